"""The parameters a plan was made with, as its summary.json records them (``params``: the
bike, its e-bike class, the rider, the environment; ``rider``: the rider's name and sources),
and where another parameter set differs from them.

``simulate --strategy plan`` rides a plan on the bike and rider it was made for unless told
otherwise (:mod:`ebike_ocp.cli.plan_inputs`); a plan without these records (none written
before them) is ridden as before, on the parameters the command line gives.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

from ebike_ocp.errors import InputError
from ebike_ocp.params import Params
from ebike_ocp.params.riders import RiderSpec

#: The parts of a parameter set a plan's rider is told about: the bike (its e-bike class:
#: the motor and the battery), the rider, and the rest (the bicycle, the drivetrain, the
#: environment, the limits, the initial state, the set's name).
PARTS = ("bike", "rider", "other")


def _infinite(value: Any) -> Any:
    """summary.json's ``params`` with its nulls as infinity: a limit that is absent (a bike
    without a cut-off, a plan without a step limit) is written as null
    (:mod:`ebike_ocp.io.json_text`), and a parameter's only non-finite value is infinity."""
    if value is None:
        return math.inf
    if isinstance(value, Mapping):
        return {k: _infinite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_infinite(v) for v in value]
    return value


def recorded_params(summary: Mapping[str, Any]) -> Params | None:
    """The parameters the plan was made with (summary.json ``params``); None if the summary
    records none. InputError if they are not a parameter set this version reads (a plan of
    an older version whose sections have changed since)."""
    data = summary.get("params")
    if not isinstance(data, Mapping):
        return None
    try:
        return Params().replace(**_infinite(dict(data)))
    except (InputError, TypeError) as exc:
        why = str(exc).removeprefix("override: ").split(" (known:")[0]
        raise InputError(f"its summary.json params cannot be read ({why})") from None


def recorded_rider(summary: Mapping[str, Any], params: Params) -> RiderSpec:
    """The rider the plan was made for: ``params``' rider (the plan's own) with the name,
    sources and notes summary.json ``rider`` records (default: 'the plan's rider')."""
    block = summary.get("rider")
    block = block if isinstance(block, Mapping) else {}
    name = block.get("name")
    sources = block.get("sources")
    notes = block.get("notes")
    spec = RiderSpec.of(params.rider, name if isinstance(name, str) and name.strip()
                        else "the plan's rider",
                        {str(k): str(v) for k, v in sources.items()}
                        if isinstance(sources, Mapping) else {})
    if isinstance(notes, list):
        spec = dataclasses.replace(spec, notes=tuple(str(n) for n in notes))
    return spec


def _flat(params: Params) -> dict[str, Any]:
    """``section.field`` -> value (the labels ``name`` and ``ebike`` as they are)."""
    out: dict[str, Any] = {}
    for key, value in params.to_dict().items():
        if isinstance(value, Mapping):
            out.update({f"{key}.{k}": v for k, v in value.items()})
        else:
            out[key] = value
    return out


def _part(key: str) -> str:
    if key == "ebike" or key.startswith(("motor.", "battery.")):
        return "bike"
    return "rider" if key.startswith("rider.") else "other"


def changed(made: Params, params: Params) -> dict[str, list[str]]:
    """The parameters (``section.field``, or the label ``ebike``, ``name``) in which
    ``params`` differs from ``made``, by part (:data:`PARTS`); an empty list: that part is
    the same."""
    a, b = _flat(made), _flat(params)
    out: dict[str, list[str]] = {part: [] for part in PARTS}
    missing = object()
    for key in sorted(set(a) | set(b)):
        if a.get(key, missing) != b.get(key, missing):
            out[_part(key)].append(key)
    return out
