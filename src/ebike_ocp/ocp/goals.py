"""The NLP for each ride goal (``ebike_ocp.plan.goal``): fastest, target time, bounded effort.

* fastest: :func:`~ebike_ocp.ocp.solve.solve_route` as it is;
* effort X: the rider model says what X bounds (``RiderModel.effort_sof_max`` and
  ``effort_margins``): the fastest ride with SOF <= its bound on every state variable
  (``OcpSettings.sof_max``); then, if the ride breaks one of the model's whole-ride margins
  (the critical-power rider: mean power <= X PD(T)), warm-started from it, the same NLP with
  those margins, functions of the NLP's travel time and rider work, as constraint rows;
* target time T: first the fastest ride (its time T_min says whether T can be made at all:
  a target below it is infeasible, and the error names T_min); then, warm-started from it,
  the NLP with the rider's work sum_i P_rider,i dt_i as the objective and the travel time
  sum_i dt_i <= T as one more constraint (dt_i the same quadrature of 1/v the time objective
  uses), solved on the uniform mesh first and then on the fastest ride's refined mesh
  (:func:`_least_effort`). The built transcription is reused: only the objective and one
  constraint row are new, so no physics is restated here.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import casadi as ca
import numpy as np

from ebike_ocp.errors import InfeasibleError, InputError
from ebike_ocp.mesh import mesh_inputs
from ebike_ocp.metrics.intensity import NP_WINDOW_S
from ebike_ocp.model import rider_model
from ebike_ocp.ocp import ipopt
from ebike_ocp.ocp.diagnostics import describe_failure
from ebike_ocp.ocp.infeasibility import explain_failure
from ebike_ocp.ocp.refine import transfer_duals, transfer_solution
from ebike_ocp.ocp.settings import OcpSettings
from ebike_ocp.ocp.solve import (
    REFINE_WARM_START_OPTIONS,
    TIME_REFERENCE_MAX_PASSES,
    OcpResult,
    interval_ref_times_s,
    make_plan,
    solve_route,
    time_fixed_point,
)
from ebike_ocp.ocp.transcription import (
    EXCESS_POWER_PENALTY,
    EXCESS_ROW,
    MOTOR_USE_PENALTY,
    N_CONTROLS,
    ROAD_EXTRA,
    Transcription,
    build_transcription,
    constraint_bounds,
    travel_time_s,
    variable_bounds,
)
from ebike_ocp.params import Params
from ebike_ocp.plan.goal import (
    IntensityGoal,
    RideGoal,
    effort_margins_j,
    effort_report,
    intensity_ftp_w,
    intensity_report,
)
from ebike_ocp.routes import Route
from ebike_ocp.support.durations import format_duration

WORK_UNIT_J = 5000.0  # objective units of the effort goal: multipliers near one
EFFORT_MARGIN_UNIT_J = 1.0e5  # constraint units of the effort bound's whole-ride margins
TIME_UNIT_S = 100.0  # constraint units of the effort bound's ride-time link row
TARGET_TIME_TOL_REL = 1e-6  # a target this close to the fastest time is the fastest ride
WARM_START = {
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-6,
    "warm_start_mult_bound_push": 1e-6,
    "mu_init": 1e-4,
}


def time_and_work(tr: Transcription) -> tuple[ca.MX, ca.MX]:
    """The NLP's travel time, s, and the rider's work, J, as expressions of its variables."""
    dt, p_rider = interval_time_and_power(tr)
    return ca.sum2(dt), ca.sum2(p_rider * dt)


def interval_time_and_power(tr: Transcription) -> tuple[ca.MX, ca.MX]:
    """Each interval's travel time, s, and rider power, W (1 x N rows of the NLP's
    variables): the quadrature of 1/v the time objective uses, and the interval's control."""
    w = tr.nlp["x"]
    N, d, ns = tr.n_intervals, tr.scheme.degree, tr.n_states
    W = ca.reshape(w[ns:], tr.n_w, N)
    XC = W[N_CONTROLS : N_CONTROLS + ns * d, :]
    end_rows = slice(N_CONTROLS + ns * d, N_CONTROLS + ns * (d + 1))
    ends = XC[ns * (d - 1) :, :] if tr.radau else W[end_rows, :]
    X0 = ca.horzcat(w[:ns], ends[:, : N - 1])
    v_scale = tr.scaling.state[0]
    # each interval's length is an NLP parameter (a refined mesh is not uniform)
    n_par = 2 * d + ROAD_EXTRA
    H = ca.reshape(tr.nlp["p"][: n_par * N], n_par, N)[2 * d, :]
    dt = travel_time_s(X0[0, :] * v_scale, XC[0 : ns * d : ns, :] * v_scale,
                       tr.scheme, H)
    p_rider = W[0, :] * tr.scaling.control[0]
    return dt, p_rider


