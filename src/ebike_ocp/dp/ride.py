"""The DP's forward pass inside a stage: the stage's decision ridden on the true road as a
feedback law, cell by cell.

The backward pass decides on each stage's mean grade: a target speed v1 at the stage's end
and the rider's power, the transition taking the speed linearly in distance from v0 to v1
with the wheel power of the work-energy balance (:mod:`ebike_ocp.dp.transitions`). Held for
the whole stage on the 10 m road, those controls cannot follow the road: where a steeper
stretch needs more power the speed sags, where a flatter one needs less it overshoots v_max
and the limiter brakes the surplus away; at a 500 m stage the held controls even stall on a
13 % ramp. Here the same transition model is applied to each road cell of the stage in turn,
from the actual state: the cell's target speed is on the straight line from the actual speed
to v1 at the stage's end (capped at v_max), its wheel power the work-energy balance on the
cell's own grade and wind, the motor's share the rest of the rider's decided power (inside
the motor's limits: its peak, an e-bike's assist ratio and cut-off), the brake what full
regeneration cannot take; where a cell needs braking the rider first stops pedalling (he
never pedals into the brake). The model is then integrated over the cell (RK4,
:func:`~ebike_ocp.dp.transitions.integrate_segment`) with the speed limit held along it, and
the next cell starts from the state reached. Nothing here restates the model: each step is a
call into :mod:`ebike_ocp.dp.transitions`, which evaluates :mod:`ebike_ocp.model`.

Measured on the bundled climb (docs/model.md): ridden with held controls the DP is 2.5 %
slower than the NLP, ridden this way 1.9 %, both on the same 10 m road with the same cap.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ebike_ocp.dp.table import Decision
from ebike_ocp.dp.transitions import (
    CadenceFn,
    integrate_segment,
    motor_split,
    rider_wheel_power_w,
    segment_time_s,
    wheel_power_needed_w,
)
from ebike_ocp.model import mean_assist_factor, motor_model
from ebike_ocp.params import Params


@dataclass
class CellRows:
    """The ride cell by cell: positions (m), the state at each cell's end (t, v, SOF, SOC),
    the controls held over each cell (rider W, motor command W, brake N), grade and wind."""

    x_m: list[float] = field(default_factory=list)
    states: list[np.ndarray] = field(default_factory=list)
    controls: list[tuple[float, float, float]] = field(default_factory=list)
    grade: list[float] = field(default_factory=list)
    headwind_mps: list[float] = field(default_factory=list)

    def append(self, x_m: float, state: np.ndarray, control: tuple[float, float, float],
               grade: float, headwind_mps: float) -> None:
        self.x_m.append(x_m)
        self.states.append(state)
        self.controls.append(control)
        self.grade.append(grade)
        self.headwind_mps.append(headwind_mps)

    def extend(self, other: CellRows) -> None:
        for name in ("x_m", "states", "controls", "grade", "headwind_mps"):
            getattr(self, name).extend(getattr(other, name))


def _cell_controls(y: np.ndarray, dec: Decision, h_m: float, remaining_m: float, grade: float,
                   wind: float, p: Params) -> tuple[float, float, float]:
    """Rider power, motor command and brake force for one road cell (see the module's
    docstring), from the state ``y`` at the cell's start."""
    v0 = float(y[1])
    v_top = p.limits.v_max_mps
    v_t = min(v0 + (dec.v_target_mps - v0) * h_m / remaining_m, v_top)
    v_t = max(v_t, p.limits.v_min_mps)
    dt = float(segment_time_s(v0, v_t, h_m))
    p_wheel = float(wheel_power_needed_w(v0, v_t, dt, grade, wind, h_m, p))
    if dec.coast:  # rider and motor off: the brake takes what the cell must lose
        return 0.0, 0.0, max(-p_wheel, 0.0) * dt / h_m
    factor = float(mean_assist_factor(v0, v_t, p.motor))
    p_rider = dec.p_rider_w
    p_em, brake_w, _ = (float(a) for a in motor_split(p_wheel, p_rider, p,
                                                       assist_factor=factor))
    if brake_w > 0.0 and p_rider > 0.0:  # never pedal into the brake
        p_rider = max(0.0, p_rider - brake_w / float(rider_wheel_power_w(1.0, p)))
        p_em, brake_w, _ = (float(a) for a in motor_split(p_wheel, p_rider, p,
                                                           assist_factor=factor))
    top = float(motor_model(p).motoring_limit_w(0.0, p_rider)) * factor
    p_em = min(p_em, top)
    # the command the drive fades by the cut-off along the cell (as the backward pass's mean)
    command = p_em / factor if p_em > 0.0 and factor > 0.0 else min(p_em, 0.0)
    return p_rider, command, brake_w * dt / h_m


def ride_stage(y0: np.ndarray, dec: Decision, edges_m: np.ndarray, grade: np.ndarray,
               wind: np.ndarray, substeps: int, cadence: CadenceFn, p: Params,
               rows: CellRows) -> tuple[np.ndarray, float]:
    """Ride one stage over its road cells (``edges_m``, with ``grade`` and ``wind`` per
    cell) from ``y0`` under the decision ``dec``; appends each cell to ``rows``. Returns the
    state at the stage's end and the energy the speed limiter braked away, J."""
    y = np.asarray(y0, dtype=float).copy()
    x_end = float(edges_m[-1])
    v_top = p.limits.v_max_mps
    limiter_j = 0.0
    for k in range(len(edges_m) - 1):
        h = float(edges_m[k + 1] - edges_m[k])
        p_rider, command, brake = _cell_controls(y, dec, h, x_end - float(edges_m[k]),
                                                 float(grade[k]), float(wind[k]), p)
        steps = np.full(substeps, h / substeps)
        g = np.full(substeps, grade[k])
        w = np.full(substeps, wind[k])

        def run(cmd: float, brk: float, y=y, p_rider=p_rider, g=g, w=w, steps=steps
                ) -> tuple[np.ndarray, float]:
            out, work = integrate_segment(y, p_rider, np.array([cmd]), np.array([brk]), g, w,
                                          steps, cadence, p, v_cap_mps=v_top)
            return out[:, 0], float(work[0])

        y1, work = run(command, brake)
        if y1[3] < 0.0 and command > 0.0:  # the battery runs empty inside the cell
            drop = y[3] - y1[3]
            command *= max(0.0, y[3] - 1e-7) / drop if drop > 0 else 0.0
            y1, work = run(command, brake)
        elif y1[3] > 1.0 and command < 0.0:  # full: regenerate less, brake the rest
            rise = y1[3] - y[3]
            new = command * (max(0.0, 1.0 - 1e-7 - y[3]) / rise if rise > 0 else 0.0)
            brake += (new - command) / max(0.5 * (y[1] + y1[1]), 1e-3)
            command = new
            y1, work = run(command, brake)
        limiter_j += work
        rows.append(float(edges_m[k + 1]), y1, (p_rider, command, brake), float(grade[k]),
                    float(wind[k]))
        y = y1
    return y, limiter_j
