"""The DP's RK4 step in distance, compiled from the model's own expressions (CasADi), equals
the numpy evaluation: to the bit for the paper's rider, to a few ulps for the critical-power
rider (its long-ride decline's exp in another libm), with the cut-off's fade and without."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from ebike_ocp.model import integrate as integ
from ebike_ocp.model import rider_model
from ebike_ocp.model.drivetrain import cadence_radps, smooth_cadence_radps
from ebike_ocp.params import Params, with_ebike
from ebike_ocp.params.riders import load_rider


def _numpy_step(y: np.ndarray, h: float, pr: Any, pe: Any, fb: Any, g: Any, w: Any,
                p: Params, rider: Any, fade: bool) -> Any:
    def f(yy: np.ndarray) -> Any:
        return integ.distance_rates(yy, pr, pe, fb, g, w, smooth_cadence_radps, p, rider,
                                    fade)
    return integ._rk4(f, y, h)


@pytest.mark.parametrize(("name", "rtol"), [("paper", 0.0), ("trained-amateur", 1e-12),
                                            ("eu-pedelec", 1e-12)])
@pytest.mark.parametrize("fade", [False, True])
def test_the_compiled_step_is_the_numpy_step(name: str, rtol: float, fade: bool) -> None:
    if name == "paper":
        p = Params()
    elif name == "eu-pedelec":
        p = with_ebike(load_rider("trained-amateur").apply(Params()), "eu-pedelec")
    else:
        p = load_rider(name).apply(Params())
    rider = rider_model(p)
    rng = np.random.default_rng(3)
    n = 9
    y = np.vstack([rng.uniform(0, 20000, n), rng.uniform(3, 13, n), rng.uniform(0, 1, n),
                   rng.uniform(0, 1, n)])
    pr, pe = rng.uniform(0, 600, n), rng.uniform(-300, 600, n)
    fb, g, w = np.where(rng.random(n) < 0.3, 50.0, 0.0), rng.normal(0, 0.05, n), 1.5
    got = integ.rk4_distance_step(y, 10.0, pr, pe, fb, g, w, smooth_cadence_radps, p, rider,
                                  fade_assist=fade)
    ref = _numpy_step(y, 10.0, pr, pe, fb, g, w, p, rider, fade)
    np.testing.assert_allclose(got, ref, rtol=rtol, atol=0.0)
    # the kink of the critical-power rider's fatigue is the exact max, not the smooth one
    assert rider.lifts_excess_power == (name != "paper")


def test_a_compiled_step_is_built_once_per_parameters_and_rider_mapped_per_batch() -> None:
    p = Params()
    y = np.tile(np.array([[0.0], [8.0], [0.2], [0.9]]), (1, 3))
    integ._STEPS.clear()
    for _ in range(3):  # a new RiderModel each call, as the DP's callers make them
        integ.rk4_distance_step(y, 5.0, 200.0, 100.0, 0.0, 0.02, 0.0, smooth_cadence_radps,
                                p, rider_model(p))
    assert len(integ._STEPS) == 1
    integ.rk4_distance_step(y[:, :2], 5.0, 200.0, 100.0, 0.0, 0.02, 0.0,
                            smooth_cadence_radps, p, rider_model(p))
    assert len(integ._STEPS) == 1  # another batch size: the same step, mapped again
    (entry,) = integ._STEPS.values()
    assert sorted(entry[3]) == [2, 3]
    other = p.replace(bike={"mass_kg": p.bike.mass_kg + 5.0})
    a = integ.rk4_distance_step(y, 5.0, 200.0, 100.0, 0.0, 0.02, 0.0, smooth_cadence_radps,
                                other, rider_model(other))
    b = integ.rk4_distance_step(y, 5.0, 200.0, 100.0, 0.0, 0.02, 0.0, smooth_cadence_radps,
                                p, rider_model(p))
    assert len(integ._STEPS) == 2 and not np.allclose(a, b)  # the heavier bike is slower


def test_the_gears_drivetrain_and_single_states_keep_the_numpy_path() -> None:
    p = Params()
    integ._STEPS.clear()
    y = np.tile(np.array([[0.0], [8.0], [0.2], [0.9]]), (1, 3))
    integ.rk4_distance_step(y, 5.0, 200.0, 100.0, 0.0, 0.02, 0.0, cadence_radps, p,
                            rider_model(p))
    integ.rk4_distance_step(y[:, 0], 5.0, 200.0, 100.0, 0.0, 0.02, 0.0, smooth_cadence_radps,
                            p, rider_model(p))
    assert integ._STEPS == {}
