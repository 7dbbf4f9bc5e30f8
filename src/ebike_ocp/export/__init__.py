"""The plan taken on the road: sections, the cue sheet, bike-computer exports (FIT course and
workout, GPX, Zwift) and the interactive plan page.

Reports render data and run nothing: this package reads a :class:`~ebike_ocp.plan.plan.Plan` (and
the route positions written beside it) and never imports a solver, the simulator or the CLI.
Like ``plan`` and ``checks``, the package imports nothing: import the module itself
(``from ebike_ocp.export.cues import CueSheet``), so that the format names and the start time
(``ebike_ocp.export.formats``) are checked without importing the renderers.
"""
