"""E-bike classes: the motor and battery of a legal class of e-bike, as named sets with sources.

An e-bike class replaces the ``motor`` and ``battery`` sections of a parameter set; the rider,
the bicycle's mass and resistances, the gears and the speed cap ``limits.v_max_mps`` stay as
they are (the bike is not speed-limited by its assist cut-off: a rider may descend faster
than the cut-off without assistance). Every value names its source: the regulation text for
the legal limits, a manufacturer's data for the typical drive and battery, and
``assumption: ...`` for what neither gives. ``docs/ebike.md`` compares the classes.

Select one with ``--ebike NAME`` or ``--ebike FILE`` (a TOML file with ``[motor]`` and
``[battery]`` tables, optionally ``base = "NAME"`` to start from a class); a parameter file
may name one too (``ebike = "eu-pedelec"``) and override any field (``[motor]
assist_cutoff_kmh = 25``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ebike_ocp.errors import InputError, named
from ebike_ocp.params.components import Battery, Motor
from ebike_ocp.params.parameter_set import Params, _apply_overrides
from ebike_ocp.params.toml_file import read_toml

MPH_TO_KMH = 1.609344

# Sources, quoted once.
EU_168 = (
    "Regulation (EU) No 168/2013, Art. 2(2)(h): excluded from type approval (a bicycle) are "
    "pedal cycles with an auxiliary motor of maximum continuous rated power <= 250 W whose "
    "output is cut off when the cyclist stops pedalling and is progressively reduced and "
    "finally cut off before 25 km/h (also EN 15194, Directive 2006/42/EC)"
)
EU_L1EB = (
    "Regulation (EU) No 168/2013, Annex I, category L1e-B (moped): maximum design speed "
    "> 25 and <= 45 km/h, continuous rated power <= 4000 W; a pedal-assisted L1e-B "
    "(speed pedelec) assists at most 400 % of the rider's power (Spiegel Online, 2019, on the "
    "2017 rules)"
)
US_CPSA = (
    "15 U.S.C. 2085 (Consumer Product Safety Act, low-speed electric bicycle): fully operable "
    "pedals, motor of less than 750 W"
)
US_CLASSES = (
    "the three-class state laws (e.g. California Vehicle Code 312.5): class 1 assists only "
    "while pedalling and ceases at 20 mph; class 2 may be propelled by the motor alone "
    "(throttle) and ceases at 20 mph; class 3 assists only while pedalling and ceases at "
    "28 mph; all with a motor of less than 750 W"
)
BOSCH_CX = (
    "Bosch eBike Systems, Performance Line CX: 250 W rated, up to 600 W peak, up to 340 % "
    "assistance (heise online, 2024; ebikelink.com)"
)
BOSCH_MODES = (
    "Bosch Smart System standard modes: ECO 60 %, TOUR 140 %, SPORT 240 %, TURBO 340 % "
    "(a Bosch eBike expert as reported on forums.electricbikereview.com; 340 % also heise "
    "online)"
)
BOSCH_CUTOFF = (
    "Bosch operating instructions (Purion, Active Line): assistance switches off as soon as "
    "the rider stops pedalling or reaches 25/45 km/h"
)
MID_DRIVE_NO_REGEN = (
    "a mid-drive drives the chain through the freewheel, so it cannot regenerate"
)
GEARED_HUB_NO_REGEN = (
    "a geared hub motor has a freewheel clutch, so it cannot regenerate"
)
BOSCH_500 = "Bosch PowerTube 500: 36 V, 13.4 Ah, 500 Wh (manufacturer)"
BOSCH_625 = "Bosch PowerTube 625: 36 V, 17.4 Ah, 625 Wh (manufacturer)"
RAD = (
    "Rad Power Bikes RadCity 5 Plus (class 2): 750 W geared hub, 48 V 14 Ah (672 Wh) battery "
    "(manufacturer)"
)
STROMER = (
    "Stromer ST3 (speed pedelec, rear hub): 820 W continuous rated, 44 Nm, three assist "
    "levels, recuperation (Spiegel Online 2019; grenchnertagblatt.ch 2020); 983 Wh 48 V "
    "battery (manufacturer)"
)
CELLS_36V = "assumption: 10s4p 18650 pack at ~55 mOhm per cell (10 x 0.055 / 4 = 0.14 Ohm)"
CELLS_48V = "assumption: 13s4p 18650 pack at ~55 mOhm per cell (13 x 0.055 / 4 = 0.18 Ohm)"
CELLS_48V_5P = "assumption: 13s5p 18650 pack at ~55 mOhm per cell (13 x 0.055 / 5 = 0.14 Ohm)"
# The motor's heat (params.components.Motor's thermal_* fields; model/motor_thermal.py).
FIRMWARE_DERATE = ("an open e-bike firmware cuts the motor current linearly from 75 degC winding "
                   "temperature (issue 23)")
FIRMWARE_CUTOFF = "the same firmware's zero current at 85 degC (issue 23)"
AMBIENT = "assumption: a mild day's air, 25 degC"


def _thermal(tau_s: float, tau_src: str) -> dict[str, tuple[Any, str]]:
    """A drive's thermal figures: the firmware's derate thresholds and its time constant."""
    return {
        "thermal_ambient_c": (25.0, AMBIENT),
        "thermal_derate_start_c": (75.0, FIRMWARE_DERATE + "; taken for every class "
                                   "(assumption: makers do not publish theirs)"),
        "thermal_cutoff_c": (85.0, FIRMWARE_CUTOFF),
        "thermal_time_constant_s": (tau_s, tau_src),
    }


MID_DRIVE_TAU = ("assumption: 20 min, a ~3 kg mid-drive's winding-to-air time constant (the "
                 "order Grin Technologies' motor simulator models for small geared hubs; no "
                 "maker publishes it)")
GEARED_HUB_TAU = ("assumption: 20 min, a small geared hub's winding-to-air time constant (the "
                  "order Grin Technologies' motor simulator models; not published)")
DIRECT_HUB_TAU = ("assumption: 40 min, a heavier direct-drive hub (more copper and iron to "
                  "heat; the order Grin Technologies' simulator models for direct-drive hubs)")

MID_DRIVE_EFF = "assumption: a mid-drive motor with its controller, ~80 % (not published)"
HUB_EFF = "assumption: a hub motor with its controller, ~85 % (as the paper's bike)"
TAPER = (
    "assumption: assistance fades over the last 2 km/h below the cut-off (the regulation "
    "asks for a progressive reduction; the width is typical, not published)"
)
PEAK_AT_WHEEL = "600 W at the crank (Bosch) times the chain's eta_g 0.95 = 570 W at the wheel"
LEGAL_750 = "the 750 W of 15 U.S.C. 2085 taken as the cap at every instant (conservative)"


@dataclass(frozen=True)
class EbikeClass:
    """An e-bike class: its name, a one-line description, its motor and battery, and the
    source of each value (field name -> source; :func:`sources`)."""

    name: str
    description: str
    motor: Motor
    battery: Battery
    sources: dict[str, str] = field(default_factory=dict)

    def apply(self, p: Params) -> Params:
        """``p`` with this class's motor and battery (validated as a whole)."""
        return dataclasses.replace(p, motor=self.motor, battery=self.battery, ebike=self.name)


