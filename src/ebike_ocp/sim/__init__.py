"""The forward simulator and the strategies that ride in it.

>>> from ebike_ocp.sim import simulate, AggressiveStrategy  # doctest: +SKIP
>>> result = simulate(route, params, AggressiveStrategy())  # doctest: +SKIP

The names are imported on first use (:mod:`ebike_ocp.support.lazy`): the strategy names
(``ebike_ocp.sim.registry.STRATEGY_NAMES``) are known without importing the simulator.
"""

from typing import TYPE_CHECKING

from ebike_ocp.support.lazy import exports_of, lazy_exports

if TYPE_CHECKING:
    from ebike_ocp.sim.cadence_table import CadenceTable
    from ebike_ocp.sim.curves import Curve
    from ebike_ocp.sim.energy import EnergyAccount, energy_account
    from ebike_ocp.sim.registry import STRATEGY_NAMES, simulate_strategy
    from ebike_ocp.sim.simulator import DID_NOT_FINISH, FINISHED, SimResult, SimSettings, simulate
    from ebike_ocp.sim.strategies import (
        AggressiveConfig,
        AggressiveStrategy,
        ConservativeConfig,
        ConservativeStrategy,
        EvenConfig,
        EvenPacingStrategy,
        FollowerConfig,
        PlanFollower,
        calibrate_even_assist,
    )
    from ebike_ocp.sim.strategy import Command, Observation, Strategy, StrategyContext

_EXPORTS = exports_of({
    "ebike_ocp.sim.cadence_table": ["CadenceTable"],
    "ebike_ocp.sim.curves": ["Curve"],
    "ebike_ocp.sim.energy": ["EnergyAccount", "energy_account"],
    "ebike_ocp.sim.registry": ["STRATEGY_NAMES", "simulate_strategy"],
    "ebike_ocp.sim.simulator": ["DID_NOT_FINISH", "FINISHED", "SimResult", "SimSettings",
                                "simulate"],
    "ebike_ocp.sim.strategies": ["AggressiveConfig", "AggressiveStrategy", "ConservativeConfig",
                                 "ConservativeStrategy", "EvenConfig", "EvenPacingStrategy",
                                 "FollowerConfig", "PlanFollower", "calibrate_even_assist"],
    "ebike_ocp.sim.strategy": ["Command", "Observation", "Strategy", "StrategyContext"],
})
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)

__all__ = [
    "DID_NOT_FINISH",
    "FINISHED",
    "STRATEGY_NAMES",
    "AggressiveConfig",
    "AggressiveStrategy",
    "CadenceTable",
    "Command",
    "ConservativeConfig",
    "ConservativeStrategy",
    "Curve",
    "EnergyAccount",
    "EvenConfig",
    "EvenPacingStrategy",
    "FollowerConfig",
    "Observation",
    "PlanFollower",
    "SimResult",
    "SimSettings",
    "Strategy",
    "StrategyContext",
    "calibrate_even_assist",
    "energy_account",
    "simulate",
    "simulate_strategy",
]
