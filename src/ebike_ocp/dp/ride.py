"""The DP's forward pass inside a stage: the stage's decision ridden on the true road as a
feedback law, cell by cell, several ways at once.

The backward pass decides on each stage's mean grade: a target speed v1 at the stage's end
and the rider's power, the transition taking the speed linearly in distance from v0 to v1
with the wheel power of the work-energy balance (:mod:`ebike_ocp.dp.transitions`). Held for
the whole stage on the 10 m road, those controls cannot follow the road: where a steeper
stretch needs more power the speed sags, where a flatter one needs less it overshoots v_max
and the limiter brakes the surplus away; at a 500 m stage the held controls even stall on a
13 % ramp. Here a decision is ridden over the stage's road cells in up to three ways, all
integrated together (one batch of RK4 steps per cell):

* ``track``: each cell's target speed is on the straight line from the actual speed to v1
  at the stage's end (capped at v_max), its wheel power the work-energy balance on the
  cell's own grade and wind, the motor's share the rest of the rider's decided power
  (inside the motor's limits: its peak, an e-bike's assist ratio and cut-off), the brake
  what full regeneration cannot take; where a cell needs braking the rider first stops
  pedalling (he never pedals into the brake);
* ``eager``: the same, each cell aiming at v1 itself: the speed reaches v1 as fast as the
  motor's and the rider's limits allow, then holds it (a fast start, a surge out of a climb);
* ``held``: the decision's rider power, motor command and brake held over the stage;
* ``limited`` (a plan a rider can follow: ``limits.rider_step_max_w``): ``track`` with the
  rider's power moving from the row before by at most the allowed step at each cell
  (:func:`ebike_ocp.metrics.followable.allowed_step_w`, the NLP's limit), never coasting, the
  motor taking the rest: whatever the value function's candidates do, one ride of each
  keeps within the limits.

The speed limit holds along every cell, and in the plan's own controls: where a cell's
controls would carry the speed past v_max, the cell is split where the speed reaches it (the
speed is monotone inside a cell: the road and the controls are held, an autonomous ODE in one
dimension) and the rest of the cell holds v_max with the controls of the same transition
model (the rider eases off, the motor regenerates, the brake takes what is left), so the
plan's rows, ridden as they are, stay at the cap (:func:`_split_at_cap`). What a split leaves
shorter than :data:`MIN_ROW_M` is not split off: the limiter (the rider braking at v_max, as
in the simulator) takes the speed back there.

The forward pass keeps the way whose time plus the value function's time to go from the state
it reaches is the smallest (a one-step lookahead on the road actually ridden). Nothing
here restates the model: each step is a call into :mod:`ebike_ocp.dp.transitions`, which
evaluates :mod:`ebike_ocp.model`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ebike_ocp.dp.table import Decision
from ebike_ocp.dp.transitions import (
    battery_split,
    integrate_segment,
    rider_wheel_power_w,
    segment_time_s,
    wheel_power_needed_w,
)
from ebike_ocp.metrics.followable import allowed_step_w
from ebike_ocp.model import mean_assist_factor, motor_model
from ebike_ocp.model.assist import motor_section
from ebike_ocp.model.drivetrain import CadenceFn
from ebike_ocp.params import Params

WAYS = ("track", "eager", "held")
#: The way of a plan a rider can follow (module docstring), ridden besides :data:`WAYS`.
LIMITED = "limited"
#: The shortest row a cap split leaves, m (a shorter remainder is taken by the limiter).
MIN_ROW_M = 0.5


@dataclass
class CellRows:
    """The ride cell by cell: positions (m), the state at each cell's end (t, v, SOF, SOC),
    the controls held over each cell (rider W, motor command W, brake N), grade and wind."""

    x_m: list[float] = field(default_factory=list)
    states: list[np.ndarray] = field(default_factory=list)
    controls: list[tuple[float, ...]] = field(default_factory=list)
    grade: list[float] = field(default_factory=list)
    headwind_mps: list[float] = field(default_factory=list)

    def append(self, x_m: float, state: np.ndarray, control: tuple[float, ...],
               grade: float, headwind_mps: float) -> None:
        self.x_m.append(x_m)
        self.states.append(state)
        self.controls.append(control)
        self.grade.append(grade)
        self.headwind_mps.append(headwind_mps)

    def extend(self, other: CellRows) -> None:
        for name in ("x_m", "states", "controls", "grade", "headwind_mps"):
            getattr(self, name).extend(getattr(other, name))


@dataclass
class StageRides:
    """Every way a stage was ridden (batch axis B): the end states (4, B), the limiter's
    energy (B, J), what each way is (``ways``, ``decision`` index) and the cells' rows."""

    y_end: np.ndarray
    limiter_j: np.ndarray
    ways: list[str]
    decision: list[int]
    x_m: np.ndarray
    states: np.ndarray  # (n_cells, 4, B)
    controls: np.ndarray  # (n_cells, 3, B)
    grade: np.ndarray
    headwind_mps: np.ndarray
    x0_m: float = 0.0
    # cells split at the cap (:func:`_split_at_cap`): where (m, NaN: not split), the state
    # there (n_cells, 4, B) and the controls that hold v_max after it (n_cells, 3, B)
    split_x_m: np.ndarray | None = None
    split_states: np.ndarray | None = None
    split_controls: np.ndarray | None = None

    def rows(self, b: int) -> CellRows:
        """The cells of way ``b`` as plan rows, a cell split at the cap as two (a held way:
        one row, the stage, with its mean grade and wind, unless a battery limit or the cap
        changed its controls inside)."""
        split = (np.zeros(len(self.x_m), dtype=bool) if self.split_x_m is None
                 else np.isfinite(self.split_x_m[:, b]))
        same = bool(np.all(self.controls[:, :, b] == self.controls[:1, :, b]))
        if self.ways[b] == "held" and same and not split.any():
            widths = np.diff(np.concatenate([[self.x0_m], self.x_m]))
            return CellRows([float(self.x_m[-1])], [self.y_end[:, b]],
                            [tuple(float(c) for c in self.controls[0, :, b])],
                            [float(self.grade @ widths / widths.sum())],
                            [float(self.headwind_mps @ widths / widths.sum())])
        out = CellRows()
        for k in range(len(self.x_m)):
            g, w = float(self.grade[k]), float(self.headwind_mps[k])
            if split[k]:
                assert self.split_x_m is not None and self.split_states is not None
                assert self.split_controls is not None
                out.append(float(self.split_x_m[k, b]), self.split_states[k, :, b],
                           tuple(map(float, self.controls[k, :, b])), g, w)
                out.append(float(self.x_m[k]), self.states[k, :, b],
                           tuple(map(float, self.split_controls[k, :, b])), g, w)
            else:
                out.append(float(self.x_m[k]), self.states[k, :, b],
                           tuple(map(float, self.controls[k, :, b])), g, w)
        return out


