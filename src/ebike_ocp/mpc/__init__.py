"""Shrinking-horizon MPC: the controller that re-plans from the measured state, its SOF
estimator, the DP-table and bike-computer controllers, the plant's rider and the disturbance
scenarios (issue 5). The closed-loop rides themselves (a plant and a controller over a
scenario) are a study: :mod:`ebike_ocp.studies.closed_loop`."""

from ebike_ocp.mpc.controller import MpcConfig, MpcStrategy
from ebike_ocp.mpc.dp_table import DPTableStrategy
from ebike_ocp.mpc.estimator import SofEstimator
from ebike_ocp.mpc.plant import PlantRider
from ebike_ocp.mpc.scenarios import SCENARIOS, Scenario, load_scenario, scenario_from_dict
from ebike_ocp.plan.stats import ReplanRecord

__all__ = [
    "SCENARIOS",
    "DPTableStrategy",
    "MpcConfig",
    "MpcStrategy",
    "PlantRider",
    "ReplanRecord",
    "Scenario",
    "SofEstimator",
    "load_scenario",
    "scenario_from_dict",
]
