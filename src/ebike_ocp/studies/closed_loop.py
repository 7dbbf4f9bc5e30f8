"""Closed-loop rides under a disturbance scenario: the MPC, and the comparison of strategies.

Every strategy rides the *plant* (the scenario's parameters, wind and rider execution, through
:class:`~ebike_ocp.mpc.plant.PlantRider`) while it plans, if it plans, with the nominal ones.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ebike_ocp.mpc.bike_computer import BikeComputer
from ebike_ocp.mpc.controller import MpcConfig, MpcStrategy
from ebike_ocp.mpc.dp_table import DPTableStrategy
from ebike_ocp.mpc.plant import PlantRider
from ebike_ocp.mpc.scenarios import Scenario
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.results import ClosedLoopComparison, MpcRun, Ride
from ebike_ocp.plan.stats import SimStats
from ebike_ocp.plan.summary import PlanSummary
from ebike_ocp.routes import Route
from ebike_ocp.sim import (
    AggressiveStrategy,
    ConservativeStrategy,
    FollowerConfig,
    SimResult,
    SimSettings,
    Strategy,
    simulate,
)

SOC_EMPTY = 1e-3
Progress = Callable[[float], None]  # called with the position, m


def breaches(sim: SimResult, plant: PlantRider, route: Route) -> dict[str, Any]:
    """Constraint breaches of a ride: rider over-asked, battery empty, did not finish."""
    assert sim.stats is not None  # every ride of the simulator has its statistics
    counters = sim.stats.counters
    lg = sim.log
    empty = lg["soc"].to_numpy(float) <= SOC_EMPTY
    first_empty = float(lg["distance_m"].to_numpy(float)[empty][0]) if empty.any() else None
    return {
        "finished": sim.finished,
        "rider_overask_steps": int(plant.overask_steps),
        "rider_overask_time_s": float(plant.overask_time_s),
        "rider_overask_over_1pct_steps": int(plant.overask_notable_steps),
        "rider_overask_over_5pct_steps": int(plant.overask_big_steps),
        "rider_overask_max_rel": float(plant.overask_max_rel),
        "rider_clipped_steps": counters["rider_clipped_steps"],
        "battery_empty_time_s": float(lg["dt_s"].to_numpy(float)[empty].sum()),
        "battery_empty_at_km": None if first_empty is None else first_empty / 1000.0,
        "battery_empty_before_finish_km": (
            None if first_empty is None else (route.total_distance_m - first_empty) / 1000.0
        ),
        "forced_rests": counters["forced_rests"],
        "stops": sim.stats.stops,
    }


def ride(
    route: Route,
    nominal: Params,
    scenario: Scenario,
    strategy: Strategy,
    settings: SimSettings | None = None,
    *,
    label: str | None = None,
    progress: Progress | None = None,
) -> Ride:
    """Ride ``strategy`` on the scenario's plant."""
    s = settings or SimSettings()
    plant = PlantRider(strategy, power_bias=scenario.power_bias,
                       power_noise=scenario.power_noise, seed=scenario.seed, on_step=progress)
    t0 = time.perf_counter()
    sim = simulate(route, scenario.plant_params(nominal), plant, s,
                   headwind_offset_mps=scenario.headwind_fn(s.max_time_s))
    wall = time.perf_counter() - t0
    return Ride(strategy.name, label or strategy.name, sim.plan, sim.log, dict(sim.counters),
                sim.finished, wall, breaches(sim, plant, route))


def replan_stats(mpc: MpcStrategy) -> dict[str, Any]:
    """Counts and times (wall clock, s) of the MPC's re-plans."""
    rec = mpc.records
    wall = np.array([r.wall_time_s for r in rec], dtype=float)
    iters = np.array([r.iterations for r in rec], dtype=float)

    def q(a: np.ndarray, f: Callable[[np.ndarray], Any]) -> float | None:
        return float(f(a)) if len(a) else None

    return {
        "replans": len(rec),
        "replans_scheduled": sum(r.reason == "schedule" for r in rec),
        "replans_on_drift": sum(r.reason != "schedule" for r in rec),
        "replan_failures": sum(r.fallback for r in rec),
        "fallbacks": sum(r.fallback for r in rec),
        "replan_time_median_s": q(wall, np.median),
        "replan_time_p95_s": q(wall, lambda a: np.percentile(a, 95)),
        "replan_time_max_s": q(wall, np.max),
        "replan_time_total_s": float(wall.sum()),
        "replan_iterations_median": q(iters, np.median),
        "replan_iterations_max": q(iters, np.max),
        "messages": list(mpc.messages),
    }


