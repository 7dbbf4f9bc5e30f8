"""Parameter dataclasses of the rider, the bicycle, its drivetrain, battery and motor.

Every field carries its unit in its name (or, for dimensionless ones, in its docstring) and,
in its metadata, where the value comes from: ``"paper, Table I"`` for the paper's values,
``"assumption: ..."`` for what the paper does not give. ``docs/model.md`` lists them all.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

RPM_TO_RADPS = 2.0 * math.pi / 60.0


def param(
    default: Any,
    source: str,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    doc: str = "",
    allow_inf: bool = False,
) -> Any:
    """A dataclass field with its source and the interval a valid value lies in.

    ``lo``/``hi`` are inclusive bounds unless ``lo_open`` (then the value must be > lo);
    ``allow_inf``: +inf is a valid value (meaning "no such limit", e.g. no assist cut-off).
    Boolean and string defaults make boolean and string fields.
    """
    return field(
        default=default,
        metadata={"source": source, "lo": lo, "hi": hi, "lo_open": lo_open, "doc": doc,
                  "allow_inf": allow_inf},
    )


def param_list(
    default: tuple[Any, ...], source: str, doc: str = "", *, kind: str = "number",
    allow_empty: bool = False,
) -> Any:
    """A tuple-valued field, e.g. chainring teeth: numbers in (0, 100] (``kind="number"``) or
    non-empty strings (``kind="str"``); ``allow_empty``: the empty list is valid."""
    return field(
        default=default,
        metadata={"source": source, "lo": 0.0, "hi": 100.0, "lo_open": True, "doc": doc,
                  "kind": kind, "allow_empty": allow_empty},
    )


class RiderParameters:
    """What every rider's parameter section has, whatever its fatigue model.

    ``model`` names the rider model (``model.rider.rider_model`` finds its implementation);
    ``identified_fields`` are the parameters the MPC identifies on the road and the NLP can
    take as parameters (as factors of the nominal values). Every section has ``mass_kg`` and
    ``p_max_w`` (the box bound on the rider's crank power, W).
    """

    model: ClassVar[str]
    identified_fields: ClassVar[tuple[str, ...]]
    mass_kg: float
    p_max_w: float

    def disturbed_fields(self, fatigue_k_factor: float, recovery_r_factor: float,
                         mvc_factor: float) -> dict[str, float]:
        """The fields of a rider who tires ``fatigue_k_factor`` times as fast, recovers
        ``recovery_r_factor`` times as fast and is ``mvc_factor`` times as strong, in this
        model's own terms (the MPC's disturbance scenarios): each model says what the three
        factors mean for it."""
        raise NotImplementedError(f"{self.model}: no disturbance scenarios")


class MotorParameters:
    """What every motor/battery parameter section has, whatever its model: ``model`` names
    the implementation (``model.motor.motor_model``), ``p_motoring_max_w`` and
    ``p_regen_max_w`` bound the motor's power at the wheel in any condition (box bounds of
    the NLP, grids of the DP) and ``efficiency`` is the motor's between wheel and battery."""

    model: ClassVar[str]
    p_motoring_max_w: float
    p_regen_max_w: float
    efficiency: float


RIDER_PARAMETER_CLASSES: dict[str, type] = {}
"""Rider parameter sections by model name (``[rider] model = "..."`` in a TOML file)."""
MOTOR_PARAMETER_CLASSES: dict[str, type] = {}
"""Motor parameter sections by model name (``[motor] model = "..."``)."""


def register_rider_parameters(cls: type) -> type:
    """Class decorator: make a rider parameter section selectable by its ``model`` name."""
    RIDER_PARAMETER_CLASSES[cls.model] = cls
    return cls


def register_motor_parameters(cls: type) -> type:
    """Class decorator: make a motor parameter section selectable by its ``model`` name."""
    MOTOR_PARAMETER_CLASSES[cls.model] = cls
    return cls


