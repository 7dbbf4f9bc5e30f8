"""What a strategy of the simulator sees and what it asks for: the interface between the
simulator (:func:`ebike_ocp.sim.simulator.simulate`) and the strategies that ride in it.

A strategy gets a :class:`StrategyContext` once before the ride, then each step an
:class:`Observation` (SI units: s, m, m/s, rad/s, N), and answers with a :class:`Command`
(W, N). Strategies import this module, not the simulator, unless they ride the route
themselves (the even pacing's calibration).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from ebike_ocp.params import Params
from ebike_ocp.routes import Route
from ebike_ocp.sim.cadence_table import CadenceTable


@dataclass(frozen=True)
class Observation:
    """What a strategy knows at one step. ``route`` is None unless the strategy may see it;
    ``motor_temp_c``: the motor's winding temperature, degC, as a drive reports it over the
    bike's bus (the simulator's own; NaN where no one measures it)."""

    t_s: float
    x_m: float
    v_mps: float
    sof: float
    soc: float
    grade: float
    headwind_mps: float
    cadence_radps: float
    gear_ratio: float
    f_max_n: float
    route: Route | None = None
    motor_temp_c: float = math.nan


@dataclass(frozen=True)
class Command:
    """A strategy's request for one step.

    Give the rider's effort either as crank power ``p_rider_w`` or as pedal force
    ``f_rider_n`` (not both). ``p_em_w`` is the motor's power at the wheel (> 0 assist,
    < 0 regeneration); ``brake_n`` the brake force; ``rest`` marks a rider who chooses to rest.
    """

    p_rider_w: float | None = None
    f_rider_n: float | None = None
    p_em_w: float = 0.0
    brake_n: float = 0.0
    rest: bool = False
    mode: str = ""
    assist_mode: str | None = None  # the assist mode the rider has set (None: the bike's)


@dataclass(frozen=True)
class StrategyContext:
    """Given to a strategy once, before the ride."""

    params: Params
    total_distance_m: float
    dt_s: float
    cadence: CadenceTable
    route: Route | None = None


@runtime_checkable
class Strategy(Protocol):
    """Anything that rides: ``name``, ``sees_route`` (terrain preview), ``reset``, ``control``."""

    name: str
    sees_route: bool

    def reset(self, ctx: StrategyContext) -> None: ...

    def control(self, obs: Observation) -> Command: ...
