"""The state-flow transitions of the aggressive strategy (Fig. 3, Table III), one by one."""

from __future__ import annotations

from dataclasses import replace

import pytest

from ebike_ocp.params import Params
from ebike_ocp.sim import AggressiveConfig, AggressiveStrategy, SimSettings, simulate
from ebike_ocp.sim.strategies.aggressive import (
    ASSIST,
    GENERATE,
    IDLE,
    PEDAL,
    REST,
    Levels,
    next_motor_state,
    next_rider_state,
)

CFG = AggressiveConfig()


def test_table_iii_thresholds_are_the_defaults():
    c = CFG
    assert c.sof == Levels(low=0.2, med=0.45, high=0.85)
    assert c.soc == Levels(low=0.25, med=0.4, high=0.95)
    assert (c.v_min_mps, c.v_max_mps) == (5.0, 14.0)


@pytest.mark.parametrize(
    ("state", "v", "sof", "expected"),
    [
        (PEDAL, 10.0, 0.5, PEDAL),  # nothing happens
        (PEDAL, 10.0, 0.86, REST),  # very fatigued: rest
        (PEDAL, 10.0, 0.85, PEDAL),  # exactly at SOF_high: not above it
        (PEDAL, 14.0, 0.1, REST),  # at v_max: rest
        (REST, 10.0, 0.5, REST),  # resting, neither fresh nor slow
        (REST, 10.0, 0.19, PEDAL),  # refreshed: pedal again
        (REST, 4.9, 0.7, PEDAL),  # too slow: pedal again, however tired
        (REST, 14.0, 0.1, REST),  # fresh but at v_max: keep resting
        (REST, 10.0, 0.2, REST),  # exactly at SOF_low: not below it
    ],
)
def test_rider_transitions(state, v, sof, expected):
    assert next_rider_state(state, v, sof, CFG) == expected


@pytest.mark.parametrize(
    ("state", "reason", "v", "sof", "soc", "expected"),
    [
        (IDLE, "", 14.0, 0.5, 0.5, (GENERATE, "vmax")),  # at v_max, battery not full: recharge
        (IDLE, "", 14.0, 0.5, 0.96, (IDLE, "vmax")),  # at v_max, battery full: idle
        (IDLE, "", 4.0, 0.1, 0.5, (ASSIST, "vmin")),  # below v_min: assist
        (IDLE, "", 4.0, 0.1, 0.0, (GENERATE, "low_soc")),  # slow but empty: rule 4 recharges
        (IDLE, "", 10.0, 0.9, 0.5, (ASSIST, "fatigue")),  # tired, battery above SOC_med
        (IDLE, "", 10.0, 0.9, 0.35, (IDLE, "")),  # tired, battery below SOC_med: no help
        (IDLE, "", 10.0, 0.3, 0.2, (GENERATE, "low_soc")),  # low battery, rider fresh enough
        (IDLE, "", 10.0, 0.5, 0.2, (IDLE, "")),  # low battery but SOF above SOF_med
        (IDLE, "", 10.0, 0.3, 0.5, (IDLE, "")),  # nothing happens
        (ASSIST, "fatigue", 10.0, 0.6, 0.3, (ASSIST, "fatigue")),  # holds while SOF > SOF_med
        (ASSIST, "fatigue", 10.0, 0.44, 0.3, (IDLE, "")),  # recovered to SOF_med: stop
        (ASSIST, "fatigue", 10.0, 0.6, 0.24, (IDLE, "")),  # battery low: stop
        (ASSIST, "vmin", 5.0, 0.3, 0.5, (IDLE, "")),  # back at v_min: stop
        (GENERATE, "low_soc", 10.0, 0.3, 0.35, (GENERATE, "low_soc")),  # until SOC_med
        (GENERATE, "low_soc", 10.0, 0.3, 0.4, (IDLE, "")),  # reached SOC_med
        (GENERATE, "low_soc", 10.0, 0.5, 0.3, (IDLE, "")),  # rider tired: stop charging
        (GENERATE, "vmax", 13.0, 0.3, 0.5, (IDLE, "")),  # left the speed limit
        (GENERATE, "low_soc", 4.0, 0.3, 0.2, (ASSIST, "vmin")),  # too slow beats recharging
    ],
)
def test_motor_transitions(state, reason, v, sof, soc, expected):
    assert next_motor_state(state, reason, v, sof, soc, CFG) == expected


def test_levels_default_to_the_paper_limits(flat):
    p = Params()
    strat = AggressiveStrategy()
    simulate(flat, p, strat, SimSettings(dt_s=1.0))
    # 500 W at the preferred cadence (90 rpm): about 308 N
    assert strat._force == pytest.approx(307.5, abs=0.2)
    assert strat._assist == p.motor.p_motoring_max_w
    assert strat._regen_vmax == p.motor.p_regen_max_w


def test_rider_rests_when_fatigued_and_motor_helps(flat):
    """With a lower SOF_high the rider hits it on the flat: rests, the motor assists."""
    cfg = AggressiveConfig(sof=replace(AggressiveConfig().sof, high=0.5))
    res = simulate(flat.resample(10.0), Params(), AggressiveStrategy(cfg), SimSettings())
    modes = set(res.log["mode"])
    assert "rest/assist" in modes
    assert "pedal/idle" in modes
