"""The critical-power rider: W' balance, available power, and the long-ride decline.

State of fatigue SOF = 1 - W'bal / W' (0 fresh, 1 exhausted), the same name and meaning as the
paper's force-fatigue state, so the state vector (v, SOF, SOC) does not change.

* Depletion above CP and recovery below it follow the differential W' balance of Skiba et al.
  2015 (Eur J Appl Physiol 115:703-713; restated by Skiba & Clarke 2021, IJSPP 16:1561-1572):

      dW'bal/dt = -(P - CP)                      P >= CP
      dW'bal/dt = (CP - P) (W' - W'bal) / W'     P <  CP

  i.e. dSOF/dt = (P - CP) / W' above CP and -(CP - P) SOF / W' below it. This form is an ODE
  in the state alone, so a collocation NLP, a DP transition and a simulator step can all take
  it. (Skiba et al. 2012's integral form needs the whole past power record and a recovery time
  constant from the mean power below CP over the ride, which no ODE solver can carry.) Written
  with pos(d) = smooth max(d, 0) for d = P - CP as dSOF/dt = (pos(d) (1 - SOF) + d SOF) / W',
  which is exactly the two branches away from d = 0 and differentiable everywhere.
* Available power: P_avail = CP(t) + (P_max - CP(t)) W'bal / W' = CP(t) + (P_max - CP(t))
  (1 - SOF): P_max fresh, CP when W' is spent. An all-out effort from fresh then delivers the
  mean power CP + W'/T (1 - exp(-T (P_max - CP) / W')) over T seconds: exactly the short-term
  part of the omni-domain power-duration model (OmPD, Puchowicz, Baker & Clarke 2020, J Sports
  Sci 38:801-813), so the rate at which W' can be spent is limited by what is left of it.
* Long-ride decline: OmPD subtracts A ln(T / TCPmax) from the power sustainable for T > TCPmax
  (30 min). The dynamic model needs an instantaneous CP(t) whose running mean gives that
  decline; with the kink of ln(T/TCPmax)+ rounded to w ln(1 + (T/TCPmax)^(1/w)),

      D(T)      = A w ln(1 + q),   q = (T / TCPmax)^(1/w)          (decline of the PD curve)
      CP(t)     = CP - d/dt [t D(t)] = CP - A (w ln(1 + q) + q / (1 + q))

  so that (1/T) int_0^T CP(t) dt = CP - D(T) exactly. Elapsed time t is the time since the
  start of the ride (docs/model.md says why elapsed time and not work done).
* Durable long-ride power: OmPD's term falls too slowly past 4-5 h, so a second, bounded drop
  of CP(t) (:mod:`model.fatigue_decline`, B ``late_decline_w`` on the time scale
  ``late_decline_time_s``) is added to both: D(T) += D2(T), CP(t) -= c(t), with the same
  running-mean relation. Everything below (the curve, W' balance, available power, the NLP's
  elapsed-time reference, the DP and the simulator) goes through these two functions.

All functions take numbers, numpy arrays or CasADi symbols (through :mod:`model.backend`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ebike_ocp.model.backend import exp, fmax, is_symbolic, log, smooth_pos
from ebike_ocp.model.drivetrain import pedal_force_n
from ebike_ocp.model.fatigue_decline import late_cp_drop_w, late_decline_w
from ebike_ocp.model.rider import RiderModel, register_rider_model

if TYPE_CHECKING:
    from ebike_ocp.params.cp_rider import CpRider

# 1 / w of the rounded kink of the long-ride decline: an integer, so (t / TCPmax)^(1/w) is a
# polynomial, defined and smooth at t = 0. w = 0.25 rounds the kink over about a factor of two
# in duration around TCPmax and moves the curve by at most 0.17 A (at TCPmax itself).
DECLINE_SHARPNESS = 4


def _all_scalars(*xs: Any) -> bool:
    """True if every argument is a Python or numpy float, an int or None."""
    # a loop, not all(...): no generator on the simulator's hot path
    for x in xs:  # noqa: SIM110
        if x is not None and type(x) not in _SCALAR_TYPES:
            return False
    return True


_SCALAR_TYPES = (float, int, np.float64)


def _q(t_s: Any, r: CpRider) -> Any:
    return (t_s / r.decline_onset_s) ** DECLINE_SHARPNESS


def pd_decline_w(duration_s: Any, r: CpRider) -> Any:
    """D(T), W: how much the long-ride terms lower the power sustainable for ``duration_s``
    (OmPD's A ln(T / TCPmax) for T > TCPmax, with its kink rounded, plus the late drop of
    durable long-ride power, :func:`model.fatigue_decline.late_decline_w`)."""
    return (r.decline_w * log(1.0 + _q(duration_s, r)) / DECLINE_SHARPNESS
            + late_decline_w(duration_s, r))


def cp_at_time_w(t_s: Any, r: CpRider) -> Any:
    """CP(t), W: the critical power after ``t_s`` seconds of riding (nonincreasing in t):
    CP - d/dt [t D(t)] for both long-ride terms of :func:`pd_decline_w`."""
    scalar = type(t_s) in _SCALAR_TYPES
    if scalar:  # a simulator's step asks for CP(t) at one or two times, about 7 times
        last = _CP_LAST.get((id(r), t_s))
        if last is not None and last[0] is r:
            return last[1]
    q = _q(t_s, r)
    cp = (r.cp_w - r.decline_w * (log(1.0 + q) / DECLINE_SHARPNESS + q / (1.0 + q))
          - late_cp_drop_w(t_s, r))
    if scalar and type(cp) in _SCALAR_TYPES:
        if len(_CP_LAST) >= _CP_KEPT:
            _CP_LAST.clear()
        _CP_LAST[(id(r), t_s)] = (r, cp)
    return cp


# The last scalar CP(t) evaluated: (id of the rider, t) -> (rider, CP). The rider is held
# and compared by identity (a frozen dataclass: its numbers cannot change), so a value is
# reused only for that rider at that time: the same float as computing it again. A step
# simulated with a bike computer evaluates CP(t) about 7 times for 2 riders (the plant's,
# the estimator's) at 2 or 3 times (this step's, the last one's, 0 for the limit's inverse).
_CP_LAST: dict[tuple[int, float], tuple[Any, Any]] = {}
_CP_KEPT = 64  # values kept (then all forgotten at once: a memo, not a store)


def mean_cp_w(duration_s: Any, r: CpRider) -> Any:
    """(1/T) int_0^T CP(t) dt, W: the mean critical power over the first ``duration_s``."""
    return r.cp_w - pd_decline_w(duration_s, r)


def power_duration_w(duration_s: Any, r: CpRider) -> Any:
    """The model's power-duration curve, W: the highest mean power over ``duration_s`` seconds
    from fresh (an all-out effort): OmPD with its kink rounded. No window of any ride the model
    allows has a higher mean power (docs/model.md proves it)."""
    t = duration_s
    k = (r.p_max_w - r.cp_w) / r.w_prime_j
    return mean_cp_w(t, r) + r.w_prime_j / t * (1.0 - exp(-k * t))


def window_work_bound_j(duration_s: Any, r: CpRider) -> Any:
    """The most work, J, that any ``duration_s`` seconds of any ride the model allows hold,
    whenever in the ride they start: CP T + W' (1 - exp(-T (P_max - CP) / W')), the
    power-duration curve without its long-ride terms, times T. CP(t) <= CP at every time, so
    the bound holds whatever elapsed time a method evaluates CP(t) at (the NLP and the DP use
    a reference time profile); it is nondecreasing in T and at most P_max T."""
    t = duration_s
    k = (r.p_max_w - r.cp_w) / r.w_prime_j
    return r.cp_w * t + r.w_prime_j * (1.0 - exp(-k * t))


def ompd_power_w(duration_s: Any, r: CpRider) -> np.ndarray:
    """The omni-domain power-duration model as published (numpy only), W: the reference the
    rounded curve is tested against (Puchowicz et al. 2020, Eq. 1-2 with TCPmax = 30 min)."""
    t = np.asarray(duration_s, dtype=float)
    k = (r.p_max_w - r.cp_w) / r.w_prime_j
    p = r.w_prime_j / t * (1.0 - np.exp(-k * t)) + r.cp_w
    return p - r.decline_w * np.log(np.maximum(t / r.decline_onset_s, 1.0))


def sof_from_w_bal(w_bal_j: Any, r: CpRider) -> Any:
    """SOF = 1 - W'bal / W', -."""
    return 1.0 - w_bal_j / r.w_prime_j


def w_bal_from_sof(sof: Any, r: CpRider) -> Any:
    """W'bal = W' (1 - SOF), J."""
    return r.w_prime_j * (1.0 - sof)


def available_power_w(sof: Any, t_s: Any, r: CpRider) -> Any:
    """P_avail, W: CP(t) plus the part of P_max - CP(t) that what is left of W' allows."""
    cp = cp_at_time_w(t_s, r)
    return cp + (r.p_max_w - cp) * (1.0 - sof)


