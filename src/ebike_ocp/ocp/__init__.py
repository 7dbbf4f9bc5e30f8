"""The spatial-domain minimum-time problem, transcribed by direct collocation for IPOPT.

The names below are imported on first use (:mod:`ebike_ocp.support.lazy`): importing a light module
of the package (``ebike_ocp.ocp.budget``, ``ebike_ocp.ocp.settings``) does not import CasADi.
"""

from typing import TYPE_CHECKING

from ebike_ocp.support.lazy import exports_of, lazy_exports

if TYPE_CHECKING:
    # MeshInputs and mesh_inputs live in ebike_ocp.mesh; re-exported for the NLP's callers.
    from ebike_ocp.mesh import MeshInputs, mesh_inputs
    from ebike_ocp.ocp.settings import DEFAULT_IPOPT_OPTIONS, OcpSettings
    from ebike_ocp.ocp.solve import OcpResult, solve_mesh, solve_route
    from ebike_ocp.ocp.transcription import Transcription, build_transcription

_EXPORTS = exports_of({
    "ebike_ocp.mesh": ["MeshInputs", "mesh_inputs"],
    "ebike_ocp.ocp.settings": ["DEFAULT_IPOPT_OPTIONS", "OcpSettings"],
    "ebike_ocp.ocp.solve": ["OcpResult", "solve_mesh", "solve_route"],
    "ebike_ocp.ocp.transcription": ["Transcription", "build_transcription"],
})
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

__all__ = [
    "DEFAULT_IPOPT_OPTIONS",
    "MeshInputs",
    "OcpResult",
    "OcpSettings",
    "Transcription",
    "build_transcription",
    "mesh_inputs",
    "solve_mesh",
    "solve_route",
]
