"""Durable long-ride power: the late decline of the CP rider's sustainable power past 2-4 h.

OmPD's long-ride term (``critical_power.pd_decline_w``, A ln(T / 30 min)) fits the 30 min to
4 h that riders' own files cover, but it falls too slowly after: with the presets' A the trained
amateur held 80 % of CP for 9.3 h and the elite 85 % for 21.7 h, where real riders hold about
70-75 % of FTP over an Ironman bike leg, about 67 % over 12 h and about 66 % over 24 h (issue 23;
docs/model.md, "Durable long-ride power"). The missing fall is the one the durability literature
attributes to glycogen depletion and accumulated work (Coyle et al. 1986, J Appl Physiol
61:165-172: trained cyclists at 71 % of VO2max fatigued after 3 h without carbohydrate, 4 h
with; Maunder et al. 2021, Sports Med 51:1619-1628; Spragg et al. 2023, Eur J Sport Sci
23:489-498): a drop of the instantaneous critical power that sets in over the first hours and
then levels off, the rider riding on fat.

The late term is a drop c(t) of the instantaneous CP, a smooth step of height B (``late_decline_w``)
with time scale tau (``late_decline_time_s``): the gamma(2) distribution function

    c(t)  = B (1 - (1 + x) e^(-x)),                x = t / tau        (CP(t) falls by c(t))
    D2(T) = (1/T) int_0^T c(t) dt = B (1 - (2 - (2 + x) e^(-x)) / x),   x = T / tau

so that the running mean of CP(t) falls by D2(T) on top of OmPD's term: the same construction as
``critical_power`` uses for A (CP(t) = CP - d/dt[t D(t)]). c is nondecreasing in t (c' = B x e^(-x)
/ tau >= 0), so CP(t) stays nonincreasing and the proof that no ride beats the power-duration curve
(docs/model.md) still holds. c starts quadratically (c(1 h) = 0.045 B for tau = 3 h), so the 20-min
to 1-h power a rider tests (CP, FTP) is unchanged to within 1 %.

*Wiring* (in ``model/critical_power.py``): the rider's CP(t) and decline add this module's
terms,

    pd_decline_w(T, r)  = <OmPD term> + late_decline_w(T, r)
    cp_at_time_w(t, r)  = <CP - OmPD drop> - late_cp_drop_w(t, r)

and nothing else changes: ``mean_cp_w``, ``power_duration_w``, ``available_power_w``,
``dsof_dt_per_s``, ``w_bal_series_j``, ``sof_step`` and the rider interface all go through those
two functions. Riders without the fields (``getattr`` default 0) keep the OmPD curve.

Every function takes numbers, numpy arrays or CasADi symbols (through :mod:`model.backend`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ebike_ocp.model.backend import exp, is_symbolic

# Below this x = T / tau the mean's closed form loses digits to cancellation (2 - (2 + x) e^-x is
# x - x^3/6 + ...): its series is used instead (numpy), exact to 1e-12 relative there.
_SERIES_X = 1e-3


def _b_tau(r: Any) -> tuple[Any, Any]:
    return getattr(r, "late_decline_w", 0.0), getattr(r, "late_decline_time_s", 10800.0)


def late_cp_drop_w(t_s: Any, r: Any) -> Any:
    """c(t), W: how much the late term lowers the instantaneous CP after ``t_s`` s of riding
    (nondecreasing from 0 to B)."""
    b, tau = _b_tau(r)
    x = t_s / tau
    return b * (1.0 - (1.0 + x) * exp(-x))


def late_decline_w(duration_s: Any, r: Any) -> Any:
    """D2(T), W: how much the late term lowers the power sustainable for ``duration_s`` s (the
    running mean of :func:`late_cp_drop_w`)."""
    b, tau = _b_tau(r)
    x = duration_s / tau
    if is_symbolic(x):
        # the NLP evaluates it at ride times (minutes to hours: x >= 1e-2), far from 0
        return b * (1.0 - (2.0 - (2.0 + x) * exp(-x)) / x)
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < _SERIES_X
    xs = np.where(small, 1.0, x)
    closed = 1.0 - (2.0 - (2.0 + xs) * np.exp(-xs)) / xs
    series = x * x / 6.0 - x ** 3 / 12.0  # 1 - (x - x^3/6 + x^4/12)/x to O(x^4)
    out = b * np.where(small, series, closed)
    return out if out.ndim else float(out)
