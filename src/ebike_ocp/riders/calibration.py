"""The paper's force-fatigue model calibrated to a rider's CP, W' and P_max at a cadence.

At a constant cadence omega the paper's rider (Eqs. 2-5) pedals with force F = P / (l_c omega)
and has F_max = c F_max_iso available, c = 1 - omega / omega_max. Three figures fix its three
constants:

* CP (the power held indefinitely): at the limit F = c F_eq with the equilibrium
  F_eq = R MVC / (k F / MVC + R), so the ratio rho = k / R = (c MVC - F) MVC / F^2 at F = CP /
  (l_c omega).
* W' (how long powers above CP last): at fixed rho the time to exhaustion scales as 1 / k.
  Eq. 2 at constant F is linear in F_max_iso: F_max_iso(t) = F_eq + (MVC - F_eq) exp(-lambda t),
  lambda = k F / MVC + R, so t_lim(P) = ln((MVC - F_eq) / (F / c - F_eq)) / lambda in closed
  form. k is the least-squares fit (in log time) of t_lim to the CP model's T = W' / (P - CP) at
  the powers a CP test uses (exhaustion in 3 to 15 minutes).
* MVC: setting it from the sprint power (P_max = l_c omega c MVC) makes the model's
  time-to-exhaustion curve much flatter than the CP hyperbola (about 50 % off in time), so MVC
  is fitted too, at most that value; the model's fresh limit at this cadence, l_c omega c MVC,
  then lies below the rider's sprint power (the paper's equations cannot hold both).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from ebike_ocp.errors import InputError
from ebike_ocp.model.fatigue import time_to_exhaustion_s
from ebike_ocp.params.components import RPM_TO_RADPS, Bike, Drivetrain, Rider
from ebike_ocp.params.cp_rider import CpRider

CP_TEST_DURATIONS_S = (180.0, 300.0, 600.0, 900.0)


@dataclass(frozen=True)
class Calibration:
    """The fitted force-fatigue rider and how well it reproduces the CP model."""

    rider: Rider
    cadence_radps: float
    durations_s: tuple[float, ...]  # the CP model's time to exhaustion at the test powers
    fitted_durations_s: tuple[float, ...]  # the force-fatigue model's, after the fit

    @property
    def max_log_error(self) -> float:
        """Largest |ln(t_fitted / t_cp)| over the test powers."""
        return float(np.max(np.abs(np.log(np.divide(self.fitted_durations_s,
                                                    self.durations_s)))))

    def describe(self) -> str:
        r = self.rider
        return (
            f"force-fatigue model calibrated at {self.cadence_radps / RPM_TO_RADPS:.0f} rpm: "
            f"k = {r.fatigue_k_per_s:.4g} 1/s, R = {r.recovery_r_per_s:.4g} 1/s, MVC = "
            f"{r.mvc_n:.0f} N (times to exhaustion within "
            f"{100.0 * (math.exp(self.max_log_error) - 1.0):.0f} % of the CP model's "
            f"at {', '.join(f'{t / 60:.0f}' for t in self.durations_s)} min)"
        )


def calibrate_force_fatigue(
    cp: CpRider,
    template: Rider,
    *,
    cadence_radps: float | None = None,
    crank_length_m: float | None = None,
) -> Calibration:
    """k, R and MVC of the paper's model for the rider ``cp`` at ``cadence_radps`` (default
    the drivetrain's preferred 90 rpm). ``template`` gives omega_max; the result's mass and
    P_max are the CP rider's. The long-ride decline has no counterpart in the paper's model."""
    omega = Drivetrain().preferred_cadence_radps if cadence_radps is None else cadence_radps
    lc = Bike().crank_length_m if crank_length_m is None else crank_length_m
    c = 1.0 - omega / template.omega_max_radps
    if c <= 0.0:
        raise InputError(f"cadence {omega:g} rad/s is at or above rider.omega_max_radps")
    f_cp = cp.cp_w / (lc * omega)
    durations = np.array(CP_TEST_DURATIONS_S)
    powers = cp.cp_w + cp.w_prime_j / durations
    if np.any(powers >= cp.p_max_w):
        raise InputError(
            f"rider.w_prime_j ({cp.w_prime_j:g}) is too large for p_max_w ({cp.p_max_w:g}): "
            "a 3-minute effort would need more than P_max"
        )
    mvc_hi = cp.p_max_w / (lc * omega * c)  # MVC that makes the fresh limit P_max
    mvc_lo = 1.0001 * float(np.max(powers)) / (lc * omega * c)  # the 3-min power must be possible

    def fit_k(mvc: float) -> tuple[float, float, float]:
        """k, rho and the log-time misfit for this MVC (rho from CP, k in closed form)."""
        rho = (c * mvc - f_cp) * mvc / f_cp**2  # k / R
        # With k = 1 (and R = 1 / rho) the times scale exactly as 1 / k: ln k in closed form.
        unit = dataclasses.replace(template, fatigue_k_per_s=1.0, recovery_r_per_s=1.0 / rho,
                                   mvc_n=mvc)
        log_t = np.log([time_to_exhaustion_s(p, unit, omega, lc) for p in powers])
        log_k = float(np.mean(log_t - np.log(durations)))
        return math.exp(log_k), rho, float(np.sum((log_t - log_k - np.log(durations)) ** 2))

    # The model's time-to-exhaustion curve is flatter than the CP hyperbola when MVC is set by
    # the sprint power, so MVC is fitted too (bounded by that): CP exact, W' in least squares.
    best = minimize_scalar(lambda m: fit_k(m)[2], bounds=(mvc_lo, mvc_hi), method="bounded",
                           options={"xatol": 1e-3})
    mvc = float(best.x)
    k, rho, _ = fit_k(mvc)
    rider = dataclasses.replace(
        template, fatigue_k_per_s=k, recovery_r_per_s=k / rho, mvc_n=mvc,
        mass_kg=cp.mass_kg, p_max_w=cp.p_max_w,
    )
    fitted = tuple(time_to_exhaustion_s(p, rider, omega, lc) for p in powers)
    return Calibration(rider=rider, cadence_radps=omega, durations_s=tuple(durations),
                       fitted_durations_s=fitted)
