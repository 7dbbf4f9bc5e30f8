"""The full parameter set, its named variants, validation and TOML loading."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ebike_ocp.errors import InputError, named
from ebike_ocp.params.components import (
    MOTOR_PARAMETER_CLASSES,
    RIDER_PARAMETER_CLASSES,
    Battery,
    Bike,
    Drivetrain,
    Environment,
    InitialState,
    Limits,
    Motor,
    MotorParameters,
    Rider,
    RiderParameters,
)
from ebike_ocp.params.cp_rider import CpRider, check_humanly_possible
from ebike_ocp.params.toml_file import read_toml

# The sections whose implementation is chosen by a ``model`` name, and their registries.
MODEL_SECTIONS: dict[str, dict[str, type]] = {
    "rider": RIDER_PARAMETER_CLASSES,
    "motor": MOTOR_PARAMETER_CLASSES,
}


@dataclasses.dataclass(frozen=True)
class Params:
    """Everything the model needs, grouped by component, in SI units."""

    rider: RiderParameters = dataclasses.field(default_factory=Rider)
    bike: Bike = dataclasses.field(default_factory=Bike)
    drivetrain: Drivetrain = dataclasses.field(default_factory=Drivetrain)
    battery: Battery = dataclasses.field(default_factory=Battery)
    motor: MotorParameters = dataclasses.field(default_factory=Motor)
    environment: Environment = dataclasses.field(default_factory=Environment)
    limits: Limits = dataclasses.field(default_factory=Limits)
    initial: InitialState = dataclasses.field(default_factory=InitialState)
    name: str = "paper"
    ebike: str = "paper"  # the e-bike class the motor and battery come from (params.ebike)

    def __post_init__(self) -> None:
        validate(self)

    @property
    def total_mass_kg(self) -> float:
        """Rider plus bicycle (rotating inertia neglected, as in the paper)."""
        return self.rider.mass_kg + self.bike.mass_kg

    def to_dict(self) -> dict[str, Any]:
        """Nested plain dict (JSON/TOML-ready), SI units."""
        out: dict[str, Any] = {"name": self.name, "ebike": self.ebike}
        for f in dataclasses.fields(self):
            if f.name in _LABELS:
                continue
            comp = getattr(self, f.name)
            section: dict[str, Any] = {"model": comp.model} if f.name in MODEL_SECTIONS else {}
            out[f.name] = section | {
                cf.name: list(v) if isinstance(v := getattr(comp, cf.name), tuple) else v
                for cf in dataclasses.fields(comp)
            }
        return out

    def replace(self, **sections: Mapping[str, Any]) -> Params:
        """A copy with some fields overridden, e.g. ``p.replace(rider={"mass_kg": 70})``."""
        return _apply_overrides(self, dict(sections), origin="override")


_LABELS = ("name", "ebike")  # the fields of Params that are labels, not components


def _shown(value: Any) -> str:
    """``repr(value)`` cut to one short line (an integer of 5,000 digits has no repr)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f"an integer of about 10^{int(value.bit_length() * 0.30103)}"
    try:
        text = repr(value)
    except ValueError:
        return f"a {type(value).__name__}"
    return text if len(text) <= 60 else text[:57] + "..."


def _check_value(section: str, f: dataclasses.Field, value: Any) -> Any:
    """Coerce ``value`` for field ``f`` and check it lies in the field's interval."""
    where = f"{section}.{f.name}"
    meta = f.metadata
    if isinstance(f.default, bool):
        if not isinstance(value, bool):
            raise InputError(f"parameter {where} must be true or false, got {_shown(value)}")
        return value
    if isinstance(f.default, str):
        if not isinstance(value, str):
            raise InputError(f"parameter {where} must be a string, got {_shown(value)}")
        return value
    if isinstance(f.default, tuple):
        kind = "strings" if meta.get("kind") == "str" else "numbers"
        empty_ok = bool(meta.get("allow_empty"))
        if not isinstance(value, list | tuple) or not (0 if empty_ok else 1) <= len(value) <= 64:
            what = "a list" if empty_ok else "a non-empty list"
            raise InputError(
                f"parameter {where} must be {what} of at most 64 {kind}, got {_shown(value)}"
            )
        if kind == "strings":
            if not all(isinstance(v, str) and v.strip() for v in value):
                raise InputError(
                    f"parameter {where} must be a list of non-empty strings, got {_shown(value)}"
                )
            return tuple(value)
        return tuple(_check_number(where, v, meta) for v in value)
    return _check_number(where, value, meta)


def _check_number(where: str, value: Any, meta: Mapping[str, Any]) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"parameter {where} must be a number, got {_shown(value)}")
    try:
        x = float(value)
    except OverflowError:
        raise InputError(f"parameter {where} is out of range, got {_shown(value)}") from None
    if not (math.isfinite(x) or (meta.get("allow_inf") and x == math.inf)):
        allowed = "finite or inf" if meta.get("allow_inf") else "finite"
        raise InputError(f"parameter {where} must be {allowed}, got {_shown(value)}")
    if x == math.inf:  # "no such limit" (allow_inf): beyond any plausibility bound by design
        return x
    lo, hi = meta.get("lo"), meta.get("hi")
    if lo is not None and (x <= lo if meta.get("lo_open") else x < lo):
        op = ">" if meta.get("lo_open") else ">="
        raise InputError(f"parameter {where} must be {op} {lo:g}, got {_shown(value)}")
    if hi is not None and x > hi:
        raise InputError(f"parameter {where} must be <= {hi:g}, got {_shown(value)}")
    return x


