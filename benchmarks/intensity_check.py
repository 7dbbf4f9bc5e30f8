"""NP, IF and TSS of written plans, computed independently of
ebike_ocp.metrics.intensity (issue 23).

Reads each PLAN_DIR's plan.csv and summary.json; rebuilds the rider power on a 1-s grid by
sampling each row's power at every whole second (pandas, not the package's energy-exact
resampling), takes the 30-s rolling mean, its 4th-power mean and root; IF with the FTP in
summary.json (the rider's CP), TSS = 100 x hours x IF^2. Prints them beside summary.json's.

Run: ``python benchmarks/intensity_check.py out/climb_if out/climb_tss ...`` (instant).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd


def independent(plan_dir: Path) -> dict[str, float]:
    table = pd.read_csv(plan_dir / "plan.csv", comment="#")
    summary = json.loads((plan_dir / "summary.json").read_text())
    t = table["time_s"].to_numpy()
    p = table["p_rider_w"].to_numpy()
    seconds = np.arange(0.5, np.floor(t[-1]), 1.0)  # each second's midpoint
    row = np.searchsorted(t, seconds, side="right") - 1
    series = pd.Series(p[row])
    rolling = series.rolling(30).mean().dropna()
    np_w = float((rolling ** 4).mean() ** 0.25)
    ftp = float(summary["rider"]["parameters"]["cp_w"])
    hours = (t[-1] - t[0]) / 3600.0
    return {"np_w": np_w, "if": np_w / ftp, "tss": 100.0 * hours * (np_w / ftp) ** 2,
            "summary_np_w": summary["np_w"], "summary_if": summary["intensity_factor"],
            "summary_tss": summary["tss"], "travel_time_s": summary["travel_time_s"],
            "goal": summary["goal"]["description"]}


if __name__ == "__main__":
    print("| plan | goal | time | NP W (summary) | IF (summary) | TSS (summary) |")
    print("|---|---|---|---|---|---|")
    for d in sys.argv[1:]:
        r = independent(Path(d))
        m, s = divmod(round(r["travel_time_s"]), 60)
        print(f"| {Path(d).name} | {r['goal']} | {m // 60}:{m % 60:02d}:{s:02d} | "
              f"{r['np_w']:.1f} ({r['summary_np_w']:.1f}) | {r['if']:.3f} "
              f"({r['summary_if']:.3f}) | {r['tss']:.1f} ({r['summary_tss']:.1f}) |")