def solve_goal(route: Route, params: Params, settings: OcpSettings | None, goal: RideGoal,
               *, fastest: OcpResult | None = None) -> OcpResult:
    """The plan for ``goal`` (raises InfeasibleError naming the physical reason).
    ``fastest``: the fastest ride already solved for these route, parameters, settings and
    final SOC (a target-time goal then starts from it instead of solving it again)."""
    settings = dataclasses.replace(settings or OcpSettings(), soc_final_min=goal.soc_final)
    if goal.intensity is not None and goal.intensity.active:
        base_goal = dataclasses.replace(goal, intensity=None)
        base = solve_goal(route, params, settings, base_goal, fastest=fastest)
        return _with_intensity(route, params, settings, goal, base)
    if goal.kind == "effort":
        return _bounded_effort(route, params, settings, goal)
    if fastest is None:
        fastest = _solve(route, params, settings, RideGoal(soc_final=goal.soc_final), "")
    if goal.kind == "fastest":
        return fastest
    assert goal.target_time_s is not None
    t_min = fastest.plan.travel_time_s
    if goal.target_time_s < t_min * (1.0 - TARGET_TIME_TOL_REL):
        raise InfeasibleError(
            f"goal.target_time_s {format_duration(goal.target_time_s)} is faster than the fastest "
            f"possible ride on {route.name} with this bike and rider: "
            f"{format_duration(t_min)} ({t_min:.0f} s, locally optimal NLP)"
        )
    if goal.target_time_s <= t_min:
        fastest.plan.summary["goal"] = goal.to_dict()
        fastest.plan.summary["fastest_time_s"] = t_min
        return fastest
    return _least_effort(route, settings, goal, fastest)


def _solve(route: Route, params: Params, settings: OcpSettings, goal: RideGoal,
           why: str) -> OcpResult:
    result = solve_route(route, params, settings, raise_on_failure=False)
    result.plan.summary["goal"] = goal.to_dict()
    if not result.plan.converged:
        msg = explain_failure(result, route, params, settings)  # the physical cause, in words
        raise InfeasibleError(f"{msg}; {why}" if why else msg)
    return result


