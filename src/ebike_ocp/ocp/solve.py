"""Solve the minimum-time problem on a route with IPOPT and return a :class:`Plan`."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ebike_ocp.errors import InfeasibleError
from ebike_ocp.mesh import MeshInputs, Road, collocation_scheme, mesh_inputs, mesh_on_nodes
from ebike_ocp.model import brake_power_w, motor_model, rider_model, smooth_cadence_radps
from ebike_ocp.ocp import ipopt
from ebike_ocp.ocp.budget import refinement_budget_stop
from ebike_ocp.ocp.diagnostics import constraint_violations, describe_failure
from ebike_ocp.ocp.initial_guess import guess_speeds_mps, initial_guess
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
    N_CONTROLS,
    RIDER_WORK_PRICE_S_PER_KJ,
    Transcription,
    build_transcription,
    constraint_bounds,
    motor_heat_columns,
    travel_time_s,
    variable_bounds,
)
from ebike_ocp.ocp.windows import Window, WindowedSolve, solve_in_windows, windows_on
from ebike_ocp.params import Params, ebike_summary
from ebike_ocp.plan.assist_modes import add_assist_modes
from ebike_ocp.plan.goal import RideGoal, battery_used_wh, rider_work_j
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.stats import NlpStats, RideFigures
from ebike_ocp.plan.status import Status
from ebike_ocp.plan.summary import CommonFigures, PlanSummary
from ebike_ocp.plan.table import make_plan_table, ride_columns
from ebike_ocp.routes import Route
from ebike_ocp.support import progress

#: Aliases of the solver seam's (:mod:`ebike_ocp.ocp.ipopt`), for older callers.
REFINE_WARM_START_OPTIONS = ipopt.WARM_START_OPTIONS
IPOPT_CONVERGED = ipopt.CONVERGED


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
    warm_start: OcpResult | _Warm | None = None,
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
    par = tr.parameters_on(mesh, secondary=secondary, assist_ratio=assist_ratio,
                           elapsed_s=elapsed_s)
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
    raw = ipopt.run(tr.solver, args)
    raw.update(lbg=lbg, ubg=ubg, lbx=lbx, ubx=ubx, guess_time_s=guess_time, elapsed_s=elapsed_s)
    return raw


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

    A pipeline of named steps (docs/model.md, "Constraints along the road"):
    :func:`first_mesh` (terrain-aware or uniform), :func:`solve_pass` (build, IPOPT, and for a
    rider with a long-ride decline the elapsed-time fixed point), :func:`audit_between_rows`
    (every interval ridden on the road under its controls), :func:`refined_mesh` (cut where
    a row breaks the speed cap or assists while braking, solved again in windows around the
    cuts, :func:`refined_in_windows`, or whole), and :func:`report_passes`. The end-speed
    test is reported, and refined on only with ``settings.refine_off_speed``
    (``--accurate``).
    """
    settings = settings or OcpSettings()
    road = Road.from_route(route, params, settings.road_step_m)
    init = params.initial
    x_initial = np.array([init.v_mps, init.sof, init.soc])
    mesh, solvers, passed, start = _first_pass(route, params, settings, road, x_initial,
                                               first_solve)
    fallback = _terrain_failure(passed, start, settings, first_solve)
    if fallback is not None:  # the uniform first mesh from the initial guess, as --accurate
        progress.report("mesh pass", 1, None, "the terrain mesh failed: the uniform mesh")
        settings = dataclasses.replace(settings, first_mesh="uniform", coarse_start_every=1)
        mesh, solvers, passed, start = _first_pass(route, params, settings, road, x_initial,
                                                   None)
    rounds: list[dict[str, Any]] = []
    refinements = 0
    stopped: str | None = None
    while True:
        tr = solvers.tr
        plan = make_plan(tr, mesh, passed.raw, route, settings)
        audit = audit_between_rows(plan, params, road, mesh, settings,
                                   near_cap=refinements < NEAR_CAP_ROUNDS)
        rounds.append(_round_record(mesh, plan, passed, audit))
        progress.report("mesh pass", len(rounds), None,
                        f"{mesh.n_intervals} intervals, {passed.iterations} iterations")
        if not plan.converged:
            break
        fine = (refined_mesh(route, params, mesh, audit.split, road, settings,
                             over=audit.over)
                if np.any(audit.split) and refinements < settings.refine_rounds else None)
        stopped = (None if fine is None else
                   refinement_budget_stop(mesh.n_intervals, fine.n_intervals, settings))
        if fine is not None and stopped is None:
            if in_windows(params, settings) and _fixed_point_open(passed):
                # the windows share the mesh's reference times: its fixed point closed first
                passed = _fixed_point_closed(solvers, mesh, x_initial, settings, passed)
                continue  # audited again: the plan moved
            solvers, passed = _refine(solvers, mesh, passed, fine, audit, x_initial, settings)
            mesh = fine
            refinements += 1
            continue
        if _fixed_point_open(passed):  # the final mesh: the fixed point to its tolerance
            passed = _fixed_point_closed(solvers, mesh, x_initial, settings, passed)
            continue
        break
    solvers, passed, plan = assist_and_brake_apart(route, params, road, mesh, solvers, passed,
                                                   plan, audit, x_initial, settings, rounds)
    raw = passed.raw
    if settings.measure_secondary_cost and plan.converged:
        secondary_cost(plan, solvers, mesh, raw, route, x_initial, settings, passed.reference)
    report_passes(plan, rounds, mesh, passed, stopped, None if start is None else start.record,
                  fallback)
    result = OcpResult(plan, raw["w"], raw["lam_x"], raw["lam_g"],
                       dataclasses.replace(solvers.tr, control_caps=None), mesh)
    if raise_on_failure and not plan.converged:
        raise InfeasibleError(describe_failure(plan.summary, settings))
    return result


#: The controls :func:`assist_and_brake_apart` caps (the transcription's order: rider power,
#: motoring, regeneration, brake force, excess power), and the cap: not 0, which would make
#: them fixed variables (IPOPT takes those out of the problem; see ipopt.MOTORLESS_OPTIONS),
#: but below the audit's thresholds (ocp.refine: 5 W, 5 N) by far: 1 mW, 1 mN.
_MOTORING, _BRAKE = 1, 3
APART_CAP = 1e-3
#: Passes of :func:`assist_and_brake_apart` at most.
APART_PASSES = 3