@register_rider_parameters
@dataclass(frozen=True)
class Rider(RiderParameters):
    """The rider: mass, the fatigue model of Sec. II-B, and the power limit of Table II."""

    model: ClassVar[str] = "force-fatigue"
    identified_fields: ClassVar[tuple[str, ...]] = (
        "fatigue_k_per_s", "recovery_r_per_s", "mvc_n"
    )

    mass_kg: float = param(81.6, "paper, Table I (measured)", lo=0.0, hi=300.0, lo_open=True)
    fatigue_k_per_s: float = param(
        0.0153, "paper, Sec. II-B", lo=0.0, hi=1.0, lo_open=True, doc="fatigue coefficient k"
    )
    recovery_r_per_s: float = param(
        0.0063, "paper, Sec. II-B", lo=0.0, hi=1.0, lo_open=True, doc="recovery coefficient R"
    )
    mvc_n: float = param(
        1000.0, "paper, Sec. II-B", lo=0.0, hi=10000.0, lo_open=True,
        doc="maximum voluntary contraction",
    )
    omega_max_radps: float = param(
        20.0, "paper, Sec. II-B", lo=0.0, hi=50.0, lo_open=True,
        doc="cadence at which the available dynamic force vanishes (Eq. 5)",
    )
    p_max_w: float = param(500.0, "paper, Table II", lo=0.0, hi=3000.0, lo_open=True)

    def disturbed_fields(self, fatigue_k_factor: float, recovery_r_factor: float,
                         mvc_factor: float) -> dict[str, float]:
        """The paper's k, R and MVC scaled by the factors themselves."""
        return {"fatigue_k_per_s": self.fatigue_k_per_s * fatigue_k_factor,
                "recovery_r_per_s": self.recovery_r_per_s * recovery_r_factor,
                "mvc_n": self.mvc_n * mvc_factor}


# The paper rider's fatigue parameters that vary from rider to rider (the MPC identifies them).
RIDER_FATIGUE_FIELDS = Rider.identified_fields


def scaled_rider(nominal: Any, factors: Any) -> Any:
    """``nominal`` with its ``identified_fields`` (the paper's rider: k, R and MVC) multiplied
    by ``factors[0..]``: numbers, numpy arrays (a bank of riders evaluated at once) or CasADi
    symbols (the NLP's rider parameters). Not validated: the caller owns the values."""
    fields = type(nominal).identified_fields
    return dataclasses.replace(
        nominal, **{f: getattr(nominal, f) * factors[i] for i, f in enumerate(fields)}
    )


@dataclass(frozen=True)
class Bike:
    """The bicycle's mass, resistances and crank geometry (Table I)."""

    mass_kg: float = param(19.0, "paper, Table I (measured)", lo=0.0, hi=100.0, lo_open=True)
    rolling_resistance: float = param(
        0.0032, "paper, Table I (Wilson, Table 6.4)", lo=0.0, hi=0.1, doc="coefficient mu, -"
    )
    drag_coefficient: float = param(
        0.9, "paper, Table I (Wilson, Table 5.1)", lo=0.0, hi=3.0, doc="C_d, -"
    )
    frontal_area_m2: float = param(0.4, "paper, Table I (Wilson, Table 5.1)", lo=0.0, hi=3.0)
    wheel_radius_m: float = param(0.35, "paper, Table I (measured)", lo=0.0, hi=1.0, lo_open=True)
    crank_length_m: float = param(0.1725, "paper, Table I (measured)", lo=0.0, hi=0.3,
                                   lo_open=True)
    drivetrain_efficiency: float = param(
        0.95, "paper, Table I (Wilson, Table 9.4)", lo=0.0, hi=1.0, lo_open=True, doc="eta_g, -"
    )


#: The drivetrain models, the one registry of the choice (the DP's and the simulator's
#: ``drivetrain``, the checks' ``model``): "gears", the real cassette and the shifting rule;
#: "smooth", its smooth twin (the NLP's). ``model.drivetrain.CADENCE_MODELS`` maps each name
#: to its cadence; here, in the light parameters, so that settings check a name without
#: importing the model.
DRIVETRAIN_MODELS = ("gears", "smooth")


@dataclass(frozen=True)
class Drivetrain:
    """Gears and the shifting rule (the paper's gear model, from its ref. [6], is not given).

    The simulator and the DP use the real gears: the rider picks the gear whose cadence is
    closest to ``preferred_cadence_radps``; below the speed at which the lowest gear gives that
    cadence, cadence falls with speed. The NLP uses a smooth version of the same rule
    (``model.drivetrain``).
    """

    chainring_teeth: tuple[float, ...] = param_list(
        (50.0, 34.0), "assumption: a compact road double, as on the paper's road-style test bike"
    )
    cassette_teeth: tuple[float, ...] = param_list(
        (11.0, 12.0, 13.0, 14.0, 15.0, 17.0, 19.0, 21.0, 24.0, 27.0, 30.0, 32.0),
        "assumption: an 11-32 twelve-sprocket cassette",
    )
    preferred_cadence_radps: float = param(
        90.0 * RPM_TO_RADPS,
        "assumption: 90 rpm, the cadence trained riders choose at endurance power "
        "(at 70 rpm, 500 W lasts the 2 minutes the paper reports; see docs/model.md)",
        lo=0.0, hi=30.0, lo_open=True,
    )
    cadence_smoothing_radps: float = param(
        0.3, "numerical: width of the smooth min in the NLP's cadence model", lo=0.0, hi=10.0,
        lo_open=True,
    )


