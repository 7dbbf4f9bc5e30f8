"""Check plan folders (any command's output) against their e-bike class's rules.

Prints, per folder: the bike, rows faster than the cut-off (by 0.5 %), the largest assist at
those rows, the motor's largest and smallest power, and each rule's worst excess
(``ebike_ocp.checks.assist``). Run: ``python benchmarks/ebike_check.py out/eu out/eu-sim``.
The bike is the one in the folder's summary.json (``ebike``), re-read with its name.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ebike_ocp.checks.assist import assist_above_cutoff_rows, assist_report
from ebike_ocp.params import Params, with_ebike
from ebike_ocp.plan.plan import Plan
from ebike_ocp.support.durations import format_duration


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path)
    ap.add_argument("--mode", default=None,
                    help="check the assist ratio against this mode (not the plan's column)")
    args = ap.parse_args()
    for folder in args.folders:
        plan = Plan.read(folder)
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        p = with_ebike(Params(), summary["ebike"]["name"])
        mode = summary["params"]["motor"].get("assist_mode", "")
        if args.mode:
            mode = args.mode
            plan.table = plan.table.drop(columns=["assist_mode"], errors="ignore")
        if mode:
            p = p.replace(motor={"assist_mode": mode})
        t = plan.table
        v, pem = t["v_mps"].to_numpy(float), t["p_em_w"].to_numpy(float)
        fast = v > p.motor.assist_cutoff_kmh / 3.6 * 1.005
        print(f"{folder}: {summary['method']}, bike {p.ebike}"
              f"{' mode ' + mode if mode else ''}, {format_duration(plan.travel_time_s)}, "
              f"{len(t)} rows")
        print(f"  rows above the cut-off (+0.5 %): {assist_above_cutoff_rows(plan, p)}, "
              f"largest assist there {np.max(pem[fast], initial=0.0):.3g} W; "
              f"motor power {pem.min():.3g} .. {pem.max():.4g} W "
              f"(peak {p.motor.p_motoring_max_w:g} W, regeneration up to "
              f"{p.motor.p_regen_max_w:g} W)")
        for rule, excess in assist_report(plan, p).items():
            print(f"  {rule}: {excess:.3g}")


if __name__ == "__main__":
    main()