def _class(name: str, description: str, motor: dict[str, tuple[Any, str]],
           battery: dict[str, tuple[Any, str]]) -> EbikeClass:
    """A class from {field: (value, source)} of the motor and the battery."""
    m = Motor(**{k: v for k, (v, _) in motor.items()})
    b = Battery(**{k: v for k, (v, _) in battery.items()})
    src = {f"motor.{k}": s for k, (_, s) in motor.items()}
    src.update({f"battery.{k}": s for k, (_, s) in battery.items()})
    return EbikeClass(name, description, m, b, src)


def _pedelec_modes(cutoff_kmh: float, cutoff_src: str) -> dict[str, tuple[Any, str]]:
    """The motor of a Bosch-class mid-drive pedelec with its four standard modes."""
    return {
        "p_motoring_max_w": (570.0, PEAK_AT_WHEEL),
        "p_rated_w": (250.0, EU_168 + "; " + BOSCH_CX),
        "p_regen_max_w": (0.0, MID_DRIVE_NO_REGEN),
        "efficiency": (0.8, MID_DRIVE_EFF),
        "assist_cutoff_kmh": (cutoff_kmh, cutoff_src),
        "assist_taper_kmh": (2.0, TAPER),
        "pedal_required": (True, EU_168 + "; " + BOSCH_CUTOFF),
        "assist_ratio_max": (3.4, BOSCH_CX),
        "assist_mode_names": (("eco", "tour", "sport", "turbo"), BOSCH_MODES),
        "assist_mode_ratios": ((0.6, 1.4, 2.4, 3.4), BOSCH_MODES),
        "assist_mode": ("", "choice: a free split up to assist_ratio_max"),
        **_thermal(1200.0, MID_DRIVE_TAU),
    }