def assist_and_brake_apart(route: Route, params: Params, road: Road, mesh: MeshInputs,
                           solvers: _Solvers, passed: _Pass, plan: Plan, audit: Audit,
                           x_initial: np.ndarray, settings: OcpSettings,
                           rounds: list[dict[str, Any]]) -> tuple[_Solvers, _Pass, Plan]:
    """The final mesh solved again, warm, while intervals the refinement cannot cut (the
    road's cells) still assist while braking (at most :data:`APART_PASSES` times; a
    converged plan only): in each, the smaller of the motor's power and the brake's (at the
    row's speed) is capped at :data:`APART_CAP`, the caps of the passes before kept, and the
    passes after the first take any interval a fight moved to. An interval the refinement
    could cut is otherwise left to it (a plan whose refinement was stopped, or not asked for,
    keeps it: capping a long interval's assist costs time).
    Held over an interval at the speed cap, assist and brake together are degenerate: the
    time is the same for any assist the brake takes back, and the brake's price (0.01 s/Wh)
    is below what IPOPT's tolerance sees (the 25 km/h paper bike on mt-tam-climb: 250 W of
    assist against 3-63 N of brake on 6 rows, one on a -4.3 % descent). A pass is kept where
    it converges (a pass of its own in ``mesh_refinement``); else the plan before it."""
    caps = np.full((mesh.n_intervals, N_CONTROLS), np.inf)
    uncut = ~splittable(mesh, road, settings)
    windows = in_windows(params, settings)  # until a pass in windows leaves a fight
    whole, first = 0, True
    while whole < APART_PASSES:
        # the passes after the first take every interval the ones before moved a fight to
        stuck = audit.fights & (uncut if first else True)
        first = False
        if not plan.converged or not np.any(stuck):
            break
        p_em = plan.column("p_em_w")[:-1]
        brake_w = brake_power_w(plan.column("brake_n")[:-1], plan.column("v_mps")[:-1])
        caps[stuck & (p_em >= brake_w), _BRAKE] = APART_CAP
        caps[stuck & (p_em < brake_w), _MOTORING] = APART_CAP
        apart = dataclasses.replace(solvers, tr=dataclasses.replace(solvers.tr,
                                                                    control_caps=caps.copy()))
        tried, windowed = _kept_apart(apart, mesh, passed, stuck, x_initial, settings, windows)
        whole += int(not windowed)
        kept = make_plan(apart.tr, mesh, tried.raw, route, settings)
        if not kept.converged:
            break
        solvers, passed, plan = apart, tried, kept
        audit = audit_between_rows(plan, params, road, mesh, settings, near_cap=False)
        rounds.append(_round_record(mesh, plan, passed, audit))
        # a window's ends hold the charge the plan had there: where the battery has no room
        # for what the caps save, the fight only moves inside the window (the start of
        # mt-tam-climb on a full battery); the whole mesh can spend it elsewhere
        windows = windows and not np.any(audit.fights)
    return solvers, passed, plan


def _kept_apart(apart: _Solvers, mesh: MeshInputs, passed: _Pass, stuck: np.ndarray,
                x_initial: np.ndarray, settings: OcpSettings, windows: bool
                ) -> tuple[_Pass, bool]:
    """``passed``'s mesh solved again warm under ``apart``'s control caps: with ``windows``,
    in windows around the ``stuck`` intervals (the mesh's other intervals keep their answer,
    as a refinement's do), the elapsed-time fixed point closed after them where it is open;
    else, or where a window fails, the whole mesh. True with the pass where it was in
    windows."""
    raw = passed.raw
    start = _Warm(raw["w"], raw["lam_x"], raw["lam_g"])
    label = f"assist and brake apart in {int(stuck.sum())}"
    done = None
    if windows:
        reference = raw.get("elapsed_s")
        done = _solved_in_windows(apart, mesh, windows_on(mesh, stuck, mesh), start,
                                  reference, x_initial, settings)
        if done.success:
            kept = _windows_pass(apart.tr, mesh, done, reference, 0.0, f"windows, {label}")
            if _fixed_point_open(kept):
                closed = _fixed_point_closed(apart, mesh, x_initial, settings, kept)
                closed.warm_start = f"primal-dual, {label} (windows, then the fixed point)"
                return closed, True
            return kept, True
    whole = solve_pass(apart, mesh, x_initial, settings, start=start,
                       max_time_passes=(1 if passed.time_reference is None
                                        else TIME_REFERENCE_MAX_PASSES))
    whole.warm_start = f"primal-dual, {label}"
    return (whole if done is None else _after_failed_windows(whole, done, whole.warm_start),
            False)


def _terrain_failure(passed: _Pass, start: CoarseStart | None, settings: OcpSettings,
                     first_solve: FirstSolve | None) -> dict[str, Any] | None:
    """The record of a terrain first mesh whose solve failed without a proof of
    infeasibility (e.g. IPOPT's iteration limit: the EU pedelec with a cut-off taper of
    1 km/h or less, whose solve from the coarse start does not converge while the uniform
    mesh's from the initial guess does), its coarse start's work included, for the summary;
    None if it did not fail so."""
    raw = passed.raw
    if (first_solve is not None or settings.first_mesh != "terrain"
            or raw["stats"].get("success", False)
            or ipopt.status_of(raw["return_status"]) != Status.FAILED.value):
        return None
    coarse = {} if start is None else start.record
    return {"first_mesh": "terrain", "return_status": raw["return_status"],
            "iterations": passed.iterations + coarse.get("iterations", 0),
            "build_time_s": passed.build_time_s + coarse.get("build_time_s", 0.0),
            "solve_time_s": raw["solve_time_s"] + coarse.get("solve_time_s", 0.0),
            "then": "the uniform first mesh from the initial guess"}


