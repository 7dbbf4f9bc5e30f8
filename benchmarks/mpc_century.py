"""Closed-loop comparison on the bundled century under every named scenario (docs/mpc.md).

    .venv/bin/python benchmarks/mpc_century.py [--out docs/mpc] [--scenarios a,b] [--no-dp]

Writes, per scenario, ``OUT/<scenario>/`` (the MPC trace, summary, figures, comparison files)
and ``OUT/results.json`` / ``OUT/results.md`` / ``OUT/summary.md`` (all scenarios, the last one
row per scenario). Run on an otherwise idle machine:
the replan times are wall-clock times.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from ebike_ocp.io.atomic import write_json_atomic, write_text_atomic
from ebike_ocp.mpc import SCENARIOS, load_scenario
from ebike_ocp.params import Params
from ebike_ocp.report.mpc import (
    comparison_markdown,
    comparison_record,
    results_summary_markdown,
    write_comparison_outputs,
)
from ebike_ocp.routes import load_route
from ebike_ocp.studies.closed_loop import compare_closed_loop


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="docs/mpc")
    ap.add_argument("--route", default="mt-tam-century")
    ap.add_argument("--scenarios", default=",".join(SCENARIOS))
    ap.add_argument("--no-dp", action="store_true")
    args = ap.parse_args()
    out = Path(args.out)
    route = load_route(args.route)
    params = Params()
    # results of other scenarios already in OUT are kept (re-run a few with --scenarios)
    old = out / "results.json"
    records = json.loads(old.read_text()) if old.is_file() else []
    cache: dict = {}
    for name in args.scenarios.split(","):
        t0 = time.perf_counter()
        comp = compare_closed_loop(route, params, load_scenario(name), dp=not args.no_dp,
                                   cache=cache)
        write_comparison_outputs(comp, out / name)
        rec = comparison_record(comp)
        rec["wall_time_s"] = time.perf_counter() - t0
        rec["markdown"] = comparison_markdown(comp)
        records = [r for r in records if r["scenario"]["name"] != name] + [rec]
        order = list(SCENARIOS)
        records.sort(key=lambda r: order.index(r["scenario"]["name"])
                     if r["scenario"]["name"] in order else len(order))
        write_json_atomic(out / "results.json", records)
        write_text_atomic(out / "results.md", "\n".join(r["markdown"] for r in records))
        write_text_atomic(out / "summary.md", results_summary_markdown(records))
        print(f"{name}: {rec['wall_time_s']:.0f} s", flush=True)


if __name__ == "__main__":
    main()
