"""Strategies by name, as the command line knows them."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ebike_ocp.errors import InputError

if TYPE_CHECKING:
    from ebike_ocp.params import Params
    from ebike_ocp.plan.plan import Plan
    from ebike_ocp.routes import Route
    from ebike_ocp.sim.simulator import SimResult, SimSettings

STRATEGY_NAMES = ("aggressive", "conservative", "even", "even-no-regen", "plan")


def check_strategy(name: str, plan: object) -> None:
    """InputError unless ``name`` is a strategy and ``plan`` (None: none) goes with it: the
    plan strategy needs one, the others take none."""
    if name not in STRATEGY_NAMES:
        raise InputError(f"unknown strategy {name!r} (known: {', '.join(STRATEGY_NAMES)})")
    if name == "plan" and plan is None:
        raise InputError("simulate.strategy plan needs simulate.plan DIR_OR_CSV (an optimize "
                         "or dp output)")
    if name != "plan" and plan is not None:
        raise InputError(f"simulate.plan is only used with simulate.strategy plan, not {name}")


def simulate_strategy(
    route: Route,
    params: Params,
    name: str,
    *,
    plan: Plan | str | Path | None = None,
    settings: SimSettings | None = None,
) -> SimResult:
    """Ride ``route`` with the strategy called ``name`` (``plan``: a plan, or its folder / csv,
    for the "plan" strategy). Even pacing is calibrated to the largest constant assist the
    battery sustains for the whole ride (:func:`ebike_ocp.sim.strategies.calibrate_even_assist`)."""
    check_strategy(name, plan)
    # imported here: the strategy names alone (the command line's help) need no simulator
    from ebike_ocp.plan.plan import Plan
    from ebike_ocp.sim.simulator import simulate
    from ebike_ocp.sim.strategies import (
        AggressiveStrategy,
        ConservativeStrategy,
        EvenConfig,
        PlanFollower,
        calibrate_even_assist,
    )

    if name == "plan":
        to_follow = plan if isinstance(plan, Plan) else Plan.read(plan)
        return simulate(route, params, PlanFollower(to_follow), settings)
    if name == "aggressive":
        return simulate(route, params, AggressiveStrategy(), settings)
    if name == "conservative":
        return simulate(route, params, ConservativeStrategy(), settings)
    return calibrate_even_assist(
        route, params, EvenConfig(regen_at_limit=name == "even"), settings
    )[1]