def validate(p: Params) -> None:
    """Check every field's range, then the relations between fields; raise InputError."""
    for f in dataclasses.fields(p):
        if f.name in _LABELS:
            continue
        comp = getattr(p, f.name)
        for cf in dataclasses.fields(comp):
            _check_value(f.name, cf, getattr(comp, cf.name))
    lim, b, m = p.limits, p.battery, p.motor
    _validate_motor(m)
    if lim.v_min_mps >= lim.v_max_mps:
        raise InputError(
            f"parameter limits.v_min_mps ({lim.v_min_mps:g}) must be below "
            f"limits.v_max_mps ({lim.v_max_mps:g})"
        )
    if not lim.v_min_mps <= p.initial.v_mps <= lim.v_max_mps:
        raise InputError(
            f"parameter initial.v_mps ({p.initial.v_mps:g}) must lie in "
            f"[limits.v_min_mps, limits.v_max_mps] = [{lim.v_min_mps:g}, {lim.v_max_mps:g}]"
        )
    # Eq. 6 has a real solution only while P_batt <= V_oc^2 / (4 R).
    p_batt_max = m.p_motoring_max_w / m.efficiency
    p_batt_limit = b.open_circuit_voltage_v**2 / (4.0 * b.internal_resistance_ohm)
    if p_batt_max >= p_batt_limit:
        raise InputError(
            f"parameter battery.internal_resistance_ohm ({b.internal_resistance_ohm:g}) is too "
            f"high: the battery cannot deliver motor.p_motoring_max_w / motor.efficiency = "
            f"{p_batt_max:.0f} W (its limit V_oc^2/4R is {p_batt_limit:.0f} W)"
        )
    omega_top = p.drivetrain.preferred_cadence_radps
    omega_max = getattr(p.rider, "omega_max_radps", None)  # a force-cadence rider model's
    if omega_max is not None and omega_top >= omega_max:
        raise InputError(
            f"parameter drivetrain.preferred_cadence_radps ({omega_top:g}) must be below "
            f"rider.omega_max_radps ({p.rider.omega_max_radps:g})"
        )


def _validate_motor(m: Motor) -> None:
    """The relations between the e-bike fields of the motor (see ``model.motor``)."""
    if not m.thermal_ambient_c < m.thermal_derate_start_c < m.thermal_cutoff_c:
        raise InputError(
            "parameter motor.thermal_ambient_c, thermal_derate_start_c and thermal_cutoff_c "
            f"must rise, got {m.thermal_ambient_c:g}, {m.thermal_derate_start_c:g}, "
            f"{m.thermal_cutoff_c:g} degC"
        )
    names, ratios = m.assist_mode_names, m.assist_mode_ratios
    if len(names) != len(ratios):
        raise InputError(
            f"parameter motor.assist_mode_names has {len(names)} entries but "
            f"motor.assist_mode_ratios has {len(ratios)}: one ratio per mode"
        )
    if len(set(names)) != len(names) or "auto" in names:
        raise InputError(
            f"parameter motor.assist_mode_names must be distinct and not 'auto', got {names!r}"
        )
    if m.assist_mode not in ("", "auto", *names):
        known = ", ".join(["'' (free split)", *(["auto", *names] if names else [])])
        raise InputError(f"parameter motor.assist_mode {m.assist_mode!r} is not a mode of this "
                         f"bike (known: {known})")
    if m.assist_mode == "auto" and not names:
        raise InputError("parameter motor.assist_mode 'auto' needs motor.assist_mode_names "
                         "(this bike has no assist modes: a free split of rider and motor)")
    if m.pedal_required and not math.isfinite(m.assist_ratio_max):
        raise InputError(
            "parameter motor.assist_ratio_max must be finite when motor.pedal_required is true "
            "(a pedelec's motor follows the rider's power), got inf"
        )
    for name, r in zip(names, ratios, strict=True):
        if r > m.assist_ratio_max:
            raise InputError(
                f"parameter motor.assist_mode_ratios: mode {name!r} ratio {r:g} is above "
                f"motor.assist_ratio_max ({m.assist_ratio_max:g})"
            )
    if m.assist_taper_kmh >= m.assist_cutoff_kmh:
        raise InputError(
            f"parameter motor.assist_taper_kmh ({m.assist_taper_kmh:g}) must be below "
            f"motor.assist_cutoff_kmh ({m.assist_cutoff_kmh:g})"
        )


