"""Even pacing: what a sensible rider without terrain preview does today.

The rider holds the power they can sustain indefinitely (the pedal force at which fatigue and
recovery balance, at the preferred cadence: about 494 W with the defaults); the motor gives a
constant assist, the largest the battery sustains for the whole ride (its lowest SOC, at the
finish or, with regeneration, before a descent that refills it, just at empty); at the speed
limit the rider keeps
pedalling while the motor regenerates whatever holding v_max does not need (variant
``regen_at_limit=False``: the rider eases off and the motor idles instead, the brake doing the
rest).

Sizing the constant assist needs the ride's duration; :func:`calibrate_even_assist` finds it by
riding the route repeatedly (a bracketed search on the assist power, steered by the battery
model's cost of a watt, until the ride's lowest SOC is just empty). That is hindsight no rider
has, so it flatters this baseline, never the optimum.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ebike_ocp.model import (
    drive_power_w,
    motor_model,
    resistance_force_n,
    rider_model,
    rider_power_for_wheel_w,
)
from ebike_ocp.params import Params
from ebike_ocp.routes import Route
from ebike_ocp.sim.simulator import SimResult, SimSettings, simulate
from ebike_ocp.sim.strategy import Command, Observation, Strategy, StrategyContext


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
COARSE_DT_FACTOR = 4.0  # the first estimate's ride: this many times the step (an estimate only)


@dataclass(frozen=True)
class _Ride:
    """What a calibration ride tells the search: its assist, W; its excess, the ride's lowest
    SOC over the tolerance (< 0 for a ride that emptied the battery: by how much it fell short,
    extrapolated, see :func:`_ride_of`); and the seconds it held the constant assist (strategy
    mode "even"), over which a watt more of assist costs SOC."""

    p_assist_w: float
    excess: float
    assist_s: float


def _soc_cost(params: Params) -> Callable[[float], float]:
    """u(P): the SOC per second that an assist of P W at the wheel draws (the motor and
    battery models: losses make it convex); the search is linear in u, not in P."""
    motor = motor_model(params)

    def u(pa: float) -> float:
        return -float(motor.dsoc_dt_per_s(motor.battery_power_w(pa)))

    return u


def _inverse(u: Callable[[float], float], target: float, p_top: float) -> float:
    """The assist P in [0, p_top] with u(P) = target (u is increasing), by bisection."""
    lo, hi = 0.0, p_top
    if target <= u(lo):
        return lo
    if target >= u(hi):
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if u(mid) < target else (lo, mid)
    return 0.5 * (lo + hi)


def _ride_of(res: SimResult, pa: float, soc_tol: float, u: Callable[[float], float]) -> _Ride:
    """The search's view of a ride at assist ``pa``: its lowest SOC (over every step's start
    and the finish) less ``soc_tol``. Not the final SOC: with regeneration at the speed limit
    a ride that ran empty on a climb refills the battery on a later descent and may finish
    above the tolerance (on mt-tam-climb, the default rider's, every assist tried from 526 W
    up ran empty, at 800 W by km 12.7 of 20, and ended at SOC 0.052: the search ran up to
    P_max, 800 W, slower than without regeneration). A ride that emptied the battery is given a
    negative excess: the SOC its assist would have drawn, from the first step it ran empty to
    the finish (so the search can interpolate across the root instead of bisecting blind).
    Without regeneration the SOC never rises, its lowest is the final one, and the excess is
    what it was when the final SOC was taken."""
    log = res.log
    even = (log["mode"] == "even").to_numpy()
    dt = log["dt_s"].to_numpy()
    soc = log["soc"].to_numpy()  # (each step's start; the finish's is the summary's)
    excess = min(float(np.min(soc, initial=np.inf)), res.plan.summary["final_soc"]) - soc_tol
    if excess <= 0.0:
        empty = np.flatnonzero(soc <= soc_tol)
        if empty.size:
            short = float(np.sum(dt[empty[0]:] * even[empty[0]:])) * u(pa)
            excess = min(excess, -short)
    return _Ride(pa, float(excess), float(np.sum(dt * even)))


SECANT_SPAN_W = 5.0  # two rides on one side of the root this close: their secant is local


def _predict_root(rides: list[_Ride], u: Callable[[float], float], p_top: float) -> float:
    """Where the excess crosses zero, W, linear in u. Between the two rides nearest the root
    (the secant) if they lie on both sides of it or within :data:`SECANT_SPAN_W` of each
    other; else from the nearest ride and the model's cost of a watt held over that ride's
    assisted time (Newton's step with the battery model's slope). Far apart on one side the
    secant misleads: the ride's time changes with the assist (on the century the rides at 0
    and 42 W put the root at 94 W, where it is at 70 W; Newton's step from 42 W: 73 W)."""
    near = sorted(rides, key=lambda r: abs(r.excess))
    r1 = near[0]
    if len(near) >= 2:
        r0 = near[1]
        du = u(r0.p_assist_w) - u(r1.p_assist_w)
        local = (r0.excess > 0.0) != (r1.excess > 0.0) or (
            abs(r0.p_assist_w - r1.p_assist_w) <= SECANT_SPAN_W)
        if local and du != 0.0 and (r0.excess - r1.excess) / du < 0.0:  # falls with assist
            return _inverse(u, u(r1.p_assist_w) - r1.excess * du / (r0.excess - r1.excess),
                            p_top)
    if r1.assist_s <= 0.0:
        return p_top
    return _inverse(u, u(r1.p_assist_w) + r1.excess / r1.assist_s, p_top)


