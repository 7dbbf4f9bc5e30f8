"""The reference grid dynamic programme over (v, SOF, SOC) and its feedback table.

>>> from ebike_ocp.dp import DPSettings, solve_route_dp  # doctest: +SKIP
>>> result = solve_route_dp(load_route("mt-tam-climb"), Params(), DPSettings())  # doctest: +SKIP
>>> result.plan.summary["travel_time_s"], result.table(1000.0, 6.0, 0.2, 0.9)  # doctest: +SKIP

The names are imported on first use (:mod:`ebike_ocp.support.lazy`): ``ebike_ocp.dp.settings`` alone
imports neither numba nor the model.
"""

from typing import TYPE_CHECKING

from ebike_ocp.support.lazy import exports_of, lazy_exports

if TYPE_CHECKING:
    from ebike_ocp.dp.backward_pass import backward as backward
    from ebike_ocp.dp.grid import StateGrid as StateGrid
    from ebike_ocp.dp.grid import check_memory as check_memory
    from ebike_ocp.dp.grid import memory_estimate_mb as memory_estimate_mb
    from ebike_ocp.dp.settings import DPSettings as DPSettings
    from ebike_ocp.dp.solve import STAGES as STAGES
    from ebike_ocp.dp.solve import DPResult as DPResult
    from ebike_ocp.dp.solve import forward as forward
    from ebike_ocp.dp.solve import solve_mesh_dp as solve_mesh_dp
    from ebike_ocp.dp.solve import solve_route_dp as solve_route_dp
    from ebike_ocp.dp.table import TABLE_FORMAT as TABLE_FORMAT
    from ebike_ocp.dp.table import Decision as Decision
    from ebike_ocp.dp.table import DPTable as DPTable
    from ebike_ocp.dp.table import interpolate as interpolate

_EXPORTS = exports_of({
    "ebike_ocp.dp.backward_pass": ["backward"],
    "ebike_ocp.dp.grid": ["StateGrid", "check_memory", "memory_estimate_mb"],
    "ebike_ocp.dp.settings": ["DPSettings"],
    "ebike_ocp.dp.solve": ["STAGES", "DPResult", "forward", "solve_mesh_dp", "solve_route_dp"],
    "ebike_ocp.dp.table": ["TABLE_FORMAT", "Decision", "DPTable", "interpolate"],
})
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

__all__ = sorted(_EXPORTS)  # one list: the names and their modules above
