"""The cases of a sweep and their content keys.

A case is one route, one parameter combination and one method. Its key is a hash of what
determines its result: the route file's bytes and loading options, the full parameter set the
overrides produce (so two specs that reach the same parameters share results), the method and
its settings, and the package version (not the time limit: a case that finished within one
limit finishes within a larger one; ``--retry-failed`` re-runs those stopped by it). A
finished case is stored under its key; a sweep skips every case whose key it already holds.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from ebike_ocp.errors import InputError
from ebike_ocp.params import PARAMETER_SETS, Params, load_params
from ebike_ocp.routes.loader import resolve_route_path
from ebike_ocp.studies.sweep.presets import AFTER_FILE, BEFORE_FILE, PRESET_AXES
from ebike_ocp.studies.sweep.spec import MethodSpec, Override, RouteRef, SweepSpec

#: What a case computes beyond its inputs, versioned: 2 since the NLP refines its mesh as
#: ``optimize`` does (a store of uniform-mesh results is not read back as refined ones).
KEY_VERSION = 2


def package_version() -> str:
    try:
        return metadata.version("ebike-ocp")
    except metadata.PackageNotFoundError:  # a source tree on PYTHONPATH
        return "unknown"


def case_params(spec: SweepSpec, override: Override) -> Params:
    """The parameters of one combination, made as the riding commands make them: the base set,
    the presets applied before the parameter file (``ebike``, as ``--ebike``), the file, the
    presets applied after it (``rider``, as ``--rider``), the field overrides. InputError
    naming the override key and value if one is out of range or a preset's file is bad."""
    base = override.get("base", spec.base)
    params = _apply_presets(spec, override, PARAMETER_SETS[base], BEFORE_FILE)
    params = load_params(spec.params_file, base=params)
    params = _apply_presets(spec, override, params, AFTER_FILE)
    sections: dict[str, dict[str, Any]] = {}
    for path, value in override.items():
        if "." in path:
            section, name = path.split(".", 1)
            sections.setdefault(section, {})[name] = value
    if not sections:
        return params
    try:
        return params.replace(**sections)
    except InputError as exc:
        shown = ", ".join(f"{k} = {v!r}" for k, v in override.items())
        raise InputError(f"sweep spec case ({shown}): {exc}") from None


def _apply_presets(spec: SweepSpec, override: Override, params: Params, stage: str) -> Params:
    for key, axis in PRESET_AXES.items():
        if key == "base" or key not in override or axis.stage != stage:
            continue
        value = override[key]
        try:
            params = axis.apply(params, axis.resolve(value, spec.root))
        except InputError as exc:
            raise InputError(f"sweep spec {key} = {value!r}: {exc}") from None
    return params


@dataclass(frozen=True)
class RouteSource:
    """A route as the sweep sends it to a worker: its file's bytes (so a worker on another
    machine needs no shared file system) and content hash, or why it cannot be read."""

    ref: RouteRef
    suffix: str = ""
    data: bytes = b""
    sha256: str = ""
    error: str = ""

    def without_data(self) -> RouteSource:
        """The same source without its bytes (a task whose route travels separately)."""
        return dataclasses.replace(self, data=b"")


def read_route_source(ref: RouteRef) -> RouteSource:
    """The bytes of a route file (or a bundled route); a missing file is recorded, not raised."""
    try:
        path, _ = resolve_route_path(ref.source)
        data = Path(path).read_bytes()
    except InputError as exc:
        return RouteSource(ref, error=str(exc))
    except OSError as exc:
        return RouteSource(ref, error=f"{ref.source}: cannot read file ({exc.strerror})")
    return RouteSource(ref, Path(path).suffix.lower(), data, hashlib.sha256(data).hexdigest())


@dataclass(frozen=True)
class Case:
    """One case of a sweep: ``index`` is its place in the spec's order."""

    index: int
    route: RouteRef
    override: Override
    method: MethodSpec
    params: Params
    key: str  # content key ("" if the route cannot be read: such a case is never stored)


def content_key(route: RouteSource, spec: SweepSpec, params: Params, method: MethodSpec) -> str:
    """The hash of everything that determines a case's result."""
    pdict = params.to_dict()
    pdict.pop("name", None)  # a label, not an input
    blob = json.dumps(
        {
            "route_sha256": route.sha256,
            "route_loading": {"step_m": spec.route_step_m,
                              "smoothing_window_m": spec.route_smoothing_m},
            "params": pdict,
            "method": method.name,
            "settings": method.settings,
            "warm_start": spec.warm_start and method.name == "nlp",
            "version": package_version(),
            "key_version": KEY_VERSION,
        },
        sort_keys=True, default=str,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:32]


def expand_cases(spec: SweepSpec, sources: dict[str, RouteSource]) -> list[Case]:
    """Every case in spec order: route-major, then parameter combination, then method (so
    neighbouring cases share a route and differ in one override: good warm starts)."""
    cases: list[Case] = []
    params_of = [case_params(spec, o) for o in spec.overrides]
    for ref in spec.routes:
        src = sources[ref.name]
        for o, params in zip(spec.overrides, params_of, strict=True):
            for m in spec.methods:
                key = content_key(src, spec, params, m) if not src.error else ""
                cases.append(Case(len(cases), ref, o, m, params, key))
    return cases
