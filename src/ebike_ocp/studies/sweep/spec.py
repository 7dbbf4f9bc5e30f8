"""The sweep specification: routes x parameter overrides x methods, read from TOML.

A spec (see docs/sweep.md for the full reference)::

    name = "battery-vs-time"
    base = "paper"                 # named parameter set every case starts from
    params = "my_bike.toml"        # optional parameter file over it (relative to the spec)

    [routes]
    bundled = ["mt-tam-climb"]     # bundled route names
    files = ["rides/commute.gpx"]  # route files (relative to the spec)
    folders = ["rides/"]           # every .gpx/.csv/.tcx/.fit file in these folders
    step_m = 10.0                  # route loading options (as load_route)
    smoothing_window_m = 100.0

    [grid]                         # the cartesian product of these lists
    battery.capacity_ah = [4.0, 8.0, 12.0]
    motor.p_motoring_max_w = [250.0, 500.0]

    [[cases]]                      # and/or an explicit list (each combined with the grid)
    rider.mass_kg = 70.0

    [methods.nlp]                  # one table per method, with its settings
    dx_m = 250.0
    [methods.dp]
    dx_m = 500.0
    [methods.simulate]
    strategies = ["aggressive", "even"]
    dt_s = 1.0

    [run]
    time_limit_s = 300.0           # per case
    warm_start = true              # NLP cases start from a neighbouring case's solution

An override key is a parameter path ``section.field`` or a preset axis (:mod:`.presets`):
``base`` picks the named parameter set per case, ``ebike`` the e-bike class and ``rider`` the
rider preset (each also a TOML file relative to the spec), so
``grid.rider = ["recreational", "elite"]`` is an ordinary override key.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ebike_ocp.errors import InputError
from ebike_ocp.params.toml_file import read_toml
from ebike_ocp.routes.bundled import BUNDLED_ROUTES
from ebike_ocp.routes.loader import READER_NAMES
from ebike_ocp.studies.sweep.presets import PRESET_AXES

Override = dict[str, Any]  # parameter path -> value

SPEC_KEYS = ("name", "base", "params", "routes", "grid", "cases", "methods", "run")
ROUTE_KEYS = ("bundled", "files", "folders", "step_m", "smoothing_window_m")
METHODS = ("nlp", "dp", "simulate")
RUN_KEYS = ("time_limit_s", "warm_start")
DEFAULT_TIME_LIMIT_S = 600.0


@dataclass(frozen=True)
class RouteRef:
    """A route of the sweep: its name in the table and where it comes from (a file path, or
    a bundled route name)."""

    name: str
    source: str


@dataclass(frozen=True)
class MethodSpec:
    """One method of the sweep: ``nlp``, ``dp`` or ``sim:<strategy>``, and its settings (the
    fields of OcpSettings, DPSettings or SimSettings)."""

    name: str
    settings: dict[str, Any]


@dataclass(frozen=True)
class SweepSpec:
    """A parsed, validated sweep spec (paths resolved against the spec's folder)."""

    name: str
    base: str
    params_file: Path | None
    routes: tuple[RouteRef, ...]
    overrides: tuple[Override, ...]  # one per parameter combination, in grid order
    override_keys: tuple[str, ...]  # every key any combination sets, in spec order
    methods: tuple[MethodSpec, ...]
    route_step_m: float = 10.0
    route_smoothing_m: float = 100.0
    time_limit_s: float = DEFAULT_TIME_LIMIT_S
    warm_start: bool = True
    source: str = field(default="<spec>", compare=False)
    root: Path = field(default=Path("."), compare=False)  # the folder files are relative to

    @property
    def n_cases(self) -> int:
        return len(self.routes) * len(self.overrides) * len(self.methods)


def _fail(where: str, msg: str) -> InputError:
    return InputError(f"sweep spec {where}: {msg}")


def _flatten(table: Mapping[str, Any], where: str, prefix: str = "") -> dict[str, Any]:
    """Nested tables (TOML dotted keys) to parameter paths:
    ``{"battery": {"capacity_ah": [..]}}`` -> ``{"battery.capacity_ah": [..]}``."""
    out: dict[str, Any] = {}
    for k, v in table.items():
        path = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_flatten(v, where, f"{path}."))
        else:
            out[path] = v
    return out


def _section_fields(section: str) -> tuple[str, ...]:
    """The fields a ``section.field`` key may name: those of the section's parameters, and for
    a section chosen by a model name (the rider, the motor) those of every registered model
    (a critical-power rider's ``rider.cp_w``); whether the case's own model has the field is
    checked when its parameters are made."""
    from ebike_ocp.params import Params
    from ebike_ocp.params.parameter_set import MODEL_SECTIONS

    classes = [type(getattr(Params(), section))]
    classes += list(MODEL_SECTIONS.get(section, {}).values())
    return tuple(dict.fromkeys(f for c in classes for f in c.__dataclass_fields__))


