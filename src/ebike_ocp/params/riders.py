"""Named riders with sources, and rider files (TOML) with a rider's own figures.

A rider is either the paper's force-fatigue rider (``paper``: k, R, MVC of Sec. II-B, exactly
as before) or a critical-power rider (:class:`CpRider`). ``--rider NAME|FILE`` on every command
that rides resolves through :func:`load_rider`.
"""

from __future__ import annotations

import dataclasses
import json
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ebike_ocp.errors import InputError, named
from ebike_ocp.params.components import RIDER_PARAMETER_CLASSES, Rider
from ebike_ocp.params.cp_rider import CpRider, check_humanly_possible
from ebike_ocp.params.parameter_set import Params

CRITICAL_POWER = "critical-power"  # the rider model names of model/rider.py's registry
FORCE_FATIGUE = "force-fatigue"

# FTP -> CP. FTP is defined as the highest power held for about an hour (Allen & Coggan,
# "Training and Racing with a Power Meter", 2nd ed. 2010), which is what CP approximates; the
# studies that compared the two (Borszcz et al. 2018, Int J Sports Med 39:737-742; Karsten et
# al. 2021, Front Physiol 11:613151) find them close on average but not interchangeable for one
# rider (differences of several per cent), so CP from FTP is the rougher figure.
FTP_TO_CP = 1.0
FTP_TO_CP_SOURCE = (
    "CP = 1.00 x FTP (FTP: best ~1-h power, Allen & Coggan 2010; close to CP on average, "
    "Borszcz et al. 2018, Karsten et al. 2021, but not interchangeable for one rider)"
)


