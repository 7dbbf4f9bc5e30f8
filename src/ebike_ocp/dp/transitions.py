"""One segment of the DP: from (v0, SOF0, SOC0) at a node to the speed v1 at the next node.

Everything here evaluates the shared model (:mod:`ebike_ocp.model`) on numpy arrays; nothing
restates its equations. The DP's decision on a segment of length dx is the next speed v1 (a
point of the speed grid) and the rider's crank power P_rider, held over the segment. What
follows from them:

* travel time: the speed is taken linear in distance over the segment, so
  dt = dx ln(v1 / v0) / (v1 - v0) (dx / v for v1 = v0);
* the power needed at the wheel: the work-energy balance over the segment,
  P_wheel dt = m (v1^2 - v0^2) / 2 + dx * mean resistance (Simpson's rule on
  :func:`~ebike_ocp.model.resistance_force_n`);
* the motor's power from the power balance P_wheel = (rider's power at the wheel) + P_EM
  (:func:`~ebike_ocp.model.drive_force_n` at unit speed gives the former), inside its limits;
  when even full regeneration is too little, the brake takes the rest;
* SOF integrated exactly over dt under the constant rider power at the segment's middle
  cadence (:meth:`~ebike_ocp.model.RiderModel.sof_after`: the rider model's exact step, an
  exponential for a model affine in SOF); SOC from the motor model's dSOC/dt (which does not
  depend on SOC) times dt;
* the rider's force limit (Eq. 8) checked at both ends of the segment, at each end's cadence.

The forward pass applies the chosen P_rider and re-integrates the model in distance (RK4),
adjusting the motor power (or brake) so that the segment ends at the chosen v1.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ebike_ocp.model import (
    battery_power_for_soc_rate_w,
    drive_force_n,
    kinetic_energy_change_j,
    mean_assist_factor,
    motor_model,
    resistance_force_n,
    rider_model,
    wheel_power_for_battery_w,
)
from ebike_ocp.model.assist import motor_section
from ebike_ocp.model.drivetrain import CadenceFn
from ebike_ocp.model.integrate import halving_rk4_distance_step
from ebike_ocp.params import Params


def segment_time_s(v0: Any, v1: Any, dx_m: Any) -> np.ndarray:
    """Travel time over ``dx_m`` with speed linear in distance from v0 to v1, s."""
    v0 = np.asarray(v0, dtype=float)
    r = np.asarray(v1, dtype=float) / v0 - 1.0
    small = np.abs(r) < 1e-4
    safe = np.where(small, 1.0, r)
    factor = np.where(small, 1.0 - r / 2.0 + r * r / 3.0, np.log1p(safe) / safe)
    return dx_m / v0 * factor


def wheel_power_needed_w(
    v0: Any, v1: Any, dt_s: Any, grade: Any, headwind: Any, dx_m: Any, p: Params
) -> np.ndarray:
    """Propulsive power at the wheel, W, that takes v0 to v1 over dx in dt without braking
    (the work-energy balance with Simpson's mean of the resistance)."""
    v0 = np.asarray(v0, dtype=float)
    v1 = np.asarray(v1, dtype=float)
    vm = 0.5 * (v0 + v1)
    r_mean = (
        resistance_force_n(v0, grade, headwind, p)
        + 4.0 * resistance_force_n(vm, grade, headwind, p)
        + resistance_force_n(v1, grade, headwind, p)
    ) / 6.0
    d_kinetic = kinetic_energy_change_j(v0, v1, p)
    return (d_kinetic + r_mean * dx_m) / dt_s


def rider_wheel_power_w(p_rider_w: Any, p: Params) -> Any:
    """The rider's crank power as power at the wheel, W (drive_force_n at unit speed)."""
    return drive_force_n(1.0, p_rider_w, 0.0, p)


def motor_split(
    p_wheel_w: Any, p_rider_w: Any, p: Params, *, assist_factor: Any = 1.0
) -> tuple[Any, Any, Any]:
    """Motor power, brake power (>= 0, W at the wheel) and feasibility of the power balance.

    P_EM = P_wheel - rider's wheel power (the segment's mean); below the regeneration limit
    the motor regenerates fully and the brake takes the rest (all of it on a drive that cannot
    regenerate); above the motor's limit the transition is infeasible. The limit is the
    command's (:func:`~ebike_ocp.model.motor_limit_w` below the cut-off: the peak and, for this
    rider power, the assist ratio) times ``assist_factor``, the segment's mean cut-off factor
    (:func:`~ebike_ocp.model.mean_assist_factor`), as in the NLP, whose command is faded by
    the cut-off along the interval.
    """
    motor = motor_model(p)
    p_em_raw = p_wheel_w - rider_wheel_power_w(p_rider_w, p)
    p_em = np.maximum(p_em_raw, -motor.p_regen_max_w)
    # the command's limit (below any cut-off), faded by the segment's mean cut-off factor
    limit = motor.motoring_limit_w(0.0, p_rider_w) * assist_factor
    return p_em, p_em - p_em_raw, p_em_raw <= limit


def soc_change(p_em_w: Any, dt_s: Any, p: Params) -> Any:
    """SOC change over dt at constant motor power (Eq. 6 does not depend on SOC)."""
    motor = motor_model(p)
    return motor.dsoc_dt_per_s(motor.battery_power_w(p_em_w)) * dt_s


def regen_to_fill_w(soc0: Any, dt_s: Any, p: Params) -> Any:
    """The motor's power at the wheel, W (<= 0), that charges the battery from ``soc0`` to
    full in ``dt_s`` (Eq. 6 solved for the power): what the drive regenerates where more would
    overfill it. The battery's management stops the charge at full; the rest of the wheel's
    surplus goes to the brake (``model.MotorModel.clip_w``: no regeneration into a full one)."""
    dsoc_dt = (1.0 - np.asarray(soc0, dtype=float)) / np.asarray(dt_s, dtype=float)
    return wheel_power_for_battery_w(battery_power_for_soc_rate_w(dsoc_dt, p), p)


def battery_split(p_wheel_w: Any, p_rider_w: Any, soc0: Any, dt_s: Any, p: Params, *,
                  assist_factor: Any = 1.0) -> tuple[Any, Any, Any]:
    """:func:`motor_split` from charge ``soc0`` over ``dt_s``: motor power, brake power (W at
    the wheel) and feasibility, with no regeneration past full (:func:`regen_to_fill_w`:
    the drive regenerates what fills the battery, the brake takes the rest)."""
    p_em, brake_w, ok = motor_split(p_wheel_w, p_rider_w, p, assist_factor=assist_factor)
    p_fill = regen_to_fill_w(soc0, dt_s, p)
    over = p_em < p_fill
    return np.where(over, p_fill, p_em), np.where(over, brake_w + (p_fill - p_em), brake_w), ok


@dataclass(frozen=True)
class Cadences:
    """Cadence at the segment's start, middle (drives the fatigue) and end, rad/s."""

    start: Any
    mid: Any
    end: Any

    @classmethod
    def of(cls, v0: Any, v1: Any, cadence: CadenceFn, p: Params) -> Cadences:
        v0 = np.asarray(v0, dtype=float)
        v1 = np.asarray(v1, dtype=float)
        return cls(cadence(v0, p), cadence(0.5 * (v0 + v1), p), cadence(v1, p))


def _sof_after(rider: Any, sof0: Any, p_rider_w: Any, cad: Any, dt_s: Any, elapsed_s: Any) -> Any:
    """The rider model's exact step; the elapsed time only for a model that reads it."""
    if rider.uses_elapsed_time:
        return rider.sof_after(sof0, p_rider_w, cad, dt_s, elapsed_s)
    return rider.sof_after(sof0, p_rider_w, cad, dt_s)


def rider_step(
    p_rider_w: Any, sof0: Any, dt_s: Any, cad: Cadences, p: Params, elapsed_s: Any = None
) -> tuple[Any, Any]:
    """SOF at the segment's end and whether the rider's limit holds at both ends.
    ``elapsed_s``: the stage's reference time since the start, for a rider model with a
    long-ride decline (``uses_elapsed_time``; the others ignore it)."""
    rider = rider_model(p)
    sof1 = _sof_after(rider, sof0, p_rider_w, cad.mid, dt_s, elapsed_s)
    ok_start = rider.limit_margin(sof0, p_rider_w, cad.start, elapsed_s) >= 0.0
    ok_end = rider.limit_margin(sof1, p_rider_w, cad.end, elapsed_s) >= 0.0
    return sof1, ok_start & ok_end & (sof1 <= 1.0) & (p_rider_w <= p.rider.p_max_w)


def fatigue_limited_power_w(
    sof0: Any, dt_s: Any, cad: Cadences, p: Params, *, iterations: int = 14,
    elapsed_s: Any = None,
) -> np.ndarray:
    """The largest rider power (<= P_rider_max) whose force limit holds over the segment, W.
    The rider model's closed form where it has one (:meth:`RiderModel.step_power_limit_w`),
    else bisection and one secant step; either way the feasible side is returned, so the
    result always satisfies the limit."""
    shape = np.broadcast_shapes(np.shape(sof0), np.shape(dt_s), np.shape(cad.mid))
    rider = rider_model(p)

    def margin(p_r: np.ndarray) -> np.ndarray:
        # The smaller of the rider's margins at the segment's two ends (>= 0: feasible).
        sof1 = _sof_after(rider, sof0, p_r, cad.mid, dt_s, elapsed_s)
        m0 = rider.limit_margin(sof0, p_r, cad.start, elapsed_s)
        m1 = rider.limit_margin(sof1, p_r, cad.end, elapsed_s)
        return np.minimum(m0, np.where(sof1 <= 1.0, m1, -1.0))

    p_max_w = float(p.rider.p_max_w)
    closed = _closed_form_power_w(rider, sof0, dt_s, elapsed_s, shape, margin, p_max_w)
    if closed is not None and bool(np.all(closed >= 0.0)):
        return closed
    solved = _bisect_power_w(margin, shape, p_max_w, iterations)
    return solved if closed is None else np.where(closed >= 0.0, closed, solved)


#: How far below the closed form's root the DP takes the fatigue-limited power, W: the root
#: itself may miss the limit by a rounding (the result is checked, and bisected where it does).
CLOSED_FORM_BACKOFF_W = 1e-6


def _closed_form_power_w(rider: Any, sof0: Any, dt_s: Any, elapsed_s: Any,
                         shape: tuple[int, ...], margin: Any, p_max_w: float
                         ) -> np.ndarray | None:
    """The model's closed-form fatigue-limited power where its limit holds (-1 elsewhere, and
    where SOF0 lies outside [0, 1], the form's domain), W; None for a model without one.
    P_max itself is kept exact (below it the root is backed off)."""
    p_lim = rider.step_power_limit_w(sof0, dt_s, elapsed_s)
    if p_lim is None:
        return None
    p_lim = np.asarray(p_lim, dtype=float)
    p_lim = np.broadcast_to(np.where(p_lim >= p_max_w, p_max_w,
                                     np.maximum(p_lim - CLOSED_FORM_BACKOFF_W, 0.0)), shape)
    s0 = np.broadcast_to(np.asarray(sof0, dtype=float), shape)
    ok = (margin(p_lim) >= 0.0) & (s0 >= 0.0) & (s0 <= 1.0)
    return np.where(ok, p_lim, -1.0)


def _bisect_power_w(margin: Any, shape: tuple[int, ...], p_max_w: float,
                    iterations: int) -> np.ndarray:
    """The largest power in [0, P_max] with ``margin`` >= 0, W: bisection, then one secant
    step inside the final bracket kept only where it is feasible (0 where none is)."""
    lo = np.zeros(shape)
    hi = np.full(shape, p_max_w)
    g_lo, g_hi = margin(lo), margin(hi)
    top_ok = g_hi >= 0.0
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        g = margin(mid)
        ok = g >= 0.0
        lo, g_lo = np.where(ok, mid, lo), np.where(ok, g, g_lo)
        hi, g_hi = np.where(ok, hi, mid), np.where(ok, g_hi, g)
    # One secant step inside the final bracket; kept only where it is feasible.
    with np.errstate(divide="ignore", invalid="ignore"):
        sec = lo + (hi - lo) * g_lo / (g_lo - g_hi)
    sec = np.where(np.isfinite(sec), np.clip(sec, lo, hi), lo)
    lo = np.where(margin(sec) >= 0.0, sec, lo)
    return np.where(top_ok, p_max_w, lo)


def sustained_powers_w(cad_mid: Any, p: Params, offsets_w: Any,
                       elapsed_s: Any = None) -> np.ndarray:
    """The rider-power candidates around the rider's sustainable power at the segment's middle
    cadence (and, for a model with a long-ride decline, at ``elapsed_s``): that power plus each
    of ``offsets_w``, clipped to [0, P_rider_max]; shape ``cad_mid.shape + (len(offsets_w),)``.

    A uniform power grid rarely holds the rider's sustainable level (a critical-power rider
    at CP holds W' where it is, just below CP he spends it only slowly); without it the DP
    alternates the grid's powers either side of it, or spends W' that riding at CP would keep
    (docs/model.md measures what it costs)."""
    rider = rider_model(p)
    cad = np.asarray(cad_mid, dtype=float)
    off = np.asarray(offsets_w, dtype=float)
    if not rider.sustainable_power_uses_cadence:
        # one number for every cadence (the critical-power rider's CP(t)): one scalar call,
        # the value each call per distinct cadence gave (121 a stage in the forward pass)
        c0 = float(cad.flat[0]) if cad.size else 0.0
        once = (rider.sustainable_power_w(c0, elapsed_s) if rider.uses_elapsed_time
                else rider.sustainable_power_w(c0))
        return np.clip(np.full(cad.shape, float(once))[..., None] + off, 0.0,
                       float(p.rider.p_max_w))
    flat = np.unique(cad)  # few distinct cadences (the speed grid's pairs)
    at = rider.sustainable_powers_w(flat, elapsed_s)
    base = np.interp(cad, flat, at) if flat.size > 1 else np.full(cad.shape, at[0])
    return np.clip(base[..., None] + off, 0.0, float(p.rider.p_max_w))


@dataclass
class Candidates:
    """Every control the DP considers from one state on one segment, shape (n_v1, n_cand):
    columns are the rider-power grid, then the powers around the sustainable one
    (:func:`sustained_powers_w`), then the fatigue-limited power, then 'coast and brake'
    (rider and motor off, brake only; valid where the segment needs braking)."""

    v1: np.ndarray
    p_rider_w: np.ndarray
    p_em_w: np.ndarray
    brake_w: np.ndarray
    dt_s: np.ndarray
    sof1: np.ndarray
    soc1: np.ndarray
    feasible: np.ndarray
    coast: np.ndarray  # True in the 'coast and brake' column


def candidates(
    v0: float,
    sof0: float,
    soc0: float,
    v1_grid: np.ndarray,
    p_rider_grid: np.ndarray,
    grade: float,
    headwind: float,
    dx_m: float,
    cadence: CadenceFn,
    p: Params,
    elapsed_s: float | None = None,
    sustained_offsets_w: Any = (),
) -> Candidates:
    """All candidate controls from the (off-grid) state (v0, SOF0, SOC0) over ``dx_m``
    (``elapsed_s``: the stage's reference time since the start, see :func:`rider_step`;
    ``sustained_offsets_w``: the powers around the sustainable one, :func:`sustained_powers_w`)."""
    v1 = np.asarray(v1_grid, dtype=float)[:, None]
    dt = segment_time_s(v0, v1, dx_m)
    cad = Cadences.of(v0, v1, cadence, p)
    p_fat = fatigue_limited_power_w(sof0, dt, cad, p, elapsed_s=elapsed_s)
    n_v1 = v1.shape[0]
    p_sus = sustained_powers_w(cad.mid[:, 0], p, sustained_offsets_w, elapsed_s)
    pr = np.concatenate(
        [np.broadcast_to(p_rider_grid, (n_v1, len(p_rider_grid))), p_sus, p_fat,
         np.zeros((n_v1, 1))],
        axis=1,
    )
    sof1, ok_rider = rider_step(pr, sof0, dt, cad, p, elapsed_s)
    p_wheel = wheel_power_needed_w(v0, v1, dt, grade, headwind, dx_m, p)
    p_em, brake_w, ok_motor = battery_split(
        p_wheel, pr, soc0, dt, p, assist_factor=mean_assist_factor(v0, v1, motor_section(p)))
    coast = np.zeros(pr.shape, dtype=bool)
    coast[:, -1] = True
    p_em = np.where(coast, 0.0, p_em)
    brake_w = np.where(coast, np.maximum(-p_wheel, 0.0), brake_w)
    ok_coast = ~coast | (p_wheel < 0.0)
    with np.errstate(invalid="ignore"):  # beyond the motor's limit Eq. 6 has no real root
        # at most full: a charge past it is braked (battery_split); the value beyond the
        # SOC grid is the full battery's (backward_pass.padded_rows)
        soc1 = np.minimum(soc0 + soc_change(p_em, dt, p), 1.0)
    # Pedalling while braking is dominated by resting while braking (same speed and SOC) where
    # the segment needs no drive at all; where it does (a climb on an empty battery or a drive
    # that cannot regenerate), the brake only trims the rider's grid power to the power needed.
    wasted = (brake_w > 0.0) & (pr > 0.0) & (p_wheel < 0.0)
    feasible = ok_rider & ok_motor & ok_coast & ~wasted & (soc1 >= 0.0)
    return Candidates(
        v1=np.broadcast_to(v1, pr.shape),
        p_rider_w=pr,
        p_em_w=p_em,
        brake_w=brake_w,
        dt_s=np.broadcast_to(dt, pr.shape),
        sof1=sof1,
        soc1=soc1,
        feasible=feasible,
        coast=coast,
    )


# --------------------------------------------------------------------------------------------
# Re-integration of a segment (forward pass)


def integrate_segment(
    y0: np.ndarray,
    p_rider_w: ArrayLike,
    p_em_w: ArrayLike,
    brake_n: ArrayLike,
    grade: Sequence[float] | np.ndarray,
    headwind: Sequence[float] | np.ndarray,
    step_m: Sequence[float] | np.ndarray,
    cadence: CadenceFn,
    p: Params,
    *,
    v_cap_mps: float | None = None,
) -> Any:
    """RK4 in distance of (t, v, SOF, SOC) under constant controls, one step per entry of
    ``step_m`` with that step's grade and headwind; a batch of motor/brake alternatives at
    once. ``y0`` is (4,) or (4, batch), the result (4, batch). ``p_em_w`` is the motor's
    command: assist is faded by the e-bike's cut-off at each speed
    (``MotorModel.command_fade``).

    With ``v_cap_mps`` the rider also brakes whenever a step would end above that speed,
    taking the speed back to it (the speed limit holds along the segment, not only at its
    ends, as in the simulator); the result is then (y, work), ``work`` the energy that extra
    braking took, J (batch,)."""
    p_em_w = np.atleast_1d(np.asarray(p_em_w, dtype=float))
    brake_n = np.broadcast_to(np.asarray(brake_n, dtype=float), p_em_w.shape)
    y0 = np.asarray(y0, dtype=float)
    # (4,): one start for every alternative; (4, batch): each alternative from its own state
    # (then ``p_rider_w`` may be a (batch,) array too)
    y = y0.copy() if y0.ndim == 2 else np.repeat(y0[:, None], p_em_w.shape[0], axis=1)

    rider = rider_model(p)
    work = np.zeros(p_em_w.shape[0])
    for h, g, w in zip(step_m, grade, headwind, strict=True):
        y = halving_rk4_distance_step(y, h, p_rider_w, p_em_w, brake_n, g, w, cadence, p,
                                      rider, fade_assist=True)
        if v_cap_mps is not None:
            capped = np.minimum(y[1], v_cap_mps)
            work += kinetic_energy_change_j(capped, y[1], p)
            y[1] = capped
    return y if v_cap_mps is None else (y, work)
