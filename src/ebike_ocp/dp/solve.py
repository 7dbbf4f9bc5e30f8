"""The grid DP: backward in position over (v, SOF, SOC), then a forward pass that uses the
value function as a feedback law through the continuous model."""

from __future__ import annotations

import resource
import time
import tracemalloc
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ebike_ocp.checks.feasibility import speed_floor_shortfall
from ebike_ocp.dp.backward_pass import (
    DECLINE_BAND_W,
    Progress,
    StageSolver,
    _noop,
    band_times_s,
)
from ebike_ocp.dp.diagnosis import explain_no_ride
from ebike_ocp.dp.grid import StateGrid, check_memory, keep_value_limit_mb
from ebike_ocp.dp.ride import LIMITED, MIN_ROW_M, WAYS, CellRows, StageRides, ride_stage
from ebike_ocp.dp.settings import DPSettings
from ebike_ocp.dp.store import ValueStore, checkpoint_spacing
from ebike_ocp.dp.table import Decision, DPTable
from ebike_ocp.dp.transitions import integrate_segment
from ebike_ocp.errors import InfeasibleError, InputError
from ebike_ocp.mesh import MeshInputs, Road, default_scheme, mesh_inputs
from ebike_ocp.metrics.followable import is_limited, step_excess_w
from ebike_ocp.model import mean_assist_factor, motor_model, rider_model
from ebike_ocp.model.assist import motor_section
from ebike_ocp.model.drivetrain import CADENCE_MODELS, CadenceFn
from ebike_ocp.params import Params, ebike_summary
from ebike_ocp.plan.assist_modes import add_assist_modes
from ebike_ocp.plan.goal import RideGoal, battery_used_wh, rider_work_j
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.stats import DpStats, RideFigures
from ebike_ocp.plan.status import Status
from ebike_ocp.plan.summary import CommonFigures, PlanSummary
from ebike_ocp.plan.table import make_plan_table, ride_columns
from ebike_ocp.routes import Route

if TYPE_CHECKING:
    import pandas as pd

STAGES = ("prepare", "backward", "forward")
#: The road of the forward pass: the route at this resolution, m (what checks audit on).
FORWARD_ROAD_STEP_M = 10.0


@dataclass
class DPResult:
    """A DP solve: the plan of the forward pass and the feedback table."""

    plan: Plan
    table: DPTable
    mesh: MeshInputs