def held_controls(dec: Decision, v0: float, p: Params) -> tuple[float, float, float]:
    """The decision's controls held over its stage: rider power, motor command (its mean
    assist as a command the cut-off fades along the stage, inside the command's limit) and
    brake force, N."""
    if dec.coast:
        return 0.0, 0.0, dec.brake_n
    e_hi = float(motor_model(p).motoring_limit_w(0.0, dec.p_rider_w))
    command = dec.p_em_w
    if command > 0.0:
        c_mean = float(mean_assist_factor(v0, dec.v_target_mps, motor_section(p)))
        command = min(command / c_mean, e_hi) if c_mean > 0.0 else 0.0
    return dec.p_rider_w, command, dec.brake_n


def _cell_controls(y: np.ndarray, v1: np.ndarray, p_rider: np.ndarray, coast: np.ndarray,
                   h_m: float | np.ndarray, remaining_m: np.ndarray, grade: float, wind: float,
                   p: Params, p_rider_floor: float | np.ndarray = 0.0
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rider power, motor command and brake force (B each) for one road cell from the states
    ``y`` (4, B) at its start, aiming at ``v1`` ``remaining_m`` ahead (see the module).
    ``p_rider_floor``: the least the rider eases off to where the cell brakes, W (the
    ``limited`` way's step from the row before; else 0)."""
    v0 = y[1]
    v_t = np.clip(v0 + (v1 - v0) * h_m / remaining_m, p.limits.v_min_mps, p.limits.v_max_mps)
    dt = segment_time_s(v0, v_t, h_m)
    p_wheel = wheel_power_needed_w(v0, v_t, dt, grade, wind, h_m, p)
    factor = mean_assist_factor(v0, v_t, motor_section(p))
    # a full battery takes no more charge: the surplus is braked (battery_split)
    p_em, brake_w, _ = battery_split(p_wheel, p_rider, y[3], dt, p, assist_factor=factor)
    braking = brake_w > 0.0
    if np.any(braking):  # never pedal into the brake: the rider eases off first
        eased = np.maximum(p_rider_floor, p_rider - brake_w / float(rider_wheel_power_w(1.0, p)))
        p_rider = np.where(braking, np.minimum(p_rider, eased), p_rider)
        p_em, brake_w, _ = battery_split(p_wheel, p_rider, y[3], dt, p, assist_factor=factor)
    top = np.asarray(motor_model(p).motoring_limit_w(0.0, p_rider), dtype=float) * factor
    p_em = np.minimum(p_em, top)
    with np.errstate(divide="ignore", invalid="ignore"):
        command = np.where((p_em > 0.0) & (factor > 0.0), p_em / factor, np.minimum(p_em, 0.0))
    brake_n = brake_w * dt / h_m
    # 'coast and brake': rider and motor off, the brake takes what the cell must lose
    return (np.where(coast, 0.0, p_rider), np.where(coast, 0.0, command),
            np.where(coast, np.maximum(-p_wheel, 0.0) * dt / h_m, brake_n))


def _within_battery(y: np.ndarray, y1: np.ndarray, cmd: np.ndarray, brake: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the battery runs empty inside the cell (from ``y`` to ``y1``), less assist; where
    it runs full, less regeneration, and the brake takes the rest: (where either happens,
    the motor command, the brake force)."""
    empty = (y1[3] < 0.0) & (cmd > 0.0)
    full = (y1[3] > 1.0) & (cmd < 0.0)
    if not np.any(empty | full):
        return empty | full, cmd, brake
    with np.errstate(divide="ignore", invalid="ignore"):
        drop = y[3] - y1[3]
        scale_e = np.where(drop > 0, np.maximum(0.0, y[3] - 1e-7) / drop, 0.0)
        rise = y1[3] - y[3]
        scale_f = np.where(rise > 0, np.maximum(0.0, 1.0 - 1e-7 - y[3]) / rise, 0.0)
    new = np.where(empty, cmd * scale_e, np.where(full, cmd * scale_f, cmd))
    brake = brake + np.where(full, (new - cmd) / np.maximum(0.5 * (y[1] + y1[1]), 1e-3), 0.0)
    return empty | full, new, brake


def ride_stage(y0: np.ndarray, decisions: list[Decision], ways: tuple[str, ...],
               edges_m: np.ndarray, grade: np.ndarray, wind: np.ndarray, substeps: int,
               cadence: CadenceFn, p: Params,
               step_from: tuple[float, float] | None = None) -> StageRides:
    """Ride one stage over its road cells (``edges_m``, ``grade`` and ``wind`` per cell)
    from ``y0`` under each decision each of the ``ways`` (:data:`WAYS`, and :data:`LIMITED`
    with ``step_from``: the rider power (W) and grade of the row before), all at once."""
    combos = [(d, w) for d in range(len(decisions)) for w in ways]
    n_b = len(combos)
    dec = [decisions[d] for d, _ in combos]
    is_held = np.array([w == "held" for _, w in combos])
    eager = np.array([w == "eager" for _, w in combos])
    stepped = np.array([w == LIMITED for _, w in combos]) & (step_from is not None)
    v1 = np.array([d.v_target_mps for d in dec])
    coast = np.array([d.coast for d in dec]) & ~stepped
    p_rider0 = np.array([d.p_rider_w for d in dec])
    held = np.array([held_controls(d, float(y0[1]), p) for d in dec]).T  # (3, B)
    y = np.repeat(np.asarray(y0, dtype=float)[:, None], n_b, axis=1)
    x_end = float(edges_m[-1])
    v_top = p.limits.v_max_mps
    n_cells = len(edges_m) - 1
    states = np.empty((n_cells, 4, n_b))
    controls = np.empty((n_cells, 3, n_b))
    limiter_j = np.zeros(n_b)
    splits = _Splits(n_cells, n_b)
    prev = (np.full(n_b, step_from[0]), float(step_from[1])) if step_from else None
    for k in range(n_cells):
        h = float(edges_m[k + 1] - edges_m[k])
        remaining = np.where(eager, h, x_end - float(edges_m[k]))
        p_in, floor = _stepped_power(prev, stepped, p_rider0, y[1], float(grade[k]), p)
        pr, cmd, brake = _cell_controls(y, v1, p_in, coast, h, remaining,
                                        float(grade[k]), float(wind[k]), p, floor)
        pr = np.where(is_held, held[0], pr)
        cmd = np.where(is_held, held[1], cmd)
        brake = np.where(is_held, held[2], brake)
        steps = np.full(substeps, h / substeps)
        g = np.full(substeps, grade[k])
        w = np.full(substeps, wind[k])
        y1, work = integrate_segment(y, pr, cmd, brake, g, w, steps, cadence, p,
                                     v_cap_mps=v_top)
        limited, cmd_b, brake_b = _within_battery(y, y1, cmd, brake)
        if np.any(limited):
            cmd, brake = cmd_b, brake_b
            y1, work = integrate_segment(y, pr, cmd, brake, g, w, steps, cadence, p,
                                         v_cap_mps=v_top)
            # a held way's corrected controls hold for the rest of its stage
            held = np.where(is_held & limited, np.stack([pr, cmd, brake]), held)
        ctrl = np.stack([pr, cmd, brake])
        if np.any(work > 0.0):  # the limiter braked in the cell: split it where the cap binds
            # the limited way's rider eases off at the cap by at most a step from this row
            ease = np.where(stepped, np.maximum(pr - allowed_step_w(p, v_top, 0.0), 0.0), 0.0)
            cut = _split_at_cap(y, ctrl, coast, work > 0.0, h, substeps, float(grade[k]),
                                float(wind[k]), cadence, p, ease)
            if cut is not None:
                a, y_a, ctrl_b, y_b, work_b = cut
                whole = cut[0] == 0.0  # the cell holds v_max from its start: one row
                at = np.isfinite(a)
                y1 = np.where(at, y_b, y1)
                work = np.where(at, work_b, work)
                ctrl = np.where(whole, ctrl_b, ctrl)
                splits.store(k, at & ~whole, float(edges_m[k]) + a, y_a, ctrl_b)
        limiter_j += work
        states[k] = y1
        controls[k] = ctrl
        if prev is not None:
            prev = (splits.last_rider_w(k, ctrl[0]), float(grade[k]))
        y = y1
    return StageRides(y_end=y, limiter_j=limiter_j, ways=[w for _, w in combos],
                      decision=[d for d, _ in combos], x_m=np.asarray(edges_m[1:], dtype=float),
                      states=states, controls=controls, grade=np.asarray(grade, dtype=float),
                      headwind_mps=np.asarray(wind, dtype=float), x0_m=float(edges_m[0]),
                      split_x_m=splits.x_m, split_states=splits.states,
                      split_controls=splits.controls)


def _stepped_power(prev: tuple[np.ndarray, float] | None, stepped: np.ndarray,
                   p_rider0: np.ndarray, v_mps: np.ndarray, grade: float, p: Params
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The rider power each way asks of a cell and the least it eases off to where the cell
    brakes (W, B each): the limited way's (``stepped``) within the allowed step of ``prev``
    (the row before's rider power, W, and grade) at the cell's starting speeds ``v_mps``; the
    other ways' the decision's power ``p_rider0`` and 0."""
    if prev is None:
        return p_rider0, np.zeros_like(p_rider0)
    allow = allowed_step_w(p, v_mps, grade - prev[1])
    lo = np.maximum(prev[0] - allow, 0.0)
    return (np.where(stepped, np.clip(p_rider0, lo, prev[0] + allow), p_rider0),
            np.where(stepped, lo, 0.0))


class _Splits:
    """The cells of a stage split at the cap, made on the first split: where (m, NaN: not
    split), the state there (n_cells, 4, B) and the controls that hold v_max after it."""

    def __init__(self, n_cells: int, n_b: int) -> None:
        self.shape = (n_cells, n_b)
        self.x_m: np.ndarray | None = None
        self.states: np.ndarray | None = None
        self.controls: np.ndarray | None = None

    def store(self, k: int, part: np.ndarray, x_m: np.ndarray, y_a: np.ndarray,
              ctrl_b: np.ndarray) -> None:
        """Cell ``k``'s splits, for the ways ``part`` whose cell splits inside."""
        if not part.any():
            return
        n_cells, n_b = self.shape
        if self.x_m is None or self.states is None or self.controls is None:
            self.x_m = np.full((n_cells, n_b), np.nan)
            self.states = np.zeros((n_cells, 4, n_b))
            self.controls = np.zeros((n_cells, 3, n_b))
        self.x_m[k] = np.where(part, x_m, np.nan)
        self.states[k] = y_a
        self.controls[k] = ctrl_b

    def last_rider_w(self, k: int, rider_w: np.ndarray) -> np.ndarray:
        """The rider power of cell ``k``'s last row, W: after a split, the holding controls'."""
        if self.x_m is None or self.controls is None:
            return rider_w
        return np.where(np.isfinite(self.x_m[k]), self.controls[k][0], rider_w)


def _split_at_cap(y: np.ndarray, ctrl: np.ndarray, coast: np.ndarray, capped: np.ndarray,
                  h_m: float, substeps: int, grade: float, wind: float, cadence: CadenceFn,
                  p: Params, p_rider_floor: float | np.ndarray = 0.0
                  ) -> tuple[np.ndarray, ...] | None:
    """One road cell (length ``h_m``, from the states ``y`` (4, B) under the controls
    ``ctrl`` (3, B)) split where its ride reaches v_max, for the ways ``capped`` whose ride
    the limiter braked: first the cell's controls up to that point, then the transition
    model's controls that hold v_max over the rest (:func:`_cell_controls` aiming at v_max).

    Returns (a, y_a, ctrl_b, y_b, work_b): the split's distance into the cell (m; NaN where
    not split, 0 where the whole cell holds v_max), the state there, the holding controls,
    the state at the cell's end and the limiter's remaining energy (J); None if no way is
    split (the cap is reached within :data:`MIN_ROW_M` of the cell's end).
    ``p_rider_floor``: the least the holding controls' rider eases off to, W."""
    v_top = p.limits.v_max_mps
    n_b = y.shape[1]
    h_s = h_m / substeps
    pr, cmd, brake = ctrl
    # where the ride without the limiter first passes v_max: in the cell the road and the
    # controls are held, so the speed is monotone and one crossing is all there is
    a = np.full(n_b, np.nan)
    ya = y.copy()
    for s in range(substeps):
        yb = integrate_segment(ya, pr, cmd, brake, [grade], [wind], [h_s], cadence, p)
        cross = capped & np.isnan(a) & (yb[1] > v_top)
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = np.clip((v_top - ya[1]) / (yb[1] - ya[1]), 0.0, 1.0)
        a = np.where(cross, (s + np.where(np.isfinite(frac), frac, 0.0)) * h_s, a)
        if not np.any(capped & np.isnan(a)):
            break
        ya = yb
    a = np.where(a < MIN_ROW_M, 0.0, a)  # a sliver first: the whole cell holds v_max
    a = np.where(h_m - a < MIN_ROW_M, np.nan, a)  # a sliver last: the limiter takes it
    at = np.isfinite(a)
    if not at.any():
        return None
    a0 = np.where(at, a, 0.0)
    steps_a = np.repeat((a0 / substeps)[None, :], substeps, axis=0)
    g = np.full(substeps, grade)
    w = np.full(substeps, wind)
    y_a, work_a = integrate_segment(y, pr, cmd, brake, g, w, steps_a, cadence, p,
                                    v_cap_mps=v_top)
    rest = h_m - a0
    v_hold = np.full(n_b, v_top)
    ctrl_b = np.stack(_cell_controls(y_a, v_hold, pr, coast, rest, rest, grade, wind, p,
                                     p_rider_floor))
    ctrl_b = np.where(at, ctrl_b, ctrl)
    steps_b = np.repeat((rest / substeps)[None, :], substeps, axis=0)
    y_b, work_b = integrate_segment(y_a, ctrl_b[0], ctrl_b[1], ctrl_b[2], g, w, steps_b,
                                    cadence, p, v_cap_mps=v_top)
    return a, y_a, ctrl_b, y_b, work_a + work_b