def _first_pass(route: Route, params: Params, settings: OcpSettings, road: Road,
                x_initial: np.ndarray, first_solve: FirstSolve | None
                ) -> tuple[MeshInputs, _Solvers, _Pass, CoarseStart | None]:
    """The first mesh solved: the terrain-aware (or uniform) mesh from its coarse start (or
    the initial guess), or ``first_solve``'s uniform mesh (a sweep's reused NLP)."""
    cold, warm = solver_options(params, settings)
    if first_solve is not None:
        scheme = collocation_scheme(settings.degree, settings.scheme)
        mesh = mesh_inputs(route, settings.dx_m, params, scheme)
        tr, raw, info = first_solve(mesh, x_initial)
        return (mesh, _Solvers(tr, cold, warm, {"cold": tr.solver}),
                _Pass(raw, _iterations_of(raw, info), info, tr.build_time_s), None)
    mesh = first_mesh(route, params, settings, road)
    start = coarse_start(route, params, settings, mesh, x_initial, cold, warm)
    tr = _build(params, settings, mesh.n_intervals, cold if start is None else start.options)
    solvers = _Solvers(tr, cold, warm, {"cold" if start is None else "guess": tr.solver},
                       guess_options=None if start is None else start.options)
    passed = solve_pass(solvers, mesh, x_initial, settings, max_time_passes=1,
                        guess=None if start is None else start.on(tr, mesh))
    return mesh, solvers, passed, start


def solver_options(params: Params, settings: OcpSettings) -> tuple[dict[str, Any],
                                                                    dict[str, Any]]:
    """IPOPT's options for a cold and a warm (primal-dual) start of this rider's NLP."""
    model = rider_model(params).name
    fading = motor_model(params).fades_with_speed
    bare = ipopt.motorless(params)
    return (ipopt.options(settings.ipopt, rider_model=model, motorless=bare),
            ipopt.options(settings.ipopt, rider_model=model, warm=True, fading_motor=fading,
                          motorless=bare))


def _build(params: Params, settings: OcpSettings, n: int, options: dict[str, Any]
           ) -> Transcription:
    return build_transcription(params, n, settings.dx_m, degree=settings.degree,
                               scheme=settings.scheme, ipopt_options=options)


def first_mesh(route: Route, params: Params, settings: OcpSettings, road: Road) -> MeshInputs:
    """The first mesh: as many intervals as the uniform ``dx_m`` mesh, laid out for the
    terrain (``settings.first_mesh == "terrain"``, :mod:`ebike_ocp.ocp.first_mesh`) or
    uniform."""
    scheme = collocation_scheme(settings.degree, settings.scheme)
    mesh = mesh_inputs(route, settings.dx_m, params, scheme)
    if settings.first_mesh != "terrain":
        return mesh
    from ebike_ocp.ocp.first_mesh import TerrainWeights, terrain_nodes

    n = max(1, round(mesh.n_intervals * settings.terrain_intervals_per_uniform))
    # a step asked for below the terrain mesh's shortest interval (--dx 5) is honoured: the
    # bounds follow it, or the count above could not be laid out
    nodes = terrain_nodes(road, params, n,
                          min_dx_m=min(settings.terrain_min_dx_m, 0.5 * settings.dx_m),
                          max_dx_m=max(settings.terrain_max_dx_m, 4.0 * settings.dx_m),
                          weights=TerrainWeights(*settings.terrain_weights))
    return mesh_on_nodes(route, nodes, params, scheme)


#: The coarse start is skipped on a first mesh of fewer intervals (a short climb: its solve
#: from the initial guess is already a fraction of a second).
COARSE_START_MIN_INTERVALS = 200


#: The coarse start's nodes: every this many of the first mesh's (``coarse_every``). Measured
#: on the bundled century, IPOPT iterations of the coarse mesh + the first mesh from it
#: (docs/performance.md): the paper's bike every 3rd node 3.0 s of the first pass, 5th 2.6 s;
#: a drive whose assist fades at a cut-off speed (its coarse plan is far from the first
#: mesh's: the EU pedelec's 1.9 % slower, the paper bike's 0.6 %) the EU pedelec every 5th
#: 383 + 687, 4th 449 + 531, 3rd 405 + 399, 2nd 497 + 332 (whole plan 99 / 68 / 62 / 79 s
#: of CPU, loaded); the US class 1 first mesh 516 -> 344 from every 3rd, class 2 583 -> 443,
#: the S-pedelec 572 -> 351.
COARSE_START_EVERY = 5
COARSE_START_EVERY_FADING_MOTOR = 3


def coarse_every(settings: OcpSettings, params: Params) -> int:
    """The coarse start's node spacing: ``settings.coarse_start_every``, or by the motor."""
    if settings.coarse_start_every is not None:
        return settings.coarse_start_every
    fading = motor_model(params).fades_with_speed
    return COARSE_START_EVERY_FADING_MOTOR if fading else COARSE_START_EVERY


@dataclass(frozen=True)
class CoarseStart:
    """A coarse mesh's solution (``w`` on ``tr``, ``mesh``) as the first mesh's starting
    point, the IPOPT options to start from it, and the pass's record."""

    tr: Transcription
    mesh: MeshInputs
    w: np.ndarray
    options: dict[str, Any]
    record: dict[str, Any]

    def on(self, tr: Transcription, mesh: MeshInputs) -> np.ndarray:
        """The solution in the layout of ``tr`` on ``mesh`` (a refinement of the coarse)."""
        return transfer_solution(self.tr, self.mesh, self.w, tr, mesh)