def _bounded_effort(route: Route, params: Params, settings: OcpSettings,
                    goal: RideGoal) -> OcpResult:
    """The fastest ride within the rider model's effort bound (module docstring)."""
    assert goal.effort is not None
    x = goal.effort
    rider = rider_model(params)
    sof_max = rider.effort_sof_max(x)
    settings = dataclasses.replace(settings, sof_max=sof_max)
    why = f"the rider held to {goal.effort:.0%} effort ({rider.effort_meaning})"
    first = _solve(route, params, settings, goal, why)
    s = first.plan.summary
    if min(effort_margins_j(params, x, first.plan.table), default=0.0) >= 0.0:
        s["effort_bound"] = effort_report(params, x, first.plan.table)
        return first
    tr = first.transcription
    total_time, work = time_and_work(tr)
    # The ride's time enters the bound through PD(T), a nonlinear function of a sum over
    # every collocation speed: written on the sum itself its Hessian is dense (n^2 entries,
    # the solver's build never ends on a refined mesh). One auxiliary variable T = sum dt
    # keeps the Hessian sparse: the link row is a sum of per-point terms, PD acts on a scalar.
    t_aux = ca.MX.sym("ride_time_s")
    rows = rider.effort_margins(x, t_aux, work)
    g = ca.vertcat((t_aux - total_time) / TIME_UNIT_S,
                   ca.vertcat(*rows) / EFFORT_MARGIN_UNIT_J)
    n = g.numel()
    result = _with_rows(route, settings, first, tr.nlp["f"], g, np.zeros(n),
                        np.append(0.0, np.full(n - 1, np.inf)), secondary=1.0,
                        passes=TIME_REFERENCE_MAX_PASSES, name="ebike_ocp_effort_bound",
                        aux=t_aux, aux_start=first.plan.travel_time_s)
    s = result.plan.summary
    s["goal"] = goal.to_dict()
    s["effort_first_pass_travel_time_s"] = first.plan.travel_time_s
    f0 = first.plan.summary
    for key in ("mesh_refinement", "min_dx_m"):  # the mesh is the first pass's
        if key in f0:
            s[key] = f0[key]
    s["iterations_total"] = (int(f0.get("iterations_total", f0["iterations"]))
                             + s["goal_nlp"]["ipopt_iterations"])
    s["effort_bound"] = effort_report(params, x, result.plan.table)
    if not result.plan.converged:
        raise InfeasibleError(describe_failure(s, settings) + f"; {why}")
    return result


def _intensity_rows(tr: Transcription, caps: IntensityGoal, ftp_w: float, window: np.ndarray,
                    targets: dict[str, float | None]
                    ) -> tuple[ca.MX, ca.MX, np.ndarray, np.ndarray]:
    """The intensity goal's constraint rows (>= 0 where met) and its auxiliary variable, the
    ride time T (its link row first, as the effort bound's). ``targets``: the rows' IF and TSS
    (``if_max``, ``tss_max``: the goal's, or as calibrated; not goals a user set, so not held
    to their ranges).

    With S = sum_i (P_i / FTP)^4 dt_i (a sum of per-interval terms: a sparse Hessian) and
    NP^4 <= S FTP^4 / (T - 30 s) for any ride (``ebike_ocp.metrics.intensity``):
    IF <= X:   X^4 (T - 30) - S >= 0;
    TSS <= N:  TSS = 100 (T / 3600) IF^2 = T IF^2 / 36 (T in s), so IF^4 <= (36 N / T)^2 and
               (36 N / T)^2 (T - 30) - S >= 0 (the IF row with X^4 = (36 N / T)^2: same units);
    easy start: share x FTP - P_i >= 0 for each interval that starts within it (``window``)."""
    dt, p_rider = interval_time_and_power(tr)
    total_time = ca.sum2(dt)
    t_aux = ca.MX.sym("ride_time_s")
    q = p_rider / ftp_w
    s4 = ca.sum2(q * q * q * q * dt)
    rows = [(t_aux - total_time) / TIME_UNIT_S]
    lb, ub = [0.0], [0.0]
    win = NP_WINDOW_S
    if_max, tss_max = targets["if_max"], targets["tss_max"]
    if if_max is not None:
        rows.append((if_max ** 4 * (t_aux - win) - s4) / TIME_UNIT_S)
        lb.append(0.0)
        ub.append(np.inf)
    if tss_max is not None:
        rows.append(((36.0 * tss_max / t_aux) ** 2 * (t_aux - win) - s4) / TIME_UNIT_S)
        lb.append(0.0)
        ub.append(np.inf)
    idx = np.flatnonzero(window)
    if idx.size:
        assert caps.easy_start_s is not None
        cap = caps.easy_start_share
        rows.append(ca.vertcat(*[cap - q[0, int(i)] for i in idx]))
        lb += [0.0] * idx.size
        ub += [np.inf] * idx.size
    return ca.vertcat(*rows), t_aux, np.array(lb), np.array(ub)