@dataclass(frozen=True)
class RiderSpec:
    """A rider as the commands use it: its name, model, parameters and where they came from."""

    name: str
    model: str  # CRITICAL_POWER or FORCE_FATIGUE
    cp: CpRider | None = None  # the critical-power rider (model == CRITICAL_POWER)
    force_fatigue: Rider | None = None  # the paper's model (FORCE_FATIGUE); None: p.rider
    sources: Mapping[str, str] = dataclasses.field(default_factory=dict)
    notes: tuple[str, ...] = ()

    @classmethod
    def of(cls, rider: Any, name: str, sources: Mapping[str, str]) -> RiderSpec:
        """The spec of a rider parameter section as it stands (a parameter file's own
        [rider] table), whatever its model."""
        return cls(name=name, model=type(rider).model,
                   cp=rider if isinstance(rider, CpRider) else None,
                   force_fatigue=rider if isinstance(rider, Rider) else None,
                   sources=dict(sources))

    @property
    def mass_kg(self) -> float | None:
        if self.cp is not None:
            return self.cp.mass_kg
        return None if self.force_fatigue is None else self.force_fatigue.mass_kg

    def apply(self, p: Params) -> Params:
        """``p`` with this rider (the paper's preset leaves ``p.rider`` as it is)."""
        if self.cp is not None:
            return dataclasses.replace(p, rider=self.cp)
        if self.force_fatigue is not None:
            return dataclasses.replace(p, rider=self.force_fatigue)
        return p

    def headline(self) -> str:
        """One line for the first lines of a command's output."""
        if self.model == CRITICAL_POWER and self.cp is not None:
            c = self.cp
            return (
                f"rider: {self.name} (critical power: CP {c.cp_w:.0f} W, W' "
                f"{c.w_prime_j / 1000:.1f} kJ, P_max {c.p_max_w:.0f} W, {c.mass_kg:.0f} kg, "
                f"long-ride decline A {c.decline_w:.0f} W, late drop B {c.late_decline_w:.0f} W)"
            )
        return f"rider: {self.name} (the paper's force-fatigue model, Sec. II-B)"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``model``, ``name`` and the parameters (summary.json's ``rider``)."""
        out: dict[str, Any] = {"name": self.name, "model": self.model}
        if self.cp is not None:
            out["parameters"] = self.cp.to_dict()
        elif self.force_fatigue is not None:
            out["parameters"] = dataclasses.asdict(self.force_fatigue)
        out["sources"] = dict(self.sources)
        if self.notes:
            out["notes"] = list(self.notes)
        return out


_ACSM = "Allen & Coggan 2010, power profile table"
_JONES = "Jones et al. 2010, Med Sci Sports Exerc 42:1876-1890 (W' typically 10-30 kJ)"
_LEO = "Leo et al. 2022, Eur J Appl Physiol 122:301-316 (power profiling review)"
_DECLINE = (
    "assumption: OmPD long-ride term A (Puchowicz et al. 2020) set so that the 4-h power is "
    "{r4:.0%} of the 1-h power, within the falls the durability literature reports "
    "(Maunder et al. 2021, Sports Med 51:1619-1628; Spragg et al. 2023, Eur J Sport Sci "
    "23:489-498) and what riders hold in 100-mile time trials (about 85 % of FTP)"
)

_LATE = (
    "assumption: the late drop B = {b:.2f} x CP of durable long-ride power "
    "(model/fatigue_decline.py; tau = 3 h, Coyle et al. 1986), set so that the power for 8 h "
    "is {r8:.0%} and for 24 h {r24:.0%} of CP: at most the 78 % and 67 % that real riders "
    "hold (Ironman bike legs at 70-75 % of FTP, a 12-h solo ride about 67 %, the 24-h record "
    "about 66 %: issue 23's figures; Maunder et al. 2021 and Spragg et al. 2023 on durability)"
)


def _cp_preset(name: str, rider: CpRider, who: str, *, cp_w: str, w_prime_j: str, p_max_w: str,
               mass_kg: str, power_ratios: tuple[float, float, float]) -> RiderSpec:
    """A critical-power preset with its sources. ``power_ratios`` are what the sources state:
    the 4-h power over the 1-h power with the long-ride term A alone, and the 8-h and 24-h
    power over CP with the late drop B too (a test holds them to the model's curve); B's share
    of CP is the rider's own."""
    r4, r8, r24 = power_ratios
    sources = {"cp_w": cp_w, "w_prime_j": w_prime_j, "p_max_w": p_max_w, "mass_kg": mass_kg,
               "decline_w": _DECLINE.format(r4=r4),
               "late_decline_w": _LATE.format(b=rider.late_decline_w / rider.cp_w, r8=r8,
                                              r24=r24)}
    return RiderSpec(name=name, model=CRITICAL_POWER, cp=rider, sources=sources, notes=(who,))


RIDER_PRESETS: dict[str, RiderSpec] = {
    "paper": RiderSpec(
        name="paper",
        model=FORCE_FATIGUE,
        force_fatigue=None,
        sources={"all": "paper, Sec. II-B and Tables I-II (k, R, MVC, P_max 500 W, 81.6 kg)"},
        notes=("the paper's rider exactly as in the paper; at 90 rpm it holds about 494 W "
               "indefinitely, which no human does",),
    ),
    "recreational": _cp_preset(
        "recreational",
        CpRider(mass_kg=85.0, cp_w=170.0, w_prime_j=14000.0, p_max_w=750.0, decline_w=15.0,
                late_decline_w=17.0),
        "a fit commuter or weekend rider",
        cp_w=f"{_ACSM}: 2.0 W/kg FTP, untrained to fair (CP = FTP)", w_prime_j=_JONES,
        p_max_w=f"{_ACSM}: 5-s power of about 9 W/kg, untrained to fair",
        mass_kg="assumption: an adult recreational rider", power_ratios=(0.86, 0.72, 0.58)),
    "trained-amateur": _cp_preset(
        "trained-amateur",
        CpRider(mass_kg=75.0, cp_w=260.0, w_prime_j=20000.0, p_max_w=1100.0, decline_w=18.0,
                late_decline_w=31.0),
        "a club rider who trains with power",
        cp_w=f"{_ACSM}: 3.5 W/kg FTP, a category 3-4 amateur (CP = FTP)", w_prime_j=_JONES,
        p_max_w=f"{_ACSM}: 5-s power of about 15 W/kg, category 3-4",
        mass_kg="assumption: a trained adult amateur", power_ratios=(0.89, 0.77, 0.64)),
    "elite": _cp_preset(
        "elite",
        CpRider(mass_kg=68.0, cp_w=400.0, w_prime_j=25000.0, p_max_w=1500.0, decline_w=16.0,
                late_decline_w=124.0),
        "a professional road cyclist",
        cp_w=f"{_LEO}: CP of professional road cyclists 5.5-6.4 W/kg (5.9 W/kg)",
        w_prime_j=f"{_LEO}: W' of professionals 15-30 kJ",
        p_max_w=f"{_ACSM}: 5-s power of about 22 W/kg, world class",
        mass_kg=f"{_LEO}: professional road cyclists 65-72 kg", power_ratios=(0.93, 0.78, 0.61)),
}
DEFAULT_RIDER = "trained-amateur"

_CP_FIELDS = {f.name: f for f in dataclasses.fields(CpRider)}
_FILE_KEYS = {"name", "model", "base", "cp_w", "ftp_w", "ftp_to_cp", "notes", "sources",
              *_CP_FIELDS}


def get_rider_preset(name: str) -> RiderSpec:
    """A rider preset by name; InputError listing the presets if unknown."""
    return named(RIDER_PRESETS, name,
                 "unknown rider {name!r}: neither a preset ({known}) nor a file")


def load_rider(name_or_file: str | Path | None) -> RiderSpec:
    """A preset by name, or a rider TOML file; None gives :data:`DEFAULT_RIDER`."""
    if name_or_file is None:
        return RIDER_PRESETS[DEFAULT_RIDER]
    text = str(name_or_file)
    if text in RIDER_PRESETS:
        return RIDER_PRESETS[text]
    path = Path(text)
    if path.suffix.lower() != ".toml" and not path.exists():
        return get_rider_preset(text)
    return load_rider_file(path)


def load_rider_file(path: str | Path) -> RiderSpec:
    """Read a rider file: a ``[rider]`` table (or top-level keys) with the rider's figures.

    Required: ``mass_kg`` and one of ``cp_w`` or ``ftp_w`` (CP = ``ftp_to_cp`` x FTP, default
    :data:`FTP_TO_CP`). Optional: ``w_prime_j``, ``p_max_w`` (taken from the preset ``base``,
    default trained-amateur, and said so), ``decline_w``, ``late_decline_w`` (the base's
    fraction of CP: durable long-ride power scales with CP), ``decline_onset_s``,
    ``late_decline_time_s``,
    ``name``, ``model`` ("critical-power", or "force-fatigue" for the paper's equations
    calibrated to these figures), ``notes`` (a list of strings: what ``rider fit`` found,
    its warnings) and ``sources`` (a table of strings: where each figure comes from). Errors
    name the field and the value; exit 2 on the CLI.
    """
    path = Path(path)
    try:
        raw = path.read_bytes().decode("utf-8-sig")
    except FileNotFoundError:
        raise InputError(f"rider file {path} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read rider file {path}: {exc}") from None
    try:
        data = tomllib.loads(raw)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"rider file {path} is not valid TOML: {exc}") from None
    if "rider" in data:
        extra = set(data) - {"rider"}
        if extra:
            raise InputError(f"{path}: unknown section or key {sorted(extra)[0]!r} "
                             "(a rider file holds one [rider] table)")
        data = data["rider"]
        if not isinstance(data, Mapping):
            raise InputError(f"{path}: [rider] must be a table, got {data!r}")
    return rider_from_mapping(data, origin=str(path), default_name=path.stem)