def coarse_start(route: Route, params: Params, settings: OcpSettings, mesh: MeshInputs,
                 x_initial: np.ndarray, cold: dict[str, Any], warm: dict[str, Any]
                 ) -> CoarseStart | None:
    """Solve every ``settings.coarse_start_every``-th node of ``mesh`` (a mesh it refines,
    so the solution transfers interval by interval) from the initial guess, and return it
    in ``mesh``'s layout; None where it does not pay (a short route, the setting at 1) or
    the coarse solve fails (the first mesh then starts from the initial guess)."""
    k = coarse_every(settings, params)
    if k <= 1 or mesh.n_intervals < COARSE_START_MIN_INTERVALS:
        return None
    scheme = collocation_scheme(settings.degree, settings.scheme)
    idx = np.unique(np.r_[np.arange(0, len(mesh.nodes_m), k), len(mesh.nodes_m) - 1])
    coarse = mesh_on_nodes(route, mesh.nodes_m[idx], params, scheme)
    tr = _build(params, settings, coarse.n_intervals, cold)
    passed = solve_pass(_Solvers(tr, cold, warm, {"cold": tr.solver}), coarse, x_initial,
                        settings, max_time_passes=1)
    if not passed.raw["stats"].get("success", False):
        return None
    parts = tr.unpack(passed.raw["w"])
    record = {"n_intervals": coarse.n_intervals, "every_nth_node": k,
              "travel_time_s": float(np.sum(travel_time_s(
                  parts["nodes"][0][:-1], parts["collocation"][0], tr.scheme, coarse.h_m))),
              "iterations": passed.iterations, "solver_status": passed.raw["return_status"],
              "warm_start": passed.warm_start, "build_time_s": passed.build_time_s,
              "solve_time_s": passed.raw["solve_time_s"],
              "round_time_s": passed.build_time_s + passed.raw["solve_time_s"]}
    return CoarseStart(tr, coarse, passed.raw["w"],
                       {**ipopt.NEAR_SOLUTION_OPTIONS, **cold, "mu_init": settings.coarse_start_mu},
                       record)


@dataclass
class _Solvers:
    """One mesh's transcription and its IPOPT instances (cold, warm), built as needed."""

    tr: Transcription
    cold: dict[str, Any]
    warm: dict[str, Any]
    built: dict[str, Any] = field(default_factory=dict)
    guess_options: dict[str, Any] | None = None  # a primal start near the answer (coarse)

    def get(self, kind: str) -> Transcription:
        if kind not in self.built:
            options = {"cold": self.cold, "warm": self.warm,
                       "guess": self.guess_options or self.cold}[kind]
            self.built[kind] = self.tr.make_solver(options)
        return dataclasses.replace(self.tr, solver=self.built[kind])


@dataclass
class _Pass:
    """One mesh's solve: IPOPT's raw result, the iterations of every run in it, the
    elapsed-time fixed point's report (None: no long-ride decline) and the build time."""

    raw: dict[str, Any]
    iterations: int
    time_reference: dict[str, Any] | None
    build_time_s: float
    warm_start: str = "initial guess"
    reference: np.ndarray | None = None
    fixed_point_run: bool = False  # the fixed point iterated here, not one pass of it
    windows: dict[str, Any] | None = None  # solved in windows (ocp.windows): their record


def _iterations_of(raw: dict[str, Any], info: dict[str, Any] | None) -> int:
    if info is not None and "ipopt_iterations_all_passes" in info:
        return int(info["ipopt_iterations_all_passes"])
    return int(raw["stats"].get("iter_count", 0))


def _fixed_point_open(passed: _Pass) -> bool:
    """The pass left the elapsed-time fixed point short of its tolerance."""
    info = passed.time_reference
    return info is not None and not info["converged"] and not passed.fixed_point_run


def solve_pass(solvers: _Solvers, mesh: MeshInputs, x_initial: np.ndarray,
               settings: OcpSettings, start: _Warm | None = None,
               max_time_passes: int = 1, guess: np.ndarray | None = None) -> _Pass:
    """Solve one mesh: from ``start`` (primal-dual) if given, else from ``guess`` (primal,
    a coarse mesh's solution, with ``solvers.guess_options``), else the initial guess; a
    start that fails is retried, a warm one primal only with the cold options, a guess from
    the initial guess. For a rider with a long-ride decline, up to ``max_time_passes`` of
    the elapsed-time fixed point (:func:`solve_with_time_reference`)."""
    kind = "primal-dual" if start is not None else "initial guess"
    spent_iterations, spent_s = 0, 0.0  # of a coarse start that failed: counted below
    if guess is not None and start is None:
        raw, info = solve_with_time_reference(solvers.get("guess"), mesh, x_initial, settings,
                                              guess_w=guess,
                                              warm_solver=lambda: solvers.get("warm"),
                                              max_passes=max_time_passes)
        if raw["stats"].get("success", False):
            return _Pass(raw, _iterations_of(raw, info), info, solvers.tr.build_time_s,
                         "coarse mesh (primal)", _reference_of(solvers.tr, mesh, raw["w"]),
                         fixed_point_run=max_time_passes > 1)
        spent_iterations, spent_s = _iterations_of(raw, info), raw["solve_time_s"]
        kind = "initial guess (from the coarse mesh failed)"
    tr = solvers.get("warm" if start is not None else "cold")
    raw, info = solve_with_time_reference(tr, mesh, x_initial, settings, warm=start,
                                          warm_solver=lambda: solvers.get("warm"),
                                          max_passes=max_time_passes)
    raw["solve_time_s"] += spent_s
    iterations = _iterations_of(raw, info) + spent_iterations
    if start is not None and not raw["stats"].get("success", False):
        first_time = raw["solve_time_s"]
        raw, info = solve_with_time_reference(solvers.get("cold"), mesh, x_initial, settings,
                                              guess_w=start.w,
                                              warm_solver=lambda: solvers.get("warm"),
                                              max_passes=max_time_passes)
        raw["solve_time_s"] += first_time
        iterations += _iterations_of(raw, info)
        kind = "primal"
    reference = _reference_of(solvers.tr, mesh, raw["w"])
    return _Pass(raw, iterations, info, solvers.tr.build_time_s, kind, reference,
                 fixed_point_run=max_time_passes > 1)


#: Rows within this fraction of v_max are near the cap: an end-speed error there is refined.
NEAR_CAP_FRACTION = 0.05


#: ... and so is every interval this far before one: the speed error it ends with is carried
#: into the stretch at the cap, m.
NEAR_CAP_LOOKBACK_M = 2000.0