def _next_assist(lo: float, hi: float, root: float) -> float:
    """The next assist to ride, W, inside (lo, hi): just short of the predicted ``root`` if the
    bracket's upper end is the nearer to it, else just past it, so that the next ride lands on
    the side the bracket lacks and the bracket closes within :data:`ASSIST_TOL_W`; bisection
    if the aim leaves the bracket."""
    step = 0.4 * ASSIST_TOL_W
    aim = root - step if hi - root < root - lo else root + step
    return aim if lo < aim < hi else 0.5 * (lo + hi)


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
    """The largest constant assist the battery sustains for the whole ride.

    The smallest assist on [0, P_mot_max], within :data:`ASSIST_TOL_W`, whose ride's lowest
    SOC is <= soc_tol (a larger one empties the battery before the finish, or before a descent
    that refills it, and rides on unassisted until then; a watt less never comes within the
    tolerance of empty); P_mot_max if even its ride keeps the SOC above the tolerance. Without
    regeneration the lowest SOC is the final one: the assist that leaves the battery just
    empty at the finish. A bracketed search (:func:`_next_assist`) whose rides all use
    ``settings``.
    Its first aim comes from an unassisted ride at :data:`COARSE_DT_FACTOR` times the step
    (an estimate, never part of the bracket), the next from the rides so far
    (:func:`_predict_root`): on the century 4 rides where bisection took 11.
    Returns the config and the ride with it. ``wrap``: what the strategy rides with (e.g. a
    bike computer's view, :class:`ebike_ocp.mpc.bike_computer.BikeComputer`).
    """
    base = config or EvenConfig()
    s = settings or SimSettings()
    p_top = params.motor.p_motoring_max_w
    u = _soc_cost(params)

    def ride(pa: float, at: SimSettings = s) -> tuple[SimResult, _Ride]:
        cfg = dataclasses.replace(base, p_assist_w=pa)
        strategy: Strategy = EvenPacingStrategy(cfg)
        res = simulate(route, params, wrap(strategy) if wrap else strategy, at)
        return res, _ride_of(res, pa, soc_tol, u)

    if params.initial.soc - soc_tol <= 1e-9:
        # (unassisted, the SOC never falls: a battery fuller than the tolerance needs no ride
        # to know that it has energy to spend; one at the tolerance cannot sustain any assist
        # from the start, whatever a descent gives back later)
        unassisted, r0 = ride(0.0)
        if r0.excess <= 0.0:  # nothing to spend
            return dataclasses.replace(base, p_assist_w=0.0), unassisted
        rides = [r0]
    else:
        coarse = dataclasses.replace(s, dt_s=min(COARSE_DT_FACTOR * s.dt_s, 10.0))
        rides = [ride(0.0, coarse)[1]]  # an estimate: not in the bracket
    lo, hi, best = 0.0, p_top, None
    for _ in range(max_iter):
        if hi - lo < ASSIST_TOL_W:
            break
        root = _predict_root(rides, u, p_top)
        pa = p_top if best is None and root >= p_top else _next_assist(lo, hi, root)
        res, r = ride(pa)
        if r.excess > 0.0 and pa == p_top:
            return dataclasses.replace(base, p_assist_w=p_top), res
        rides.append(r)
        if r.excess > 0.0:
            lo = pa
        else:
            hi, best = pa, res
    if best is None:  # no ride emptied the battery: full assist, if it lasts the whole ride
        best, r = ride(p_top)
        if r.excess > 0.0:
            return dataclasses.replace(base, p_assist_w=p_top), best
    return dataclasses.replace(base, p_assist_w=hi), best
