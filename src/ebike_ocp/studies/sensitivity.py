"""The sensitivity study: the comparison on one route under variants of what the paper leaves
open (gear / cadence model, thresholds of the aggressive rule, battery size, fatigue
recovery). Returns one row of travel times and savings per variant."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from ebike_ocp.params import Params, load_params
from ebike_ocp.plan.results import hmm
from ebike_ocp.routes import Route
from ebike_ocp.sim import AggressiveConfig, SimSettings, simulate
from ebike_ocp.sim.strategies import AggressiveStrategy
from ebike_ocp.studies.comparison import NamedRun, nlp_run, run_comparison, strategy_runs

Variant = tuple[str, Params, SimSettings, AggressiveConfig]


def default_variants() -> list[Variant]:
    """The variants of docs/comparison/sensitivity.md."""
    base = Params()
    gears, smooth = SimSettings(), SimSettings(drivetrain="smooth")
    return [
        ("baseline (90 rpm, real gears)", base, gears, AggressiveConfig()),
        ("baselines on the smooth drivetrain", base, smooth, AggressiveConfig()),
        ("70 rpm preferred cadence", load_params(base="paper-70rpm"), gears, AggressiveConfig()),
        ("aggressive SOF_high 0.7", base, gears,
         AggressiveConfig(sof=replace(AggressiveConfig().sof, high=0.7))),
        ("battery 2 x 9.6 Ah", base.replace(battery={"capacity_ah": 19.2}), gears,
         AggressiveConfig()),
        ("battery 4.8 Ah", base.replace(battery={"capacity_ah": 4.8}), gears, AggressiveConfig()),
        ("recovery R x 2", base.replace(rider={"recovery_r_per_s": 0.0126}), gears,
         AggressiveConfig()),
    ]


def run_sensitivity(route: Route, variants: list[Variant] | None = None, *,
                    log: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    """The NLP plan, even pacing and both rule-based baselines under each variant."""
    rows = []
    for label, p, s, agg in variants or default_variants():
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
        row: dict[str, Any] = {"variant": label}
        for k in ("nlp", "even", "aggressive", "conservative"):
            row[f"{k}_time"] = hmm(t[k])
            row[f"{k}_s"] = t[k]
            if k != "nlp":
                row[f"saving_vs_{k}_pct"] = 100.0 * (t[k] - t["nlp"]) / t[k]
        row["conservative_stops"] = comp.plans["conservative"].summary["stops"]
        row["aggressive_final_soc"] = comp.plans["aggressive"].summary["final_soc"]
        rows.append(row)
        if log is not None:
            log(f"{label}: {row} ({time.perf_counter() - t0:.0f} s)")
    return rows
