"""Figures, tables and reports; they read only :class:`ebike_ocp.plan.Plan`."""

from ebike_ocp.report.figures import plot_plan, plot_plans, save_figure
from ebike_ocp.report.validation import Validation, run_validation, write_validation

__all__ = [
    "Validation",
    "plot_plan",
    "plot_plans",
    "run_validation",
    "save_figure",
    "write_validation",
]
