"""The spatial-domain minimum-time problem, transcribed by direct collocation for IPOPT.

The names below are imported on first use (:mod:`ebike_ocp.support.lazy`): importing a light module
of the package (``ebike_ocp.ocp.budget``, ``ebike_ocp.ocp.settings``) does not import CasADi.
"""

from typing import TYPE_CHECKING

from ebike_ocp.support.lazy import exports_of, lazy_exports

if TYPE_CHECKING:
    from ebike_ocp.mesh import MeshInputs as MeshInputs
    from ebike_ocp.mesh import mesh_inputs as mesh_inputs
    from ebike_ocp.ocp.settings import DEFAULT_IPOPT_OPTIONS as DEFAULT_IPOPT_OPTIONS
    from ebike_ocp.ocp.settings import OcpSettings as OcpSettings
    from ebike_ocp.ocp.solve import OcpResult as OcpResult
    from ebike_ocp.ocp.solve import solve_mesh as solve_mesh
    from ebike_ocp.ocp.solve import solve_route as solve_route
    from ebike_ocp.ocp.transcription import Transcription as Transcription
    from ebike_ocp.ocp.transcription import build_transcription as build_transcription

_EXPORTS = exports_of({
    "ebike_ocp.mesh": ["MeshInputs", "mesh_inputs"],
    "ebike_ocp.ocp.settings": ["DEFAULT_IPOPT_OPTIONS", "OcpSettings"],
    "ebike_ocp.ocp.solve": ["OcpResult", "solve_mesh", "solve_route"],
    "ebike_ocp.ocp.transcription": ["Transcription", "build_transcription"],
})
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

__all__ = sorted(_EXPORTS)  # one list: the names and their modules above