def _leading_up_to(nodes_m: np.ndarray, mask: np.ndarray, lookback_m: float) -> np.ndarray:
    """``mask`` (per interval) widened to every interval that starts at most ``lookback_m``
    before the start of a marked one."""
    starts = nodes_m[:-1]
    marked = starts[mask]
    if marked.size == 0:
        return mask
    nxt = np.searchsorted(marked, starts)  # the first marked interval at or after each
    ok = nxt < marked.size
    gap = np.where(ok, marked[np.minimum(nxt, marked.size - 1)] - starts, np.inf)
    return mask | (gap <= lookback_m)


@dataclass(frozen=True)
class Audit:
    """A plan's intervals ridden on the road under their controls: which rise above the speed
    cap between the rows, end off the plan's speed (an accuracy figure), or assist while
    braking; ``split``: those the refinement cuts."""

    over: np.ndarray
    off: np.ndarray
    fights: np.ndarray
    split: np.ndarray
    max_v_mps: float


#: The near-cap end-speed rule refines the first mesh only: a refined mesh is cut again only
#: where its rows break the cap or assist while braking. On the century's default plan the
#: rule's second round cut 4 intervals for a third solve of the route (17 IPOPT iterations,
#: 0.7 s) that gained 0.5 s of 16,277 s; ridden open loop at 1 m the plan's top speed is
#: +0.14 % of the cap either way (benchmarks/cap_at_1m.py).
NEAR_CAP_ROUNDS = 1


def audit_between_rows(plan: Plan, params: Params, road: Road, mesh: MeshInputs,
                       settings: OcpSettings, *, near_cap: bool = True) -> Audit:
    """Ride every interval of ``plan`` on ``road`` (:func:`ride_intervals`) and judge it
    (``near_cap``: end-speed errors near the cap are defects too)."""
    rides = ride_intervals(plan, params, road)
    v_max = params.limits.v_max_mps
    v_tol = v_max * settings.refine_speed_tol
    over = rides.max_v_mps > v_max + v_tol
    # The speed the interval really ends at, against the plan's: errors that the ride
    # carries on and that bias the time. Refining on it cut the century's 1,214 intervals to
    # 4,945 for 0.4 % of travel time: by default a reported figure only.
    off = np.abs(rides.end_v_mps - plan.column("v_mps")[1:]) > v_tol
    # An interval that assists while braking needs finer controls: held over it, motor and
    # brake together hold a speed (reach v_max, then stay at it) that a rider would hold by
    # assisting first and braking after.
    fights = ((plan.column("p_em_w")[:-1] > ASSIST_THRESHOLD_W)
              & (plan.column("brake_n")[:-1] > BRAKE_THRESHOLD_N))
    # ... except near the cap, where an end speed too high carries on over it (an open-loop
    # ride of the whole road, checks.along_road_check, then breaks the cap on a descent).
    v = plan.column("v_mps")
    close = (_leading_up_to(mesh.nodes_m, np.maximum(v[:-1], v[1:])
                            >= v_max * (1.0 - NEAR_CAP_FRACTION), NEAR_CAP_LOOKBACK_M)
             if near_cap else np.zeros_like(over))
    defect = over | fights | (off if settings.refine_off_speed else off & close)
    return Audit(over, off, fights, defect & splittable(mesh, road, settings),
                 float(np.max(rides.max_v_mps)))


#: An interval whose ride breaks the cap is cut at every road edge inside it (one grade per
#: collocation interval), not in ``refine_split`` parts: on the century's default plan the
#: 8 such intervals of the first mesh (50-100 m) cut in 4 left 3 of their parts over the cap
#: and a third solve of the whole route (17 IPOPT iterations, 0.7 s) to cut them again.
OVER_CAP_PARTS = 10_000


def refined_mesh(route: Route, params: Params, mesh: MeshInputs, split: np.ndarray,
                 road: Road, settings: OcpSettings, over: np.ndarray | None = None
                 ) -> MeshInputs:
    """``mesh`` with the intervals of ``split`` cut in ``settings.refine_split`` (at road
    edges), those of ``over`` (above the cap between the rows) at every road edge."""
    scheme = collocation_scheme(settings.degree, settings.scheme)
    over = np.zeros_like(split) if over is None else over & split
    nodes = refine_nodes(mesh.nodes_m, split & ~over, settings.refine_split, road.edges_m)
    if np.any(over):
        nodes = np.union1d(nodes, refine_nodes(mesh.nodes_m, over, OVER_CAP_PARTS,
                                               road.edges_m))
    return mesh_on_nodes(route, nodes, params, scheme)


def _carried_onto(solvers: _Solvers, mesh: MeshInputs, raw: dict[str, Any], fine: MeshInputs,
                  settings: OcpSettings) -> tuple[_Solvers, _Warm]:
    """The refined mesh's NLP (warm-start options) and ``mesh``'s solution ``raw`` carried
    onto it, primal-dual (:func:`transfer_solution`, :func:`transfer_duals`)."""
    tr = _build(solvers.tr.params, settings, fine.n_intervals, solvers.warm)
    w = transfer_solution(solvers.tr, mesh, raw["w"], tr, fine)
    lam_x, lam_g = transfer_duals(solvers.tr, mesh, raw["lam_x"], raw["lam_g"], tr, fine)
    return _Solvers(tr, solvers.cold, solvers.warm, {"warm": tr.solver}), _Warm(w, lam_x, lam_g)


def refined_pass(solvers: _Solvers, mesh: MeshInputs, raw: dict[str, Any], fine: MeshInputs,
                 x_initial: np.ndarray, settings: OcpSettings) -> tuple[_Solvers, _Pass]:
    """Build the refined mesh's NLP and solve it from the coarse solution, primal-dual."""
    fine_solvers, start = _carried_onto(solvers, mesh, raw, fine, settings)
    return fine_solvers, solve_pass(fine_solvers, fine, x_initial, settings, start=start)


