"""Figures, tables and reports: they render what the studies and the methods return (plans,
:mod:`ebike_ocp.plan.results`) and run nothing (no solver, no simulator)."""

from ebike_ocp.report.comparison import comparison_markdown, write_comparison
from ebike_ocp.report.figures import plot_plan, plot_plans, save_figure
from ebike_ocp.report.validation import write_validation

__all__ = [
    "comparison_markdown",
    "plot_plan",
    "plot_plans",
    "save_figure",
    "write_comparison",
    "write_validation",
]
