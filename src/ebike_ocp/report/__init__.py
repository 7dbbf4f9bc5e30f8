"""Figures, tables and reports; they read only :class:`ebike_ocp.plan.Plan`."""

from ebike_ocp.report.figures import plot_plan, plot_plans, save_figure

__all__ = ["plot_plan", "plot_plans", "save_figure"]
