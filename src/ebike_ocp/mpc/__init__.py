"""Shrinking-horizon MPC: re-plan from the measured state, SOF estimation, disturbance
scenarios and closed-loop comparison (issue 5)."""

from ebike_ocp.mpc.closed_loop import (
    ClosedLoopComparison,
    DPTableStrategy,
    MpcRun,
    Ride,
    compare_closed_loop,
    replan_stats,
    ride,
    run_mpc,
)
from ebike_ocp.mpc.controller import MpcConfig, MpcStrategy, ReplanRecord
from ebike_ocp.mpc.estimator import SofEstimator
from ebike_ocp.mpc.plant import PlantRider
from ebike_ocp.mpc.scenarios import SCENARIOS, Scenario, load_scenario, scenario_from_dict

__all__ = [
    "SCENARIOS",
    "ClosedLoopComparison",
    "DPTableStrategy",
    "MpcConfig",
    "MpcRun",
    "MpcStrategy",
    "PlantRider",
    "ReplanRecord",
    "Ride",
    "Scenario",
    "SofEstimator",
    "compare_closed_loop",
    "load_scenario",
    "replan_stats",
    "ride",
    "run_mpc",
    "scenario_from_dict",
]
