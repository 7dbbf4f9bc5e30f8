"""The critical-power rider's parameters, with their sources.

A critical-power (CP) rider is described by the figures a rider or coach knows: critical power
CP, the work capacity above it W', the peak (sprint) power P_max, the mass, and how much the
sustainable power falls on a long ride (the long-ride term A of the omni-domain power-duration
model, Puchowicz, Baker & Clarke 2020, and the late drop B of durable long-ride power,
:mod:`ebike_ocp.model.fatigue_decline`). The equations are in :mod:`ebike_ocp.model.critical_power`;
docs/model.md explains the choices.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

from ebike_ocp.errors import InputError
from ebike_ocp.params.components import RiderParameters, param, register_rider_parameters

# The omni-domain model's TCPmax: the duration up to which CP is sustainable before the long-ride
# decline sets in (Puchowicz et al. 2020 fix it at 30 min).
OMPD_TCP_MAX_S = 1800.0
MAX_DECLINE_PER_CP = 0.12  # the largest long-ride term A, as a fraction of CP
# The late drop of durable long-ride power (model/fatigue_decline.py): its time scale, and the
# largest B as a fraction of CP (the elite preset's is 0.31).
LATE_DECLINE_TIME_S = 10800.0
MAX_LATE_DECLINE_PER_CP = 0.4


_OWN = "rider's own figure (default: the trained-amateur preset's)"


@register_rider_parameters
@dataclass(frozen=True)
class CpRider(RiderParameters):
    """A rider of the critical-power / W' balance model (SI units): ``[rider] model =
    "critical-power"`` in a parameter file, or a rider file / preset (``--rider``)."""

    model: ClassVar[str] = "critical-power"
    # What the MPC identifies on the road (and the NLP takes as parameters).
    identified_fields: ClassVar[tuple[str, ...]] = ("cp_w", "w_prime_j")

    mass_kg: float = param(75.0, _OWN, lo=20.0, hi=250.0)
    cp_w: float = param(
        260.0, _OWN, lo=30.0, hi=700.0, doc="critical power CP"
    )
    w_prime_j: float = param(
        20000.0, _OWN, lo=1000.0, hi=100000.0,
        doc="work capacity above CP, W'",
    )
    p_max_w: float = param(
        1100.0, _OWN, lo=50.0, hi=3000.0, doc="peak (sprint) power P_max"
    )
    decline_w: float = param(
        18.0,
        "assumption: OmPD long-ride term A (Puchowicz et al. 2020), the trained-amateur "
        "preset's (docs/model.md)",
        lo=0.0, hi=200.0,
        doc="A: fall of sustainable power per e-fold of duration beyond decline_onset_s, W",
    )
    decline_onset_s: float = param(
        OMPD_TCP_MAX_S,
        "Puchowicz, Baker & Clarke 2020 (OmPD): TCPmax = 30 min",
        lo=60.0, hi=36000.0,
    )
    # Durable long-ride power (model/fatigue_decline.py): the late drop of CP past 2-4 h.
    late_decline_w: float = param(
        31.0,
        "assumption: the late drop B of CP (glycogen depletion, Coyle et al. 1986), the "
        "trained-amateur preset's 0.12 x CP, set so that the power for 8 h is at most 78 % "
        "and for 24 h at most 67 % of CP (docs/model.md, 'Durable long-ride power')",
        lo=0.0, hi=300.0,
        doc="B: how far the instantaneous CP falls late in a long ride (gamma(2) step), W",
    )
    late_decline_time_s: float = param(
        LATE_DECLINE_TIME_S,
        "assumption: tau = 3 h, the time to fatigue of trained cyclists at 71 % of VO2max "
        "without carbohydrate (Coyle et al. 1986, J Appl Physiol 61:165-172: 3 h; 4 h fed)",
        lo=1800.0, hi=86400.0,
        doc="tau: the time scale of the late drop (half of B is gone at 1.68 tau), s",
    )
    max_cadence_radps: float = param(
        25.0,
        "assumption: the cadence of zero torque of the linear torque-cadence relation of "
        "maximal cycling, ~240 rpm (Dorel et al. 2005, Eur J Appl Physiol 94:403-410: 230-250 "
        "rpm in trained cyclists)",
        lo=5.0, hi=40.0,
        doc="omega_0: with P_max at omega_0 / 2 it sets the largest pedal force, "
            "4 P_max / (crank length omega_0), the force limit near standstill, rad/s",
    )
    power_smoothing_w: float = param(
        10.0,
        "numerical: width of the smooth max(P - CP, 0) in the W' balance for a symbolic "
        "caller without the NLP's lift (the NLP lifts the kink, numpy evaluates it exactly); "
        "it can only add fatigue, never remove it",
        lo=0.0, lo_open=True, hi=50.0,
    )

    def __post_init__(self) -> None:
        validate_cp_rider(self)

    def disturbed_fields(self, fatigue_k_factor: float, recovery_r_factor: float,
                         mvc_factor: float) -> dict[str, float]:
        """What the factors mean for this model: strength (the MVC factor) scales CP and
        P_max, faster fatigue (the k factor) shrinks W' (W' / k factor); recovery below CP
        follows from CP and W' (the R factor has no counterpart)."""
        return {"cp_w": self.cp_w * mvc_factor, "p_max_w": self.p_max_w * mvc_factor,
                "w_prime_j": self.w_prime_j / fatigue_k_factor}

    def to_dict(self) -> dict[str, float]:
        return {f.name: float(getattr(self, f.name)) for f in dataclasses.fields(self)}


