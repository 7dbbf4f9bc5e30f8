"""Run several strategies on one route: a list of named runs, each producing a :class:`Plan`.

A run is a function of the plans already made (so a plan follower can ride the optimiser's
plan); adding the DP is one more :class:`NamedRun` in the list. The tables and files are in
:mod:`ebike_ocp.report.comparison`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from ebike_ocp.params import Params
from ebike_ocp.plan import Plan
from ebike_ocp.routes import Route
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
    from ebike_ocp.ocp import OcpSettings, solve_route

    return NamedRun("nlp", "optimal (NLP)",
                    lambda done: solve_route(route, params, OcpSettings(dx_m=dx_m)).plan)


def follower_run(route: Route, params: Params, of: str, settings: SimSettings,
                 label: str | None = None) -> NamedRun:
    """The simulator riding the plan of the earlier entry ``of``."""

    def run(done: dict[str, Plan]) -> Plan:
        return simulate(route, params, PlanFollower(done[of], name=f"follow:{of}"),
                        settings).plan

    return NamedRun(f"{of}-follow", label or f"{of.upper()} plan ridden in the simulator", run)


def strategy_runs(route: Route, params: Params, settings: SimSettings) -> list[NamedRun]:
    """Even pacing (both variants) and the paper's two rule-based strategies."""

    def even(regen: bool) -> RunFn:
        return lambda done: calibrate_even_assist(
            route, params, EvenConfig(regen_at_limit=regen), settings
        )[1].plan

    return [
        NamedRun("even", "even pacing", even(True)),
        NamedRun("even-no-regen", "even pacing, no regeneration at v_max", even(False)),
        NamedRun("aggressive", "aggressive rule-based",
                 lambda done: simulate(route, params, AggressiveStrategy(AggressiveConfig()),
                                       settings).plan),
        NamedRun("conservative", "conservative rule-based",
                 lambda done: simulate(route, params,
                                       ConservativeStrategy(ConservativeConfig()), settings).plan),
    ]


def default_runs(
    route: Route, params: Params, *, dx_m: float = 125.0, settings: SimSettings | None = None
) -> list[NamedRun]:
    """NLP plan, the NLP plan ridden in the simulator, even pacing, aggressive, conservative."""
    s = settings or SimSettings()
    return [
        nlp_run(route, params, dx_m),
        follower_run(route, params, "nlp", s),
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
