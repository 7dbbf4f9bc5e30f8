"""Sensitivity of the comparison on the century to what the paper leaves open.

Runs :func:`ebike_ocp.studies.sensitivity.run_sensitivity` (the NLP plan, even pacing and
both rule-based baselines under a few variants: gear / cadence model, thresholds of the
aggressive rule, battery size, fatigue recovery) and writes docs/comparison/sensitivity.csv
and sensitivity.md.

    .venv/bin/python benchmarks/compare_sensitivity.py [--route mt-tam-century] [--out DIR]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from ebike_ocp.io.atomic import write_text_atomic
from ebike_ocp.routes import load_route
from ebike_ocp.studies.sensitivity import run_sensitivity


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--route", default="mt-tam-century")
    ap.add_argument("--out", default="docs/comparison")
    args = ap.parse_args()
    route = load_route(args.route)
    rows = run_sensitivity(route, log=lambda msg: print(msg, flush=True))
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
