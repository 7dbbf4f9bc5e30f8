"""The comparison study: several strategies on one route, a list of named runs, each producing
a :class:`Plan`, and the table of their figures (travel time, energies, checks).

Every strategy is ridden the same way: in the simulator, on the route at its full resolution,
with the real gears, and with the same information. The optimal plan is ridden by the plan
follower ("nlp-follow"), and the savings are of that ride; the plan's own estimate ("nlp") is
a row of its own. The rule-based baselines see what a rider's bike computer shows (the SOF
estimated from the power meter by the MPC's estimator, no wind:
:class:`ebike_ocp.mpc.bike_computer.BikeComputer`), not the plant's true SOF, F_max or wind.

A run is a function of the plans already made (so a plan follower can ride the optimiser's
plan); adding the DP is one more :class:`NamedRun` in the list. The files are written by
:mod:`ebike_ocp.report.comparison`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ebike_ocp.checks.reintegration import constraint_report
from ebike_ocp.mpc.bike_computer import BikeComputer
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.results import hmm
from ebike_ocp.plan.stats import SimStats
from ebike_ocp.plan.status import Status
from ebike_ocp.routes import Route
from ebike_ocp.sim.energy import energy_account
from ebike_ocp.sim.simulator import SimSettings, simulate
from ebike_ocp.sim.strategies import (
    AggressiveConfig,
    AggressiveStrategy,
    ConservativeConfig,
    ConservativeStrategy,
    EvenConfig,
    PlanFollower,
    calibrate_even_assist,
)

RunFn = Callable[[dict[str, Plan]], Plan]


@dataclass(frozen=True)
class NamedRun:
    """One entry of a comparison: ``name`` (CSV key), ``label`` (for tables and figures) and
    ``run`` (given the plans of the earlier entries, by name, returns this entry's plan)."""

    name: str
    label: str
    run: RunFn


@dataclass
class Comparison:
    """The plans of a comparison, in run order, with their labels and run times."""

    route: Route
    params: Params
    plans: dict[str, Plan] = field(default_factory=dict)
    labels: dict[str, str] = field(default_factory=dict)
    run_time_s: dict[str, float] = field(default_factory=dict)


def nlp_run(route: Route, params: Params, dx_m: float = 125.0) -> NamedRun:
    """The minimum-time plan of the collocation NLP."""
    return NamedRun("nlp", "optimal (NLP)",
                    lambda done: solve_route(route, params, OcpSettings(dx_m=dx_m)).plan)


def follower_run(route: Route, params: Params, of: str, settings: SimSettings,
                 label: str | None = None) -> NamedRun:
    """The simulator riding the plan of the earlier entry ``of``."""

    def run(done: dict[str, Plan]) -> Plan:
        return simulate(route, params, PlanFollower(done[of], name=f"follow:{of}"),
                        settings).plan

    return NamedRun(f"{of}-follow", label or f"{of.upper()} plan ridden in the simulator", run)


#: The entry whose ride the savings are of (the optimal plan, ridden like every other).
REFERENCE = "nlp-follow"


def strategy_runs(route: Route, params: Params, settings: SimSettings, *,
                  true_information: bool = False) -> list[NamedRun]:
    """Even pacing (both variants) and the paper's two rule-based strategies, on a bike
    computer's information (``true_information``: on the plant's true SOF, F_max and wind,
    as the comparison did before it rode every strategy the same way)."""

    def view(strategy: Any) -> Any:
        return strategy if true_information else BikeComputer(strategy, params)

    def even(regen: bool) -> RunFn:
        return lambda done: calibrate_even_assist(
            route, params, EvenConfig(regen_at_limit=regen), settings, wrap=view
        )[1].plan

    return [
        NamedRun("even", "even pacing", even(True)),
        NamedRun("even-no-regen", "even pacing, no regeneration at v_max", even(False)),
        NamedRun("aggressive", "aggressive rule-based",
                 lambda done: simulate(route, params, view(AggressiveStrategy(
                     AggressiveConfig())), settings).plan),
        NamedRun("conservative", "conservative rule-based",
                 lambda done: simulate(route, params, view(ConservativeStrategy(
                     ConservativeConfig())), settings).plan),
    ]


def default_runs(
    route: Route, params: Params, *, dx_m: float = 125.0, settings: SimSettings | None = None
) -> list[NamedRun]:
    """NLP plan (its own estimate), the NLP plan ridden in the simulator (the reference of
    the savings), even pacing, aggressive, conservative (on a bike computer's information)."""
    s = settings or SimSettings()
    return [
        nlp_run(route, params, dx_m),
        follower_run(route, params, "nlp", s, label="optimal plan, ridden in the simulator"),
        *strategy_runs(route, params, s),
    ]


def run_comparison(route: Route, params: Params, runs: Sequence[NamedRun]) -> Comparison:
    """Run the entries in order; each sees the plans of those before it."""
    names = [r.name for r in runs]
    if len(set(names)) != len(names):
        raise ValueError(f"comparison entries must have distinct names, got {names}")
    comp = Comparison(route=route, params=params)
    for r in runs:
        t0 = time.perf_counter()
        comp.plans[r.name] = r.run(dict(comp.plans))
        comp.run_time_s[r.name] = time.perf_counter() - t0
        comp.labels[r.name] = r.label
    return comp


# --------------------------------------------------------------------------------------------
# The table

FINISHED_STATUSES = tuple(s.value for s in Status if s.success)


def _metrics(name: str, label: str, plan: Plan, params: Params) -> dict[str, Any]:
    s = plan.summary
    acct = energy_account(plan, params)
    ride = SimStats.from_summary(s)  # None for a plan that was not ridden (the NLP's estimate)
    t = plan.travel_time_s
    dist = float(s.get("distance_m", plan.table["distance_m"].iloc[-1]))
    violations = constraint_report(plan, params)
    return {
        "strategy": name,
        "label": label,
        "method": s.get("method", ""),
        "status": s.get("status", ""),
        "finished": s.get("status") in FINISHED_STATUSES,
        "travel_time_s": t,
        "travel_time_hmm": hmm(t),
        "avg_speed_kmh": 3.6 * dist / t if t > 0 else float("nan"),
        "battery_energy_wh": ride.battery_energy_wh if ride else acct.battery_terminal_wh,
        "battery_discharged_wh": (ride.energy_wh["battery_discharged_wh"] if ride
                                  else float("nan")),
        "rider_work_wh": ride.rider_work_wh if ride else acct.rider_work_wh,
        "stops": ride.stops if ride else 0,
        "rest_time_s": ride.rest_time_s if ride else 0.0,
        "final_soc": float(s.get("final_soc", plan.table["soc"].iloc[-1])),
        "max_sof": float(s.get("max_sof", plan.table["sof"].max())),
        "clipped_steps": ride.clipped_steps if ride else 0,
        "drivetrain": ride.drivetrain_model if ride else s.get("drivetrain_model", ""),
        "worst_constraint_violation": max(violations.values()),
        # the simulator's exact step account if there is one, else the plan table's
        "energy_residual_rel": ride.energy_residual_rel if ride else acct.battery_residual_rel,
    }


def comparison_table(
    plans: Mapping[str, Plan], labels: Mapping[str, str], params: Params
) -> pd.DataFrame:
    """One row per entry; ``saved_vs_<other>_pct`` = how much less time this entry took than
    <other>, in percent of <other>'s time (negative: it took longer)."""
    rows = [_metrics(n, labels.get(n, n), p, params) for n, p in plans.items()]
    df = pd.DataFrame(rows)
    times = dict(zip(df["strategy"], df["travel_time_s"], strict=True))
    for other, t_other in times.items():
        df[f"saved_vs_{other}_pct"] = 100.0 * (t_other - df["travel_time_s"]) / t_other
    return df


def savings_summary(df: pd.DataFrame, reference: str = REFERENCE) -> dict[str, float]:
    """Percent less time of ``reference`` against every other entry."""
    t = dict(zip(df["strategy"], df["travel_time_s"], strict=True))
    ref = t[reference]
    return {k: float(100.0 * (v - ref) / v) for k, v in t.items() if k != reference
            and np.isfinite(v)}