def _no_modes(why: str) -> dict[str, tuple[Any, str]]:
    return {
        "assist_mode_names": ((), why),
        "assist_mode_ratios": ((), why),
        "assist_mode": ("", "choice: a free split"),
    }


def _bosch_battery(volt: float, ah: float, src: str) -> dict[str, tuple[Any, str]]:
    return {
        "open_circuit_voltage_v": (volt, src),
        "internal_resistance_ohm": (0.14, CELLS_36V),
        "capacity_ah": (ah, src),
    }


def _paper() -> EbikeClass:
    m, b = Motor(), Battery()
    src = {f"motor.{f.name}": f.metadata["source"] for f in dataclasses.fields(m)}
    src.update({f"battery.{f.name}": f.metadata["source"] for f in dataclasses.fields(b)})
    return EbikeClass(
        "paper", "the paper's research bike: 800 W hub motor, assists and regenerates at any "
        "speed, free split of rider and motor power", m, b, src,
    )


def _us_class(n: int) -> EbikeClass:
    cutoff = (20.0 if n < 3 else 28.0) * MPH_TO_KMH
    cut_src = US_CLASSES
    if n == 2:
        motor = {
            "p_motoring_max_w": (750.0, LEGAL_750 + "; " + RAD),
            "p_rated_w": (750.0, US_CPSA + "; " + RAD),
            "p_regen_max_w": (0.0, GEARED_HUB_NO_REGEN),
            "efficiency": (0.85, HUB_EFF),
            "assist_cutoff_kmh": (cutoff, cut_src),
            "assist_taper_kmh": (2.0, TAPER),
            "pedal_required": (False, US_CLASSES + " (class 2: throttle)"),
            "assist_ratio_max": (math.inf, "throttle: a free split of rider and motor power"),
            **_no_modes("the throttle sets the power; Rad's pedal-assist levels are speeds, "
                        "not ratios"),
            **_thermal(1200.0, GEARED_HUB_TAU),
        }
        battery = {
            "open_circuit_voltage_v": (48.0, RAD),
            "internal_resistance_ohm": (0.18, CELLS_48V),
            "capacity_ah": (14.0, RAD),
        }
        desc = "US class 2: throttle, 750 W geared hub, assistance ends at 20 mph, no regeneration"
        return _class("us-class-2", desc, motor, battery)
    motor = _pedelec_modes(cutoff, cut_src)
    motor["p_motoring_max_w"] = (750.0 if n == 3 else 570.0,
                                 LEGAL_750 if n == 3 else PEAK_AT_WHEEL + "; " + US_CPSA)
    motor["p_rated_w"] = (750.0 if n == 3 else 250.0,
                          US_CPSA if n == 3 else US_CPSA + "; " + BOSCH_CX)
    battery = _bosch_battery(36.0, 17.4, BOSCH_625) if n == 3 else _bosch_battery(
        36.0, 13.4, BOSCH_500)
    desc = (
        f"US class {n}: pedal-assist mid-drive, assistance ends at {20 if n == 1 else 28} mph, "
        f"{'750' if n == 3 else '570'} W peak, no regeneration, Bosch-style modes"
    )
    return _class(f"us-class-{n}", desc, motor, battery)