def rider_from_mapping(data: Mapping[str, Any], *, origin: str, default_name: str) -> RiderSpec:
    """The :class:`RiderSpec` of a rider file's table (see :func:`load_rider_file`)."""
    for key in data:
        if key not in _FILE_KEYS:
            raise InputError(
                f"{origin}: unknown rider field {key!r} (known: {', '.join(sorted(_FILE_KEYS))})"
            )
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name.strip():
        raise InputError(f"{origin}: rider.name must be a non-empty string, got {name!r}")
    model = data.get("model", CRITICAL_POWER)
    if isinstance(model, str):
        model = model.replace("_", "-")
    if model not in RIDER_PARAMETER_CLASSES:  # the registry of rider parameter sections
        raise InputError(f"{origin}: rider.model must be one of "
                         f"{', '.join(sorted(RIDER_PARAMETER_CLASSES))}, got {model!r}")
    base_name = data.get("base", DEFAULT_RIDER)
    base = RIDER_PRESETS.get(base_name) if isinstance(base_name, str) else None
    if base is None or base.cp is None:
        known = ", ".join(k for k, v in RIDER_PRESETS.items() if v.cp is not None)
        raise InputError(f"{origin}: rider.base must be one of {known}, got {base_name!r}")
    if "mass_kg" not in data:
        raise InputError(f"{origin}: rider.mass_kg is missing (the rider's mass, kg)")
    sources: dict[str, str] = {}
    notes: list[str] = _strings(origin, "notes", data.get("notes", []))
    file_sources = data.get("sources", {})
    if not isinstance(file_sources, Mapping) or not all(
            k in _CP_FIELDS and isinstance(v, str) for k, v in file_sources.items()):
        raise InputError(f"{origin}: rider.sources must be a table of rider fields to strings, "
                         f"got {file_sources!r}")
    has_cp, has_ftp = "cp_w" in data, "ftp_w" in data
    if has_cp == has_ftp:
        raise InputError(
            f"{origin}: give exactly one of rider.cp_w (critical power, W) or rider.ftp_w "
            f"(functional threshold power, W), got {'both' if has_cp else 'neither'}"
        )
    values: dict[str, Any] = {}
    if has_ftp:
        ftp = _number(origin, "ftp_w", data["ftp_w"])
        factor = _number(origin, "ftp_to_cp", data.get("ftp_to_cp", FTP_TO_CP))
        if not 0.8 <= factor <= 1.1:
            raise InputError(f"{origin}: rider.ftp_to_cp must lie in [0.8, 1.1], got {factor!r}")
        values["cp_w"] = factor * ftp
        sources["cp_w"] = (
            FTP_TO_CP_SOURCE if "ftp_to_cp" not in data
            else f"CP = {factor:g} x FTP (the rider file's own conversion)"
        )
        notes.append(f"CP {values['cp_w']:.0f} W from FTP {ftp:.0f} W: {sources['cp_w']}")
    elif "ftp_to_cp" in data:
        raise InputError(f"{origin}: rider.ftp_to_cp applies only with rider.ftp_w")
    for key, value in data.items():
        if key in _CP_FIELDS:
            values[key] = value
            sources.setdefault(key, file_sources.get(key, "rider file"))
    defaulted = _from_base(base, values, sources)
    if defaulted:
        notes.append(f"{', '.join(defaulted)} not given: taken from the {base.name} preset")
    # Let CpRider check every field and relation; its messages name the field and value.
    cp_rider = _make_cp_rider(values, origin)
    if model == FORCE_FATIGUE:
        from ebike_ocp.riders.calibration import calibrate_force_fatigue  # (riders imports params)

        calib = calibrate_force_fatigue(cp_rider, Rider())
        notes.append(calib.describe())
        return RiderSpec(name=name, model=FORCE_FATIGUE, cp=None, force_fatigue=calib.rider,
                         sources=sources, notes=tuple(notes))
    return RiderSpec(name=name, model=CRITICAL_POWER, cp=cp_rider, sources=sources,
                     notes=tuple(notes))


