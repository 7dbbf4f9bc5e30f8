"""One integrator step of the model in distance, for every method that re-integrates a ride
under held controls (the checks' fine re-integration, the DP's forward pass).

The rates are the model's (``dynamics.time_rates``), written once and evaluated either on numpy
arrays or, on the smooth drivetrain, as a CasADi function of the same expressions built once
per parameter set (:func:`_compiled_step`): the DP's forward pass takes tens of thousands of
steps of a few rides each, where numpy's per-call overhead is most of the time (a step of 9
rides 126 us on numpy arrays, 64 us compiled, the same values to the bit).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ebike_ocp.model.backend import fmax, is_symbolic
from ebike_ocp.model.drivetrain import CadenceFn, smooth_cadence_radps
from ebike_ocp.model.dynamics import dt_dx_s_per_m, per_metre, time_rates
from ebike_ocp.model.motor import motor_model
from ebike_ocp.model.rider import RiderModel
from ebike_ocp.params import Params

V_FLOOR_MPS = 1e-3  # the spatial form needs v > 0; a plan never gets near this


def distance_rates(
    y: Any, p_rider_w: Any, p_em_w: Any, brake_n: Any, grade: Any, headwind_mps: Any,
    cadence: CadenceFn, p: Params, rider: RiderModel, fade_assist: bool = False,
    exact_kink: bool = False,
) -> Any:
    """d/dx of y = (t, v, SOF, SOC) under held controls (numpy, y (4,) or (4, batch); or
    CasADi, y 4 x 1). ``fade_assist``: ``p_em_w`` is the motor's command, its assist faded by
    the drive's cut-off at each speed (``MotorModel.faded_command_w``; the DP's forward pass).
    ``exact_kink``: a rider model with a kink in its fatigue rate gets it exactly on symbols
    too, max(P - P_c, 0) as its lifted excess (what numpy evaluates; a symbolic caller
    otherwise gets the smooth max the NLP avoids by its lift)."""
    v = fmax(y[1], V_FLOOR_MPS)
    if fade_assist:
        p_em_w = motor_model(p).faded_command_w(p_em_w, v)
    # y[0] is the time since the start: a rider with a long-ride decline reads it
    excess = (fmax(rider.excess_power_w(p_rider_w, y[0]), 0.0)
              if exact_kink and rider.lifts_excess_power else None)
    r = time_rates(v, y[2], y[3], p_rider_w, p_em_w, brake_n, cadence(v, p), grade,
                   headwind_mps, p, rider=rider, elapsed_s=y[0], excess_w=excess)
    if is_symbolic(v):
        return ca.vertcat(dt_dx_s_per_m(v), *per_metre(r, v))
    return np.stack([dt_dx_s_per_m(v) * np.ones_like(v), *per_metre(r, v)])


def _rk4(f: Any, y: Any, h_m: Any) -> Any:
    """The classical RK4 combination of ``f`` over ``h_m`` from ``y`` (numpy or CasADi)."""
    k1 = f(y)
    k2 = f(y + 0.5 * h_m * k1)
    k3 = f(y + 0.5 * h_m * k2)
    k4 = f(y + h_m * k3)
    return y + h_m / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _compiled_step(p: Params, rider: RiderModel, fade_assist: bool) -> ca.Function:
    """One RK4 step of :func:`distance_rates` on the smooth drivetrain, as a CasADi function
    ``[y; p_rider_w; p_em_w; brake_n; grade; headwind_mps; h_m] -> y`` of one ride (a
    10 x 1 input)."""
    y = ca.SX.sym("y", 4)
    pr, pe, fb, g, w, h = (ca.SX.sym(n) for n in ("p_rider_w", "p_em_w", "brake_n", "grade",
                                                  "headwind_mps", "h_m"))

    def f(yy: Any) -> Any:
        return distance_rates(yy, pr, pe, fb, g, w, smooth_cadence_radps, p, rider,
                              fade_assist, exact_kink=True)

    # one input of ten rows (the state, the controls, the road, the step): one conversion a call
    z = ca.vertcat(y, pr, pe, fb, g, w, h)
    return ca.Function("rk4_distance_step", [z], [_rk4(f, y, h)])


# The compiled steps by (parameters, rider model and its parameter section, fade), keyed by
# identity: hashing a parameter set at every step would cost what compiling saves (a
# RiderModel is made anew by most callers; its section is the parameters' own object). The
# entries hold their keys' objects, so an id is not reused while its entry stands. Each entry
# keeps its step mapped over the batch sizes asked for: building the step is about 9 ms, a
# map of it 0.1 ms (a ride of the intervals, :func:`ebike_ocp.ocp.refine.ride_intervals`,
# asks for one batch size per substep count).
_StepEntry = tuple[Params, Any, ca.Function, dict[int, ca.Function]]  # its keys, step, maps
_STEPS: dict[tuple[int, type, int, bool], _StepEntry] = {}
MAX_COMPILED_STEPS = 64
MAX_BATCH_SIZES = 512


def _mapped_step(p: Params, rider: RiderModel, fade_assist: bool, batch: int) -> ca.Function:
    """:func:`_compiled_step` over ``batch`` rides at once: the step built once per key, its
    map once per batch size."""
    key = (id(p), type(rider), id(rider.rider), fade_assist)
    hit = _STEPS.get(key)
    if hit is None or hit[0] is not p or hit[1] is not rider.rider:
        if len(_STEPS) >= MAX_COMPILED_STEPS:
            _STEPS.clear()
        hit = (p, rider.rider, _compiled_step(p, rider, fade_assist), {})
        _STEPS[key] = hit
    maps = hit[3]
    fn = maps.get(batch)
    if fn is None:
        if len(maps) >= MAX_BATCH_SIZES:
            maps.clear()
        fn = maps[batch] = hit[2].map(batch)
    return fn


def rk4_distance_step(
    y: np.ndarray, h_m: Any, p_rider_w: Any, p_em_w: Any, brake_n: Any, grade: Any,
    headwind_mps: Any, cadence: CadenceFn, p: Params, rider: RiderModel,
    fade_assist: bool = False,
) -> np.ndarray:
    """One classical RK4 step of ``h_m`` metres (a number, or one per ride of a batch) of
    (t, v, SOF, SOC), controls and road held (``fade_assist``: see :func:`distance_rates`);
    on the smooth drivetrain a batch (y (4, batch)) takes the compiled step."""
    y = np.asarray(y)
    if cadence is smooth_cadence_radps and y.ndim == 2:
        n = y.shape[1]
        z = np.empty((10, n))
        z[:4] = y
        for row, x in enumerate((p_rider_w, p_em_w, brake_n, grade, headwind_mps, h_m), 4):
            z[row] = x
        out = _mapped_step(p, rider, fade_assist, n)(z)
        return np.asarray(out, dtype=float).reshape(4, n)

    def f(yy: np.ndarray) -> np.ndarray:
        return distance_rates(yy, p_rider_w, p_em_w, brake_n, grade, headwind_mps, cadence, p,
                              rider, fade_assist)

    return _rk4(f, y, h_m)


#: :func:`halving_rk4_distance_step` takes an RK4 step again in halves where it changes a
#: ride's speed by more than this fraction (or leaves it not finite), at most
#: :data:`MAX_STEP_HALVINGS` times. In distance dv/dx = a / v, whose stiffness grows as
#: P / (m v^3) at low speed: explicit RK4 is unstable there for steps over about 2 m v^3 / P
#: (2.6 m for the trained amateur at 300 W, 1.6 m/s on a 19 % ramp, his steady speed there).
#: A 10 m cell of mt-tam-climb's ramp at km 1.74 ridden in one step ended at 14 m/s (the DP's
#: forward pass: the cap's limiter took the blow-up for a braked overspeed).
MAX_STEP_SPEED_CHANGE = 0.25
MAX_STEP_HALVINGS = 6

#: :func:`stable_step_m`'s shortest step, m (a ride at a standstill is flagged, not stepped).
MIN_STABLE_STEP_M = 0.05


def stable_step_m(v_mps: Any, p_wheel_w: Any, p: Params) -> np.ndarray:
    """The longest RK4 step in distance, m, that rides the power term of dv/dx = P / (m v^2)
    - F / (m v) well inside RK4's stability: its rate's derivative is -2 P / (m v^3), and
    steps of at most m v^3 / |P| keep h times it within 2 (RK4 is unstable past 2.79; the
    resistances only add stiffness at speed, where the steps are short anyway). ``v_mps``:
    the slowest speed of the ride, ``p_wheel_w``: the power held at the wheel (rider plus
    motor); at least :data:`MIN_STABLE_STEP_M`. The trained amateur at 300 W and 1.5 m/s on
    a 19 % ramp: 1.2 m; a 4 m step there ends 0.09 m/s off, a 5 m one diverges."""
    v = np.maximum(np.asarray(v_mps, dtype=float), V_FLOOR_MPS)
    power = np.maximum(np.abs(np.asarray(p_wheel_w, dtype=float)), 1e-9)
    return np.maximum(p.total_mass_kg * v**3 / power, MIN_STABLE_STEP_M)


def interval_steps_m(v_nodes_mps: Any, p_wheel_w: Any, step_m: float, p: Params) -> np.ndarray:
    """Each interval's longest RK4 step, m, between nodes whose speeds are ``v_nodes_mps``
    (N + 1) under the wheel power held over it (``p_wheel_w``, N): ``step_m``, or at walking
    pace :func:`stable_step_m` at the interval's slower end (the audit's and the
    re-integration's rides of a plan)."""
    v = np.asarray(v_nodes_mps, dtype=float)
    return np.minimum(step_m, stable_step_m(np.minimum(v[:-1], v[1:]), p_wheel_w, p))