def _apply_overrides(base: Params, data: Mapping[str, Any], *, origin: str) -> Params:
    """Return ``base`` with the sections of ``data`` applied; unknown keys are errors."""
    known = {f.name: f for f in dataclasses.fields(Params)}
    sections: dict[str, Any] = {}
    labels = {"name": base.name, "ebike": base.ebike}
    for key, value in data.items():
        if key in _LABELS:
            if not isinstance(value, str):
                raise InputError(f"{origin}: {key!r} must be a string, got {_shown(value)}")
            labels[key] = value
            continue
        if key == "base":
            continue
        if key not in known:
            raise InputError(
                f"{origin}: unknown parameter section {key!r} "
                f"(known: {', '.join(k for k in known if k not in _LABELS)})"
            )
        if not isinstance(value, Mapping):
            raise InputError(
                f"{origin}: [{key}] must be a table of parameters, got {_shown(value)}"
            )
        comp = getattr(base, key)
        value = dict(value)
        if key in MODEL_SECTIONS and "model" in value:
            comp = _section_for_model(key, value.pop("model"), comp, origin)
        fields = {f.name: f for f in dataclasses.fields(comp)}
        changes = {}
        for fname, fval in value.items():
            if fname not in fields:
                raise InputError(
                    f"{origin}: unknown parameter {key}.{fname} (known: {', '.join(fields)})"
                )
            changes[fname] = _check_value(key, fields[fname], fval)
        sections[key] = dataclasses.replace(comp, **changes)
    return dataclasses.replace(base, **labels, **sections)


def _section_for_model(section: str, model: Any, current: Any, origin: str) -> Any:
    """The section ``current`` if it is already of model ``model``, else that model's
    defaults (the fields given beside ``model`` then override them)."""
    registry = MODEL_SECTIONS[section]
    if not isinstance(model, str) or model not in registry:
        raise InputError(
            f"{origin}: unknown {section}.model {model!r} (known: {', '.join(registry)})"
        )
    return current if current.model == model else registry[model]()


PARAMETER_SETS: dict[str, Params] = {
    "paper": Params(),
    "paper-70rpm": Params(
        name="paper-70rpm",
        drivetrain=Drivetrain(preferred_cadence_radps=70.0 * 2.0 * math.pi / 60.0),
    ),
}
"""Named parameter sets. ``paper``: the paper's values plus the documented assumptions.
``paper-70rpm``: the same rider at 70 rpm, where 500 W lasts the 2 minutes the paper reports."""

#: The sources of the values a named set changes from ``paper`` ("section.field" -> source),
#: which the TOML export writes beside them in place of the default's.
PARAMETER_SET_SOURCES: dict[str, dict[str, str]] = {
    "paper-70rpm": {
        "drivetrain.preferred_cadence_radps":
            "the paper-70rpm set: 70 rpm, the cadence at which the paper's 500 W lasts the "
            "2 minutes it reports (docs/model.md)",
    },
}


#: The limits of a plan a rider can follow (issue 23, docs/followable.md): rider power changes
#: by at most 50 W between neighbouring rows of steady grade, and rider and motor together
#: deliver at least 50 W on a climb.
FOLLOWABLE_LIMITS: dict[str, float] = {"rider_step_max_w": 50.0, "climb_min_power_w": 50.0}


def with_followable_limits(p: Params) -> Params:
    """``p`` with :data:`FOLLOWABLE_LIMITS` for the limits it leaves at their defaults (a
    parameter file's own step limit or climb floor is kept)."""
    off = Limits()
    todo = {k: v for k, v in FOLLOWABLE_LIMITS.items()
            if getattr(p.limits, k) == getattr(off, k)}
    return p.replace(limits=todo) if todo else p


def get_parameter_set(name: str) -> Params:
    """A named parameter set; InputError listing the names if unknown."""
    return named(PARAMETER_SETS, name, "unknown parameter set {name!r} (known: {known})")


def load_params(path: str | Path | None = None, *, base: str | Params = "paper") -> Params:
    """Load parameters: a named set (``base``), overridden by the TOML file ``path``.

    The file holds tables named after the components (``[rider]``, ``[battery]`` ...) with
    the fields to change; a top-level ``base = "paper-70rpm"`` picks another starting set.
    A value out of range, a NaN, a wrong type or an unknown key raises InputError naming
    the field and the value.
    """
    params = get_parameter_set(base) if isinstance(base, str) else base
    if path is None:
        return params
    path = Path(path)
    data = read_toml(path, "parameter file")
    if "base" in data:
        if not isinstance(data["base"], str):
            raise InputError(f"{path}: 'base' must be the name of a parameter set")
        params = get_parameter_set(data["base"])
    if "ebike" in data:  # an e-bike class (name or file next to this one), then the overrides
        from ebike_ocp.params.ebike import load_ebike

        spec = data.pop("ebike")
        if not isinstance(spec, str):
            raise InputError(f"{path}: 'ebike' must name an e-bike class or file, got {spec!r}")
        near = path.parent / spec
        params = load_ebike(near if near.suffix.lower() == ".toml" else spec).apply(params)
    out = _apply_overrides(params, data, origin=str(path))
    if "rider" in data and isinstance(out.rider, CpRider):  # the file's own rider
        try:
            check_humanly_possible(out.rider)
        except InputError as exc:
            raise InputError(f"{path}: {exc}") from None
    return out
