"""Write a parameter set as a TOML file that ``load_params`` reads back, with sources."""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping

from ebike_ocp.params.parameter_set import Params


def _toml_value(value: object) -> str:
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    return json.dumps(value)


# "hub" names the motor model (power at the wheel under the class's rules), which mid-drive
# classes ride too: the comment says so, as a reader of an eu-pedelec file would ask.
_MODEL_NOTES = {"motor": "the motor model: power at the wheel under the class's rules (a "
                         "mid-drive's too, whose ratio is of crank powers)"}


def _default_of(comp: object) -> object | None:
    """The component with every field at its default, or None where it has no defaults."""
    try:
        return type(comp)()
    except TypeError:
        return None


def _source(set_name: str, section: str, f: dataclasses.Field, value: object,
            default: object | None) -> str:
    """The source of ``section.f`` at ``value``: the named set's own where it changed the
    field, the field's where the value is its default, and a plain "override" otherwise (a
    value from a --params file or --set KEY=VALUE: the field's source describes another)."""
    from ebike_ocp.params.parameter_set import PARAMETER_SET_SOURCES

    own = PARAMETER_SET_SOURCES.get(set_name, {}).get(f"{section}.{f.name}")
    if own is not None:
        return own
    source = str(f.metadata.get("source", ""))
    if default is None or getattr(default, f.name) == value:
        return source
    return f"override of the default ({_toml_value(getattr(default, f.name))}: {source})"


def params_to_toml(p: Params, rider_sources: Mapping[str, str] | None = None) -> str:
    """Every field of ``p`` as TOML, each with its source as a comment; round-trips.
    ``rider_sources``: the sources of the rider ``p`` rides with (``RiderSpec.sources``: by
    field, or ``"all"`` for every field), in place of the rider section's defaults'."""
    from ebike_ocp.params.ebike import EBIKE_CLASSES

    ebike = EBIKE_CLASSES.get(p.ebike)
    lines = [
        f"# ebike-ocp parameter set {p.name!r}: SI units; edit what you need, delete the rest.",
        "# Load with: ebike-ocp optimize --params THIS_FILE",
        f"name = {json.dumps(p.name)}",
        f"ebike = {json.dumps(p.ebike)}" if ebike is not None else
        f"# e-bike {p.ebike!r} (from a file): its motor and battery are below",
    ]
    for section in dataclasses.fields(p):
        if section.name in ("name", "ebike"):
            continue
        comp = getattr(p, section.name)
        lines += ["", f"[{section.name}]"]
        if hasattr(type(comp), "model"):
            note = _MODEL_NOTES.get(section.name, f"the {section.name} model")
            lines.append(f"model = {json.dumps(comp.model)}  # {note}")
        default = _default_of(comp)
        for f in dataclasses.fields(comp):
            source = _source(p.name, section.name, f, getattr(comp, f.name), default)
            if ebike is not None and section.name in ("motor", "battery"):
                # the class's source, unless the value was overridden
                same = getattr(comp, f.name) == getattr(getattr(ebike, section.name), f.name)
                source = ebike.sources.get(f"{section.name}.{f.name}", source) if same else (
                    "override of the e-bike class")
            if section.name == "rider" and rider_sources:
                source = rider_sources.get(f.name, rider_sources.get("all", source))
            lines.append(f"{f.name} = {_toml_value(getattr(comp, f.name))}  # {source}")
    return "\n".join(lines) + "\n"
