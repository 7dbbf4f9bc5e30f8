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
    from ebike_ocp.studies.sweep.engine import SweepRun as SweepRun
    from ebike_ocp.studies.sweep.engine import run_sweep as run_sweep
    from ebike_ocp.studies.sweep.presets import PRESET_AXES as PRESET_AXES
    from ebike_ocp.studies.sweep.presets import register_preset_axis as register_preset_axis
    from ebike_ocp.studies.sweep.spec import SweepSpec as SweepSpec
    from ebike_ocp.studies.sweep.spec import load_spec as load_spec
    from ebike_ocp.studies.sweep.spec import parse_spec as parse_spec

_EXPORTS = exports_of({
    "ebike_ocp.studies.sweep.engine": ["SweepRun", "run_sweep"],
    "ebike_ocp.studies.sweep.presets": ["PRESET_AXES", "register_preset_axis"],
    "ebike_ocp.studies.sweep.spec": ["SweepSpec", "load_spec", "parse_spec"],
})
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

__all__ = sorted(_EXPORTS)  # one list: the names and their modules above