def _refine(solvers: _Solvers, mesh: MeshInputs, passed: _Pass, fine: MeshInputs,
            audit: Audit, x_initial: np.ndarray, settings: OcpSettings
            ) -> tuple[_Solvers, _Pass]:
    """The refined mesh ``fine`` solved from ``passed``'s solution on ``mesh``: in windows
    (:func:`refined_in_windows`) or whole (:func:`refined_pass`: one pass of the elapsed-time
    fixed point per mesh that is refined, the refined mesh's solve starting from this one's
    times)."""
    if in_windows(solvers.tr.params, settings):
        return refined_in_windows(solvers, mesh, passed, fine, audit, x_initial, settings)
    return refined_pass(solvers, mesh, passed.raw, fine, x_initial, settings)


def in_windows(params: Params, settings: OcpSettings) -> bool:
    """A refined mesh is solved in windows (:mod:`ebike_ocp.ocp.windows`) unless the settings
    ask for it whole (``--accurate``) or the scheme is Legendre's (its end states are not
    collocation points: carried onto a refined mesh by interpolation, the intervals outside
    the windows would not keep their solution exactly)."""
    return settings.refine_in_windows and settings.scheme == "radau"


def _fixed_point_closed(solvers: _Solvers, mesh: MeshInputs, x_initial: np.ndarray,
                        settings: OcpSettings, passed: _Pass) -> _Pass:
    """The mesh solved again, warm, until the long-ride decline's reference times agree with
    the plan's (a pass of its own in the summary)."""
    raw = passed.raw
    return solve_pass(solvers, mesh, x_initial, settings,
                      start=_Warm(raw["w"], raw["lam_x"], raw["lam_g"]),
                      max_time_passes=TIME_REFERENCE_MAX_PASSES)


def refined_in_windows(solvers: _Solvers, mesh: MeshInputs, passed: _Pass, fine: MeshInputs,
                       audit: Audit, x_initial: np.ndarray, settings: OcpSettings
                       ) -> tuple[_Solvers, _Pass]:
    """The refined mesh ``fine`` solved only in windows around the intervals ``audit`` cut,
    their ends held (:mod:`ebike_ocp.ocp.windows`); the whole refined mesh, as
    :func:`refined_pass`, where a window fails."""
    raw = passed.raw
    fine_solvers, start = _carried_onto(solvers, mesh, raw, fine, settings)
    old_ref = raw.get("elapsed_s")
    reference = (None if old_ref is None
                 else np.interp(fine.nodes_m[1:], mesh.nodes_m[1:], np.asarray(old_ref)))
    done = _solved_in_windows(fine_solvers, fine, windows_on(mesh, audit.split, fine), start,
                              reference, x_initial, settings)
    if not done.success:  # the whole refined mesh, from the same start
        again = solve_pass(fine_solvers, fine, x_initial, settings, start=start)
        return fine_solvers, _after_failed_windows(again, done, "primal-dual")
    return fine_solvers, _windows_pass(fine_solvers.tr, fine, done, reference,
                                       fine_solvers.tr.build_time_s)


def _after_failed_windows(again: _Pass, done: WindowedSolve, how: str) -> _Pass:
    """The whole mesh's pass ``again`` after windows that failed (``done``), their
    iterations, build and solve time counted in it."""
    again.raw["solve_time_s"] += done.raw["solve_time_s"]
    return dataclasses.replace(
        again, iterations=again.iterations + done.iterations,
        build_time_s=again.build_time_s + done.build_time_s,
        warm_start=f"{how} (windows failed: {done.raw['return_status']})")


def _solved_in_windows(solvers: _Solvers, mesh: MeshInputs, windows: list[Window],
                       start: _Warm, reference: np.ndarray | None, x_initial: np.ndarray,
                       settings: OcpSettings) -> WindowedSolve:
    """``mesh``'s NLP (``solvers.tr``, its control caps included) solved in ``windows`` from
    ``start``, the rest kept (:func:`~ebike_ocp.ocp.windows.solve_in_windows`), the constraint
    values of the stitched answer in its ``raw``."""
    tr = solvers.tr
    lbx, ubx = variable_bounds(tr, x_initial, settings.soc_final_min, settings.sof_max)
    lbg, ubg = constraint_bounds(tr)
    par = tr.parameters_on(mesh, elapsed_s=reference)
    done = solve_in_windows(tr, mesh, windows, vars(start),
                            {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}, reference, par,
                            settings, lambda n: _build(tr.params, settings, n, solvers.warm))
    if done.success:
        done.raw["g"] = constraint_values(tr, done.raw["w"], par)
    return done


def _windows_pass(tr: Transcription, mesh: MeshInputs, done: WindowedSolve,
                  reference: np.ndarray | None, build_time_s: float,
                  how: str = "windows (ends held)") -> _Pass:
    """A converged :func:`_solved_in_windows` as a pass of the pipeline."""
    return _Pass(done.raw, done.iterations, _windows_fixed_point(tr, mesh, done.raw, reference),
                 build_time_s + done.build_time_s, how, _reference_of(tr, mesh, done.raw["w"]),
                 windows=done.record)


def constraint_values(tr: Transcription, w: np.ndarray, par: np.ndarray) -> np.ndarray:
    """The NLP's constraints at ``w`` with the parameters ``par``
    (:meth:`Transcription.parameters_on`)."""
    g = ca.Function("g", [tr.nlp["x"], tr.nlp["p"]], [tr.nlp["g"]])
    return np.asarray(g(w, par), dtype=float).ravel()


def _windows_fixed_point(tr: Transcription, mesh: MeshInputs, raw: dict[str, Any],
                         reference: np.ndarray | None) -> dict[str, Any] | None:
    """The elapsed-time fixed point's report of a plan stitched from windows: its times
    against the reference it was solved on (None: no long-ride decline)."""
    if reference is None:
        return None
    mismatch = cp_mismatch_w(tr.params, interval_ref_times_s(tr, mesh, raw["w"]), reference)
    return time_reference_report(1, int(raw["iterations"]), mismatch)


def cp_mismatch_w(p: Params, times_s: np.ndarray, reference_s: np.ndarray) -> float:
    """The largest difference of the rider's CP(t) between a plan's own interval times and
    the reference times it was solved on, W (the elapsed-time fixed point's measure)."""
    rider = rider_model(p)
    return float(np.max(np.abs(rider.max_crank_power_w(1.0, 0.0, times_s)
                               - rider.max_crank_power_w(1.0, 0.0, reference_s))))