def _easy_window(tr: Transcription, mesh: Any, w: np.ndarray, caps: IntensityGoal) -> np.ndarray:
    """The intervals that start within the easy start on solution ``w``'s times."""
    if caps.easy_start_s is None:
        return np.zeros(tr.n_intervals, dtype=bool)
    ends = interval_ref_times_s(tr, mesh, w)
    starts = np.concatenate([[0.0], ends[:-1]])
    return starts < caps.easy_start_s


INTENSITY_MAX_WINDOW_PASSES = 3  # re-solves while the easy start's window moves
INTENSITY_CALIBRATIONS = 3  # re-solves with the rows' targets moved by NP's bound gap


def _secant_target(target: float, under: tuple[float, float] | None,
                   over: tuple[float, float] | None, margin: float) -> float:
    """The rows' next target for a bound whose plans' figure should reach ``target * margin``:
    ``under``/``over`` are (row target, plan's figure) of the last plans below and above the
    target. Scaled by the last ratio until a plan overshoots, then the secant between the two
    (clamped inside the bracket)."""
    goal = target * margin
    if under is None:
        assert over is not None
        return over[0] * goal / over[1]
    if over is None or over[1] <= under[1]:
        return under[0] * goal / under[1]
    frac = (goal - under[1]) / (over[1] - under[1])
    return under[0] + min(max(frac, 0.05), 0.95) * (over[0] - under[0])


def least_work_objective(tr: Transcription) -> tuple[ca.MX, ca.MX]:
    """The travel time, s, and the least-work goals' objective on ``tr``: the rider's work
    (in WORK_UNIT_J) with the fastest plan's small prices on motor use and on the rider's
    lifted excess power. Without the last nothing holds the excess on its bound
    max(P_rider - P_c, 0) where the SOF does not bind (the work does not depend on it): it
    floated above, and the plan's SOF was fatigue the rider never had (mt-tam-climb in 36 min:
    0.67 at the finish, 0.05 ridden again from the plan's own power)."""
    total_time, work = time_and_work(tr)
    U = ca.reshape(tr.nlp["x"][tr.n_states:], tr.n_w, tr.n_intervals)[0:N_CONTROLS, :]
    return total_time, (work / WORK_UNIT_J + MOTOR_USE_PENALTY * ca.sum2(U[1, :] + U[2, :])
                        + EXCESS_POWER_PENALTY * ca.sum2(U[EXCESS_ROW, :]))


def _target_time_rows(tr: Transcription, goal: RideGoal, g: Any, lb: np.ndarray,
                      ub: np.ndarray) -> tuple[Any, Any, np.ndarray, np.ndarray]:
    """The target-time goal's objective (:func:`least_work_objective`) and its travel-time
    row before the rows ``g`` (bounds ``lb``, ``ub``)."""
    assert goal.target_time_s is not None
    total_time, f = least_work_objective(tr)
    return (f, ca.vertcat(total_time, g), np.append(-np.inf, lb),
            np.append(goal.target_time_s, ub))


def _calibrated(targets: dict[str, float | None], caps: IntensityGoal,
                brackets: dict[str, list[tuple[float, float] | None]]
                ) -> dict[str, float | None]:
    """The rows' targets moved by the secant on the last plans' figures (:func:`_secant_target`
    for each bound the goal has)."""
    moved = dict(targets)
    for key, margin in (("if_max", 0.998), ("tss_max", 0.996)):
        if getattr(caps, key) is not None:
            under, over = brackets[key]
            moved[key] = _secant_target(getattr(caps, key), under, over, margin)
    return moved


