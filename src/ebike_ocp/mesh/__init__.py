"""The road as the methods see it: nodes, intervals, collocation cells, grade and headwind per
cell, and the piecewise-constant :class:`Road` (neutral ground for the NLP, the DP, the checks
and the simulator, none of which imports another for it).

``collocation`` holds the collocation points and quadrature weights, which define the cells.
The names are imported on first use (:mod:`ebike_ocp.support.lazy`): ``ebike_ocp.mesh.defaults``
alone imports neither NumPy nor CasADi.
"""

from typing import TYPE_CHECKING

from ebike_ocp.support.lazy import exports_of, lazy_exports

if TYPE_CHECKING:
    from ebike_ocp.mesh.collocation import CollocationScheme as CollocationScheme
    from ebike_ocp.mesh.collocation import collocation_scheme as collocation_scheme
    from ebike_ocp.mesh.defaults import DEFAULT_DEGREE as DEFAULT_DEGREE
    from ebike_ocp.mesh.defaults import DEFAULT_SCHEME as DEFAULT_SCHEME
    from ebike_ocp.mesh.road import MeshInputs as MeshInputs
    from ebike_ocp.mesh.road import Road as Road
    from ebike_ocp.mesh.road import default_scheme as default_scheme
    from ebike_ocp.mesh.road import mesh_inputs as mesh_inputs
    from ebike_ocp.mesh.road import mesh_on_nodes as mesh_on_nodes

_EXPORTS = exports_of({
    "ebike_ocp.mesh.collocation": ["CollocationScheme", "collocation_scheme"],
    "ebike_ocp.mesh.defaults": ["DEFAULT_DEGREE", "DEFAULT_SCHEME"],
    "ebike_ocp.mesh.road": ["MeshInputs", "Road", "default_scheme", "mesh_inputs",
                            "mesh_on_nodes"],
})
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

__all__ = sorted(_EXPORTS)  # one list: the names and their modules above