def _peak_rss_mb() -> float:
    """The process's peak resident memory so far, MB (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


# Passes of the long-ride decline's time reference
# (:func:`ebike_ocp.dp.backward_pass.decline_bands`).
TIME_REFERENCE_MAX_PASSES = 3
TIME_REFERENCE_TOL_W = 0.5
REFERENCE_SPEED_MPS = 8.0  # the first pass's reference: a steady ride (29 km/h)
#: The first pass of the time reference is made on stages this many times as long and a
#: speed grid this many times as coarse, ridden on those stages (not on the road's cells):
#: its only use is the next pass's reference times. On the century with the default rider the
#: solve 31.3 -> 20.5 s of CPU; the plan that follows +0.013 s of 16,282 s, the next pass's
#: mismatch 0.21 W (0.13 W after a fine first pass).
FIRST_PASS_COARSENING = 2
FIRST_PASS_MIN_STAGES = 16  # fewer: the fine first pass
#: A forward ride that ends a stage with SOF above 1 by more than this has gone beyond the
#: rider's fatigue limit (W' spent and more); the value function, clipped at SOF 1, would not
#: see it, so its lookahead is inf. Below it: the road's cells against the stage's mean grade
#: (the century's DP rides reach 1.000). A route where every ride does fails there, naming it.
SOF_OVERSHOOT = 0.01


# --------------------------------------------------------------------------------------------
# Forward pass


def _apply(dec: Decision, e: np.ndarray, dt: float, dx: float, p: Params, e_hi: float
           ) -> tuple[np.ndarray, np.ndarray]:
    """Motor power and brake force for the 'effort' e (motor power up to ``e_hi``, continued
    below the regeneration limit by the brake; for 'coast and brake', the brake alone)."""
    scale = dt / dx  # brake power -> brake force
    if dec.coast:
        return np.zeros_like(e), np.maximum(-e, 0.0) * scale
    p_em = np.clip(e, -p.motor.p_regen_max_w, e_hi)
    return p_em, np.maximum(-p.motor.p_regen_max_w - e, 0.0) * scale


def _shoot(
    y0: np.ndarray,
    dec: Decision,
    grade: np.ndarray,
    headwind: np.ndarray,
    steps: np.ndarray,
    cadence: CadenceFn,
    p: Params,
    *,
    tol_mps: float = 1e-6,
    max_iter: int = 4,
) -> tuple[float, float, np.ndarray]:
    """Integrate the model over the segment under the decision's controls. If the end speed
    leaves [v_min, v_max] (the decision's power balance is an approximation), adjust the motor
    power (or brake) by secant steps so the segment ends at the decision's target speed; the
    rider's power stays as decided. Returns (P_EM, F_b, y1)."""
    dt = dec.predicted["dt_s"]
    dx = float(np.sum(steps))
    scale = dt / dx
    lim = p.limits
    # The effort's motor part is the command (the cut-off fades it with speed along the
    # segment, as in the NLP): at most the peak and the assist ratio of this rider power.
    e_hi = 0.0 if dec.coast else float(motor_model(p).motoring_limit_w(0.0, dec.p_rider_w))
    e_lo = -(0.0 if dec.coast else p.motor.p_regen_max_w) - lim.brake_max_n / scale
    e0 = dec.p_em_w - dec.brake_w
    if e0 > 0.0:  # the decision's mean assist, as a command
        c_mean = float(mean_assist_factor(float(y0[1]), dec.v_target_mps, motor_section(p)))
        e0 = min(e0 / c_mean, e_hi) if c_mean > 0.0 else 0.0

    def run(e: np.ndarray) -> np.ndarray:
        p_em, brake = _apply(dec, e, dt, dx, p, e_hi)
        return integrate_segment(
            y0, dec.p_rider_w, p_em, brake, grade, headwind, steps, cadence, p
        )

    best_e, best_y = e0, run(np.array([e0]))[:, 0]
    if lim.v_min_mps <= best_y[1] <= lim.v_max_mps:
        p_em, brake = _apply(dec, np.array([best_e]), dt, dx, p, e_hi)
        return float(p_em[0]), float(brake[0]), best_y
    target = dec.v_target_mps
    e1 = e0 + 5.0 if e0 + 5.0 <= e_hi else e0 - 5.0
    y1 = run(np.array([e1]))[:, 0]
    slope = (y1[1] - best_y[1]) / (e1 - e0)
    if abs(y1[1] - target) < abs(best_y[1] - target):
        best_e, best_y = e1, y1
    for _ in range(max_iter):
        err = target - best_y[1]
        if abs(err) <= tol_mps or not slope > 0:
            break
        e_new = float(np.clip(best_e + err / slope, e_lo, e_hi))
        if e_new == best_e:
            break
        y_new = run(np.array([e_new]))[:, 0]
        if not abs(y_new[1] - target) < abs(best_y[1] - target):
            break  # no better: a flat or kinked response (the speed limit's brake below)
        if y_new[1] != best_y[1]:
            slope = max((y_new[1] - best_y[1]) / (e_new - best_e), 1e-9)
        best_e, best_y = e_new, y_new
    p_em, brake = _apply(dec, np.array([best_e]), dt, dx, p, e_hi)
    return float(p_em[0]), float(brake[0]), best_y


def _substeps(road: Road, x0: float, x1: float, n: int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RK4 steps over [x0, x1]: n uniform ones, split at the road's cell edges inside."""
    inner = road.edges_m[(road.edges_m > x0 + 1e-9) & (road.edges_m < x1 - 1e-9)]
    edges = np.unique(np.concatenate([np.linspace(x0, x1, n + 1), inner]))
    edges = edges[np.concatenate([[True], np.diff(edges) > 1e-6])]
    edges[-1] = x1
    grade, wind = road.at(0.5 * (edges[:-1] + edges[1:]))
    return np.diff(edges), grade, wind


def forward(
    table: DPTable,
    mesh: MeshInputs,
    settings: DPSettings,
    p: Params,
    progress: Progress = _noop,
    road: Road | None = None,
) -> dict[str, Any]:
    """Ride the route from the initial state, choosing each segment's control from the value
    function at the actual state and integrating the model over the segment, on ``road``
    (default ``mesh.road()``, the NLP's collocation cells when the mesh has them, else the
    segments; :func:`solve_route_dp` passes the route itself at 10 m, the road every plan is
    audited on), with the speed limit held along every segment. ``settings.forward_law``:
    "best" rides the value function's ``forward_candidates`` best decisions of each stage
    each way of :mod:`ebike_ocp.dp.ride` and keeps the ride with the least time plus time to
    go; "track" one way, cell by cell; "held" the decision's controls held (with shooting to
    its target speed). The result's ``cells`` are the plan's rows."""
    n = mesh.n_intervals
    road = road if road is not None else mesh.road()
    cadence = CADENCE_MODELS[settings.drivetrain]
    init = p.initial
    states = np.empty((n + 1, 4))
    states[0] = (0.0, init.v_mps, init.sof, init.soc)
    controls = np.zeros((n, 3))
    limiter_j = 0.0  # braked away inside segments to hold v_max, J
    every = max(1, n // 200)
    cells = CellRows()  # the ride's rows: road cells of tracked stages, held stages whole
    lookahead = settings.forward_law == "best"
    # a plan a rider can follow (ebike_ocp.metrics.followable): the value function knows no
    # previous rider power, so the limits choose among its candidate rides of each stage, one
    # way of which (ride.LIMITED) steps the rider's power from the last row within them
    follow = lookahead and is_limited(p)
    ways = dict.fromkeys(WAYS + ((LIMITED,) if follow else ()), 0)  # stages ridden each way
    n_candidates = max(settings.forward_candidates, 8) if follow else settings.forward_candidates
    last: tuple[float, float, float] | None = None  # the last row: P_rider, P_EM, grade
    for i in range(n):
        _t, v, sof, soc = states[i]
        decs = table.decisions(i, v, min(max(sof, 0.0), 1.0), min(max(soc, 0.0), 1.0),
                               n_candidates if lookahead else 1)
        if not decs:
            raise InfeasibleError(
                f"DP forward pass: no feasible control at {mesh.nodes_m[i] / 1000:.2f} km "
                f"(v {v:.2f} m/s, SOF {sof:.3f}, SOC {soc:.3f}); the grid may be too coarse"
            )
        if settings.forward_law == "held":
            # the shooting's trials may run away (a stall on a ramp): caught below
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                y1, controls[i], extra = _ride_held(states[i], decs[0], mesh.nodes_m[i],
                                                    mesh.nodes_m[i + 1], road, settings,
                                                    cadence, p)
            cells.append(float(mesh.nodes_m[i + 1]), y1, tuple(controls[i]),
                         float(mesh.grade[i]), float(mesh.headwind_mps[i]))
            ways["held"] += 1
        else:
            rides = _ride_ways(states[i], decs, i, mesh, road, settings, cadence, p,
                               (last[0], last[2]) if follow and last is not None else None)
            stage_rows, y1, extra, way = _best_ride(table, i, rides, states[i], p,
                                                    last if follow else None, follow)
            if follow:
                c = stage_rows.controls[-1]
                last = (float(c[0]), float(c[1]), float(stage_rows.grade[-1]))
            cells.extend(stage_rows)
            ctrl = np.array(stage_rows.controls)
            w = np.diff(np.concatenate([[mesh.nodes_m[i]], stage_rows.x_m]))
            controls[i] = ctrl.T @ w / np.sum(w)  # the stage's mean (the rows have their own)
            ways[way] += 1
        limiter_j += extra
        _check_stage_end(y1, i, mesh, p, sof)
        states[i + 1] = y1
        if i % every == 0:
            progress("forward", i + 1, n)
    progress("forward", n, n)
    out: dict[str, Any] = {"states": states, "controls": controls, "limiter_brake_j": limiter_j}
    out["cells"] = cells
    out["stages_by_way"] = ways
    return out


def _check_stage_end(y1: np.ndarray, i: int, mesh: MeshInputs, p: Params, sof0: float) -> None:
    """Refuse the forward pass's ride of stage ``i`` (end state ``y1``: t, v, SOF, SOC) where
    it stalled or took the rider beyond his fatigue limit (every ride of the stage did: the
    chosen one's lookahead was inf); ``sof0``: the SOF it started from."""
    x0_km, x1_km = mesh.nodes_m[i] / 1000, mesh.nodes_m[i + 1] / 1000
    if not (np.all(np.isfinite(y1)) and y1[1] >= 0.5 * p.limits.v_min_mps):
        raise InfeasibleError(
            f"DP forward pass: the ride stalls between {x0_km:.2f} and {x1_km:.2f} km (the "
            "stage's decision cannot be ridden on the road); a smaller dp.dx_m may help"
        )
    if y1[2] > 1.0 + SOF_OVERSHOOT:
        raise InfeasibleError(
            f"DP forward pass: between {x0_km:.2f} and {x1_km:.2f} km "
            f"({100 * float(mesh.grade[i]):.1f} %) every ride of the stage's decisions takes "
            f"the rider beyond his fatigue limit (SOF {y1[2]:.2f} at its end, from "
            f"{sof0:.2f}); the grid may be too coarse (dp.dv_mps, dp.dsof, dp.dx_m) or the "
            "stretch too hard for the rider"
        )


def _best_ride(table: DPTable, i: int, rides: StageRides, y0: np.ndarray, p: Params,
               last: tuple[float, float, float] | None, follow: bool
               ) -> tuple[Any, np.ndarray, float, str]:
    """Of stage ``i``'s candidate rides, the one with the least time plus time to go (with
    ``follow``, the rider-power step limits' cost from ``last``, the row before): its rows,
    end state, energy braked away inside the segment (J) and way."""
    b = 0
    if rides.y_end.shape[1] > 1:
        cost = _lookahead_s(table, i + 1, rides.y_end)
        if follow:
            cost = _followable_cost(cost, rides, last, y0, p)
        b = int(np.argmin(cost))
    return rides.rows(b), rides.y_end[:, b], float(rides.limiter_j[b]), rides.ways[b]


def _followable_cost(cost: np.ndarray, rides: StageRides,
                     last: tuple[float, float, float] | None, y0: np.ndarray,
                     p: Params) -> np.ndarray:
    """The candidate rides' time to go, the ones within the followable limits first (the least
    excess, when none is: :func:`ebike_ocp.metrics.followable.step_excess_w`, from the last row)."""
    excess = np.empty(cost.size)
    for b in range(cost.size):
        r = rides.rows(b)
        ctrl = np.array(r.controls, dtype=float).reshape(-1, 3)
        v_start = [float(y0[1])] + [float(s[1]) for s in r.states[:-1]]
        if last is not None:
            pr, pm = np.r_[last[0], ctrl[:, 0]], np.r_[last[1], ctrl[:, 1]]
            g, v = np.r_[last[2], r.grade], np.r_[v_start[0], v_start]
        else:
            pr, pm, g, v = ctrl[:, 0], ctrl[:, 1], np.array(r.grade), np.array(v_start)
        excess[b] = step_excess_w(p, pr, pm, g, v)
    ok = excess <= 1e-6
    return np.where(ok, cost, np.inf) if ok.any() else excess


def _ride_ways(y0: np.ndarray, decs: list[Decision], i: int, mesh: MeshInputs, road: Road,
               settings: DPSettings, cadence: CadenceFn, p: Params,
               step_from: tuple[float, float] | None = None) -> StageRides:
    """Stage ``i`` ridden under each decision each way the forward law asks for (and the
    limited way, stepping from ``step_from``'s rider power and grade, where given)."""
    x0, x1 = float(mesh.nodes_m[i]), float(mesh.nodes_m[i + 1])
    edges = _cell_edges(road, x0, x1)
    grade, wind = road.at(0.5 * (edges[:-1] + edges[1:]))
    # RK4 steps of at most the stage over forward_substeps, never across a cell's edge
    substeps = max(1, int(np.ceil(np.max(np.diff(edges)) * settings.forward_substeps
                                  / (x1 - x0) - 1e-9)))
    ways: tuple[str, ...] = WAYS if settings.forward_law == "best" else ("track",)
    if step_from is not None:
        ways = (*ways, LIMITED)
    # a held way may run away (a stall on a ramp): its lookahead is then inf
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return ride_stage(y0, decs, ways, edges, grade, wind, substeps, cadence, p, step_from)


def _lookahead_s(table: DPTable, node: int, y: np.ndarray) -> np.ndarray:
    """Time at ``node`` plus the value function's time to go from each state ``y`` (4, B)
    there, s (inf for a ride that failed); one interpolation for the whole batch."""
    ok = np.all(np.isfinite(y), axis=0) & (y[1] > 0.0) & (y[2] <= 1.0 + SOF_OVERSHOOT)
    v = np.where(ok, y[1], table.grid.v[0])
    sof = np.clip(np.where(ok, y[2], 0.0), 0.0, 1.0)
    soc = np.clip(np.where(ok, y[3], 0.0), 0.0, 1.0)
    return np.where(ok, y[0] + table.value_at(node, v, sof, soc), np.inf)


def _cell_edges(road: Road, x0: float, x1: float) -> np.ndarray:
    """The road's cell edges over [x0, x1], both ends included. A road edge within
    :data:`~ebike_ocp.dp.ride.MIN_ROW_M` of a stage's end is dropped (the mesh's nodes do
    not fall on the road's 10 m edges): the sliver rides with its neighbour's grade, and no
    plan row is a few millimetres long (plan.csv's distance strictly increases)."""
    e = road.edges_m
    inner = e[(e > x0 + MIN_ROW_M) & (e < x1 - MIN_ROW_M)]
    return np.concatenate([[x0], inner, [x1]])


def _ride_held(y0: np.ndarray, dec: Decision, x0: float, x1: float, road: Road,
               settings: DPSettings, cadence: CadenceFn, p: Params
               ) -> tuple[np.ndarray, np.ndarray, float]:
    """The stage ridden with its decision's controls held (``forward_law="held"``): the end
    state, the controls (rider W, motor command W, brake N) and the limiter's energy, J."""
    steps, grade, wind = _substeps(road, x0, x1, settings.forward_substeps)
    y = y0
    p_em, brake, y1 = _shoot(y, dec, grade, wind, steps, cadence, p)
    for _ in range(3):  # the decision's SOC was predicted on the segment's mean grade
        if not (y1[3] < 0.0 and p_em > 0.0):
            break
        drop = y[3] - y1[3]
        p_em *= max(0.0, y[3] - 1e-7) / drop if drop > 0 else 0.0
        y1 = integrate_segment(y, dec.p_rider_w, np.array([p_em]), brake, grade,
                               wind, steps, cadence, p)[:, 0]
    for _ in range(3):  # likewise a regeneration that would overfill the battery:
        if not (y1[3] > 1.0 and p_em < 0.0):  # less regeneration, more brake
            break
        rise = y1[3] - y[3]
        new = p_em * (max(0.0, 1.0 - 1e-7 - y[3]) / rise if rise > 0 else 0.0)
        brake += (new - p_em) / (0.5 * (y[1] + y1[1]))
        p_em = new
        y1 = integrate_segment(y, dec.p_rider_w, np.array([p_em]), brake, grade,
                               wind, steps, cadence, p)[:, 0]
    v_top = p.limits.v_max_mps
    # A speed over v_max (the decision's power balance is on the segment's mean grade) is
    # taken by the limiter below, where it arises: a held brake sized for the segment's
    # excess kinetic energy stops the bike on the steeper climbs of a long segment.
    # The cap holds along the segment, not only at its end: where a steeper stretch
    # inside it would carry the speed over v_max the rider brakes there, as in the
    # simulator. The plan's brake column is the held brake; the extra braking is the
    # rider's rule "never above v_max", reported as limiter_brake_energy_wh.
    y_end, extra_j = integrate_segment(y, dec.p_rider_w, np.array([p_em]), brake,
                                       grade, wind, steps, cadence, p, v_cap_mps=v_top)
    return y_end[:, 0], np.array([dec.p_rider_w, p_em, float(np.asarray(brake).ravel()[0])]), \
        float(extra_j[0])


# --------------------------------------------------------------------------------------------


def _backward_store(mesh: MeshInputs, grid: StateGrid, settings: DPSettings, p: Params,
                    progress: Progress, reference: np.ndarray | None) -> ValueStore:
    """The backward pass into a :class:`ValueStore`: every node when the whole value function
    takes at most ``settings.keep_value_mb`` (:func:`~ebike_ocp.dp.grid.keep_value_limit_mb`),
    else checkpoints (:mod:`ebike_ocp.dp.store`)."""
    progress("prepare", 0, 1)
    solver = StageSolver(mesh, grid, settings, p, reference)
    solver.tables(mesh.n_intervals - 1)
    progress("prepare", 1, 1)
    whole_mb = (mesh.n_intervals + 1) * grid.n_states * 4 / 2**20
    keep = keep_value_limit_mb(settings.keep_value_mb)
    every = 1 if whole_mb <= keep else checkpoint_spacing(mesh.n_intervals)
    return ValueStore(solver, every).run(progress)


def solve_mesh_dp(
    mesh: MeshInputs,
    params: Params,
    settings: DPSettings,
    *,
    route_name: str = "",
    climbing_m: float = float("nan"),
    progress: Progress | None = None,
    road: Road | None = None,
) -> DPResult:
    """The DP on a given mesh (uniform spacing, as :func:`ebike_ocp.mesh.mesh_inputs` makes);
    its forward pass rides ``road`` (default the mesh's own)."""
    progress = progress or _noop
    grid = StateGrid.build(settings, params)
    n = mesh.n_intervals
    estimate = check_memory(grid, n, settings)
    steps = np.diff(mesh.nodes_m)
    if not np.allclose(steps, steps[0], rtol=1e-9, atol=1e-9):
        raise ValueError("the DP needs a uniform mesh")

    t0 = time.perf_counter()
    res = _solve_passes(mesh, grid, settings, params, progress, road, route_name)
    t2 = time.perf_counter()
    ride, value, t1 = res.ride, res.value, res.backward_end_s

    x_rows, states, controls, elevation, grade, headwind = _ride_rows(mesh, ride)
    columns = ride_columns(states, controls)
    v = columns["v_mps"][:-1]  # each row's speed
    p_command = np.maximum(columns["p_em_w"], 0.0)
    # the command, as the drive delivers it at each row's speed (an e-bike's cut-off)
    columns["p_em_w"] = motor_model(params).faded_command_w(columns["p_em_w"], v)
    cadence = CADENCE_MODELS[settings.drivetrain]
    plan_table = make_plan_table(
        distance_m=x_rows, elevation_m=elevation, grade=grade, headwind_mps=headwind,
        **columns, cadence_radps=cadence(v, params), params=params)
    dp_stats = DpStats(
        solver="grid dynamic programming (numba)",
        dp_value_s=res.v_start,
        grid=grid.describe(),
        transitions_per_stage=grid.n_states * len(grid.v) * (
            len(grid.p_rider) + len(settings.sustained_offsets_w) + 2),
        solve_time_s=t2 - t0,
        backward_time_s=t1 - t0,
        forward_time_s=t2 - t1,
        kernel_threads=value.solver.threads.most_used,
        memory_estimate_mb=estimate,
        value_function_mb=value.whole_nbytes / 2**20,
        dp_traced_peak_mb=res.traced_peak / 2**20,
        peak_memory_mb=_peak_rss_mb(),
    )
    summary = _dp_summary(mesh, params, settings, res, dp_stats, plan_table, states, road,
                          route_name=route_name, climbing_m=climbing_m)
    plan = add_assist_modes(Plan(table=plan_table, summary=summary), params,
                            command_w=p_command)
    return DPResult(plan=plan, table=res.table, mesh=mesh)


@dataclass
class _Passes:
    """The DP's last pass (backward, then forward) and how the passes went: each pass rides
    on the previous pass's times for the long-ride decline."""

    value: ValueStore
    traced_peak: int  # bytes traced by tracemalloc in the backward pass
    table: DPTable
    v_start: float  # the value function at the initial state, s
    ride: dict[str, Any]  # the forward pass
    uses_time: bool
    passes: int
    mismatch: float  # the CP mismatch between the last two passes' times, W
    backward_end_s: float  # perf_counter at the end of the last backward pass
    coarse_first: bool = False  # the first pass was on coarse stages (_first_reference)


def _coarse_mesh(mesh: MeshInputs, factor: int) -> MeshInputs:
    """A uniform mesh of ``factor`` times fewer stages over the same road: each stage's grade
    and headwind the mean of the fine stages' over it (their integrals interpolated)."""
    n = -(-mesh.n_intervals // factor)
    x = np.linspace(mesh.nodes_m[0], mesh.nodes_m[-1], n + 1)
    h = np.diff(x)

    def mean(per_stage: np.ndarray) -> np.ndarray:
        total = np.concatenate([[0.0], np.cumsum(np.asarray(per_stage, dtype=float)
                                                 * mesh.h_m)])
        return np.diff(np.interp(x, mesh.nodes_m, total)) / h

    return MeshInputs(x, np.interp(x, mesh.nodes_m, mesh.elevation_m), mean(mesh.grade),
                      mean(mesh.headwind_mps))


@dataclass
class _Pass:
    """One backward and forward pass."""

    value: ValueStore
    traced_peak: int
    table: DPTable
    v_start: float
    ride: dict[str, Any]
    backward_end_s: float


def _one_pass(mesh: MeshInputs, grid: StateGrid, settings: DPSettings, params: Params,
              progress: Progress, road: Road | None, route_name: str,
              reference: np.ndarray | None) -> _Pass:
    """The backward pass on ``reference`` (each stage's time, None without a decline), then
    the forward pass on ``road``."""
    tracemalloc.start()
    try:
        value = _backward_store(mesh, grid, settings, params, progress, reference)
        _, traced_peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    t1 = time.perf_counter()
    table = DPTable(
        value_s=value,
        grid=grid,
        nodes_m=np.asarray(mesh.nodes_m, dtype=float),
        grade=np.asarray(mesh.grade, dtype=float),
        headwind_mps=np.asarray(mesh.headwind_mps, dtype=float),
        params=params,
        settings=settings,
        route=route_name,
        elapsed_ref_s=None if reference is None else band_times_s(reference, params),
    )
    init = params.initial
    v_start = float(table.value_at(0, init.v_mps, init.sof, init.soc))
    if not np.isfinite(v_start):
        raise InfeasibleError(explain_no_ride(value, grid, mesh, params,
                                              settings.soc_final_min))
    ride = forward(table, mesh, settings, params, progress, road)
    return _Pass(value, traced_peak, table, v_start, ride, t1)


def _first_reference(mesh: MeshInputs, grid: StateGrid, settings: DPSettings,
                     params: Params, progress: Progress, route_name: str
                     ) -> tuple[np.ndarray, bool]:
    """The first pass's reference for the long-ride decline, each stage's time: the times of
    a pass on stages :data:`FIRST_PASS_COARSENING` times as long and a speed grid that many
    times as coarse (``grid`` is the fine pass's), ridden on those stages, from a steady ride
    at :data:`REFERENCE_SPEED_MPS` (True: that pass was made); the steady ride itself where
    the route has too few stages or the coarse pass finds no ride."""
    steady = mesh.nodes_m[1:] / REFERENCE_SPEED_MPS
    if mesh.n_intervals < FIRST_PASS_MIN_STAGES:
        return steady, False
    coarse = _coarse_mesh(mesh, FIRST_PASS_COARSENING)
    try:
        first_settings = replace(settings, dx_m=coarse.dx_m,
                                 dv_mps=min(FIRST_PASS_COARSENING * settings.dv_mps, 10.0))
        first = _one_pass(coarse, StateGrid.build(first_settings, params), first_settings,
                          params, progress, coarse.road(), route_name,
                          coarse.nodes_m[1:] / REFERENCE_SPEED_MPS)
    except (InfeasibleError, InputError):  # no ride on it, or stages too long to pose
        return steady, False
    return np.interp(mesh.nodes_m[1:], coarse.nodes_m, first.ride["states"][:, 0]), True


def _solve_passes(mesh: MeshInputs, grid: StateGrid, settings: DPSettings, params: Params,
                  progress: Progress, road: Road | None, route_name: str) -> _Passes:
    """Backward and forward passes until the rider's times agree with the reference the
    backward pass assumed (one pass for a rider without a long-ride decline)."""
    uses_time = rider_model(params).uses_elapsed_time
    # A first reference for the long-ride decline: the times of a coarse pass from a steady
    # ride at REFERENCE_SPEED_MPS (_first_reference); then each pass rides on the previous
    # pass's times (docs/model.md). Each stage at its segment's end time: the latest in it
    # (the decline never understated).
    reference = None
    passes = 0
    coarse = False
    if uses_time:
        reference, coarse = _first_reference(mesh, grid, settings, params, progress, route_name)
        passes += int(coarse)
    mismatch = np.inf
    while True:
        passes += 1
        one = _one_pass(mesh, grid, settings, params, progress, road, route_name, reference)
        if reference is None:
            break
        times = one.ride["states"][1:, 0]
        rider = rider_model(params)
        mismatch = float(np.max(np.abs(rider.max_crank_power_w(1.0, 0.0, times)
                                       - rider.max_crank_power_w(1.0, 0.0, reference))))
        if mismatch <= TIME_REFERENCE_TOL_W or passes >= TIME_REFERENCE_MAX_PASSES:
            break
        reference = times
        # the next pass's value function replaces this one's: not both at once (800 MB each
        # on a century at the default grid, kept whole)
        del one
    return _Passes(one.value, one.traced_peak, one.table, one.v_start, one.ride, uses_time,
                   passes, mismatch, one.backward_end_s, coarse)


def _ride_rows(mesh: MeshInputs, ride: dict[str, Any]) -> tuple[np.ndarray, ...]:
    """The plan's rows of the forward ride: (distances, states, controls, elevation, grade,
    headwind); the mesh's nodes, or the road's cells where the ride rode cells."""
    states, controls = ride["states"], ride["controls"]
    x_rows, elevation, grade, headwind = (mesh.nodes_m, mesh.elevation_m, mesh.grade,
                                          mesh.headwind_mps)
    if "cells" in ride:  # the plan's rows are the road's cells, each with its own controls
        cells = ride["cells"]
        x_rows = np.concatenate([[mesh.nodes_m[0]], cells.x_m])
        states = np.vstack([states[:1], np.array(cells.states)])
        controls = np.array(cells.controls)
        grade, headwind = np.array(cells.grade), np.array(cells.headwind_mps)
        # the road's elevation at the cell edges: its grades (rise over run) summed
        rise = np.cumsum(grade * np.diff(x_rows))
        elevation = mesh.elevation_m[0] + np.concatenate([[0.0], rise])
    return x_rows, states, controls, elevation, grade, headwind


def _dp_summary(mesh: MeshInputs, params: Params, settings: DPSettings, res: _Passes,
                dp_stats: DpStats, plan_table: pd.DataFrame, states: np.ndarray,
                road: Road | None, *, route_name: str, climbing_m: float) -> dict[str, Any]:
    """The DP plan's summary: its status, stats, ride figures (of the rows' ``states``),
    settings and parameters."""
    ride = res.ride
    t, _, sof, soc = states.T
    common = CommonFigures(
        "dp",
        # a global search over the grid: optimal for the discretised problem only
        Status.OPTIMAL_ON_GRID.value,
        RideFigures.of(t, sof, soc, distance_m=mesh.nodes_m[-1], climbing_m=climbing_m,
                       route=route_name))
    chosen: dict[str, Any] = {
        "forward_law": settings.forward_law,
        "soc_final_min": settings.soc_final_min,
        "drivetrain_model": settings.drivetrain,
        "settings": settings.to_dict(),
        "ebike": ebike_summary(params),
        "goal": RideGoal(soc_final=settings.soc_final_min).to_dict(),
        "params": params.to_dict(),
    }
    figures: dict[str, Any] = {
        "optimality": Status.OPTIMAL_ON_GRID.label,
        "dx_m": mesh.dx_m,
        "n_intervals": mesh.n_intervals,
        "n_rows": len(states),
        # how many stages the forward pass rode each way (dp/ride.py)
        "forward_stages_by_way": ride["stages_by_way"],
        "limiter_brake_energy_wh": ride["limiter_brake_j"] / 3600.0,
        # inside a segment (a row) the rider brakes at v_max (checks.along_road_check rides
        # it so)
        "in_segment_cap": "limiter",
        "forward_road": ("route" if road is not None else
                         "collocation cells" if mesh.cell_edges_m is not None else "segments"),
        "forward_road_step_m": (float(np.max(np.diff(road.edges_m))) if road is not None
                                else None),
        "rider_work_wh": rider_work_j(plan_table) / 3600.0,
        "battery_used_wh": battery_used_wh(plan_table, params),
    }
    if res.uses_time:
        figures["elapsed_time_reference"] = {
            "method": (f"each stage's rider at the previous pass's time (first pass: a steady "
                       f"{REFERENCE_SPEED_MPS * 3.6:.0f} km/h"
                       + (f", on stages {FIRST_PASS_COARSENING} times as long and a speed "
                          f"grid {FIRST_PASS_COARSENING} times as coarse"
                          if res.coarse_first else "")
                       + f"), CP in {DECLINE_BAND_W} W bands"),
            "passes": res.passes,
            "max_cp_mismatch_w": res.mismatch,
            "converged": bool(res.mismatch <= TIME_REFERENCE_TOL_W),
        }
    return PlanSummary(common, dp_stats, chosen, figures).to_dict()


def solve_route_dp(
    route: Route,
    params: Params,
    settings: DPSettings | None = None,
    *,
    progress: Progress | None = None,
) -> DPResult:
    """The DP's minimum-time plan over ``route`` on the NLP's mesh of ``settings.dx_m``."""
    settings = settings or DPSettings()
    # The NLP's mesh, with its collocation cells: the backward pass decides on the segments'
    # mean grades, the forward pass rides the cells, exactly the road the NLP solves for.
    mesh = mesh_inputs(route, settings.dx_m, params, default_scheme())
    # The forward pass rides the route itself at 10 m, with the speed limit held along each
    # segment: the road and the cap every plan is audited on (checks.along_road_check).
    try:
        return solve_mesh_dp(
            mesh, params, settings, route_name=route.name, climbing_m=route.climbing_m,
            progress=progress, road=Road.from_route(route, params, FORWARD_ROAD_STEP_M),
        )
    except InfeasibleError as exc:  # a certain cause, if there is one, goes first
        short = speed_floor_shortfall(route, params)
        if short is None:
            raise
        raise InfeasibleError(f"{short.describe(params)} [{exc}]") from exc
