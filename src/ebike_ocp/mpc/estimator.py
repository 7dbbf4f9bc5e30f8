"""SOF estimation (the paper's Fig. 2): SOF is not measured, it is the fatigue model run on
the measured pedal force (power meter and cadence) with the nominal rider parameters.

The prediction is :func:`ebike_ocp.model.dsof_dt_per_s`, integrated over each interval between
two measurements with the explicit midpoint rule, the force held (as the simulator holds it),
so with the nominal rider the estimate equals the simulator's SOF. One correction uses what a
power meter does reveal: a rider asked for a large force who delivers clearly less than he
usually delivers of a request is at his true limit, so the delivered force *is* F_max;
the estimate is then raised to the SOF at which the nominal model gives that F_max (never
lowered), which keeps a weaker-than-nominal rider from being over-asked for long. "Clearly
less" is relative to the rider's usual execution (the mean and spread of delivered / requested
on requests well below the limit, tracked online), so a rider who always under-delivers by a
bias, or with noise, is not mistaken for a tired one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ebike_ocp.model import (
    dsof_dt_per_s,
    dynamic_force_limit_n,
    sof_from_f_max_iso,
    threshold_force_n,
)
from ebike_ocp.params import Rider


@dataclass
class SofEstimator:
    """Fatigue model on measured force, nominal ``rider``.

    ``saturation_tol``: the smallest relative shortfall (below the usual execution) that counts
    as saturation, widened to three standard deviations of the execution noise; None: no
    correction. ``learn_below``: requests below this fraction of the estimated F_max (where no
    rider is at his limit) teach the execution statistics; those above it are checked, and
    ``persistence`` short steps in a row count as saturation (noise is not persistent).
    """

    rider: Rider
    sof: float = 0.0
    saturation_tol: float | None = 0.03
    learn_below: float = 0.6
    t_s: float | None = None
    f_applied_n: float = 0.0
    corrections: int = 0
    exec_mean: float = 1.0
    exec_var: float = 0.0
    exec_samples: int = 0
    persistence: int = 3
    _short_streak: int = 0
    EXEC_EMA = 0.01

    def advance(self, t_s: float) -> float:
        """Integrate up to ``t_s`` with the force applied since the last call; the estimate."""
        if self.t_s is not None:
            dt = t_s - self.t_s
            if dt > 0.0:
                f = self.f_applied_n
                mid = self.sof + 0.5 * dt * float(dsof_dt_per_s(self.sof, f, self.rider))
                self.sof = self.sof + dt * float(dsof_dt_per_s(mid, f, self.rider))
                self.sof = min(max(self.sof, 0.0), self.sof_max)
        self.t_s = t_s
        return self.sof

    def measure(self, f_delivered_n: float, f_requested_n: float, cadence_radps: float) -> None:
        """The force the rider delivers from now on (power meter), and what was asked of him."""
        self.f_applied_n = max(float(f_delivered_n), 0.0)
        tol = self.saturation_tol
        if tol is None or f_requested_n <= 1e-6:
            return
        f_lim = self.f_max_n(cadence_radps)
        ratio = f_delivered_n / f_requested_n
        if f_requested_n < self.learn_below * f_lim:
            a = max(self.EXEC_EMA, 1.0 / (self.exec_samples + 1))
            dev = ratio - self.exec_mean
            self.exec_mean += a * dev
            self.exec_var = (1.0 - a) * (self.exec_var + a * dev * dev)
            self.exec_samples += 1
            return
        tol_eff = max(tol, 3.0 * math.sqrt(self.exec_var))
        short = ratio < (1.0 - tol_eff) * self.exec_mean
        # saturation persists, noise does not: act on the third short step in a row
        self._short_streak = self._short_streak + 1 if short else 0
        if self._short_streak >= self.persistence:
            shape = 1.0 - cadence_radps / self.rider.omega_max_radps
            if shape <= 1e-3:
                return
            f_iso = f_delivered_n / shape
            sof_meas = float(sof_from_f_max_iso(f_iso, self.rider))
            if math.isfinite(sof_meas) and sof_meas > self.sof:
                self.sof = min(sof_meas, self.sof_max)
                self.corrections += 1

    @property
    def sof_max(self) -> float:
        """The estimate may exceed 1 (F_max_iso below the nominal F_th_iso: a rider weaker than
        the nominal model can describe); it stops where F_max_iso reaches zero. Planners clip
        it to [0, 1]."""
        r = self.rider
        return r.mvc_n / (r.mvc_n - threshold_force_n(r))

    def f_max_n(self, cadence_radps: float) -> float:
        """The dynamic force limit the estimate implies at ``cadence_radps``."""
        return float(dynamic_force_limit_n(self.sof, cadence_radps, self.rider))