def dsof_dt_per_s(sof: Any, p_rider_w: Any, t_s: Any, r: CpRider,
                  excess_w: Any = None) -> Any:
    """dSOF/dt, 1/s: Skiba et al. 2015's W' balance in SOF, (pos(d) (1 - SOF) + d SOF) / W'
    with d = P - CP(t).

    pos(d) = max(d, 0) exactly on numpy arrays. The NLP lifts it: ``excess_w`` is its own
    variable e >= max(d, 0) (:attr:`RiderModel.lifts_excess_power`), exact at the optimum. Only
    a symbolic caller without the lift gets the smooth max of width ``power_smoothing_w``."""
    d = p_rider_w - cp_at_time_w(t_s, r)
    if excess_w is not None:
        pos = excess_w
    elif is_symbolic(d):
        pos = smooth_pos(d, r.power_smoothing_w)
    else:
        pos = fmax(d, 0.0)  # (np.maximum, with a float's own path)
    return (pos * (1.0 - sof) + d * sof) / r.w_prime_j


def w_bal_series_j(
    time_s: np.ndarray, power_w: np.ndarray, r: CpRider, *, w_bal0_j: float | None = None
) -> np.ndarray:
    """W'bal at each sample of a power record, J (numpy; the exact two-branch model, not the
    smooth one): each step's power held constant over the step, so depletion is linear and
    recovery exponential with the time constant W' / (CP - P) within it. ``time_s`` is the
    elapsed ride time (for CP(t)); the first sample starts at ``w_bal0_j`` (default W')."""
    t = np.asarray(time_s, dtype=float)
    p = np.asarray(power_w, dtype=float)
    w = np.empty_like(t)
    w[0] = r.w_prime_j if w_bal0_j is None else w_bal0_j
    for i in range(1, t.size):
        dt = t[i] - t[i - 1]
        cp = float(cp_at_time_w(t[i - 1], r))
        d = p[i - 1] - cp
        if d >= 0.0:
            w[i] = w[i - 1] - d * dt
        else:
            w[i] = r.w_prime_j - (r.w_prime_j - w[i - 1]) * np.exp(d * dt / r.w_prime_j)
    return w


