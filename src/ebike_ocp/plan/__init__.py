"""The plan: the one result every method produces, and what it is made of.

``plan.plan`` (the :class:`~ebike_ocp.plan.plan.Plan` type and its files' text), ``plan.status``
(how a method's run ended), ``plan.stats`` (each method's statistics), ``plan.summary``
(the one typed summary every method builds, and its serialiser to summary.json), ``plan.table`` (the
per-node table from states and controls), ``plan.assist_modes`` (the display mode per section),
``plan.goal`` (what a plan optimises) and ``plan.results`` (what the studies return: the
validation, the closed-loop runs). Import the modules themselves: this package imports
nothing, so that the status vocabulary loads no pandas.
"""