def halving_rk4_distance_step(
    y: np.ndarray, h_m: Any, p_rider_w: Any, p_em_w: Any, brake_n: Any, grade: Any,
    headwind_mps: Any, cadence: CadenceFn, p: Params, rider: RiderModel,
    fade_assist: bool = False, depth: int = 0,
) -> Any:
    """:func:`rk4_distance_step` of a batch ``y`` (4, batch), taken again in two halves
    where a ride's speed changes by more than :data:`MAX_STEP_SPEED_CHANGE` of itself
    (every ride of the batch then: the same steps for all)."""
    y1 = rk4_distance_step(y, h_m, p_rider_w, p_em_w, brake_n, grade, headwind_mps, cadence,
                           p, rider, fade_assist)
    with np.errstate(invalid="ignore"):
        jump = ~np.isfinite(y1[1]) | (np.abs(y1[1] - y[1]) > MAX_STEP_SPEED_CHANGE * y[1])
    if depth >= MAX_STEP_HALVINGS or not np.any(jump):
        return y1
    half = 0.5 * h_m
    args = (p_rider_w, p_em_w, brake_n, grade, headwind_mps, cadence, p, rider, fade_assist)
    mid = halving_rk4_distance_step(y, half, *args, depth=depth + 1)
    return halving_rk4_distance_step(mid, half, *args, depth=depth + 1)
