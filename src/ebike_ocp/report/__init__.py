"""Figures, tables and reports; they read only :class:`ebike_ocp.plan.Plan`."""

from ebike_ocp.report.comparison import (
    comparison_markdown,
    comparison_table,
    savings_summary,
    write_comparison,
)
from ebike_ocp.report.figures import plot_plan, plot_plans, save_figure
from ebike_ocp.report.validation import Validation, run_validation, write_validation

__all__ = [
    "Validation",
    "comparison_markdown",
    "comparison_table",
    "plot_plan",
    "plot_plans",
    "run_validation",
    "save_figure",
    "savings_summary",
    "write_comparison",
    "write_validation",
]
