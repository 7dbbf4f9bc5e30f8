"""Studies: the work that runs several methods and returns data (validation of the NLP against
the DP, comparison of strategies, closed-loop MPC rides of a plant and a controller over a
disturbance scenario, sensitivity, the sweep). ``ebike_ocp.report`` renders what they return
and runs nothing; the CLI calls them.

Import the modules themselves (``ebike_ocp.studies.validation`` ...): this package imports
nothing. The data types they return are ``ebike_ocp.plan.results``, so that a report renders
them without importing a study.
"""
