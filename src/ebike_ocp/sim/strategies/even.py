"""Even pacing: what a sensible rider without terrain preview does today.

The rider holds the power they can sustain indefinitely (the pedal force at which fatigue and
recovery balance, at the preferred cadence: about 494 W with the defaults); the motor gives a
constant assist sized to empty the battery at the finish; at the speed limit the rider keeps
pedalling while the motor regenerates whatever holding v_max does not need (variant
``regen_at_limit=False``: the rider eases off and the motor idles instead, the brake doing the
rest).

Sizing the constant assist needs the ride's duration; :func:`calibrate_even_assist` finds it by
riding the route repeatedly (bisection on the assist power until the battery is just empty at the
finish). That is hindsight no rider has, so it flatters this baseline, never the optimum.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

from ebike_ocp.model import drive_power_w, resistance_force_n, rider_model, rider_power_for_wheel_w
from ebike_ocp.model.battery import battery_power_w, dsoc_dt_per_s
from ebike_ocp.params import Params
from ebike_ocp.routes import Route
from ebike_ocp.sim.simulator import (
    Command,
    Observation,
    SimResult,
    SimSettings,
    Strategy,
    StrategyContext,
    simulate,
)


@dataclass(frozen=True)
class EvenConfig:
    """power_fraction: the rider's power as a fraction of the sustainable power;
    p_assist_w: the constant motor assist (None: calibrate it with
    :func:`calibrate_even_assist`; riding without calibration uses 0); regen_at_limit: the
    rider keeps pedalling at v_max while the motor regenerates; v_limit_band_mps: how close to
    v_max the speed-limit rule takes over."""

    power_fraction: float = 1.0
    p_assist_w: float | None = None
    regen_at_limit: bool = True
    v_limit_band_mps: float = 0.05


class EvenPacingStrategy:
    """Constant sustainable rider power, constant motor assist; no terrain preview."""

    sees_route = False

    def __init__(self, config: EvenConfig | None = None) -> None:
        self.config = config or EvenConfig()
        self.name = "even" if self.config.regen_at_limit else "even-no-regen"

    def reset(self, ctx: StrategyContext) -> None:
        p = ctx.params
        self.params = p
        omega = p.drivetrain.preferred_cadence_radps
        p_sus = rider_model(p).sustainable_power_w(omega)
        self.p_rider = min(self.config.power_fraction * p_sus, p.rider.p_max_w)
        self.p_assist = min(self.config.p_assist_w or 0.0, p.motor.p_motoring_max_w)

    def control(self, obs: Observation) -> Command:
        p, cfg = self.params, self.config
        v_max = p.limits.v_max_mps
        if obs.v_mps < v_max - cfg.v_limit_band_mps:
            return Command(p_rider_w=self.p_rider, p_em_w=self.p_assist, mode="even")
        # at the speed limit: the wheel power that holds v_max
        hold = float(resistance_force_n(v_max, obs.grade, obs.headwind_mps, p)) * v_max
        rider_at_wheel = drive_power_w(self.p_rider, 0.0, p)
        if cfg.regen_at_limit:
            p_em = min(max(hold - rider_at_wheel, -p.motor.p_regen_max_w), self.p_assist)
            return Command(p_rider_w=self.p_rider, p_em_w=p_em, mode="limit-regen")
        p_em = min(max(hold - rider_at_wheel, 0.0), self.p_assist)
        p_r = min(max(rider_power_for_wheel_w(hold - p_em, p), 0.0), self.p_rider)
        return Command(p_rider_w=p_r, p_em_w=p_em, mode="limit")


ASSIST_TOL_W = 1.0  # the calibrated assist within this of the smallest that empties the battery


def _next_assist(lo: float, hi: float, left: list[tuple[float, float]],
                 soc_per_w: float) -> float:
    """The next assist to ride, W, inside (lo, hi). ``left``: (assist, final SOC over the
    tolerance) of the rides that had energy left; ``soc_per_w``: how much final SOC a watt
    of assist costs, estimated from the unassisted ride's time. The final SOC falls about
    linearly with the assist until the battery empties before the finish (and stays at
    zero above), so the root is extrapolated from the last ride with energy left (the
    estimate's slope after one ride, the secant after two) and aimed just past it, or just
    short of it once the bracket's upper end is that close, so that the bracket closes;
    bisection if the aim leaves the bracket."""
    a1, e1 = left[-1]
    slope = soc_per_w
    if len(left) >= 2:
        a0, e0 = left[-2]
        if e0 > e1 and a1 > a0:
            slope = (e0 - e1) / (a1 - a0)
    root = a1 + e1 / slope
    step = 0.4 * ASSIST_TOL_W
    aim = root + step if root + step < hi else root - step
    return aim if lo < aim < hi else 0.5 * (lo + hi)


def _root_beyond(left: list[tuple[float, float]], p_top: float) -> bool:
    """True if the secant through the last two rides with energy left reaches zero only past
    ``p_top`` (or the final SOC no longer falls with the assist)."""
    if len(left) < 2:
        return False
    (a0, e0), (a1, e1) = left[-2], left[-1]
    return e1 >= e0 or a1 + e1 * (a1 - a0) / (e0 - e1) >= p_top


def calibrate_even_assist(
    route: Route,
    params: Params,
    config: EvenConfig | None = None,
    settings: SimSettings | None = None,
    *,
    soc_tol: float = 0.005,
    max_iter: int = 12,
    wrap: Callable[[Strategy], Strategy] | None = None,
) -> tuple[EvenConfig, SimResult]:
    """The constant assist that leaves the battery just empty (SOC <= soc_tol) at the finish.

    The smallest assist on [0, P_mot_max], within :data:`ASSIST_TOL_W`, whose ride ends with
    SOC <= soc_tol (a larger one empties the battery before the finish and rides the end
    unassisted): a bracketed search that extrapolates the final SOC from the rides with
    energy left (:func:`_next_assist`; on the century 5-6 rides where bisection took 11).
    Returns the config and the ride with it. ``wrap``: what the strategy rides with (e.g. a
    bike computer's view, :class:`ebike_ocp.mpc.bike_computer.BikeComputer`).
    """
    base = config or EvenConfig()
    p_top = params.motor.p_motoring_max_w

    def ride(pa: float) -> tuple[SimResult, float]:
        cfg = dataclasses.replace(base, p_assist_w=pa)
        strategy: Strategy = EvenPacingStrategy(cfg)
        res = simulate(route, params, wrap(strategy) if wrap else strategy, settings)
        return res, res.plan.summary["final_soc"] - soc_tol

    unassisted, excess = ride(0.0)
    if excess <= 0.0:  # nothing to spend
        return dataclasses.replace(base, p_assist_w=0.0), unassisted
    # SOC per watt of assist held over the unassisted ride's time (the model's battery rate at
    # 1 W): a slight overestimate (assist shortens the ride), so the first aim falls short
    soc_per_w = -unassisted.plan.travel_time_s * dsoc_dt_per_s(battery_power_w(1.0, params),
                                                                params)
    lo, hi, best = 0.0, p_top, None
    left = [(0.0, excess)]
    for _ in range(max_iter):
        if hi - lo < ASSIST_TOL_W:
            break
        pa = _next_assist(lo, hi, left, soc_per_w)
        if best is None and _root_beyond(left, p_top):
            pa = p_top  # the extrapolation says full assist leaves energy over: ride it
        res, excess = ride(pa)
        if excess > 0.0 and pa == p_top:
            return dataclasses.replace(base, p_assist_w=p_top), res
        if excess > 0.0:
            lo = pa
            left.append((pa, excess))
        else:
            hi, best = pa, res
    if best is None:  # no ride emptied the battery: full assist, if it leaves energy over
        best, excess = ride(p_top)
        if excess > 0.0:
            return dataclasses.replace(base, p_assist_w=p_top), best
    return dataclasses.replace(base, p_assist_w=hi), best