def check_override_key(key: str, value: Any, where: str, root: Path | None = None) -> None:
    """A key must be a preset axis or ``section.field`` of the parameters, with a value of the
    right kind (the value's range is checked when the case's parameters are made); a preset
    axis's file is relative to ``root``."""
    from ebike_ocp.params import Params

    if key in PRESET_AXES:
        if not isinstance(value, str):
            raise _fail(where, f"{key} must be the name of a preset, got {value!r}")
        try:
            PRESET_AXES[key].check(value, root)
        except InputError as exc:
            raise _fail(where, str(exc)) from None
        return
    parts = key.split(".")
    sections = [k for k, v in Params().to_dict().items() if isinstance(v, dict)]
    if len(parts) != 2 or parts[0] not in sections:
        raise _fail(where, f"unknown override key {key!r} (a preset axis: "
                    f"{', '.join(PRESET_AXES)}; or section.field with section one of "
                    f"{', '.join(sections)})")
    known = _section_fields(parts[0])
    if parts[1] not in known:
        raise _fail(where, f"unknown parameter {key!r} (known in [{parts[0]}]: "
                    f"{', '.join(known)})")
    if isinstance(value, bool) or not isinstance(value, int | float | list):
        raise _fail(where, f"{key} must be a number, got {value!r}")