def _with_intensity(route: Route, params: Params, settings: OcpSettings, goal: RideGoal,
                    base: OcpResult) -> OcpResult:
    """The goal's plan (``base``, already solved without its intensity bounds) with the bounds
    as constraint rows, warm-started from it: the same objective (travel time, or rider work
    within the target time), the bounds' rows appended (:func:`_intensity_rows`). Solved only
    if ``base`` breaks a bound; the easy start's window (the intervals that start within it)
    is taken at the previous solution's times and re-solved while it moves (at most
    :data:`INTENSITY_MAX_WINDOW_PASSES`). InfeasibleError if the bounds cannot be kept (a
    target time too fast for them)."""
    caps = goal.intensity
    assert caps is not None
    ftp = intensity_ftp_w(params, caps)
    report = intensity_report(caps, base.plan.table, ftp)
    if report["ok"]:  # NP, IF and TSS on the 1-s grid already within the bounds
        base.plan.summary["goal"] = goal.to_dict()
        base.plan.summary["intensity_goal"] = {**report, "binding": False}
        return base
    if (caps.if_max is not None or caps.tss_max is not None) and (
            base.plan.travel_time_s <= NP_WINDOW_S):
        raise InputError(
            f"an intensity goal (IF, TSS) needs a ride of more than {NP_WINDOW_S:g} s (NP is "
            f"a {NP_WINDOW_S:g}-s rolling mean): the fastest ride of this route takes "
            f"{format_duration(base.plan.travel_time_s)}")
    tr = base.transcription
    start = base
    window = _easy_window(tr, base.mesh, base.w, caps)
    result, n_passes, kept, calibrations = base, 0, None, 0
    eff: dict[str, float | None] = {"if_max": caps.if_max, "tss_max": caps.tss_max}
    # per bound: the (row target, plan's figure) of the last plan under it and over it
    brackets: dict[str, list[tuple[float, float] | None]] = {"if_max": [None, None],
                                                             "tss_max": [None, None]}
    for _ in range(INTENSITY_MAX_WINDOW_PASSES + INTENSITY_CALIBRATIONS):
        n_passes += 1
        g, t_aux, lb, ub = _intensity_rows(tr, caps, ftp, window, eff)
        if goal.kind == "target-time":
            f, g, lb, ub = _target_time_rows(tr, goal, g, lb, ub)
            secondary, passes = 0.0, 1
        else:
            f, secondary, passes = tr.nlp["f"], 1.0, TIME_REFERENCE_MAX_PASSES
        result = _with_rows(route, settings, start, f, g, lb, ub, secondary=secondary,
                            passes=passes, name="ebike_ocp_intensity", aux=t_aux,
                            aux_start=start.plan.travel_time_s)
        if not result.plan.converged:
            if kept is not None:  # a calibration too far: the last plan that kept the bounds
                result = kept
            break
        new_window = _easy_window(tr, result.mesh, result.w, caps)
        if not np.array_equal(new_window, window):
            window, start = new_window, result
            continue
        rep = intensity_report(caps, result.plan.table, ftp)
        for key, got in (("if_max", rep["intensity_factor"]), ("tss_max", rep["tss"])):
            row = eff[key]
            if row is not None:  # the goal has this bound
                brackets[key][0 if got <= getattr(caps, key) else 1] = (row, got)
        if rep["ok"]:
            kept = result
        # NP's bound is conservative by the Jensen gap of the 30-s window (rider power that
        # changes within 30 s): the rows' targets are moved by the secant on the last plans'
        # figures (bracketing the target once one plan overshoots), and the last plan that
        # keeps the bounds is kept (:data:`INTENSITY_CALIBRATIONS` at most)
        slack_if = caps.if_max is not None and rep["intensity_factor"] < 0.995 * caps.if_max
        slack_tss = caps.tss_max is not None and rep["tss"] < 0.99 * caps.tss_max
        if calibrations >= INTENSITY_CALIBRATIONS or (rep["ok"] and not (slack_if or slack_tss)):
            result = result if rep["ok"] or kept is None else kept
            break
        start, calibrations = kept or result, calibrations + 1
        eff = _calibrated(eff, caps, brackets)
    else:  # the passes ran out while the window moved or a calibration overshot
        if kept is not None and not intensity_report(caps, result.plan.table, ftp)["ok"]:
            result = kept
    return _intensity_result(route, params, settings, goal, base, result,
                             calibrations=calibrations, n_passes=n_passes)


