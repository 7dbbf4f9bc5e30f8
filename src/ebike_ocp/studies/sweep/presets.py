"""Preset axes: override keys whose value is the name of a preset (or a preset's file), not a
number.

Three axes are registered here:

- ``base``: the named parameter sets of :mod:`ebike_ocp.params` (``paper``, ``paper-70rpm``);
- ``ebike``: the e-bike classes of :mod:`ebike_ocp.params.ebike` (``paper``, ``eu-pedelec``,
  ``us-class-1`` ...), or an e-bike TOML file, as ``--ebike`` takes;
- ``rider``: the rider presets of :mod:`ebike_ocp.params.riders` (``recreational``,
  ``trained-amateur``, ``elite``, ``paper``), or a rider TOML file, as ``--rider`` takes.

A file is named relative to the spec's folder. A case's parameters are made in the order the
riding commands make them (``--ebike``, then ``--params``, then ``--rider``): the ``base`` set,
its ``ebike`` class, the spec's parameter file, its ``rider``, then the ``section.field``
overrides. So a field override always wins over a preset. A case without a ``rider`` keeps the
rider of its parameters (the ``paper`` set's: the paper's rider), unlike the commands, whose
default is the trained amateur: put ``rider = "trained-amateur"`` in the spec to ride him.

Another axis registers itself with :func:`register_preset_axis` and is then an ordinary key of
a spec's ``[grid]`` or ``[[cases]]``: nothing else in the sweep changes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ebike_ocp.errors import InputError
from ebike_ocp.params import PARAMETER_SETS, Params

#: When an axis is applied: before the spec's parameter file (as ``--ebike``) or after it.
BEFORE_FILE = "before_file"
AFTER_FILE = "after_file"


@dataclass(frozen=True)
class PresetAxis:
    """An axis of named presets: ``names()`` lists them, ``apply(params, value)`` returns the
    parameters with the preset applied (``base`` replaces them; ``rider`` replaces the
    rider). With ``files``, a value that is not a name is a TOML file (relative to the spec's
    folder); ``apply`` then gets its absolute path."""

    key: str
    names: Callable[[], tuple[str, ...]]
    apply: Callable[[Params, str], Params]
    files: bool = False
    stage: str = AFTER_FILE
    what: str = ""  # what a value names, for messages (default "<key> preset")

    def resolve(self, value: str, root: Path) -> str:
        """The value ``apply`` takes: a preset's name, or a file's absolute path."""
        if value in self.names() or not self.files:
            return value
        return str((root / value).resolve())

    def check(self, value: str, root: Path | None = None) -> None:
        """InputError naming the value if it is no preset (nor, with ``files``, a file)."""
        known = self.names()
        if value in known:
            return
        if self.files and root is not None and (root / value).is_file():
            return
        also = "; or a TOML file, relative to the spec" if self.files else ""
        shown = f"{value!r} (no such file)" if self.files and value.endswith(".toml") else (
            repr(value))
        raise InputError(f"unknown {self.what or self.key + ' preset'} {shown} "
                         f"(known: {', '.join(known)}{also})")


PRESET_AXES: dict[str, PresetAxis] = {}


def register_preset_axis(key: str, names: Callable[[], tuple[str, ...]],
                         apply: Callable[[Params, str], Params], *, files: bool = False,
                         stage: str = AFTER_FILE, what: str = "") -> None:
    """Make ``key`` an override key whose values are the preset names ``names()`` (and, with
    ``files``, TOML files); ``stage``: applied before or after the spec's parameter file."""
    if "." in key:
        raise ValueError(f"a preset axis key has no dot (that is a parameter path): {key!r}")
    if stage not in (BEFORE_FILE, AFTER_FILE):
        raise ValueError(f"stage must be {BEFORE_FILE!r} or {AFTER_FILE!r}, got {stage!r}")
    PRESET_AXES[key] = PresetAxis(key, names, apply, files, stage, what)


def _ebike_names() -> tuple[str, ...]:
    from ebike_ocp.params.ebike import EBIKE_CLASSES

    return tuple(EBIKE_CLASSES)


def _apply_ebike(params: Params, value: str) -> Params:
    from ebike_ocp.params.ebike import load_ebike

    return load_ebike(value).apply(params)


def _rider_names() -> tuple[str, ...]:
    from ebike_ocp.params.riders import RIDER_PRESETS

    return tuple(RIDER_PRESETS)


def _apply_rider(params: Params, value: str) -> Params:
    from ebike_ocp.params.riders import load_rider

    return load_rider(value).apply(params)


register_preset_axis("base", lambda: tuple(PARAMETER_SETS), lambda p, name: PARAMETER_SETS[name])
register_preset_axis("ebike", _ebike_names, _apply_ebike, files=True, stage=BEFORE_FILE,
                     what="e-bike class")
register_preset_axis("rider", _rider_names, _apply_rider, files=True, stage=AFTER_FILE,
                     what="rider preset")
