"""The motor and battery behind one small interface, and the registry of motor models.

The methods talk to the drive only through :class:`MotorModel`: the motor's power limits at
the wheel (which may depend on speed and on the rider's power: an assist cut-off speed, an
assist ratio, pedal-required assist), the battery power the motor draws or returns (Eq. 6's
input), dSOC/dt and the actuator clipping the simulator, the MPC plant and the wind estimator
share. Bound to the parameter set; every method works on numpy arrays and CasADi symbols alike
unless it says otherwise.

A new model: a file in ``model/`` with a subclass decorated ``@register_motor_model``, a
parameter dataclass decorated ``@register_motor_parameters`` with the same ``model`` name,
imported by ``model/__init__.py``. See docs/model.md, "Adding a rider or motor model".
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from ebike_ocp.errors import named
from ebike_ocp.model.assist import (
    assist_speed_factor,
    has_speed_cutoff,
    limits_ratio,
    motor_limit_w,
    ratio_margin_w,
)
from ebike_ocp.model.backend import fmax, is_symbolic
from ebike_ocp.model.battery import (
    battery_current_a,
    battery_power_split_w,
    dsoc_dt_per_s,
    energy_capacity_j,
)
from ebike_ocp.params import Motor, Params


def no_drive(p_motoring_max_w: float, p_regen_max_w: float) -> bool:
    """True for a motor that can neither motor nor regenerate (both limits, W, 0 or less): a
    bicycle. The one test of it (the NLP's IPOPT options, the heat figures of any plan)."""
    return p_motoring_max_w <= 0.0 and p_regen_max_w <= 0.0


class MotorModel(ABC):
    """A motor with its battery, bound to the parameters ``p`` (section ``p.motor``)."""

    name: ClassVar[str]
    limits_depend_on_state: ClassVar[bool] = False
    """False if the limits are the constant box bounds ``p_motoring_max_w`` and
    ``p_regen_max_w`` (then the NLP and DP need no path constraint for them)."""

    def __init__(self, p: Params) -> None:
        self.p = p
        self.section = p.motor

    @abstractmethod
    def motoring_limit_w(self, v_mps: Any, p_rider_w: Any) -> Any:
        """The largest assist at the wheel, W (>= 0), at this speed and rider crank power."""

    @abstractmethod
    def regen_limit_w(self, v_mps: Any) -> Any:
        """The largest regeneration at the wheel, W (>= 0; 0: the motor does not regenerate)."""

    def command_fade(self, v_mps: Any) -> Any:
        """The fraction of a motoring command the drive delivers at speed ``v_mps``, -
        (numpy or CasADi). 1: none; an e-bike's assist cut-off fades it to 0. The NLP carries
        such a limit in its dynamics (the command times this), not as a path constraint."""
        return 1.0

    def faded_command_w(self, p_em_w: Any, v_mps: Any) -> Any:
        """The motor's power at the wheel, W, for the command ``p_em_w`` (> 0 assist, < 0
        regeneration) at speed ``v_mps``, m/s (numpy or CasADi): an assist faded by
        :meth:`command_fade`, a regeneration as commanded."""
        faded = p_em_w * self.command_fade(v_mps)
        if is_symbolic(p_em_w, v_mps):
            return ca.if_else(p_em_w > 0.0, faded, p_em_w)
        return np.where(p_em_w > 0.0, faded, p_em_w)

    @property
    def fades_with_speed(self) -> bool:
        """True if :meth:`command_fade` is not 1 everywhere (an assist cut-off)."""
        return False

    def command_margins_w(self, p_command_w: Any, p_rider_w: Any, ratio: Any) -> list[Any]:
        """Limits of the motoring command that depend on the rider's power, as margins, W
        (>= 0 where they hold; numpy or CasADi); ``ratio`` is the interval's assist ratio
        (an NLP parameter: the assist mode may change from section to section). None here."""
        return []

    @property
    def p_motoring_max_w(self) -> float:
        """The motoring limit in any condition, W (box bound)."""
        return float(self.section.p_motoring_max_w)

    @property
    def p_regen_max_w(self) -> float:
        """The regeneration limit in any condition, W (box bound)."""
        return float(self.section.p_regen_max_w)

    def clip_to_limits_w(self, p_em_w: float, v_mps: float, p_rider_w: float) -> float:
        """A motor power request at the wheel clipped to the motor's limits, W (scalars)."""
        return min(max(float(p_em_w), -float(self.regen_limit_w(v_mps))),
                   float(self.motoring_limit_w(v_mps, p_rider_w)))

    def clip_w(self, p_em_w: float, v_mps: float, p_rider_w: float, soc: float) -> float:
        """The motor power at the wheel the drive actually delivers for a request ``p_em_w``,
        W (scalars): inside the limits, none from an empty battery, no regeneration into a
        full one (``model.actuators.clip_actuators`` calls it for the simulator)."""
        pem = self.clip_to_limits_w(p_em_w, v_mps, p_rider_w)
        if (pem > 0.0 and soc <= 1e-12) or (pem < 0.0 and soc >= 1.0 - 1e-12):
            pem = 0.0
        return pem

    # -- the battery (Eq. 6) -----------------------------------------------------------------

    def battery_power_split_w(self, p_motoring_w: Any, p_generating_w: Any) -> Any:
        """Battery power, W (> 0 discharging), of separate motoring and generating powers."""
        return battery_power_split_w(p_motoring_w, p_generating_w, self.p)

    def battery_power_w(self, p_em_w: Any) -> Any:
        """Battery power, W (> 0 discharging), for the motor's power at the wheel."""
        return self.battery_power_split_w(fmax(p_em_w, 0.0), fmax(-p_em_w, 0.0))

    def battery_current_a(self, p_batt_w: Any) -> Any:
        """Battery current, A (> 0 discharging), for terminal power ``p_batt_w``."""
        return battery_current_a(p_batt_w, self.p)

    def dsoc_dt_per_s(self, p_batt_w: Any) -> Any:
        """dSOC/dt, 1/s, at terminal power ``p_batt_w``."""
        return dsoc_dt_per_s(p_batt_w, self.p)

    def energy_capacity_j(self) -> float:
        """The battery's nominal energy, J."""
        return energy_capacity_j(self.p)


MOTOR_MODELS: dict[str, type[MotorModel]] = {}
"""Motor model implementations by name (the ``model`` of a motor parameter section)."""


def register_motor_model(cls: type[MotorModel]) -> type[MotorModel]:
    """Class decorator: make a :class:`MotorModel` selectable by its ``name``."""
    MOTOR_MODELS[cls.name] = cls
    return cls


@register_motor_model
class HubMotor(MotorModel):
    """The paper's hub motor (Table II): constant motoring and regeneration limits, whatever
    the speed and the rider's effort."""

    name = "hub"
    section: Motor  # the hub model's parameter section (params.Motor)

    def motoring_limit_w(self, v_mps: Any, p_rider_w: Any) -> Any:
        """The peak power; with an e-bike class's rules (``model.assist``: cut-off, assist
        ratio, pedal-required) the limit at this speed and rider power (numpy only then)."""
        if not (has_speed_cutoff(self.section) or limits_ratio(self.section)):
            return self.section.p_motoring_max_w
        return motor_limit_w(v_mps, p_rider_w, self.p)

    def regen_limit_w(self, v_mps: Any) -> Any:
        return self.section.p_regen_max_w

    def command_fade(self, v_mps: Any) -> Any:
        """The e-bike's assist cut-off (1 on the paper's bike): ``model.assist``."""
        if not has_speed_cutoff(self.section):
            return 1.0
        return assist_speed_factor(v_mps, self.section)

    @property
    def fades_with_speed(self) -> bool:
        return has_speed_cutoff(self.section)

    def command_margins_w(self, p_command_w: Any, p_rider_w: Any, ratio: Any) -> list[Any]:
        """The assist ratio on a pedelec or with an assist mode (none on the paper's bike)."""
        return ratio_margin_w(p_command_w, p_rider_w, ratio, self.p)


def motor_model(p: Params) -> MotorModel:
    """The motor model of ``p.motor``, bound to ``p``."""
    cls = named(MOTOR_MODELS, p.motor.model, "no motor model {name!r} (known: {known})",
                error=ValueError)
    return cls(p)