def time_reference_report(passes: int, iterations: int, mismatch_w: float) -> dict[str, Any]:
    """summary.json's report of the elapsed-time fixed point."""
    return {"method": "fixed point: CP(t) at the previous pass's times (NLP parameters)",
            "passes": passes, "ipopt_iterations_all_passes": iterations,
            "max_cp_mismatch_w": mismatch_w, "converged": bool(mismatch_w <= TIME_REFERENCE_TOL_W)}


def _round_record(mesh: MeshInputs, plan: Plan, passed: _Pass, audit: Audit
                  ) -> dict[str, Any]:
    """summary.json's ``mesh_refinement`` entry of one pass."""
    info = passed.time_reference or {}
    return {"n_intervals": mesh.n_intervals,
            "travel_time_s": plan.travel_time_s,
            "iterations": passed.iterations,
            "solver_status": plan.summary["solver_status"],
            "warm_start": passed.warm_start,
            "intervals_over_v_max": int(np.sum(audit.over)),
            "intervals_off_speed": int(np.sum(audit.off)),
            "intervals_assist_while_braking": int(np.sum(audit.fights)),
            "max_interval_v_mps": audit.max_v_mps,
            **({"max_cp_mismatch_w": info["max_cp_mismatch_w"]}
               if "max_cp_mismatch_w" in info else {}),
            **({"time_reference_passes": info["passes"]} if "passes" in info else {}),
            "build_time_s": passed.build_time_s,
            "solve_time_s": passed.raw["solve_time_s"],
            "round_time_s": passed.build_time_s + passed.raw["solve_time_s"],
            **({"windows": passed.windows} if passed.windows is not None else {})}


def secondary_cost(plan: Plan, solvers: _Solvers, mesh: MeshInputs, raw: dict[str, Any],
                   route: Route, x_initial: np.ndarray, settings: OcpSettings,
                   reference: np.ndarray | None) -> None:
    """The same mesh solved for the travel time alone, from the plan's solution: what the
    secondary criterion (least battery energy, then rider effort) costs in time, into the
    plan's summary (``settings.measure_secondary_cost``; ``validate`` asks for it)."""
    alone = solve_mesh(solvers.get("warm"), mesh, x_initial, settings,
                       warm_start=_Warm(raw["w"], raw["lam_x"], raw["lam_g"]),
                       secondary=0.0, elapsed_s=reference)
    if not alone["stats"].get("success", False):
        alone = solve_mesh(solvers.get("cold"), mesh, x_initial, settings, guess_w=raw["w"],
                           secondary=0.0, elapsed_s=reference)
    alone_plan = make_plan(solvers.tr, mesh, alone, route, settings)
    plan.summary["secondary_cost_iterations"] = alone_plan.summary["iterations"]
    if not alone_plan.converged:
        return
    a = alone_plan.summary
    t_alone = alone_plan.travel_time_s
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


def report_passes(plan: Plan, rounds: list[dict[str, Any]], mesh: MeshInputs, passed: _Pass,
                  stopped: str | None, coarse: dict[str, Any] | None = None,
                  fallback: dict[str, Any] | None = None) -> None:
    """The summary's figures of every pass: the refinement's rounds, iterations and times,
    with the coarse start's (``coarse_start``) and a failed terrain first mesh's
    (``first_mesh_fallback``) counted in the totals."""
    s = plan.summary
    if coarse is not None:
        s["coarse_start"] = coarse
    if fallback is not None:
        s["first_mesh_fallback"] = fallback
    extra = [r for r in (coarse, fallback) if r is not None]
    if s["optimality"] == "locally optimal" and any("windows" in r for r in rounds):
        # not a KKT point of the whole refined NLP: of each window's, its ends held
        s["optimality"] = "locally optimal, refined in windows with their ends held"
    if passed.time_reference is not None:
        s["elapsed_time_reference"] = {**passed.time_reference,
                                       "passes_all_meshes": int(sum(
                                           r.get("time_reference_passes", 1) for r in rounds))}
    s.update(
        mesh_refinement=rounds,
        iterations_total=int(sum(r["iterations"] for r in rounds + extra))
        + int(s.get("secondary_cost_iterations", 0)),
        min_dx_m=float(np.min(mesh.h_m)),
        build_time_total_s=float(sum(r["build_time_s"] for r in rounds + extra)),
        solve_time_total_s=float(sum(r["solve_time_s"] for r in rounds + extra)),
    )
    if stopped is not None:
        s["mesh_refinement_stopped"] = stopped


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
    guess_w: np.ndarray | None = None, warm: _Warm | None = None,
    warm_solver: Callable[[], Transcription] | None = None,
    max_passes: int | None = None,
) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """:func:`solve_mesh` from ``warm`` (primal-dual), ``guess_w`` (primal) or the initial
    guess; for a rider with a long-ride decline, re-solved (warm) with the plan's own times
    as the reference until the decline they imply agrees with the reference's within
    :data:`TIME_REFERENCE_TOL_W` (the second value reports it; None for other riders;
    iterated by :func:`time_fixed_point`). ``warm_solver``: the transcription
    with warm-start options for the passes after a cold first one (default ``tr``);
    ``max_passes``: at most this many (default :data:`TIME_REFERENCE_MAX_PASSES`; 1 on a mesh
    that is refined next, whose solve goes on from its times)."""
    p = tr.params
    if not rider_model(p).uses_elapsed_time:
        return solve_mesh(tr, mesh, x_initial, settings, warm_start=warm, guess_w=guess_w), None
    start_w = warm.w if warm is not None else guess_w
    if start_w is not None:
        reference = interval_ref_times_s(tr, mesh, start_w)
    else:
        v = guess_speeds_mps(mesh.nodes_m, mesh.grade, mesh.headwind_mps, p, x_initial)
        reference = np.cumsum(np.diff(mesh.nodes_m) / v)
    done: list[dict[str, Any]] = []  # the passes so far

    def solve_once(elapsed_s: np.ndarray) -> dict[str, Any]:
        nonlocal tr, warm
        if done:  # the next passes start from the last one
            if warm is None and warm_solver is not None:
                tr = warm_solver()
            warm = _Warm(done[-1]["w"], done[-1]["lam_x"], done[-1]["lam_g"])
        done.append(solve_mesh(tr, mesh, x_initial, settings, warm_start=warm,
                               guess_w=guess_w if warm is None else None, elapsed_s=elapsed_s))
        return done[-1]

    limit = TIME_REFERENCE_MAX_PASSES if max_passes is None else max_passes
    return time_fixed_point(solve_once, lambda w: interval_ref_times_s(tr, mesh, w), p,
                            reference, limit)


