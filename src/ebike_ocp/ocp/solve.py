"""Solve the minimum-time problem on a route with IPOPT and return a :class:`Plan`."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ebike_ocp.assist_modes import add_assist_modes
from ebike_ocp.errors import InfeasibleError
from ebike_ocp.goals import RideGoal, battery_used_wh, rider_work_j
from ebike_ocp.mesh import MeshInputs, Road, collocation_scheme, mesh_inputs, mesh_on_nodes
from ebike_ocp.model import motor_model, rider_model, smooth_cadence_radps
from ebike_ocp.ocp.budget import refinement_budget_stop
from ebike_ocp.ocp.diagnostics import constraint_violations, describe_failure
from ebike_ocp.ocp.initial_guess import initial_guess
from ebike_ocp.ocp.refine import (
    ASSIST_THRESHOLD_W,
    BRAKE_THRESHOLD_N,
    control_figures,
    refine_nodes,
    ride_intervals,
    splittable,
    transfer_duals,
    transfer_solution,
)
from ebike_ocp.ocp.settings import OcpSettings
from ebike_ocp.ocp.transcription import (
    BATTERY_ENERGY_PRICE_S_PER_WH,
    BRAKE_WORK_PRICE_S_PER_WH,
    RIDER_WORK_PRICE_S_PER_KJ,
    Transcription,
    build_transcription,
    constraint_bounds,
    travel_time_s,
    variable_bounds,
)
from ebike_ocp.params import Params, ebike_summary
from ebike_ocp.plan import Plan
from ebike_ocp.plan_table import make_plan_table
from ebike_ocp.results import NlpStats, Status
from ebike_ocp.routes import Route

#: IPOPT options of a solve that starts from a solution, primal and dual (a refined mesh, the
#: next pass of the elapsed-time fixed point, the secondary criterion's cost): the start's
#: multipliers are used and the barrier parameter starts small, as near a solution it should
#: (from the default 0.1 IPOPT would first walk away from it). The start is pushed 1e-3 off
#: its bounds, not 1e-6 as the MPC's re-plans are: a refined mesh's start is not feasible
#: (the coarse controls held on the finer intervals), and measured on the century's first
#: refinement (1,214 -> 4,244 intervals) that took 96 IPOPT iterations instead of 133
#: (benchmarks/optimize_default.py; mu_init 1e-3..1e-6 changed nothing under the adaptive
#: barrier rule, the monotone one took 122..268).
REFINE_WARM_START_OPTIONS: dict[str, Any] = {
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-3,
    "warm_start_bound_frac": 1e-3,
    "warm_start_slack_bound_push": 1e-3,
    "warm_start_slack_bound_frac": 1e-3,
    "warm_start_mult_bound_push": 1e-3,
    "mu_init": 1e-5,
}

IPOPT_CONVERGED = {"Solve_Succeeded": Status.LOCALLY_OPTIMAL.value,
                   "Solved_To_Acceptable_Level": Status.ACCEPTABLE.value}


FirstSolve = Callable[[MeshInputs, np.ndarray],
                      tuple[Transcription, dict[str, Any], dict[str, Any] | None]]
"""``first_solve(mesh, x_initial) -> (transcription, raw, time_reference)``: the uniform mesh's
solve, as :func:`solve_with_time_reference` returns it, on a transcription of its own."""


@dataclass
class OcpResult:
    """A solve of the NLP or a re-plan of the MPC (one type for both): the plan, plus what a
    warm start or a diagnosis needs. ``node``: the node a re-plan started from (0: the route's
    start); ``n_intervals_solved``: the size of the NLP solved (0: the whole route's);
    ``recovery``: solved with the adaptive barrier rule (a poor warm start)."""

    plan: Plan
    w: np.ndarray = field(repr=False)
    lam_x: np.ndarray = field(repr=False)
    lam_g: np.ndarray = field(repr=False)
    transcription: Transcription = field(repr=False)
    mesh: MeshInputs = field(repr=False)
    node: int = 0
    n_intervals_solved: int = 0
    recovery: bool = False

    @property
    def converged(self) -> bool:
        """IPOPT converged (to its tolerances or its acceptable ones)."""
        return self.plan.converged

    @property
    def solver_status(self) -> str:
        return str(self.plan.summary.get("solver_status", "unknown"))

    @property
    def iterations(self) -> int:
        return int(self.plan.summary.get("iterations", -1))

    @property
    def solve_time_s(self) -> float:
        return float(self.plan.summary.get("solve_time_s", float("nan")))


def solve_mesh(
    tr: Transcription,
    mesh: MeshInputs,
    x_initial: np.ndarray,
    settings: OcpSettings,
    *,
    warm_start: OcpResult | None = None,
    guess_w: np.ndarray | None = None,
    secondary: float = 1.0,
    assist_ratio: np.ndarray | None = None,
    elapsed_s: np.ndarray | None = None,
) -> dict[str, Any]:
    """Run IPOPT once on a built transcription; raw results and stats. ``guess_w``: a
    starting point (scaled) instead of the initial guess; ``secondary``: the weight of the
    secondary criterion (0: the travel time alone); ``assist_ratio``: each interval's assist
    ratio (an assist mode per section; None: the motor's); ``elapsed_s``: the reference time
    since the start of each interval (a rider with a long-ride decline; see
    :func:`solve_with_time_reference`)."""
    p = tr.params
    t0 = time.perf_counter()
    grades, winds = mesh.point_inputs(tr.scheme.degree)
    par = tr.parameter_vector(grades, winds, h_m=mesh.h_m, secondary=secondary,
                              assist_ratio=assist_ratio, elapsed_s=elapsed_s)
    lbx, ubx = variable_bounds(tr, x_initial, settings.soc_final_min, settings.sof_max)
    lbg, ubg = constraint_bounds(tr)
    args: dict[str, Any] = {"p": par, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
    if warm_start is not None:
        args.update(x0=warm_start.w, lam_x0=warm_start.lam_x, lam_g0=warm_start.lam_g)
    elif guess_w is not None:
        args["x0"] = np.clip(guess_w, lbx, ubx)
    else:
        states, controls = initial_guess(mesh.nodes_m, mesh.grade, mesh.headwind_mps, p, x_initial)
        tau = tr.scheme.tau[1:]
        coll = states[:, :-1, None] + (states[:, 1:, None] - states[:, :-1, None]) * tau
        args["x0"] = np.clip(tr.pack(states, controls, coll.transpose(0, 2, 1)), lbx, ubx)
    guess_time = time.perf_counter() - t0
    t1 = time.perf_counter()
    sol = tr.solver(**args)
    solve_time = time.perf_counter() - t1
    stats = tr.solver.stats()
    return {
        "w": np.asarray(sol["x"]).ravel(),
        "g": np.asarray(sol["g"]).ravel(),
        "lam_x": np.asarray(sol["lam_x"]).ravel(),
        "lam_g": np.asarray(sol["lam_g"]).ravel(),
        "lbg": lbg,
        "ubg": ubg,
        "lbx": lbx,
        "ubx": ubx,
        "stats": stats,
        "solve_time_s": solve_time,
        "guess_time_s": guess_time,
    }


def solve_route(
    route: Route,
    params: Params,
    settings: OcpSettings | None = None,
    *,
    raise_on_failure: bool = True,
    first_solve: FirstSolve | None = None,
) -> OcpResult:
    """The minimum-time plan over ``route``.

    Raises InfeasibleError (naming the most violated constraint) when IPOPT does not converge,
    unless ``raise_on_failure`` is False, in which case the plan's summary says so.
    ``first_solve``: solves the uniform mesh in place of a fresh build (a sweep's reused,
    warm-started NLP, :mod:`ebike_ocp.ocp.reuse`); the refinement then goes on as usual.

    The adaptive mesh (docs/model.md, "Constraints along the road"): after each solve every
    interval is ridden on the route at ``road_step_m`` under its controls, and the intervals
    whose ride shows a defect are cut and the problem solved again, primal-dual warm from the
    coarser solution. For a rider with a long-ride decline the fixed point of the elapsed-time
    reference (:func:`solve_with_time_reference`) is iterated in the same passes: each solve
    takes the previous solution's times, and the loop ends only when the mesh shows no defect
    and the reference agrees with the plan's own times.
    """
    settings = settings or OcpSettings()
    scheme = collocation_scheme(settings.degree, settings.scheme)
    mesh = mesh_inputs(route, settings.dx_m, params, scheme)
    cold_options = settings.ipopt_options()
    warm_options = {**cold_options, **REFINE_WARM_START_OPTIONS}

    def build(n: int, options: dict[str, Any]) -> Transcription:
        return build_transcription(params, n, settings.dx_m, degree=settings.degree,
                                   scheme=settings.scheme, ipopt_options=options)

    tr = build(mesh.n_intervals, cold_options) if first_solve is None else None
    solvers = {} if tr is None else {"cold": tr.solver}  # the current mesh's, built as needed

    def with_solver(kind: str) -> Transcription:
        assert tr is not None
        if kind not in solvers:
            solvers[kind] = tr.make_solver(cold_options if kind == "cold" else warm_options)
        return dataclasses.replace(tr, solver=solvers[kind])

    init = params.initial
    x_initial = np.array([init.v_mps, init.sof, init.soc])
    road = Road.from_route(route, params, settings.road_step_m)
    rider = rider_model(params)
    decline = rider.uses_elapsed_time
    reference: np.ndarray | None = None
    if decline and first_solve is None:
        states, _ = initial_guess(mesh.nodes_m, mesh.grade, mesh.headwind_mps, params,
                                  x_initial)
        reference = np.cumsum(np.diff(mesh.nodes_m) / states[0, 1:])
    start: _Warm | None = None  # a primal-dual start on the current mesh
    rounds: list[dict[str, Any]] = []
    total_iter = 0
    refinements = 0
    same_mesh_passes = 0
    mismatch = 0.0
    stopped: str | None = None
    new_mesh = True
    while True:
        t_round = time.perf_counter()
        warm = start is not None
        first_info: dict[str, Any] | None = None
        if tr is None:
            assert first_solve is not None
            tr, raw, first_info = first_solve(mesh, x_initial)
            solvers = {"cold": tr.solver}
            iterations = int((first_info or {}).get("ipopt_iterations_all_passes",
                                                    raw["stats"].get("iter_count", 0)))
            if decline and "max_cp_mismatch_w" not in (first_info or {}):
                reference = interval_ref_times_s(tr, mesh, raw["w"])  # no fixed point: its own
        else:
            raw = solve_mesh(with_solver("warm") if warm else with_solver("cold"), mesh,
                             x_initial, settings, warm_start=start, elapsed_s=reference)
            iterations = int(raw["stats"].get("iter_count", 0))
        build_s, new_mesh = (tr.build_time_s if new_mesh else 0.0), False
        retried = False
        if warm and not raw["stats"].get("success", False):
            # a warm start that does not converge: the same start, primal only, cold options
            assert start is not None
            first_time = raw["solve_time_s"]
            raw = solve_mesh(with_solver("cold"), mesh, x_initial, settings, guess_w=start.w,
                             elapsed_s=reference)
            raw["solve_time_s"] += first_time
            iterations += int(raw["stats"].get("iter_count", 0))
            retried = True
        plan = make_plan(tr, mesh, raw, route, settings)
        total_iter += iterations
        times = interval_ref_times_s(tr, mesh, raw["w"]) if decline else None
        if decline and first_info is not None and "max_cp_mismatch_w" in first_info:
            mismatch = float(first_info["max_cp_mismatch_w"])
        elif decline:
            assert reference is not None and times is not None
            mismatch = float(np.max(np.abs(rider.max_crank_power_w(1.0, 0.0, times)
                                           - rider.max_crank_power_w(1.0, 0.0, reference))))
        rides = ride_intervals(plan, params, road)
        v_max = params.limits.v_max_mps
        v_tol = v_max * settings.refine_speed_tol
        over = rides.max_v_mps > v_max + v_tol
        # The speed the interval really ends at, against the plan's: errors that the ride
        # carries on (and on a descent at the cap, over the cap) and that bias the time.
        off = np.abs(rides.end_v_mps - plan.column("v_mps")[1:]) > v_tol
        # An interval that assists while braking needs finer controls: held over it, motor
        # and brake together hold a speed (reach v_max, then stay at it) that a rider would
        # hold by assisting first and braking after.
        fights = ((plan.column("p_em_w")[:-1] > ASSIST_THRESHOLD_W)
                  & (plan.column("brake_n")[:-1] > BRAKE_THRESHOLD_N))
        split = (over | off | fights) & splittable(mesh, road, settings)
        rounds.append({"n_intervals": mesh.n_intervals,
                       "travel_time_s": plan.travel_time_s,
                       "iterations": iterations,
                       "solver_status": plan.summary["solver_status"],
                       "warm_start": "primal-dual" if warm and not retried else
                       "primal" if warm else "initial guess",
                       "intervals_over_v_max": int(np.sum(over)),
                       "intervals_off_speed": int(np.sum(off)),
                       "intervals_assist_while_braking": int(np.sum(fights)),
                       "max_interval_v_mps": float(np.max(rides.max_v_mps)),
                       **({"max_cp_mismatch_w": mismatch} if decline else {}),
                       "build_time_s": build_s,
                       "solve_time_s": raw["solve_time_s"],
                       "round_time_s": time.perf_counter() - t_round + build_s})
        if not plan.converged:
            break
        if np.any(split) and refinements < settings.refine_rounds:
            nodes = refine_nodes(mesh.nodes_m, split, settings.refine_split, road.edges_m)
            stopped = refinement_budget_stop(mesh.n_intervals, len(nodes) - 1, settings)
            if stopped is None:
                fine = mesh_on_nodes(route, nodes, params, scheme)
                tr_fine = build(fine.n_intervals, warm_options)
                w = transfer_solution(tr, mesh, raw["w"], tr_fine, fine)
                lam_x, lam_g = transfer_duals(tr, mesh, raw["lam_x"], raw["lam_g"], tr_fine,
                                              fine)
                start = _Warm(w, lam_x, lam_g)
                if decline:
                    reference = interval_ref_times_s(tr_fine, fine, w)
                tr, mesh = tr_fine, fine
                solvers = {"warm": tr.solver}
                refinements += 1
                same_mesh_passes = 0
                new_mesh = True
                continue
        if (decline and mismatch > TIME_REFERENCE_TOL_W
                and same_mesh_passes < TIME_REFERENCE_MAX_PASSES - 1):
            # the fixed point on this mesh: again, with the plan's own times as the reference
            start = _Warm(raw["w"], raw["lam_x"], raw["lam_g"])
            reference = times
            same_mesh_passes += 1
            continue
        break
    if decline:
        plan.summary["elapsed_time_reference"] = {
            "method": "fixed point: CP(t) at the previous pass's times (NLP parameters), "
                      "iterated in the mesh-refinement passes",
            "passes": len(rounds),
            "ipopt_iterations_all_passes": total_iter,
            "max_cp_mismatch_w": mismatch,
            "converged": bool(mismatch <= TIME_REFERENCE_TOL_W),
        }
    if settings.measure_secondary_cost and plan.converged:
        # The same mesh with the travel time alone, from this solution (primal-dual warm):
        # what the secondary criterion (least battery energy, then rider effort) costs in time.
        alone = solve_mesh(with_solver("warm"), mesh, x_initial, settings,
                           warm_start=_Warm(raw["w"], raw["lam_x"], raw["lam_g"]),
                           secondary=0.0, elapsed_s=reference)
        if not alone["stats"].get("success", False):
            alone = solve_mesh(with_solver("cold"), mesh, x_initial, settings,
                               guess_w=raw["w"], secondary=0.0, elapsed_s=reference)
        alone_plan = make_plan(tr, mesh, alone, route, settings)
        total_iter += alone_plan.summary["iterations"]
        if alone_plan.converged:
            t_alone = alone_plan.travel_time_s
            a = alone_plan.summary
            plan.summary["secondary_criterion"] = {
                **plan.summary["secondary_criterion"],
                "time_alone_travel_time_s": t_alone,
                "time_cost_s": plan.travel_time_s - t_alone,
                "time_cost_rel": plan.travel_time_s / t_alone - 1.0,
                "time_alone_battery_energy_wh": a["battery_energy_wh"],
                "time_alone_rider_work_kj": a["rider_work_kj"],
                "time_alone_brake_energy_wh": a["brake_energy_wh"],
                "time_alone_assist_while_braking_intervals": a["assist_while_braking_intervals"],
                "time_alone_iterations": a["iterations"],
            }
    plan.summary.update(
        mesh_refinement=rounds,
        iterations_total=total_iter,
        min_dx_m=float(np.min(mesh.h_m)),
        build_time_total_s=float(sum(r["build_time_s"] for r in rounds)),
        solve_time_total_s=float(sum(r["solve_time_s"] for r in rounds)),
    )
    if stopped is not None:
        plan.summary["mesh_refinement_stopped"] = stopped
    result = OcpResult(plan, raw["w"], raw["lam_x"], raw["lam_g"], tr, mesh)
    if raise_on_failure and not plan.converged:
        raise InfeasibleError(describe_failure(plan.summary, settings))
    return result


# The long-ride decline in the NLP: elapsed time is not a state of the spatial-domain problem,
# so the rider's CP(t) is evaluated at a reference time profile (an NLP parameter per
# interval), and the solve is repeated with the plan's own times until the CP they give
# differs by less than this from the reference's (a fixed point: docs/model.md).
TIME_REFERENCE_TOL_W = 0.25
TIME_REFERENCE_MAX_PASSES = 4


def interval_ref_times_s(tr: Transcription, mesh: MeshInputs, w: np.ndarray) -> np.ndarray:
    """The reference time of each interval for the long-ride decline, s: the time since the
    start at its end, the latest in it, so CP(t) there is the lowest the interval sees and the
    decline is never understated within an interval."""
    parts = tr.unpack(w)
    v = parts["nodes"][0]
    return np.cumsum(travel_time_s(v[:-1], parts["collocation"][0], tr.scheme, mesh.h_m))


def _reference_of(tr: Transcription, mesh: MeshInputs, w: np.ndarray) -> np.ndarray | None:
    """The reference times of solution ``w`` for a rider with a long-ride decline, else None."""
    return interval_ref_times_s(tr, mesh, w) if rider_model(tr.params).uses_elapsed_time else None


def solve_with_time_reference(
    tr: Transcription, mesh: MeshInputs, x_initial: np.ndarray, settings: OcpSettings,
    guess_w: np.ndarray | None = None,
) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """:func:`solve_mesh`; for a rider with a long-ride decline, re-solved (warm) with the
    plan's own times as the reference until the decline they imply agrees with the
    reference's within :data:`TIME_REFERENCE_TOL_W` (the second value reports it; None for
    other riders)."""
    p = tr.params
    rider = rider_model(p)
    if not rider.uses_elapsed_time:
        return solve_mesh(tr, mesh, x_initial, settings, guess_w=guess_w), None
    if guess_w is not None:
        reference = interval_ref_times_s(tr, mesh, guess_w)
    else:
        states, _ = initial_guess(mesh.nodes_m, mesh.grade, mesh.headwind_mps, p, x_initial)
        reference = np.cumsum(np.diff(mesh.nodes_m) / states[0, 1:])
    total_solve = 0.0
    iterations = 0
    raw: dict[str, Any] = {}
    mismatch = np.inf
    passes = 0
    warm = None
    for passes in range(1, TIME_REFERENCE_MAX_PASSES + 1):  # noqa: B007 (reported below)
        raw = solve_mesh(tr, mesh, x_initial, settings, warm_start=warm,
                         guess_w=guess_w if warm is None else None, elapsed_s=reference)
        total_solve += raw["solve_time_s"]
        iterations += int(raw["stats"].get("iter_count", 0))
        times = interval_ref_times_s(tr, mesh, raw["w"])
        cp_ref = rider.max_crank_power_w(1.0, 0.0, reference)
        cp_new = rider.max_crank_power_w(1.0, 0.0, times)
        mismatch = float(np.max(np.abs(cp_new - cp_ref)))
        reference = times
        if mismatch <= TIME_REFERENCE_TOL_W or not raw["stats"].get("success", False):
            break
        warm = _Warm(raw["w"], raw["lam_x"], raw["lam_g"])
    raw["solve_time_s"] = total_solve
    info = {
        "method": "fixed point: CP(t) at the previous pass's times (NLP parameters)",
        "passes": passes,
        "ipopt_iterations_all_passes": iterations,
        "max_cp_mismatch_w": mismatch,
        "converged": bool(mismatch <= TIME_REFERENCE_TOL_W),
    }
    return raw, info


@dataclass
class _Warm:
    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray


def make_plan(
    tr: Transcription, mesh: MeshInputs, raw: dict[str, Any], route: Route, settings: OcpSettings,
    *, params: Params | None = None,
) -> Plan:
    """The plan and summary of one IPOPT run (``raw`` as returned by :func:`solve_mesh`).
    ``params``: the parameters the NLP was solved for, if not ``tr.params`` (a re-plan for an
    identified rider)."""
    p = tr.params if params is None else params
    parts = tr.unpack(raw["w"])
    v, sof, soc = parts["nodes"]
    p_rider, p_mot, p_gen, brake = parts["controls"]
    # what the motor delivers at each row's speed (the command faded by an assist cut-off)
    p_command = p_mot
    p_mot = p_mot * motor_model(p).command_fade(v[:-1])
    p_em = p_mot - p_gen
    dt = travel_time_s(v[:-1], parts["collocation"][0], tr.scheme, mesh.h_m)
    time_s = np.concatenate([[0.0], np.cumsum(dt)])
    table = make_plan_table(
        distance_m=mesh.nodes_m,
        elevation_m=mesh.elevation_m,
        grade=mesh.grade,
        time_s=time_s,
        v_mps=v,
        sof=sof,
        soc=soc,
        p_rider_w=p_rider,
        p_em_w=p_em,
        brake_n=brake,
        cadence_radps=smooth_cadence_radps(v[:-1], p),
        params=p,
        headwind_mps=mesh.headwind_mps,
    )
    stats = raw["stats"]
    return_status = str(stats.get("return_status", "unknown"))
    status = IPOPT_CONVERGED.get(return_status)
    if status is None:
        status = (Status.INFEASIBLE if "Infeasible" in return_status else Status.FAILED).value
    violations = constraint_violations(tr, raw)
    nlp_stats = NlpStats(
        solver="ipopt",
        solver_status=return_status,
        iterations=int(stats.get("iter_count", -1)),
        build_time_s=tr.build_time_s,
        guess_time_s=raw["guess_time_s"],
        solve_time_s=raw["solve_time_s"],
        n_variables=tr.n_variables,
        constraint_violation=max(violations.values()) if violations else 0.0,
        constraint_violation_by_group=violations,
        max_simultaneous_motor_generator_w=float(np.max(np.minimum(p_mot, p_gen))),
    )
    summary: dict[str, Any] = {
        "method": "nlp",
        "status": status,
        # IPOPT is a local method: its success is a local optimum; only a global method (the
        # DP on its grid, `ebike-ocp validate`) can say more.
        "optimality": ("locally optimal" if status == Status.LOCALLY_OPTIMAL.value else
                       "locally optimal (to IPOPT's acceptable tolerance)"
                       if status == Status.ACCEPTABLE.value else status),
        **nlp_stats.as_dict(),
        "travel_time_s": float(time_s[-1]),
        "final_soc": float(soc[-1]),
        "max_sof": float(np.max(sof)),
        "distance_m": float(mesh.nodes_m[-1]),
        "climbing_m": float(route.climbing_m),
        "route": route.name,
        "dx_m": mesh.dx_m,
        "n_intervals": mesh.n_intervals,
        "collocation": {"scheme": tr.scheme.scheme, "degree": tr.scheme.degree},
        "soc_final_min": settings.soc_final_min,
        "sof_max": settings.sof_max,
        "drivetrain_model": "smooth",
        "ebike": ebike_summary(p),
        "goal": RideGoal(soc_final=settings.soc_final_min).to_dict() if settings.sof_max >= 1.0
        else RideGoal("effort", effort=settings.sof_max,
                      soc_final=settings.soc_final_min).to_dict(),
        "rider_work_wh": rider_work_j(table) / 3600.0,
        "battery_used_wh": battery_used_wh(table, p),
        **control_figures(table),
        "secondary_criterion": {
            "order": ["travel time", "least battery energy", "least rider work"],
            "battery_energy_price_s_per_wh": BATTERY_ENERGY_PRICE_S_PER_WH,
            "brake_work_price_s_per_wh": BRAKE_WORK_PRICE_S_PER_WH,
            "rider_work_price_s_per_kj": RIDER_WORK_PRICE_S_PER_KJ,
        },
        "params": p.to_dict(),
    }
    return add_assist_modes(Plan(table=table, summary=summary), p, command_w=p_command)