def _intensity_result(route: Route, params: Params, settings: OcpSettings, goal: RideGoal,
                      base: OcpResult, result: OcpResult, *, calibrations: int,
                      n_passes: int) -> OcpResult:
    """The intensity goal's plan ``result`` with its summary completed (the first pass's
    figures from ``base``, the passes, the intensity report); InfeasibleError (naming the
    bounds) if it did not converge."""
    caps = goal.intensity
    assert caps is not None
    ftp = intensity_ftp_w(params, caps)
    s = result.plan.summary
    s["intensity_calibrations"] = calibrations
    f0 = base.plan.summary
    for key in ("mesh_refinement", "min_dx_m", "fastest_time_s", "fastest_rider_work_wh"):
        if key in f0:
            s[key] = f0[key]
    s["goal"] = goal.to_dict()
    s["intensity_first_pass_travel_time_s"] = base.plan.travel_time_s
    s["intensity_window_passes"] = n_passes
    s["iterations_total"] = (int(f0.get("iterations_total", f0["iterations"]))
                             + s["goal_nlp"]["ipopt_iterations"])
    s["intensity_goal"] = {**intensity_report(caps, result.plan.table, ftp), "binding": True}
    if not result.plan.converged:
        if goal.kind == "target-time" and goal.target_time_s is not None:
            _explain_target_time_with_caps(route, params, settings, goal)
        raise InfeasibleError(describe_failure(s, settings) + f"; the ride held to "
                              f"{caps.describe()}" + (
                                  f" within {format_duration(goal.target_time_s)}"
                                  if goal.target_time_s is not None else ""))
    return result


def _explain_target_time_with_caps(route: Route, params: Params, settings: OcpSettings,
                                   goal: RideGoal) -> None:
    """A target time that failed with intensity bounds: solve the fastest ride within the
    bounds, and if it is slower than the target raise InfeasibleError naming its time (the
    physical reason); otherwise return (the caller reports the solver's failure)."""
    assert goal.target_time_s is not None and goal.intensity is not None
    try:
        fastest = solve_goal(route, params, settings,
                             RideGoal(soc_final=goal.soc_final, intensity=goal.intensity))
    except InfeasibleError:
        return
    t_min = fastest.plan.travel_time_s
    if t_min > goal.target_time_s * (1.0 + TARGET_TIME_TOL_REL):
        raise InfeasibleError(
            f"goal.target_time_s {format_duration(goal.target_time_s)} cannot be made within "
            f"{goal.intensity.describe()} on {route.name}: the fastest ride within them takes "
            f"{format_duration(t_min)} ({t_min:.0f} s, locally optimal NLP)")


