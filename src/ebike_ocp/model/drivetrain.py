"""Cadence and pedal force: the real gears with a shifting rule, and its smooth twin.

Gear ratio G = chainring teeth / sprocket teeth (wheel turns per crank turn), so the cadence
in gear G is omega = v / (G r_w) and the pedal force for rider power P is
F_rider = P / (l_c omega) (crank power P = F_rider l_c omega).

Real gears (simulator, DP): the rider picks the gear whose cadence is closest (in ratio) to the
preferred cadence; once in the lowest gear, cadence falls with speed. Smooth (NLP):
omega = smooth_min(omega_pref, v / (G_min r_w)), i.e. the same rule with an infinitely fine
cassette, which keeps the NLP differentiable. Both share :func:`gear_ratios`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ebike_ocp.model.backend import smooth_min
from ebike_ocp.params import Params
from ebike_ocp.params.components import DRIVETRAIN_MODELS

#: A cadence model: speed, m/s (any shape) -> cadence, rad/s.
CadenceFn = Callable[[Any, Params], Any]


def gear_ratios(p: Params) -> np.ndarray:
    """All distinct gear ratios (wheel turns per crank turn), ascending (read-only)."""
    return _gear_ratios(p.drivetrain.chainring_teeth, p.drivetrain.cassette_teeth)


@functools.lru_cache(maxsize=64)
def _gear_ratios(chainrings: tuple[float, ...], cassette: tuple[float, ...]) -> np.ndarray:
    ratios = np.unique(np.array([c / s for c in chainrings for s in cassette]))
    ratios.setflags(write=False)
    return ratios


def cadence_in_gear_radps(v_mps: Any, gear_ratio: Any, p: Params) -> Any:
    """Cadence, rad/s, at speed ``v_mps`` in gear ``gear_ratio``."""
    return v_mps / (gear_ratio * p.bike.wheel_radius_m)


def gear_ratio_at_cadence(v_mps: Any, cadence_radps: Any, p: Params) -> Any:
    """The (effective) gear ratio that turns speed ``v_mps`` into ``cadence_radps``: the
    cadence relation inverted, G = v / (omega r_w)."""
    return v_mps / (cadence_radps * p.bike.wheel_radius_m)


def select_gear(v_mps: Any, p: Params) -> np.ndarray:
    """The gear ratio the shifting rule picks at each speed (numpy only).

    The gear whose cadence is closest to the preferred cadence in log ratio, so the rider
    shifts up when the cadence would be further above it than below it in the next gear.
    """
    ratios = gear_ratios(p)
    v = np.asarray(v_mps, dtype=float)
    wanted = v.reshape(-1) / (p.drivetrain.preferred_cadence_radps * p.bike.wheel_radius_m)
    dist = np.abs(np.log(np.maximum(wanted[:, None], 1e-12)) - np.log(ratios[None, :]))
    g = ratios[np.argmin(dist, axis=1)]
    return g.reshape(v.shape) if v.ndim else g[0]


def cadence_radps(v_mps: Any, p: Params) -> Any:
    """Cadence, rad/s, with the real gears and the shifting rule (numpy only)."""
    return cadence_in_gear_radps(v_mps, select_gear(v_mps, p), p)


def smooth_cadence_radps(v_mps: Any, p: Params) -> Any:
    """Cadence, rad/s, of the smooth drivetrain (numpy or CasADi): preferred cadence, falling
    with speed below the speed at which the lowest gear reaches it."""
    g_min = float(gear_ratios(p)[0])
    omega_low_gear = cadence_in_gear_radps(v_mps, g_min, p)
    return smooth_min(
        omega_low_gear, p.drivetrain.preferred_cadence_radps, p.drivetrain.cadence_smoothing_radps
    )


def pedal_force_n(p_rider_w: Any, cadence: Any, p: Params) -> Any:
    """Pedal force, N, that delivers crank power ``p_rider_w`` at ``cadence`` rad/s."""
    return p_rider_w / (p.bike.crank_length_m * cadence)


def power_limit_force_n(cadence_radps: float, p: Params) -> float:
    """The pedal force of the rider's power limit ``rider.p_max_w`` at this cadence, N
    (infinite at zero cadence, where the power limit does not bind the force)."""
    if cadence_radps <= 1e-9:
        return math.inf
    return float(pedal_force_n(p.rider.p_max_w, cadence_radps, p))


def crank_power_w(f_pedal_n: Any, cadence: Any, p: Params) -> Any:
    """Crank power, W, of pedal force ``f_pedal_n`` at ``cadence`` rad/s."""
    return f_pedal_n * p.bike.crank_length_m * cadence


#: Cadence by drivetrain model, for speeds of any shape (the names: ``DRIVETRAIN_MODELS``).
CADENCE_MODELS: dict[str, CadenceFn] = {"gears": cadence_radps, "smooth": smooth_cadence_radps}
if tuple(CADENCE_MODELS) != DRIVETRAIN_MODELS:  # one registry: the names and the functions
    raise ImportError(f"CADENCE_MODELS {tuple(CADENCE_MODELS)} != {DRIVETRAIN_MODELS}")