def sof_step(sof: Any, p_rider_w: Any, t_s: Any, dt_s: Any, r: CpRider) -> Any:
    """SOF after ``dt_s`` seconds at constant power from ``sof`` at ride time ``t_s`` (numpy;
    the exact solution of the two branches with CP frozen at CP(t_s) over the step; a
    simulator or a DP transition takes it, and it cannot overshoot SOF = 0)."""
    sof = np.asarray(sof, dtype=float)
    d = np.asarray(p_rider_w, dtype=float) - cp_at_time_w(t_s, r)
    up = sof + d * dt_s / r.w_prime_j
    down = sof * np.exp(np.minimum(d, 0.0) * dt_s / r.w_prime_j)
    return np.where(d >= 0.0, up, down)


@register_rider_model
class CriticalPowerRider(RiderModel):
    """The critical-power rider behind the rider interface (``model = "critical-power"``).

    Power, not force, is what tires this rider, so cadence does not enter (a CP test at the
    rider's own cadence is what its figures describe). ``elapsed_s`` (time since the start) drives
    the long-ride decline; a caller that passes none gets the fresh rider (CP(0) = CP).
    dSOF/dt is affine in SOF for fixed power (r0 = pos(d) / W', lam = (d - pos(d)) / W' <= 0),
    and :meth:`sof_after` integrates it exactly in a form that stays finite as lam -> 0.
    """

    name = "critical-power"
    rider: CpRider  # this model's parameter section (params.CpRider)
    state_meaning = "SOF = 1 - W'bal / W': 0 with W' full, 1 with W' spent (Skiba et al. 2015)"
    affine_in_sof = True
    uses_elapsed_time = True
    sustainable_power_uses_cadence = False  # CP(t): power, not force, tires this rider

    @staticmethod
    def _t(elapsed_s: Any) -> Any:
        return 0.0 if elapsed_s is None else elapsed_s

    lifts_excess_power = True

    def dsof_dt_per_s(self, sof: Any, p_rider_w: Any, cadence_radps: Any,
                      elapsed_s: Any = None, excess_w: Any = None) -> Any:
        return dsof_dt_per_s(sof, p_rider_w, self._t(elapsed_s), self.rider, excess_w)

    def excess_power_w(self, p_rider_w: Any, elapsed_s: Any = None) -> Any:
        """P - CP(t), W."""
        return p_rider_w - cp_at_time_w(self._t(elapsed_s), self.rider)

    def max_crank_power_w(self, sof: Any, cadence_radps: Any, elapsed_s: Any = None) -> Any:
        return available_power_w(sof, self._t(elapsed_s), self.rider)

    def max_pedal_force_n(self, sof: Any, cadence_radps: Any, elapsed_s: Any = None) -> Any:
        """The pedal force available, N (numpy): the available power at this cadence, capped
        by the peak force of the linear torque-cadence relation, F0 = 4 P_max / (l omega_0).
        Without the cap the force of a power limit is infinite at zero cadence (a standstill
        on a steep ramp); the cap binds only below ~1/4 of omega_0 at full power."""
        f_peak = 4.0 * self.rider.p_max_w / (self.p.bike.crank_length_m
                                             * self.rider.max_cadence_radps)
        if _all_scalars(sof, cadence_radps, elapsed_s):  # the simulator's steps: no numpy
            p_scalar = float(self.max_crank_power_w(sof, cadence_radps, elapsed_s))
            f_scalar = (p_scalar / (self.p.bike.crank_length_m * cadence_radps)
                        if cadence_radps > 1e-9 else math.inf)
            return min(f_scalar, f_peak)
        cad = np.asarray(cadence_radps, dtype=float)
        p_avail = np.asarray(self.max_crank_power_w(sof, cadence_radps, elapsed_s), dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            f_power = np.where(cad > 1e-9, p_avail / (self.p.bike.crank_length_m
                                                      * np.where(cad > 1e-9, cad, 1.0)), np.inf)
        out = np.minimum(f_power, f_peak)
        return out if out.ndim else float(out)

    def sustainable_power_w(self, cadence_radps: Any, elapsed_s: Any = None) -> Any:
        """CP(t) (CP itself without ``elapsed_s``); numpy arrays of times give arrays."""
        cp = np.asarray(cp_at_time_w(self._t(elapsed_s), self.rider), dtype=float)
        return cp if cp.ndim else float(cp)

    def sof_at_limit(self, p_rider_w: Any, cadence_radps: Any, elapsed_s: Any = None) -> Any:
        """P_avail = CP(t) + (P_max - CP(t)) (1 - SOF) inverted; NaN below CP(t), where a
        rider at full effort would be recovering (the limit says nothing there)."""
        if _all_scalars(p_rider_w, elapsed_s, self.rider.p_max_w):  # a simulator's steps
            cp_s = cp_at_time_w(self._t(elapsed_s), self.rider)  # (a bank's: an array)
            if type(cp_s) in _SCALAR_TYPES:
                excess_s, span = float(p_rider_w) - cp_s, float(self.rider.p_max_w) - cp_s
                if span != 0.0:
                    return (min(max(1.0 - excess_s / span, 0.0), 1.0) if excess_s > 0.0
                            else math.nan)
        cp = np.asarray(cp_at_time_w(self._t(elapsed_s), self.rider), dtype=float)
        excess = np.asarray(p_rider_w, dtype=float) - cp
        sof = 1.0 - excess / (np.asarray(self.rider.p_max_w, dtype=float) - cp)
        return np.where(excess > 0.0, np.clip(sof, 0.0, 1.0), np.nan)

    def sof_affine(self, p_rider_w: Any, cadence_radps: Any,
                   elapsed_s: Any = None) -> tuple[Any, Any]:
        t = self._t(elapsed_s)
        r0 = dsof_dt_per_s(0.0, p_rider_w, t, self.rider)
        return r0, dsof_dt_per_s(1.0, p_rider_w, t, self.rider) - r0

    def sof_after(self, sof0: Any, p_rider_w: Any, cadence_radps: Any, dt_s: Any,
                  elapsed_s: Any = None) -> Any:
        """SOF0 e^(lam dt) + r0 (e^(lam dt) - 1) / lam: exact for the smooth model at
        constant power, finite as lam -> 0 (above CP, where depletion is linear)."""
        r0, lam = self.sof_affine(p_rider_w, cadence_radps, elapsed_s)
        x = np.asarray(lam * dt_s, dtype=float)
        small = np.abs(x) < 1e-8
        with np.errstate(divide="ignore", invalid="ignore"):
            growth = np.where(small, dt_s * (1.0 + 0.5 * x), np.expm1(x) / np.where(small, 1.0,
                                                                                   lam))
        return sof0 * np.exp(x) + r0 * growth

    def step_power_limit_w(self, sof0: Any, dt_s: Any, elapsed_s: Any = None) -> Any:
        """min(P_max, CP + (P_max - CP)(1 - SOF0) / (1 + (P_max - CP) dt / W')), W, CP at
        CP(t) (frozen over the step, as in :meth:`sof_after`).

        At or below CP the rider recovers, so the limit P <= P_avail(SOF) holds at the
        step's end if it holds at its start, and P_avail(SOF0) >= CP. Above CP, SOF rises
        linearly by (P - CP) dt / W', and P_avail(SOF1) >= P is linear in P with this root,
        which lies below P_avail(SOF0) and below the power that takes SOF past 1 (W' spent)."""
        r = self.rider
        cp = cp_at_time_w(self._t(elapsed_s), r)
        span = r.p_max_w - cp
        p_lim = cp + span * (1.0 - np.asarray(sof0, dtype=float)) / (
            1.0 + span * np.asarray(dt_s, dtype=float) / r.w_prime_j)
        return np.minimum(p_lim, r.p_max_w)

    def equilibrium_sof(self, p_rider_w: Any, cadence_radps: Any) -> Any:
        r0, lam = self.sof_affine(p_rider_w, cadence_radps)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(lam < 0.0, -r0 / np.where(lam < 0.0, lam, -1.0), np.inf)

    effort_meaning = (
        "W' use <= X (SOF <= X) and mean power over the ride <= X x the rider's power for "
        "the ride's duration (the power-duration curve)"
    )

    def power_for_duration_w(self, duration_s: Any) -> Any:
        """The rider's power-duration curve at ``duration_s``, W (:func:`power_duration_w`)."""
        return power_duration_w(duration_s, self.rider)

    def window_work_bound_j(self, duration_s: Any) -> Any:
        """:func:`window_work_bound_j`: the most work any window of ``duration_s`` holds, J."""
        return window_work_bound_j(duration_s, self.rider)

    def effort_margins(self, effort: float, ride_time_s: Any, rider_work_j: Any) -> list[Any]:
        """A ride at effort X averages at most X times the rider's power for its duration
        T: W_rider <= X T PD(T), written in joules without division (docs/goals.md). At X = 1
        it holds for every ride the model allows (no ride beats the curve), so the fastest
        ride is the ride at full effort."""
        t = ride_time_s
        return [effort * t * self.power_for_duration_w(t) - rider_work_j]

    @property
    def force_scale_n(self) -> float:
        return float(pedal_force_n(self.rider.p_max_w, self.p.drivetrain.preferred_cadence_radps,
                                   self.p))
