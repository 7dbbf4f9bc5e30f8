"""The rider's fatigue model (Eqs. 2-5) in terms of the state of fatigue SOF.

The paper's state is the maximal isometric force F_max_iso; with
``F_max_iso = MVC - SOF (MVC - F_th_iso)`` (Eq. 4) the same dynamics are written for SOF, which
is the state the optimisers carry (0 = fresh, 1 = maximally fatigued).
"""

from __future__ import annotations

import math
from typing import Any, cast

import numpy as np

from ebike_ocp.model.backend import sqrt
from ebike_ocp.model.drivetrain import crank_power_w, pedal_force_n
from ebike_ocp.model.rider import RiderModel, register_rider_model
from ebike_ocp.params import Params, Rider


def threshold_force_n(rider: Rider) -> Any:
    """F_th_iso, N (Eq. 3): the force at which fatigue and recovery balance when it is the
    whole available force; about 468 N with the paper's values. (The rider's k, R and MVC may
    be CasADi symbols: the MPC's NLP takes them as parameters.)"""
    k, r = rider.fatigue_k_per_s, rider.recovery_r_per_s
    return rider.mvc_n * (r / (2.0 * k)) * (-1.0 + sqrt(1.0 + 4.0 * k / r))


def f_max_iso_n(sof: Any, rider: Rider) -> Any:
    """Maximal isometric force available at a given SOF, N (Eq. 4 inverted)."""
    return rider.mvc_n - sof * (rider.mvc_n - threshold_force_n(rider))


def sof_from_f_max_iso(f_max_iso: Any, rider: Rider) -> Any:
    """SOF, -, from the maximal isometric force (Eq. 4)."""
    return (rider.mvc_n - f_max_iso) / (rider.mvc_n - threshold_force_n(rider))


def dsof_dt_per_s(sof: Any, f_iso_n: Any, rider: Rider) -> Any:
    """dSOF/dt, 1/s, when the rider applies the force ``f_iso_n`` (Eq. 2 through Eq. 4)."""
    f_max_iso = f_max_iso_n(sof, rider)
    df_dt = (
        -rider.fatigue_k_per_s * f_max_iso * f_iso_n / rider.mvc_n
        + rider.recovery_r_per_s * (rider.mvc_n - f_max_iso)
    )
    return -df_dt / (rider.mvc_n - threshold_force_n(rider))


def dynamic_force_limit_n(sof: Any, cadence_radps: Any, rider: Rider) -> Any:
    """F_max, N (Eq. 5): the pedal force available at this SOF and cadence."""
    return f_max_iso_n(sof, rider) * (1.0 - cadence_radps / rider.omega_max_radps)


def equilibrium_sof(f_iso_n: float, rider: Rider) -> float:
    """The SOF a constant force ``f_iso_n`` drives the rider to (dSOF/dt = 0), -.

    Solves -k F_max_iso F/MVC + R (MVC - F_max_iso) = 0 for F_max_iso.
    """
    k, r, mvc = rider.fatigue_k_per_s, rider.recovery_r_per_s, rider.mvc_n
    f_max_iso = r * mvc / (k * f_iso_n / mvc + r)
    return float(sof_from_f_max_iso(f_max_iso, rider))


def sustainable_pedal_force_n(cadence_radps: Any, p: Params, rider: Rider | None = None
                              ) -> Any:
    """The largest pedal force the rider can hold indefinitely at this cadence, N (a float,
    or an array for an array of cadences: the same operations, correctly rounded sqrt).

    At the limit F = F_max = c F_max_iso with c = 1 - omega/omega_max, and the fatigue is in
    equilibrium: (k c / MVC) F_max_iso^2 + R F_max_iso - R MVC = 0.
    """
    rider = cast(Rider, p.rider) if rider is None else rider
    k, r, mvc = rider.fatigue_k_per_s, rider.recovery_r_per_s, rider.mvc_n
    c = 1.0 - cadence_radps / rider.omega_max_radps
    a = k * c / mvc
    f_max_iso = (-r + sqrt(r * r + 4.0 * a * r * mvc)) / (2.0 * a)
    return c * f_max_iso


def time_to_exhaustion_s(power_w: float, rider: Rider, cadence_radps: float,
                         crank_length_m: float) -> float:
    """How long the force-fatigue rider holds ``power_w`` from fresh at this cadence, s
    (inf where it is sustainable, 0 where it exceeds the fresh force limit).

    Eq. 2 with Eqs. 4-5 integrated in closed form at the constant pedal force
    F = P / (l_c omega): F_max_iso relaxes exponentially, at the rate k F / MVC + R, towards
    R MVC / (k F / MVC + R), and the rider is exhausted when c F_max_iso = F
    (c = 1 - omega / omega_max)."""
    c = 1.0 - cadence_radps / rider.omega_max_radps
    f = power_w / (crank_length_m * cadence_radps)
    k, r, mvc = rider.fatigue_k_per_s, rider.recovery_r_per_s, rider.mvc_n
    lam = k * f / mvc + r
    f_eq = r * mvc / lam
    if f / c >= mvc:
        return 0.0
    if f / c <= f_eq:
        return math.inf
    return math.log((mvc - f_eq) / (f / c - f_eq)) / lam