def _least_effort(route: Route, settings: OcpSettings, goal: RideGoal,
                  fastest: OcpResult) -> OcpResult:
    """The least rider work within the target time: a homotopy through the mesh. The goal is
    solved first on the uniform mesh (from the fastest ride's states and controls carried
    onto it, primal only: the fastest ride's multipliers belong to another objective), then
    on the fastest ride's refined mesh, primal-dual warm from that solution (its multipliers
    carried over as a refinement's are, the time row's as it is: one scalar), as every
    refined solve of :func:`~ebike_ocp.ocp.solve.solve_route` starts."""
    assert goal.target_time_s is not None
    tr_f, mesh_f = fastest.transcription, fastest.mesh
    coarse = mesh_inputs(route, settings.dx_m, tr_f.params, tr_f.scheme)
    stages: list[dict[str, Any]] = []
    start, lam_time = fastest, None
    if mesh_f.n_intervals > coarse.n_intervals:
        tr_c = build_transcription(tr_f.params, coarse.n_intervals, settings.dx_m,
                                   degree=settings.degree, scheme=settings.scheme)
        w_c = transfer_solution(tr_f, mesh_f, fastest.w, tr_c, coarse)
        first = _least_effort_on(route, settings, goal, _primal(fastest.plan, w_c, tr_c, coarse),
                                 warm={}, lam_time=None)
        stages.append({"n_intervals": coarse.n_intervals, **first.plan.summary["goal_nlp"],
                       "solver_status": first.plan.summary["solver_status"]})
        if first.plan.converged:
            lam_x, lam_g = transfer_duals(tr_c, coarse, first.lam_x, first.lam_g, tr_f, mesh_f)
            w = transfer_solution(tr_c, coarse, first.w, tr_f, mesh_f)
            start = OcpResult(fastest.plan, w, lam_x, lam_g, tr_f, mesh_f)
            lam_time = first.plan.summary["goal_nlp"]["extra_multipliers"]
    warm = REFINE_WARM_START_OPTIONS if lam_time is not None else {}
    if lam_time is None:  # no coarser mesh (or its solve failed): from the fastest, primal
        start = _primal(fastest.plan, fastest.w, tr_f, mesh_f)
    result = _least_effort_on(route, settings, goal, start, warm=warm, lam_time=lam_time)
    s = result.plan.summary
    stages.append({"n_intervals": mesh_f.n_intervals, **s["goal_nlp"],
                   "solver_status": s["solver_status"]})
    s["goal_nlp"]["stages"] = stages
    s["goal"] = goal.to_dict()
    s["fastest_time_s"] = fastest.plan.travel_time_s
    s["fastest_rider_work_wh"] = fastest.plan.summary["rider_work_wh"]
    s["target_time_violation_s"] = max(s["travel_time_s"] - goal.target_time_s, 0.0)
    if not result.plan.converged:
        raise InfeasibleError(
            describe_failure(s, settings) + f"; the least-effort ride within "
            f"{format_duration(goal.target_time_s)} (the fastest takes "
            f"{format_duration(fastest.plan.travel_time_s)})"
        )
    return result


def _primal(plan: Any, w: np.ndarray, tr: Transcription, mesh: Any) -> OcpResult:
    """A start of ``w`` on ``tr`` without multipliers (IPOPT's own)."""
    return OcpResult(plan, w, np.zeros(tr.n_variables), np.zeros(tr.n_g * tr.n_intervals),
                     tr, mesh)


def _least_effort_on(route: Route, settings: OcpSettings, goal: RideGoal, start: OcpResult,
                     *, warm: dict[str, Any], lam_time: list[float] | None) -> OcpResult:
    """The least-work NLP on ``start``'s transcription and mesh, from ``start``."""
    assert goal.target_time_s is not None
    tr = start.transcription
    total_time, f = least_work_objective(tr)
    # a rider with a long-ride decline: CP(t) at the start's times (one pass: a ride to a
    # target time rides below the rider's limits, where the decline seldom binds)
    return _with_rows(route, settings, start, f, total_time, np.array([-np.inf]),
                      np.array([goal.target_time_s]), secondary=0.0, passes=1,
                      name="ebike_ocp_effort", warm=warm, lam_extra=lam_time)


