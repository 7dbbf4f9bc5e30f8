"""The plan taken on the road: sections, the cue sheet, bike-computer exports (FIT course and
workout, GPX, Zwift) and the interactive plan page.

Reports render data and run nothing: this package reads a :class:`~ebike_ocp.plan.plan.Plan` (and
the route positions written beside it) and never imports a solver, the simulator or the CLI.
The names are imported on first use (:mod:`ebike_ocp.support.lazy`): the format names and the start
time (``ebike_ocp.export.formats``) are checked without importing the renderers.
"""

from typing import TYPE_CHECKING

from ebike_ocp.support.lazy import exports_of, lazy_exports

if TYPE_CHECKING:
    from ebike_ocp.export.cues import CueSheet, format_clock, parse_start, target_w
    from ebike_ocp.export.formats import CUE_FILES, FORMATS, check_start, parse_formats
    from ebike_ocp.export.sections import Section, plan_sections
    from ebike_ocp.export.writer import export_plan, render_exports

_EXPORTS = exports_of({
    "ebike_ocp.export.cues": ["CueSheet", "format_clock", "parse_start", "target_w"],
    "ebike_ocp.export.formats": ["CUE_FILES", "FORMATS", "check_start", "parse_formats"],
    "ebike_ocp.export.sections": ["Section", "plan_sections"],
    "ebike_ocp.export.writer": ["export_plan", "render_exports"],
})
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

__all__ = [
    "CUE_FILES",
    "FORMATS",
    "CueSheet",
    "Section",
    "check_start",
    "export_plan",
    "format_clock",
    "parse_formats",
    "parse_start",
    "plan_sections",
    "render_exports",
    "target_w",
]