@register_rider_model
class ForceFatigueRider(RiderModel):
    """The paper's rider (Sec. II-B): force fatigue and recovery of the maximal isometric force
    (Eqs. 2-4) and the force-cadence limit (Eq. 5). Its dSOF/dt is affine in SOF."""

    name = "force-fatigue"
    rider: Rider  # this model's parameter section (params.Rider)
    state_meaning = (
        "SOF = (MVC - F_max_iso) / (MVC - F_th_iso): 0 with the full isometric force MVC, 1 at "
        "the threshold force F_th_iso the rider can hold indefinitely (Eq. 4)"
    )
    affine_in_sof = True
    p_max_is_only_a_bound = True

    @property
    def force_scale_n(self) -> float:
        """MVC, N."""
        return float(self.rider.mvc_n)

    def dsof_dt_per_s(self, sof: Any, p_rider_w: Any, cadence_radps: Any,
                      elapsed_s: Any = None) -> Any:
        return dsof_dt_per_s(sof, pedal_force_n(p_rider_w, cadence_radps, self.p), self.rider)

    def dsof_dt_force_per_s(self, sof: Any, f_pedal_n: Any, cadence_radps: Any,
                            elapsed_s: Any = None) -> Any:
        return dsof_dt_per_s(sof, f_pedal_n, self.rider)

    def max_pedal_force_n(self, sof: Any, cadence_radps: Any, elapsed_s: Any = None) -> Any:
        return dynamic_force_limit_n(sof, cadence_radps, self.rider)

    def max_crank_power_w(self, sof: Any, cadence_radps: Any, elapsed_s: Any = None) -> Any:
        return crank_power_w(dynamic_force_limit_n(sof, cadence_radps, self.rider),
                             cadence_radps, self.p)

    def limit_margin(self, sof: Any, p_rider_w: Any, cadence_radps: Any,
                     elapsed_s: Any = None) -> Any:
        """F_max - F_rider, N."""
        return (dynamic_force_limit_n(sof, cadence_radps, self.rider)
                - pedal_force_n(p_rider_w, cadence_radps, self.p))

    def fresh_power_for_duration_w(self, duration_s: float) -> float:
        """The constant power held for ``duration_s`` from fresh at the preferred cadence,
        capped by P_max: bisection on the closed-form :func:`time_to_exhaustion_s`, W. (Not
        :meth:`power_for_duration_w`: ``--effort`` bounds this model by SOF alone.)"""
        p, rider = self.p, self.rider
        omega = p.drivetrain.preferred_cadence_radps
        lc = p.bike.crank_length_m
        lo = self.sustainable_power_w(omega)
        hi = float(rider.p_max_w)
        if time_to_exhaustion_s(hi, rider, omega, lc) >= duration_s:
            return hi
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if time_to_exhaustion_s(mid, rider, omega, lc) >= duration_s:
                lo = mid
            else:
                hi = mid
        return lo if math.isfinite(lo) else hi

    def sustainable_power_w(self, cadence_radps: float, elapsed_s: Any = None) -> float:
        f = sustainable_pedal_force_n(cadence_radps, self.p, self.rider)
        return float(crank_power_w(f, cadence_radps, self.p))

    def sustainable_powers_w(self, cadences_radps: np.ndarray, elapsed_s: Any = None
                             ) -> np.ndarray:
        cad = np.asarray(cadences_radps, dtype=float)
        return np.asarray(crank_power_w(sustainable_pedal_force_n(cad, self.p, self.rider),
                                        cad, self.p), dtype=float)

    def sustainable_pedal_force_n(self, cadence_radps: float) -> float:
        return sustainable_pedal_force_n(cadence_radps, self.p, self.rider)

    def sof_at_limit(self, p_rider_w: Any, cadence_radps: Any, elapsed_s: Any = None) -> Any:
        return self.sof_at_force_limit(pedal_force_n(p_rider_w, cadence_radps, self.p),
                                       cadence_radps)

    def sof_at_force_limit(self, f_pedal_n: Any, cadence_radps: Any,
                           elapsed_s: Any = None) -> Any:
        """Eq. 5 inverted for F_max_iso, then Eq. 4; NaN near omega_max (no force there).
        (The paper's rider does not decline over a ride: ``elapsed_s`` changes nothing.)"""
        shape = 1.0 - cadence_radps / self.rider.omega_max_radps
        if shape <= 1e-3:
            return np.full(np.shape(self.rider.mvc_n), math.nan)
        return sof_from_f_max_iso(f_pedal_n / shape, self.rider)