def time_fixed_point(solve_once: Callable[[np.ndarray], dict[str, Any]],
                     times_of: Callable[[np.ndarray], np.ndarray], p: Params,
                     reference_s: np.ndarray, max_passes: int
                     ) -> tuple[dict[str, Any], dict[str, Any]]:
    """The elapsed-time fixed point of a rider with a long-ride decline, the one place it is
    iterated: ``solve_once(reference)`` (an IPOPT run, :func:`ipopt.run`'s result, with CP(t)
    at each interval's reference time; warm from its last run: the caller's business), until
    CP(t) at the solution's own times ``times_of(w)`` agrees with the reference's within
    :data:`TIME_REFERENCE_TOL_W`, a run fails or ``max_passes`` are done. The last run's
    result (its solve time that of all) and :func:`time_reference_report`'s report; the
    reference the last run was solved on is the result's ``elapsed_s``."""
    total_solve, iterations, mismatch, passes = 0.0, 0, np.inf, 0
    raw: dict[str, Any] = {}
    for passes in range(1, max(max_passes, 1) + 1):  # noqa: B007 (reported below)
        raw = solve_once(reference_s)
        raw["elapsed_s"] = reference_s
        total_solve += raw["solve_time_s"]
        iterations += int(raw["stats"].get("iter_count", 0))
        times = times_of(raw["w"])
        mismatch = cp_mismatch_w(p, times, reference_s)
        reference_s = times
        if mismatch <= TIME_REFERENCE_TOL_W or not raw["stats"].get("success", False):
            break
    raw["solve_time_s"] = total_solve
    return raw, time_reference_report(passes, iterations, mismatch)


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
    v, sof, soc = parts["nodes"][:3]
    p_rider, p_mot, p_gen, brake = parts["controls"][:4]
    # what the motor delivers at each row's speed (the command faded by an assist cut-off)
    p_command = p_mot
    p_mot = p_mot * motor_model(p).command_fade(v[:-1])
    p_em = p_mot - p_gen
    dt = travel_time_s(v[:-1], parts["collocation"][0], tr.scheme, mesh.h_m)
    time_s = np.concatenate([[0.0], np.cumsum(dt)])
    # the states and controls in the order every method's rows share (plan.table)
    states = np.column_stack([time_s, v, sof, soc])
    controls = np.column_stack([p_rider, p_em, brake])
    table = make_plan_table(
        distance_m=mesh.nodes_m, elevation_m=mesh.elevation_m, grade=mesh.grade,
        headwind_mps=mesh.headwind_mps, **ride_columns(states, controls),
        cadence_radps=smooth_cadence_radps(v[:-1], p), params=p)
    heat = motor_heat_columns(tr, parts)
    if heat:
        table = table.assign(motor_temp_c=heat.pop("motor_temp_c"))
    stats = raw["stats"]
    return_status = str(stats.get("return_status", "unknown"))
    status = ipopt.status_of(return_status)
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
    summary = {**_nlp_summary(tr, mesh, route, settings, p, status, nlp_stats, table), **heat}
    return add_assist_modes(Plan(table=table, summary=summary), p, command_w=p_command)


def _nlp_summary(tr: Transcription, mesh: MeshInputs, route: Route, settings: OcpSettings,
                 p: Params, status: str, nlp_stats: NlpStats, table: Any) -> dict[str, Any]:
    """The NLP plan's summary: its status and stats, the ride's figures (of the plan's
    ``table``), the goal, the secondary criterion's prices and the parameters."""
    time_s, sof, soc = (table[c].to_numpy(float) for c in ("time_s", "sof", "soc"))
    common = CommonFigures("nlp", status, RideFigures.of(
        time_s, sof, soc, distance_m=mesh.nodes_m[-1], climbing_m=route.climbing_m,
        route=route.name))
    settings_: dict[str, Any] = {
        "collocation": {"scheme": tr.scheme.scheme, "degree": tr.scheme.degree},
        "soc_final_min": settings.soc_final_min,
        "sof_max": settings.sof_max,
        "drivetrain_model": "smooth",
        "ebike": ebike_summary(p),
        "goal": RideGoal(soc_final=settings.soc_final_min).to_dict() if settings.sof_max >= 1.0
        else RideGoal("effort", effort=settings.sof_max,
                      soc_final=settings.soc_final_min).to_dict(),
        "secondary_criterion": {
            "order": ["travel time", "least battery energy", "least rider work"],
            "battery_energy_price_s_per_wh": BATTERY_ENERGY_PRICE_S_PER_WH,
            "brake_work_price_s_per_wh": BRAKE_WORK_PRICE_S_PER_WH,
            "rider_work_price_s_per_kj": RIDER_WORK_PRICE_S_PER_KJ,
        },
        "params": p.to_dict(),
    }
    figures: dict[str, Any] = {
        # IPOPT is a local method: its success is a local optimum; only a global method (the
        # DP on its grid, `ebike-ocp validate`) can say more.
        "optimality": ("locally optimal" if status == Status.LOCALLY_OPTIMAL.value else
                       "locally optimal (to IPOPT's acceptable tolerance)"
                       if status == Status.ACCEPTABLE.value else status),
        "dx_m": settings.dx_m,  # the step asked for (the mesh: n_intervals, min_dx_m)
        "n_intervals": mesh.n_intervals,
        "rider_work_wh": rider_work_j(table) / 3600.0,
        "battery_used_wh": battery_used_wh(table, p),
        **control_figures(table),
    }
    return PlanSummary(common, nlp_stats, settings_, figures).to_dict()