@dataclass(frozen=True)
class Battery:
    """The battery of Eq. 6; the paper names only a '26 V BionX Li-ion module'."""

    open_circuit_voltage_v: float = param(
        26.0, "paper, Sec. V (26 V BionX module)", lo=1.0, hi=200.0
    )
    internal_resistance_ohm: float = param(
        0.1,
        "assumption: 7s4p 18650 pack at ~55 mOhm per cell plus wiring (7 x 0.055 / 4 = 0.1 Ohm)",
        lo=1e-3, hi=10.0,
        doc="no real pack with its wiring has less than 1 mOhm",
    )
    capacity_ah: float = param(
        9.6, "assumption: the BionX 26 V pack is sold as 9.6 Ah / 250 Wh", lo=0.0, hi=200.0,
        lo_open=True,
    )


@register_motor_parameters
@dataclass(frozen=True)
class Motor(MotorParameters):
    """The motor: power limits, efficiency and the rules of its e-bike class.

    The paper's hub motor (Table II) assists and regenerates at any speed. Real e-bike classes
    (``params.ebike``) add an assist cut-off speed, pedal-required assistance with a largest
    assist ratio, assist modes, and drives that cannot regenerate; the math is
    ``model.assist``, the motor model ``model.motor.HubMotor`` (with the defaults, the
    paper's motor exactly). Power is at the wheel; an assist ratio is motor power over the
    rider's power at the wheel (eta_g P_rider), which for a mid-drive is the ratio of the two
    crank powers the manufacturers quote.
    """

    model: ClassVar[str] = "hub"

    p_motoring_max_w: float = param(
        800.0, "paper, Table II", lo=0.0, hi=20000.0,
        doc="peak motor power at the wheel, the cap at every instant",
    )
    p_regen_max_w: float = param(
        800.0, "paper, Table II (P_gen_max = -800 W; stored as a magnitude)", lo=0.0,
        hi=20000.0, doc="largest regeneration power; 0: the drive cannot regenerate",
    )
    efficiency: float = param(
        0.85, "assumption: typical of a geared/direct-drive hub motor with its controller",
        lo=0.0, hi=1.0, lo_open=True,
    )
    p_rated_w: float = param(
        800.0,
        "assumption: the paper gives only the 800 W limit, taken as the rating",
        lo=0.0, lo_open=True, hi=20000.0,
        doc="continuous rated power (the regulated figure): held indefinitely, the windings "
        "settle at thermal_derate_start_c (model.motor_thermal)",
    )
    # The motor's heat (model/motor_thermal.py): one thermal node over the ambient air. It can
    # bind only where the peak is above the rating (model.motor_thermal.heat_can_bind).
    thermal_ambient_c: float = param(
        25.0, "assumption: a mild day's air, 25 degC", lo=-40.0, hi=50.0,
        doc="air temperature around the motor; the windings start at it, degC",
    )
    thermal_derate_start_c: float = param(
        75.0, "an open e-bike firmware cuts the motor current linearly from 75 degC winding "
        "temperature (issue 23)", lo=0.0, hi=250.0,
        doc="winding temperature at which the drive starts to derate its power, degC",
    )
    thermal_cutoff_c: float = param(
        85.0, "the same firmware's zero current at 85 degC (issue 23)", lo=0.0, hi=250.0,
        doc="winding temperature at which the derate reaches zero power, degC",
    )
    thermal_time_constant_s: float = param(
        1200.0, "assumption: 20 min, a small geared hub or mid-drive's winding-to-air time "
        "constant (the order Grin Technologies' motor simulator models for hub motors; no "
        "e-bike maker publishes it)", lo=60.0, hi=36000.0,
        doc="time constant of the windings' temperature, s",
    )
    assist_cutoff_kmh: float = param(
        math.inf, "paper: the research bike assists at any speed (inf: no cut-off)",
        lo=0.0, lo_open=True, hi=200.0, allow_inf=True,
        doc="speed at which assistance has ended, km/h (people quote it so)",
    )
    assist_taper_kmh: float = param(
        2.0,
        "assumption: assistance fades over the last ~2 km/h below the cut-off, as typical "
        "mid-drives do (the EU text: 'progressively reduced and finally cut off')",
        lo=0.0, lo_open=True, hi=50.0,
        doc="width of the fade below the cut-off, km/h (also the NLP's smoothing)",
    )
    pedal_required: bool = param(
        False, "paper: the research bike's motor is commanded freely (False: throttle)",
        doc="true: the motor assists only while the rider pedals, at most "
        "assist_ratio_max times the rider's power",
    )
    assist_ratio_max: float = param(
        math.inf, "paper: a free split of rider and motor power (inf: no ratio limit)",
        lo=0.0, lo_open=True, hi=100.0, allow_inf=True,
        doc="largest motor power over the rider's power at the wheel, -",
    )
    assist_mode_names: tuple[str, ...] = param_list(
        (), "paper: no assist modes", kind="str", allow_empty=True,
        doc="the modes the display offers, weakest first",
    )
    assist_mode_ratios: tuple[float, ...] = param_list(
        (), "paper: no assist modes", allow_empty=True,
        doc="each mode's assist ratio (motor power over rider power), -",
    )
    assist_mode: str = param(
        "", "choice: '' a free split (up to assist_ratio_max); a mode name: that mode all "
        "the way; 'auto': the plan picks a mode per section",
    )