def _build() -> dict[str, EbikeClass]:
    eu = _class(
        "eu-pedelec",
        "EU pedelec (EN 15194): pedal-assist mid-drive, 250 W rated, assistance ends at "
        "25 km/h, no regeneration, Bosch-style modes",
        _pedelec_modes(25.0, EU_168 + "; " + BOSCH_CUTOFF),
        _bosch_battery(36.0, 13.4, BOSCH_500),
    )
    s_ped = _class(
        "s-pedelec",
        "EU speed pedelec (L1e-B): pedal-assist rear hub, 820 W rated, assistance ends at "
        "45 km/h, regenerates",
        {
            "p_motoring_max_w": (820.0, STROMER + "; the rating taken as the cap (assumption)"),
            "p_rated_w": (820.0, EU_L1EB + "; " + STROMER),
            "p_regen_max_w": (
                400.0, "assumption: recuperation to about half the rated power (Stromer does "
                "not publish its limit)"),
            "efficiency": (0.85, HUB_EFF),
            "assist_cutoff_kmh": (45.0, EU_L1EB + "; " + BOSCH_CUTOFF),
            "assist_taper_kmh": (2.0, TAPER),
            "pedal_required": (True, EU_L1EB + " (pedal assisted)"),
            "assist_ratio_max": (4.0, EU_L1EB),
            **_no_modes("Stromer does not publish its three levels as ratios"),
            **_thermal(2400.0, DIRECT_HUB_TAU),
        },
        {
            "open_circuit_voltage_v": (48.0, STROMER),
            "internal_resistance_ohm": (0.14, CELLS_48V_5P),
            "capacity_ah": (20.5, STROMER + " (983 Wh / 48 V)"),
        },
    )
    classes = [_paper(), eu, _us_class(1), _us_class(2), _us_class(3), s_ped]
    return {c.name: c for c in classes}


EBIKE_CLASSES: dict[str, EbikeClass] = _build()
"""The named e-bike classes: ``paper`` (the paper's bike, exactly), ``eu-pedelec``,
``us-class-1``, ``us-class-2`` (throttle), ``us-class-3`` and ``s-pedelec``."""


def get_ebike_class(name: str) -> EbikeClass:
    """A named class; InputError listing the names if unknown."""
    return named(EBIKE_CLASSES, name,
                 "unknown e-bike class {name!r} (known: {known}; or a TOML file)")


def load_ebike(spec: str | Path) -> EbikeClass:
    """A class by name, or from a TOML file: ``[motor]`` and ``[battery]`` tables over the
    class named by ``base`` (default ``paper``), ``name`` optional (default the file's stem).
    Unknown keys and bad values raise InputError naming the field and the value."""
    text_spec = str(spec)
    if text_spec in EBIKE_CLASSES:
        return EBIKE_CLASSES[text_spec]
    path = Path(spec)
    if path.suffix.lower() != ".toml" and not path.exists():
        get_ebike_class(text_spec)  # raises: neither a class nor a file
    data = read_toml(path, "e-bike file")
    base_name = data.pop("base", "paper")
    if not isinstance(base_name, str):
        raise InputError(f"{path}: 'base' must be the name of an e-bike class, got {base_name!r}")
    base = get_ebike_class(base_name)
    name = data.pop("name", path.stem)
    if not isinstance(name, str) or not name.strip():
        raise InputError(f"{path}: 'name' must be a non-empty string, got {name!r}")
    description = data.pop("description", f"{base.description} (modified by {path.name})")
    extra = sorted(set(data) - {"motor", "battery"})
    if extra:
        raise InputError(
            f"{path}: an e-bike file holds only [motor] and [battery] (and name, base, "
            f"description), not {', '.join(repr(k) for k in extra)}"
        )
    p = _apply_overrides(base.apply(Params()), data, origin=str(path))
    src = dict(base.sources)
    for section in ("motor", "battery"):
        for key in data.get(section, {}):
            src[f"{section}.{key}"] = f"{path.name}"
    return EbikeClass(name, str(description), p.motor, p.battery, src)


