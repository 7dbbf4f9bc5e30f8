"""Sweeps: many cases (routes x parameter overrides x methods) on a Dask cluster, resumable.

>>> from ebike_ocp.studies.sweep import load_spec, run_sweep  # doctest: +SKIP
>>> run = run_sweep(load_spec("battery.toml"), "out/battery")  # doctest: +SKIP
>>> run.table[["route", "battery.capacity_ah", "travel_time_s"]]  # doctest: +SKIP

The names are imported on first use (:mod:`ebike_ocp.support.lazy`): the spec is read and checked
(``ebike_ocp.studies.sweep.spec``) without importing the engine (Dask, pandas, the solvers).
"""

from typing import TYPE_CHECKING

from ebike_ocp.support.lazy import exports_of, lazy_exports

if TYPE_CHECKING:
    from ebike_ocp.studies.sweep.engine import SweepRun, run_sweep
    from ebike_ocp.studies.sweep.presets import PRESET_AXES, register_preset_axis
    from ebike_ocp.studies.sweep.spec import SweepSpec, load_spec, parse_spec

_EXPORTS = exports_of({
    "ebike_ocp.studies.sweep.engine": ["SweepRun", "run_sweep"],
    "ebike_ocp.studies.sweep.presets": ["PRESET_AXES", "register_preset_axis"],
    "ebike_ocp.studies.sweep.spec": ["SweepSpec", "load_spec", "parse_spec"],
})
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

__all__ = [
    "PRESET_AXES",
    "SweepRun",
    "SweepSpec",
    "load_spec",
    "parse_spec",
    "register_preset_axis",
    "run_sweep",
]