@dataclass(frozen=True)
class Environment:
    """Air, gravity and wind (wind is one of the limits the paper names)."""

    air_density_kgpm3: float = param(
        1.2, "assumption: ~20 degC near sea level", lo=0.1, hi=2.0
    )
    gravity_mps2: float = param(9.81, "standard", lo=1.0, hi=30.0)
    wind_speed_mps: float = param(0.0, "assumption: still air, as in the paper", lo=0.0,
                                  hi=60.0)
    wind_from_deg: float = param(
        0.0, "direction the wind blows FROM, degrees clockwise from north", lo=-360.0, hi=360.0
    )
    air_speed_smoothing_mps: float = param(
        0.05, "numerical: width of the smooth |v_air| in the drag force", lo=0.0, hi=5.0,
        lo_open=True,
    )


@dataclass(frozen=True)
class Limits:
    """Speed limits (Table II) and the brake force range."""

    v_max_mps: float = param(14.0, "paper, Table II", lo=0.0, hi=50.0, lo_open=True)
    v_min_mps: float = param(
        1.0,
        "assumption: the spatial-domain NLP needs v > 0; below ~1 m/s a bicycle is walked",
        lo=0.0, hi=20.0, lo_open=True,
    )
    brake_max_n: float = param(2000.0, "assumption: more than any descent here needs", lo=0.0,
                               hi=50000.0)
    # A plan a rider can follow (issue 23, item 5; docs/model.md, "A plan a rider can follow"):
    # the NLP's rider power changes by at most this between neighbouring intervals where the
    # grade changes by less than 1 point, and on a climb (over 2 %) rider and motor together
    # deliver at least climb_min_power_w. inf / 0: off (the plan the optimum gives).
    rider_step_max_w: float = param(
        math.inf, "choice: inf, no limit (the fastest plan); issue 23 asks for 50 W between "
        "neighbouring rows for a plan a rider can follow", lo=1.0, hi=2000.0,
        allow_inf=True,
        doc="largest change of rider power between neighbouring intervals of steady grade, W",
    )
    climb_min_power_w: float = param(
        0.0, "choice: 0, none; issue 23 asks that rider and motor never both drop to zero on a "
        "climb", lo=0.0, hi=1000.0,
        doc="least rider + motor power on a climb steeper than 2 %, W",
    )


@dataclass(frozen=True)
class InitialState:
    """The state at the start of the route."""

    v_mps: float = param(5.0, "assumption: rolling start", lo=0.0, hi=50.0, lo_open=True)
    sof: float = param(0.0, "assumption: a fresh rider", lo=0.0, hi=1.0)
    soc: float = param(1.0, "assumption: a full battery", lo=0.0, hi=1.0)