def with_ebike(p: Params, spec: str | Path | None) -> Params:
    """``p`` with the e-bike class ``spec`` (a name or a TOML file); None: ``p`` unchanged."""
    if spec is None:
        return p
    return load_ebike(spec).apply(p)


def describe_ebike(p: Params) -> str:
    """One line naming the bike: class, cut-off, power, pedal/throttle, regeneration, modes."""
    m = p.motor
    cut = "no cut-off" if not math.isfinite(m.assist_cutoff_kmh) else (
        f"assist to {m.assist_cutoff_kmh:.4g} km/h")
    drive = (f"pedal-assist up to {m.assist_ratio_max:.0%}" if m.pedal_required else "throttle"
             if math.isfinite(m.assist_cutoff_kmh) else "free split")
    regen = "no regeneration" if m.p_regen_max_w <= 0.0 else f"regen {m.p_regen_max_w:.0f} W"
    mode = ""
    if m.assist_mode_names:
        mode = f", mode {m.assist_mode or 'free'}"
    wh = p.battery.open_circuit_voltage_v * p.battery.capacity_ah
    return (f"bike {p.ebike}: {cut}, {_power_rating(m)}, {drive}, {regen}, {wh:.0f} "
            f"Wh{mode}")


def _power_rating(m: Motor) -> str:
    """The peak and the continuous rating as people quote them; a rating above the peak
    (a peak lowered by a parameter file, its base's rating kept) is said to be so: such a
    motor's heat never derates it (``model.motor_thermal.heat_can_bind``)."""
    if m.p_rated_w > m.p_motoring_max_w:
        return (f"{m.p_motoring_max_w:.0f} W peak (below its {m.p_rated_w:.0f} W rating: "
                "no heat limit)")
    return f"{m.p_motoring_max_w:.0f} W peak / {m.p_rated_w:.0f} W rated"


def ebike_summary(p: Params) -> dict[str, Any]:
    """The bike of a parameter set, for summary.json: class name, one-line description and the
    limits that shape the plan (SI units; the cut-off also in km/h, as people quote it)."""
    m = p.motor
    cut = m.assist_cutoff_kmh
    return {
        "name": p.ebike,
        "description": describe_ebike(p),
        "assist_cutoff_kmh": cut if math.isfinite(cut) else None,
        "assist_cutoff_mps": cut / 3.6 if math.isfinite(cut) else None,
        "assist_taper_kmh": m.assist_taper_kmh if math.isfinite(cut) else None,
        "p_motoring_max_w": m.p_motoring_max_w,
        "p_rated_w": m.p_rated_w,
        "p_regen_max_w": m.p_regen_max_w,
        "pedal_required": m.pedal_required,
        "assist_ratio_max": m.assist_ratio_max if math.isfinite(m.assist_ratio_max) else None,
        "assist_modes": dict(zip(m.assist_mode_names, m.assist_mode_ratios, strict=True)),
        "assist_mode": m.assist_mode,
        "battery_wh": p.battery.open_circuit_voltage_v * p.battery.capacity_ah,
    }
