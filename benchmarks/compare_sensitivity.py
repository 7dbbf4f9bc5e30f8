"""Sensitivity of the comparison on the century to what the paper leaves open.

Runs the NLP plan, even pacing and both rule-based baselines under a few variants (gear /
cadence model, thresholds of the aggressive rule, battery size, fatigue recovery) and writes
docs/comparison/sensitivity.csv and sensitivity.md.

    /work/venv/bin/python benchmarks/compare_sensitivity.py [--route mt-tam-century] [--out DIR]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import pandas as pd

from ebike_ocp.io import write_text_atomic
from ebike_ocp.params import Params, load_params
from ebike_ocp.report.comparison import hmm
from ebike_ocp.routes import load_route
from ebike_ocp.sim import (
    AggressiveConfig,
    NamedRun,
    SimSettings,
    nlp_run,
    run_comparison,
    simulate,
    strategy_runs,
)
from ebike_ocp.sim.strategies import AggressiveStrategy


def variants() -> list[tuple[str, Params, SimSettings, AggressiveConfig]]:
    base = Params()
    gears, smooth = SimSettings(), SimSettings(drivetrain="smooth")
    return [
        ("baseline (90 rpm, real gears)", base, gears, AggressiveConfig()),
        ("baselines on the smooth drivetrain", base, smooth, AggressiveConfig()),
        ("70 rpm preferred cadence", load_params(base="paper-70rpm"), gears, AggressiveConfig()),
        ("aggressive SOF_high 0.7", base, gears, AggressiveConfig(sof_high=0.7)),
        ("battery 2 x 9.6 Ah", base.replace(battery={"capacity_ah": 19.2}), gears,
         AggressiveConfig()),
        ("battery 4.8 Ah", base.replace(battery={"capacity_ah": 4.8}), gears, AggressiveConfig()),
        ("recovery R x 2", base.replace(rider={"recovery_r_per_s": 0.0126}), gears,
         AggressiveConfig()),
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--route", default="mt-tam-century")
    ap.add_argument("--out", default="docs/comparison")
    args = ap.parse_args()
    route = load_route(args.route)
    rows = []
    for label, p, s, agg in variants():
        t0 = time.perf_counter()
        runs = [nlp_run(route, p)]
        for r in strategy_runs(route, p, s):
            if r.name == "even-no-regen":
                continue
            if r.name == "aggressive":
                r = NamedRun("aggressive", r.label,
                             lambda done, p=p, s=s, agg=agg: simulate(
                                 route, p, AggressiveStrategy(agg), s).plan)
            runs.append(r)
        comp = run_comparison(route, p, runs)
        t = {k: v.travel_time_s for k, v in comp.plans.items()}
        row = {"variant": label}
        for k in ("nlp", "even", "aggressive", "conservative"):
            row[f"{k}_time"] = hmm(t[k])
            row[f"{k}_s"] = t[k]
            if k != "nlp":
                row[f"saving_vs_{k}_pct"] = 100.0 * (t[k] - t["nlp"]) / t[k]
        row["conservative_stops"] = comp.plans["conservative"].summary["stops"]
        row["aggressive_final_soc"] = comp.plans["aggressive"].summary["final_soc"]
        rows.append(row)
        print(f"{label}: {row} ({time.perf_counter() - t0:.0f} s)", flush=True)
    df = pd.DataFrame(rows)
    out = Path(args.out)
    write_text_atomic(out / "sensitivity.csv", df.to_csv(index=False, float_format="%.6g"))
    lines = [
        "| variant | NLP | even | aggressive | conservative | saving vs even | vs aggressive | "
        "vs conservative | conservative stops | aggressive final SOC |",
        "|" + "---|" * 10,
    ]
    for r in rows:
        lines.append(
            f"| {r['variant']} | {r['nlp_time']} | {r['even_time']} | {r['aggressive_time']} | "
            f"{r['conservative_time']} | {r['saving_vs_even_pct']:.1f} % | "
            f"{r['saving_vs_aggressive_pct']:.1f} % | {r['saving_vs_conservative_pct']:.1f} % | "
            f"{r['conservative_stops']} | {r['aggressive_final_soc']:.2f} |"
        )
    write_text_atomic(out / "sensitivity.md", "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