def _routes(data: Any, root: Path) -> tuple[list[RouteRef], float, float]:
    if not isinstance(data, Mapping):
        raise _fail("[routes]", "must be a table with bundled / files / folders")
    unknown = set(data) - set(ROUTE_KEYS)
    if unknown:
        raise _fail("[routes]", f"unknown key {sorted(unknown)[0]!r} "
                    f"(known: {', '.join(ROUTE_KEYS)})")
    refs: list[RouteRef] = []

    def strings(key: str) -> list[str]:
        v = data.get(key, [])
        if isinstance(v, str):
            v = [v]
        if not isinstance(v, list) or not all(isinstance(s, str) for s in v):
            raise _fail(f"routes.{key}", f"must be a list of strings, got {v!r}")
        return v

    for name in strings("bundled"):
        if name not in BUNDLED_ROUTES:
            raise _fail("routes.bundled", f"unknown bundled route {name!r} "
                        f"(known: {', '.join(sorted(BUNDLED_ROUTES))})")
        refs.append(RouteRef(name, name))
    for f in strings("files"):
        p = (root / f).resolve()
        refs.append(RouteRef(p.stem, str(p)))  # a missing file is a failing case, not a crash
    for d in strings("folders"):
        folder = (root / d).resolve()
        if not folder.is_dir():
            raise _fail("routes.folders", f"{folder} is not a folder")
        files = sorted(p for p in folder.iterdir() if p.suffix.lower() in READER_NAMES)
        if not files:
            raise _fail("routes.folders", f"{folder} holds no route file "
                        f"({', '.join(sorted(READER_NAMES))})")
        refs.extend(RouteRef(p.stem, str(p)) for p in files)
    if not refs:
        raise _fail("[routes]", "names no route")
    refs = list(dict.fromkeys(refs))  # a file named twice (in files and in a folder): once
    names = [r.name for r in refs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise _fail("[routes]", f"two routes are called {dup[0]!r}; rename one of the files")
    step = _positive(data.get("step_m", 10.0), "routes.step_m")
    smooth = data.get("smoothing_window_m", 100.0)
    if isinstance(smooth, bool) or not isinstance(smooth, int | float) or not (
            math.isfinite(smooth) and smooth >= 0):
        raise _fail("routes.smoothing_window_m", f"must be a number >= 0, got {smooth!r}")
    return refs, step, float(smooth)


def _positive(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v > 0):
        raise _fail(where, f"must be a positive number, got {v!r}")
    return float(v)


def _overrides(grid: Any, cases: Any, root: Path) -> tuple[list[Override], list[str]]:
    if not isinstance(grid, Mapping):
        raise _fail("[grid]", f"must be a table of lists, got {grid!r}")
    flat = _flatten(grid, "[grid]")
    axes: list[tuple[str, list[Any]]] = []
    for key, values in flat.items():
        if not isinstance(values, list) or not values:
            raise _fail(f"grid.{key}", f"must be a non-empty list of values, got {values!r}")
        for v in values:
            check_override_key(key, v, f"grid.{key}", root)
        axes.append((key, values))
    if not isinstance(cases, list) or not all(isinstance(c, Mapping) for c in cases):
        raise _fail("[[cases]]", "must be an array of tables")
    listed: list[Override] = []
    for i, c in enumerate(cases):
        fc = _flatten(c, f"cases[{i}]")
        for key, v in fc.items():
            check_override_key(key, v, f"cases[{i}].{key}", root)
            if key in flat:
                raise _fail(f"cases[{i}].{key}", "is also a grid axis; set it in one place")
        listed.append(fc)
    listed = listed or [{}]
    combos: list[Override] = []
    for values in itertools.product(*(v for _, v in axes)):
        g = dict(zip((k for k, _ in axes), values, strict=True))
        combos.extend({**g, **c} for c in listed)
    keys = [k for k, _ in axes]
    for c in listed:
        keys.extend(k for k in c if k not in keys)
    return combos, keys


def _methods(data: Any) -> list[MethodSpec]:
    from ebike_ocp.studies.sweep.methods import check_method_settings, simulator_strategies

    if not isinstance(data, Mapping) or not data:
        raise _fail("[methods]", f"must name at least one of {', '.join(METHODS)}")
    out: list[MethodSpec] = []
    for name, settings in data.items():
        if name not in METHODS:
            raise _fail("[methods]", f"unknown method {name!r} (known: {', '.join(METHODS)})")
        if not isinstance(settings, Mapping):
            raise _fail(f"[methods.{name}]", "must be a table of settings")
        settings = dict(settings)
        if name == "simulate":
            strategies = settings.pop("strategies", None)
            known = simulator_strategies()
            if (not isinstance(strategies, list) or not strategies
                    or not all(isinstance(s, str) for s in strategies)):
                raise _fail("methods.simulate.strategies",
                            f"must be a non-empty list of strategies ({', '.join(known)})")
            for s in strategies:
                if s not in known:
                    raise _fail("methods.simulate.strategies",
                                f"unknown strategy {s!r} (known: {', '.join(known)})")
            check_method_settings("simulate", settings, f"[methods.{name}]")
            out.extend(MethodSpec(f"sim:{s}", settings) for s in strategies)
        else:
            check_method_settings(name, settings, f"[methods.{name}]")
            out.append(MethodSpec(name, settings))
    return out


def parse_spec(data: Mapping[str, Any], root: Path, source: str = "<spec>") -> SweepSpec:
    """Validate a spec's TOML data; paths are relative to ``root``. InputError names the key."""
    unknown = set(data) - set(SPEC_KEYS)
    if unknown:
        raise _fail(source, f"unknown key {sorted(unknown)[0]!r} (known: {', '.join(SPEC_KEYS)})")
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str):
        raise _fail("name", f"must be a string, got {name!r}")
    base = data.get("base", "paper")
    from ebike_ocp.params import PARAMETER_SETS

    if not isinstance(base, str) or base not in PARAMETER_SETS:
        raise _fail("base", f"must name a parameter set ({', '.join(PARAMETER_SETS)}), "
                    f"got {base!r}")
    params_file = data.get("params")
    pf: Path | None = None
    if params_file is not None:
        if not isinstance(params_file, str):
            raise _fail("params", f"must be a file name, got {params_file!r}")
        pf = (root / params_file).resolve()
        if not pf.is_file():
            raise _fail("params", f"parameter file {pf} does not exist")
    if "routes" not in data:
        raise _fail(source, "has no [routes] table")
    routes, step, smooth = _routes(data["routes"], root)
    overrides, keys = _overrides(data.get("grid", {}), data.get("cases", []), root)
    if "methods" not in data:
        raise _fail(source, "has no [methods] table")
    methods = _methods(data["methods"])
    run = data.get("run", {})
    if not isinstance(run, Mapping):
        raise _fail("[run]", "must be a table")
    bad = set(run) - set(RUN_KEYS)
    if bad:
        raise _fail("[run]", f"unknown key {sorted(bad)[0]!r} (known: {', '.join(RUN_KEYS)})")
    limit = _positive(run.get("time_limit_s", DEFAULT_TIME_LIMIT_S), "run.time_limit_s")
    warm = run.get("warm_start", True)
    if not isinstance(warm, bool):
        raise _fail("run.warm_start", f"must be true or false, got {warm!r}")
    spec = SweepSpec(
        name=name, base=base, params_file=pf, routes=tuple(routes), overrides=tuple(overrides),
        override_keys=tuple(keys), methods=tuple(methods), route_step_m=step,
        route_smoothing_m=smooth, time_limit_s=limit, warm_start=warm, source=source,
        root=root,
    )
    # Every combination must give valid parameters: a range error is the spec's, found now.
    from ebike_ocp.studies.sweep.cases import case_params

    for o in overrides:
        case_params(spec, o)
    return spec


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep spec file."""
    p = Path(path)
    data = read_toml(p, "sweep spec")  # the one TOML reader: BOM, encoding, huge numbers
    return parse_spec(data, p.resolve().parent, str(p))
