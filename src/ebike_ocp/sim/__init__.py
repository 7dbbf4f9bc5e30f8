"""The forward simulator and the strategies that ride in it.

>>> from ebike_ocp.sim import simulate, AggressiveStrategy  # doctest: +SKIP
>>> result = simulate(route, params, AggressiveStrategy())  # doctest: +SKIP

The names are imported on first use (:mod:`ebike_ocp.support.lazy`): the strategy names
(``ebike_ocp.sim.registry.STRATEGY_NAMES``) are known without importing the simulator.
"""

from typing import TYPE_CHECKING

from ebike_ocp.support.lazy import exports_of, lazy_exports

if TYPE_CHECKING:
    from ebike_ocp.sim.cadence_table import CadenceTable as CadenceTable
    from ebike_ocp.sim.curves import Curve as Curve
    from ebike_ocp.sim.energy import EnergyAccount as EnergyAccount
    from ebike_ocp.sim.energy import energy_account as energy_account
    from ebike_ocp.sim.registry import STRATEGY_NAMES as STRATEGY_NAMES
    from ebike_ocp.sim.registry import simulate_strategy as simulate_strategy
    from ebike_ocp.sim.simulator import DID_NOT_FINISH as DID_NOT_FINISH
    from ebike_ocp.sim.simulator import FINISHED as FINISHED
    from ebike_ocp.sim.simulator import SimResult as SimResult
    from ebike_ocp.sim.simulator import SimSettings as SimSettings
    from ebike_ocp.sim.simulator import simulate as simulate
    from ebike_ocp.sim.strategies import AggressiveConfig as AggressiveConfig
    from ebike_ocp.sim.strategies import AggressiveStrategy as AggressiveStrategy
    from ebike_ocp.sim.strategies import ConservativeConfig as ConservativeConfig
    from ebike_ocp.sim.strategies import ConservativeStrategy as ConservativeStrategy
    from ebike_ocp.sim.strategies import EvenConfig as EvenConfig
    from ebike_ocp.sim.strategies import EvenPacingStrategy as EvenPacingStrategy
    from ebike_ocp.sim.strategies import FollowerConfig as FollowerConfig
    from ebike_ocp.sim.strategies import PlanFollower as PlanFollower
    from ebike_ocp.sim.strategies import calibrate_even_assist as calibrate_even_assist
    from ebike_ocp.sim.strategy import Command as Command
    from ebike_ocp.sim.strategy import Observation as Observation
    from ebike_ocp.sim.strategy import Strategy as Strategy
    from ebike_ocp.sim.strategy import StrategyContext as StrategyContext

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

__all__ = sorted(_EXPORTS)  # one list: the names and their modules above
