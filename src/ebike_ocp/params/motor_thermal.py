"""The motor's heat: a lumped thermal model's parameters, with their sources (issue 23, item 4).

A drive's continuous rating is the power it delivers indefinitely without overheating; above
it the windings heat, and the controller derates the current as they do (one open firmware cuts
current linearly from 75 to 85 degC: issue 23). The equations are in
:mod:`ebike_ocp.model.motor_thermal`. The figures are the motor section's ``thermal_*`` fields
(``params.components.Motor``; each e-bike class sets its own, with sources, in
``params.ebike``). Every figure but the thresholds is an **assumption** (no e-bike maker
publishes its motors' thermal time constants): marked so in its source.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ebike_ocp.errors import InputError
from ebike_ocp.params.components import Motor

# MotorThermal's figures as fields of the motor section (sourced there, overridable from TOML)
FIELDS = {"ambient_c": "thermal_ambient_c", "derate_start_c": "thermal_derate_start_c",
          "cutoff_c": "thermal_cutoff_c", "time_constant_s": "thermal_time_constant_s"}


@dataclass(frozen=True)
class MotorThermal:
    """A single-node thermal model of the motor: temperature rise over ambient that settles,
    with time constant ``time_constant_s``, at ``rating_rise_k`` x (P / P_rated)^2 (losses
    grow with the square of the current, and the current with the power at a given speed)."""

    ambient_c: float = 25.0
    derate_start_c: float = 75.0
    cutoff_c: float = 85.0
    time_constant_s: float = 1200.0

    def __post_init__(self) -> None:
        for name in ("ambient_c", "derate_start_c", "cutoff_c", "time_constant_s"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise InputError(f"motor thermal {name} must be a finite number, got {v!r}")
        if not self.ambient_c < self.derate_start_c < self.cutoff_c:
            raise InputError("motor thermal temperatures must rise: ambient_c < derate_start_c "
                             f"< cutoff_c, got {self.ambient_c:g}, {self.derate_start_c:g}, "
                             f"{self.cutoff_c:g}")
        if self.time_constant_s <= 0.0:
            raise InputError(f"motor thermal time_constant_s must be > 0, got "
                             f"{self.time_constant_s:g}")

    @classmethod
    def of(cls, m: Motor) -> MotorThermal:
        """The thermal model of motor section ``m`` (its ``thermal_*`` fields)."""
        return cls(**{k: float(getattr(m, f)) for k, f in FIELDS.items()})

    @property
    def rating_rise_k(self) -> float:
        """The steady temperature rise at the continuous rating, K."""
        return self.derate_start_c - self.ambient_c

    def to_dict(self) -> dict[str, float]:
        return {"ambient_c": self.ambient_c, "derate_start_c": self.derate_start_c,
                "cutoff_c": self.cutoff_c, "time_constant_s": self.time_constant_s,
                "rating_rise_k": self.rating_rise_k}


DEFAULT_MOTOR_THERMAL = MotorThermal.of(Motor())


def sources() -> dict[str, str]:
    """Where each figure of the default motor comes from (an e-bike class's own sources are
    in ``EbikeClass.sources``)."""
    own = {f.name: f.metadata["source"] for f in dataclasses.fields(Motor)}
    src = {k: own[f] for k, f in FIELDS.items()}
    src["rating_rise_k"] = ("assumption: the continuous rating is the power held indefinitely "
                            "with the windings at the derate onset (rise = derate_start_c - "
                            "ambient_c)")
    return src


SOURCES = sources()
