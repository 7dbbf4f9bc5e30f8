"""Strategies that ride in the simulator: the paper's rule-based baselines (Sec. IV), even
pacing, and a follower of an optimised plan."""

from ebike_ocp.sim.strategies.aggressive import AggressiveConfig, AggressiveStrategy
from ebike_ocp.sim.strategies.conservative import ConservativeConfig, ConservativeStrategy
from ebike_ocp.sim.strategies.even import EvenConfig, EvenPacingStrategy, calibrate_even_assist
from ebike_ocp.sim.strategies.follower import FollowerConfig, PlanFollower

__all__ = [
    "AggressiveConfig",
    "AggressiveStrategy",
    "ConservativeConfig",
    "ConservativeStrategy",
    "EvenConfig",
    "EvenPacingStrategy",
    "FollowerConfig",
    "PlanFollower",
    "calibrate_even_assist",
]