def mpc_trace(r: Ride, mpc: MpcStrategy) -> Plan:
    """The ride's plan table plus the SOF estimate, the plan in force and the first plan."""
    t = r.plan.table.copy()
    x = t["distance_m"].to_numpy(float)
    t["sof_estimate"] = np.interp(x, mpc.trace_x, mpc.trace_sof)
    idx = mpc.plan_in_force(x)
    t["plan_id"] = idx
    cols = ("v_mps", "sof", "soc", "p_rider_w", "p_em_w")
    planned = {c: np.empty(len(x)) for c in cols}
    for i, (_, plan) in enumerate(mpc.plans):
        sel = np.asarray(idx) == i
        if not sel.any():
            continue
        px = plan.table["distance_m"].to_numpy(float)
        for c in cols:
            # controls are per segment (step), states at nodes (linear)
            vals = plan.table[c].to_numpy(float)
            if c.startswith("p_"):
                j = np.clip(np.searchsorted(px, x[sel], side="right") - 1, 0, len(px) - 1)
                planned[c][sel] = vals[j]
            else:
                planned[c][sel] = np.interp(x[sel], px, vals)
    for c in cols:
        t[f"planned_{c}"] = planned[c]
    fp = mpc.first_plan.table
    fx = fp["distance_m"].to_numpy(float)
    for c in ("time_s", "v_mps", "sof", "soc"):
        t[f"first_plan_{c}"] = np.interp(x, fx, fp[c].to_numpy(float))
    return Plan(table=t, summary=dict(r.plan.summary), power_record=r.plan.power_record)


def run_mpc(
    route: Route,
    nominal: Params,
    scenario: Scenario,
    config: MpcConfig | None = None,
    settings: SimSettings | None = None,
    *,
    progress: Progress | None = None,
) -> MpcRun:
    """Build the MPC (its first plan included in the wall time) and ride the scenario."""
    return _run_mpc(route, nominal, scenario, config, settings, progress=progress)[0]


def _run_mpc(
    route: Route,
    nominal: Params,
    scenario: Scenario,
    config: MpcConfig | None,
    settings: SimSettings | None,
    *,
    progress: Progress | None,
) -> tuple[MpcRun, MpcStrategy]:
    """:func:`run_mpc`, and the controller (for the comparison's open loop on its first plan)."""
    t0 = time.perf_counter()
    mpc = MpcStrategy(route, nominal, config)
    r = ride(route, nominal, scenario, mpc, settings, label="MPC", progress=progress)
    total = time.perf_counter() - t0
    trace = mpc_trace(r, mpc)
    ridden = PlanSummary.from_dict(trace.summary, SimStats)
    chosen = {k: v for k, v in ridden.settings.items() if k != "strategy_settings"}
    chosen.update({
        "scenario": scenario.to_dict(),
        "mpc_config": _config_dict(mpc.config),
        "first_plan_dx_m": mpc.config.dx_m,
    })
    figures = {
        **ridden.figures,
        "first_plan_time_s": mpc.first_plan.travel_time_s,
        "setup_time_s": mpc.setup_time_s,
        "closed_loop_wall_time_s": total,
        "sof_estimator_corrections": mpc.estimator.corrections,
        # the rider the estimator found most probable at the finish (factors of the rider
        # model's identified parameters: the paper's k, R, MVC; the CP rider's CP, W')
        "rider_factor_estimate": dict(zip(_factor_names(nominal),
                                          map(float, mpc.estimator.factor_estimate),
                                          strict=True)),
        # the headwind beyond the route's wind model the MPC had estimated by the finish, m/s
        "headwind_estimate_mps": None if mpc.wind is None else float(mpc.wind.estimate_mps),
        "breaches": r.breaches,
        **replan_stats(mpc),
    }
    common = dataclasses.replace(ridden.common, method="mpc")
    s = PlanSummary(common, ridden.stats, chosen, figures).to_dict()
    trace.summary = s
    return MpcRun(r, trace, s, list(mpc.records), list(mpc.plans), mpc.first_plan), mpc