def _from_base(base: RiderSpec, values: dict[str, Any], sources: dict[str, str]) -> list[str]:
    """The fields a rider file left out, from the ``base`` preset into ``values`` (with their
    ``sources``): W' and P_max as they are, the declines in proportion to CP. Returns the
    fields taken."""
    assert base.cp is not None
    defaulted = [f for f in ("w_prime_j", "p_max_w") if f not in values]
    for f in defaulted:
        values[f] = getattr(base.cp, f)
        sources[f] = f"not in the file: the {base.name} preset's value ({base.sources.get(f, '')})"
    cp = values.get("cp_w")
    for f in ("decline_w", "late_decline_w"):  # durable long-ride power scales with CP
        if f in values:
            continue
        frac = getattr(base.cp, f) / base.cp.cp_w
        if isinstance(cp, int | float) and not isinstance(cp, bool):
            values[f] = frac * float(cp)
        defaulted.append(f)
        sources[f] = (f"not in the file: {frac:.3f} x CP as in the {base.name} preset "
                      f"({base.sources.get(f, '')})")
    return defaulted


def _strings(origin: str, key: str, value: Any) -> list[str]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise InputError(f"{origin}: rider.{key} must be a list of strings, got {value!r}")
    return list(value)


def _number(origin: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or value != value:
        raise InputError(f"{origin}: rider.{key} must be a number, got {value!r}")
    return float(value)


def _make_cp_rider(values: Mapping[str, Any], origin: str) -> CpRider:
    for key, value in values.items():
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"{origin}: rider.{key} must be a number, got {value!r}")
    try:
        rider = CpRider(**{k: float(v) for k, v in values.items()})
        check_humanly_possible(rider)
    except InputError as exc:
        raise InputError(f"{origin}: {exc}") from None
    return rider


def rider_to_toml(spec: RiderSpec, *, comments: Mapping[str, str] | None = None) -> str:
    """A rider file for ``spec`` (critical-power riders), readable by :func:`load_rider_file`."""
    if spec.cp is None:
        raise ValueError("only a critical-power rider can be written as a rider file")
    comments = dict(comments or {})
    lines = ["# ebike-ocp rider file (SI units): --rider THIS_FILE", "[rider]",
             f"name = {json.dumps(spec.name)}", f'model = "{CRITICAL_POWER}"']
    # a field with no source of its own (not fitted, not in the file) says where its default
    # comes from, so no number in a rider file goes unexplained
    defaults = {f.name: f"default: {f.metadata['source']}"
                for f in dataclasses.fields(spec.cp) if "source" in f.metadata}
    for key, value in spec.cp.to_dict().items():
        note = comments.get(key) or spec.sources.get(key, "") or defaults.get(key, "")
        lines.append(f"{key} = {round(value, 1)!r}" + (f"  # {note}" if note else ""))
    if spec.notes:
        lines.append("notes = [" + ", ".join(json.dumps(n) for n in spec.notes) + "]")
    own = {k: v for k, v in spec.sources.items() if k in _CP_FIELDS}
    if own:  # loaded back as each figure's source (fitted, lower bound, not determined, assumed)
        lines.append("[rider.sources]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in own.items()]
    return "\n".join(lines) + "\n"