def _check(where: str, value: object, f: dataclasses.Field) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"{where} must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise InputError(f"{where} must be finite, got {value!r}")
    lo, hi = f.metadata.get("lo"), f.metadata.get("hi")
    if lo is not None and (x <= lo if f.metadata.get("lo_open") else x < lo):
        op = ">" if f.metadata.get("lo_open") else ">="
        raise InputError(f"{where} must be {op} {lo:g}, got {value!r}")
    if hi is not None and x > hi:
        raise InputError(f"{where} must be <= {hi:g}, got {value!r}")
    return x


def validate_cp_rider(r: CpRider, origin: str = "rider") -> None:
    """Each field in its range, then the relations between them; InputError names the field."""
    # CasADi symbols and numpy arrays (an NLP's parameters, the estimator's bank of riders)
    # are not validated here: their caller owns them.
    if not all(isinstance(getattr(r, f.name), int | float) for f in dataclasses.fields(r)):
        return
    for f in dataclasses.fields(r):
        _check(f"{origin}.{f.name}", getattr(r, f.name), f)
    if r.p_max_w <= r.cp_w:
        raise InputError(
            f"{origin}.p_max_w ({r.p_max_w:g}) must be above {origin}.cp_w ({r.cp_w:g})"
        )
    # The decline must leave most of CP after a day of riding: A <= 0.12 CP leaves 42 % of it
    # after 24 h (the presets span A = 0.04 CP, elite, to 0.09 CP, recreational).
    if r.late_decline_w > MAX_LATE_DECLINE_PER_CP * r.cp_w:
        raise InputError(
            f"{origin}.late_decline_w ({r.late_decline_w:g}) is too large: at most "
            f"{MAX_LATE_DECLINE_PER_CP:g} x {origin}.cp_w = "
            f"{MAX_LATE_DECLINE_PER_CP * r.cp_w:.1f} W"
        )
    if r.decline_w > MAX_DECLINE_PER_CP * r.cp_w:
        raise InputError(
            f"{origin}.decline_w ({r.decline_w:g}) is too large: at most "
            f"{MAX_DECLINE_PER_CP:g} x {origin}.cp_w = {MAX_DECLINE_PER_CP * r.cp_w:.1f} W"
        )


#: The most a human rider's figures reach per kilogram of body mass: CP above 7 W/kg is beyond
#: the world's best (professional road cyclists 5.5-6.4 W/kg: Leo et al. 2022, Eur J Appl
#: Physiol 122:301-316), a 5-s peak above 30 W/kg beyond track sprinters' (about 24-25 W/kg
#: world class: Allen & Coggan 2010, power profile table). A rider file beyond them is a typo
#: or a unit slip (a plan for it would ask a human for what no human holds).
MAX_CP_W_PER_KG = 7.0
MAX_PEAK_W_PER_KG = 30.0


def check_humanly_possible(r: CpRider, origin: str = "rider") -> None:
    """InputError if a user's rider ``r`` (a rider file, a parameter file's [rider] table)
    holds more power per kilogram than any human (:data:`MAX_CP_W_PER_KG`,
    :data:`MAX_PEAK_W_PER_KG`). Not in :func:`validate_cp_rider`: a disturbed plant rider
    (an MPC scenario's MVC +20 % on the elite) may go past them on purpose."""
    for name, value, top in (("cp_w", r.cp_w, MAX_CP_W_PER_KG),
                             ("p_max_w", r.p_max_w, MAX_PEAK_W_PER_KG)):
        per_kg = value / r.mass_kg
        if per_kg > top:
            raise InputError(
                f"{origin}.{name} = {value:g} W is {per_kg:.1f} W/kg at {origin}.mass_kg = "
                f"{r.mass_kg:g} kg: beyond any human (at most {top:g} W/kg)")

