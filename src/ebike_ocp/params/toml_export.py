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
            lines.append(f"model = {json.dumps(comp.model)}  # the {section.name} model")
        for f in dataclasses.fields(comp):
            source = f.metadata.get("source", "")
            if ebike is not None and section.name in ("motor", "battery"):
                # the class's source, unless the value was overridden
                same = getattr(comp, f.name) == getattr(getattr(ebike, section.name), f.name)
                source = ebike.sources.get(f"{section.name}.{f.name}", source) if same else (
                    "override of the e-bike class")
            if section.name == "rider" and rider_sources:
                source = rider_sources.get(f.name, rider_sources.get("all", source))
            lines.append(f"{f.name} = {_toml_value(getattr(comp, f.name))}  # {source}")
    return "\n".join(lines) + "\n"
