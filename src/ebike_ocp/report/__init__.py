"""Figures, tables and reports: they render what the studies and the methods return (plans,
:mod:`ebike_ocp.plan.results`) and run nothing (no solver, no simulator).

The names are imported on first use (:mod:`ebike_ocp.support.lazy`): a plan-writing command
that draws its figure in a process of its own (:mod:`ebike_ocp.report.figure_process`) never
imports matplotlib itself.
"""

from typing import TYPE_CHECKING

from ebike_ocp.support.lazy import exports_of, lazy_exports

if TYPE_CHECKING:
    from ebike_ocp.report.comparison import comparison_markdown as comparison_markdown
    from ebike_ocp.report.comparison import write_comparison as write_comparison
    from ebike_ocp.report.figures import plot_plan as plot_plan
    from ebike_ocp.report.figures import plot_plans as plot_plans
    from ebike_ocp.report.figures import save_figure as save_figure
    from ebike_ocp.report.validation import write_validation as write_validation

_EXPORTS = exports_of({
    "ebike_ocp.report.comparison": ["comparison_markdown", "write_comparison"],
    "ebike_ocp.report.figures": ["plot_plan", "plot_plans", "save_figure"],
    "ebike_ocp.report.validation": ["write_validation"],
})
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

__all__ = sorted(_EXPORTS)  # one list: the names and their modules above