def _with_rows(route: Route, settings: OcpSettings, start: OcpResult, f: ca.MX, extra: ca.MX,
               lb_extra: np.ndarray, ub_extra: np.ndarray, *, secondary: float, passes: int,
               name: str, aux: ca.MX | None = None, aux_start: float = 0.0,
               warm: dict[str, Any] | None = None,
               lam_extra: list[float] | None = None) -> OcpResult:
    """``start``'s NLP (same transcription and mesh) with objective ``f`` and the constraint
    rows ``lb_extra <= extra <= ub_extra`` appended, warm-started from ``start``. For a rider
    with a long-ride decline, CP(t) is taken at the previous solution's times, repeated up to
    ``passes`` times until the decline agrees within TIME_REFERENCE_TOL_W (as solve_route:
    :func:`~ebike_ocp.ocp.solve.time_fixed_point`).
    ``aux``: one scalar variable appended to the NLP's (free, >= 0, started at ``aux_start``;
    the rows define it), dropped from the solution returned. ``warm``: IPOPT's warm-start
    options (None: WARM_START); ``lam_extra``: the rows' starting multipliers (None: zeros)."""
    tr, mesh = start.transcription, start.mesh
    t0 = time.perf_counter()
    n_extra = int(extra.numel())
    n_aux = 0 if aux is None else 1
    x_all = tr.nlp["x"] if aux is None else ca.vertcat(tr.nlp["x"], aux)
    nlp: dict[str, Any] = {"x": x_all, "p": tr.nlp["p"], "f": f,
                           "g": ca.vertcat(tr.nlp["g"], extra)}
    opts = ipopt.options(settings.ipopt, motorless=ipopt.motorless(tr.params))
    solver = ipopt.build(nlp, {**opts, **(WARM_START if warm is None else warm)}, name=name)
    build_s = time.perf_counter() - t0
    p = tr.params
    rider = rider_model(p)
    init = p.initial
    lbx, ubx = variable_bounds(tr, np.array([init.v_mps, init.sof, init.soc]),
                               settings.soc_final_min, settings.sof_max)
    lbg, ubg = constraint_bounds(tr)
    lbg_all, ubg_all = np.append(lbg, lb_extra), np.append(ubg, ub_extra)
    lbx, ubx = np.append(lbx, [0.0] * n_aux), np.append(ubx, [np.inf] * n_aux)
    w, lam_x = np.append(start.w, [aux_start] * n_aux), np.append(start.lam_x, [0.0] * n_aux)
    lam_g = np.append(start.lam_g, np.zeros(n_extra) if lam_extra is None else lam_extra)
    run_args = {"lbx": lbx, "ubx": ubx, "lbg": lbg_all, "ubg": ubg_all}
    runs: list[dict[str, Any]] = []

    def solve_once(reference_s: np.ndarray | None) -> dict[str, Any]:
        last = runs[-1] if runs else {"w": w, "lam_x": lam_x, "lam_g": lam_g}
        runs.append(ipopt.run(solver, {
            "x0": last["w"], "lam_x0": last["lam_x"], "lam_g0": last["lam_g"],
            "p": tr.parameters_on(mesh, secondary=secondary, elapsed_s=reference_s),
            **run_args}))
        return runs[-1]

    if rider.uses_elapsed_time:
        run, report = time_fixed_point(
            solve_once, lambda x: interval_ref_times_s(tr, mesh, x[: x.size - n_aux]), p,
            interval_ref_times_s(tr, mesh, start.w), passes)
        k, mismatch = report["passes"], report["max_cp_mismatch_w"]
    else:
        run, k, mismatch = solve_once(None), 1, None
    iterations = sum(r["iterations"] for r in runs)
    solve_s = run["solve_time_s"]  # of every pass
    w, lam_x, lam_g = run["w"], run["lam_x"], run["lam_g"]
    g = run["g"]
    w, lam_x = w[: w.size - n_aux], lam_x[: lam_x.size - n_aux]
    lbx, ubx = lbx[: lbx.size - n_aux], ubx[: ubx.size - n_aux]
    raw: dict[str, Any] = {
        "w": w, "g": g[: g.size - n_extra], "lam_x": lam_x,
        "lam_g": lam_g[: lam_g.size - n_extra],
        "lbg": lbg, "ubg": ubg, "lbx": lbx, "ubx": ubx, "stats": run["stats"],
        "solve_time_s": solve_s, "guess_time_s": 0.0,
    }
    plan = make_plan(tr, mesh, raw, route, settings)
    s = plan.summary
    s["goal_nlp"] = {"build_time_s": build_s, "passes": k, "ipopt_iterations": iterations,
                     "extra_rows": g[g.size - n_extra:].tolist(),
                     "extra_multipliers": lam_g[lam_g.size - n_extra:].tolist(),
                     "max_cp_mismatch_w": mismatch}
    return OcpResult(plan, raw["w"], raw["lam_x"], raw["lam_g"], tr, mesh)