def _config_dict(cfg: MpcConfig) -> dict[str, Any]:
    out = {}
    for f in dataclasses.fields(cfg):
        v = getattr(cfg, f.name)
        out[f.name] = dataclasses.asdict(v) if dataclasses.is_dataclass(v) else v
    return out


def compare_closed_loop(
    route: Route,
    nominal: Params,
    scenario: Scenario,
    config: MpcConfig | None = None,
    settings: SimSettings | None = None,
    *,
    dp: bool = True,
    progress: Callable[[str], None] | None = None,
    mpc_progress: Progress | None = None,
    cache: dict[str, Any] | None = None,
) -> ClosedLoopComparison:
    """Open-loop first plan (followed without re-planning), MPC, DP table, rule-based.

    The open-loop ride follows the MPC's own first plan (the same NLP, solved once), so the
    comparison shows what re-planning adds to it. ``cache``: a dict kept between calls on the
    same route and nominal parameters, so the DP table (nominal) is computed once for several
    scenarios.
    """
    s = settings or SimSettings()
    note = progress or (lambda name: None)
    notes: list[str] = []
    cache = {} if cache is None else cache
    note("mpc")
    mpc, controller = _run_mpc(route, nominal, scenario, config, s, progress=mpc_progress)
    first = mpc.first_plan
    note("open-loop plan")
    rides: dict[str, Ride] = {}
    # A rider with a head unit: the first plan's power targets (no speed chasing), with the
    # MPC's own force cap on the estimated F_max and its battery guards, and no re-plan.
    head_unit = dataclasses.replace(controller.config, replan=False,
                                    follower=FollowerConfig(tau_s=0.0))
    rides["open-loop"] = ride(route, nominal, scenario,
                              MpcStrategy(route, nominal, head_unit, name="open-loop"), s,
                              label=f"first plan (dx {controller.config.dx_m:g} m): its power "
                                    "targets followed, the MPC's guards, no re-plan")
    rides["mpc"] = mpc.ride
    if dp:
        note("dp-table")
        try:
            from ebike_ocp.dp import DPSettings, solve_route_dp

            if "dp_table" not in cache:
                cache["dp_table"] = solve_route_dp(route, nominal, DPSettings()).table
            rides["dp-table"] = ride(route, nominal, scenario,
                                     DPTableStrategy(cache["dp_table"], nominal), s,
                                     label="DP feedback table (estimated SOF)")
        except Exception as exc:  # the DP is optional here
            notes.append(f"dp-table not run: {exc}")
    note("aggressive")
    # the rule-based baselines see what a bike computer shows (estimated SOF, no wind)
    rides["aggressive"] = ride(route, nominal, scenario,
                               BikeComputer(AggressiveStrategy(), nominal), s,
                               label="aggressive rule-based (bike computer)")
    note("conservative")
    rides["conservative"] = ride(route, nominal, scenario,
                                 BikeComputer(ConservativeStrategy(), nominal), s,
                                 label="conservative rule-based (bike computer)")
    return ClosedLoopComparison(route, scenario.to_dict(), rides, mpc, first, notes)


_SHORT_NAMES = {"fatigue_k_per_s": "k", "recovery_r_per_s": "R", "mvc_n": "MVC", "cp_w": "CP",
                "w_prime_j": "W'"}


def _factor_names(p: Params) -> tuple[str, ...]:
    """Short names of the rider model's identified parameters (k, R, MVC for the paper's)."""
    return tuple(_SHORT_NAMES.get(f, f) for f in type(p.rider).identified_fields)
