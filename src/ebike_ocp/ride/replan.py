"""Where a partial ride left the rider: the state the rest of the route is planned from.

The partial ride is placed on the route by projection (:mod:`ebike_ocp.ride.align`); it ends at
the distance of its last point. There the re-plan starts with

* the speed: the recorded speed over the last :data:`END_WINDOW_S` seconds (median), within
  the bike's speed limits (a ride that ends stopped starts again at the lowest speed);
* the state of fatigue SOF: the rider model's own SOF step
  (:meth:`ebike_ocp.model.RiderModel.sof_after`) over the ride's recorded power, a second at a
  time, from fresh, at the model's cadence for the recorded speed (for the critical-power
  rider this is its W' balance, SOF = 1 - W'bal / W'). A ride without power leaves the rider
  fresh (SOF 0), and says so;
* the battery's SOC: the one given (``--soc``), else the file's last reading (FIT
  ``ebike_battery_level``); a file without one needs ``--soc``.

The rest of the route is the route from there to the finish on a grid of the route's own step;
its plan's distances are shifted back to the route's (:meth:`RideState.continue_plan`).

A rider whose sustainable power declines over a long ride (the critical-power rider's
CP(t), which reads the time since the start) is re-planned with the decline continued: the
NLP evaluates CP at the time since *its* start, so the re-plan's rider is the same rider with
CP, A and the decline's onset refitted so that its CP(t) equals the original's CP(T0 + t)
over the rest (T0 the partial ride's elapsed time); the fit's largest error is reported.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from ebike_ocp.errors import InputError
from ebike_ocp.model import rider_model, smooth_cadence_radps
from ebike_ocp.model.critical_power import cp_at_time_w
from ebike_ocp.params import Params
from ebike_ocp.params.cp_rider import (
    LATE_DECLINE_TIME_S,
    MAX_DECLINE_PER_CP,
    MAX_LATE_DECLINE_PER_CP,
)
from ebike_ocp.plan.plan import Plan
from ebike_ocp.ride.align import align_ride
from ebike_ocp.ride.recording import Recording
from ebike_ocp.ride.review import MOVING_MPS
from ebike_ocp.routes import Route

END_WINDOW_S = 10.0  # the ride's last speed: the median over this many seconds
MIN_REST_M = 1000.0  # a rest shorter than this is not worth a plan
MIN_CADENCE_RADPS = 0.5  # at a standstill the rider delivers no power: any cadence will do
#: The decline continued: CP(t) is fitted over this many times the rest's duration at the
#: ride's own moving speed (an assisted plan rides it faster: the fit then covers it).
HORIZON_FACTOR = 1.0


@dataclass
class RideState:
    """The partial ride's end as the state of the re-plan (SI units).

    Attributes:
        ride_file: the partial ride's file.
        ridden_from_m, ridden_to_m: where on the route the ride starts and ends, m.
        elapsed_s, moving_s: the ride's elapsed and moving time, s.
        v_mps, sof, soc: the state the rest starts in.
        sof_source, soc_source: where SOF and SOC come from, in words.
        median_offset_m: the ride's median distance from the route, m.
        mean_power_w: the ride's mean power over its moving time, W (None: none recorded).
        decline: the long-ride decline continued (critical-power rider): the refitted
            rider's fields and the fit's largest CP error, W; None for other riders.
        sof_capped: where the ride's power went beyond the rider's power-duration curve, so
            that SOF was capped at 1 (:func:`sof_capped`); None if it did not.
        notes: what the reader and this module assumed, one sentence each.
    """

    ride_file: str
    ridden_from_m: float
    ridden_to_m: float
    elapsed_s: float
    moving_s: float
    v_mps: float
    sof: float
    soc: float
    sof_source: str
    soc_source: str
    median_offset_m: float
    mean_power_w: float | None
    decline: dict[str, Any] | None = None
    sof_capped: dict[str, Any] | None = None
    notes: list[str] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """The ``from_ride`` block of the re-plan's summary.json."""
        return dataclasses.asdict(self)

    def continue_plan(self, plan: Plan, route: Route) -> Plan:
        """The rest's plan with the route's distances (``distance_m`` + where the ride
        ended) and a ``from_ride`` block in its summary (with the predicted finish: the
        ride's elapsed time plus the plan's)."""
        table = plan.table.assign(distance_m=plan.table["distance_m"] + self.ridden_to_m)
        block = {**self.summary(),
                 "route_distance_m": route.total_distance_m,
                 "finish_elapsed_s": self.elapsed_s + plan.travel_time_s}
        if self.decline:
            block["decline"] = {**self.decline, "max_cp_error_over_plan_w": decline_error_w(
                self.decline, plan.travel_time_s)}
        return dataclasses.replace(plan, table=table,
                                   summary={**plan.summary, "from_ride": block})


def rest_of_route(route: Route, from_m: float) -> Route:
    """The route from ``from_m`` to the finish, its distances from 0 (the route's step)."""
    length = route.total_distance_m - from_m
    if length < MIN_REST_M:
        raise InputError(f"the ride ends {length / 1000:.2f} km before the finish of "
                         f"{route.name}: nothing left to plan")
    n = max(math.ceil(length / route.step_m - 1e-9), 1)
    grid = from_m + np.linspace(0.0, length, n + 1)
    lat, lon = route.position_at(grid) if route.has_positions else (None, None)
    return Route(name=f"{route.name} from km {from_m / 1000:.1f}", distance_m=grid - from_m,
                 elevation_m=route.elevation_at(grid), heading_rad=route.heading_at(grid),
                 source=route.source, notes=(*route.notes, f"the rest from {from_m:.0f} m"),
                 lat_deg=lat, lon_deg=lon)


def _power_1s(rec: Recording) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Time (s since the first point), power (W) and speed (m/s) on a 1-s grid; a power
    reading holds up to 5 s, a longer gap is no power."""
    t = rec.time_s
    grid = np.arange(0.0, np.floor(t[-1]) + 1.0)
    speed = np.interp(grid, t, rec.speed())
    if not rec.has_power:
        return grid, np.zeros_like(grid), speed
    assert rec.power_w is not None
    ok = np.isfinite(rec.power_w)
    idx = np.clip(np.searchsorted(t[ok], grid, side="right") - 1, 0, int(ok.sum()) - 1)
    live = grid - t[ok][idx] <= 5.0
    return grid, np.where(live, rec.power_w[ok][idx], 0.0), speed


def sof_record(p: Params, time_s: np.ndarray, power_w: np.ndarray,
               speed_mps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """SOF at each time ``time_s`` (s) of a power record (W, with the speed in m/s) from
    fresh: the rider model's own step, each second's power held over it at the model's
    cadence for the speed, clipped to [0, 1]; and how far each step went beyond 1 (0 where
    it did not: fatigue this rider has no room for, the power beyond his power-duration
    curve; for the critical-power rider (P - CP) dt / W')."""
    rider = rider_model(p)
    cad = np.maximum(np.asarray(smooth_cadence_radps(speed_mps, p), dtype=float),
                     MIN_CADENCE_RADPS)
    sof = np.zeros(time_s.size)
    beyond = np.zeros(time_s.size)
    for i in range(1, time_s.size):
        dt = float(time_s[i] - time_s[i - 1])
        step = float(rider.sof_after(sof[i - 1], float(power_w[i - 1]), float(cad[i - 1]), dt,
                                     elapsed_s=float(time_s[i - 1])))
        sof[i] = min(max(step, 0.0), 1.0)
        beyond[i] = max(step - 1.0, 0.0)
    return sof, beyond


def sof_series(p: Params, time_s: np.ndarray, power_w: np.ndarray,
               speed_mps: np.ndarray) -> np.ndarray:
    """SOF at each second of a power record from fresh (:func:`sof_record`'s, in [0, 1])."""
    return sof_record(p, time_s, power_w, speed_mps)[0]


def sof_capped(p: Params, time_s: np.ndarray, sof: np.ndarray, beyond: np.ndarray,
               route_m: np.ndarray) -> dict[str, Any] | None:
    """Where a ride's power took the rider model beyond SOF 1 (:func:`sof_record`'s ``sof``
    and ``beyond`` at ``time_s``, s, with the route's distance there, m): when and where SOF
    first reached 1, the time held at the cap, s, and the SOF cut off (its sum; for a rider
    with a W', that much of it in J: the work above CP the model has no W' for). None if the
    ride stayed within the rider's curve."""
    if not np.any(beyond > 0.0):
        return None
    first = int(np.argmax(beyond > 0.0))
    dt = np.diff(time_s, prepend=time_s[0])
    over = float(np.sum(beyond))
    w_prime = getattr(p.rider, "w_prime_j", None)
    return {"first_elapsed_s": float(time_s[first]), "first_route_m": float(route_m[first]),
            "capped_s": float(np.sum(np.where(sof >= 1.0, dt, 0.0))), "sof_cut_off": over,
            "w_prime_j": float(w_prime) if w_prime is not None else None,
            "w_prime_deficit_j": over * float(w_prime) if w_prime is not None else None}


def _capped_note(cap: dict[str, Any], ride_file: str, sof_end: float) -> str:
    """The note of a ride beyond the rider's curve (:func:`sof_capped`): how far, the start
    state it leaves, and what to do (a rider fitted to the rider's own files, or another)."""
    from ebike_ocp.support.durations import format_duration

    deficit = cap["w_prime_deficit_j"]
    how_far = (f"{deficit / 1000:.1f} kJ of work above CP beyond the rider's W' of "
               f"{cap['w_prime_j'] / 1000:.1f} kJ" if deficit is not None else
               f"SOF cut off at 1 adding up to {cap['sof_cut_off']:.2f}")
    suffixes = [x.lower() for x in Path(ride_file).suffixes if x.lower() != ".gz"]
    fit = (f"ebike-ocp rider fit {ride_file}" if suffixes and suffixes[-1] in (".fit", ".tcx")
           else "ebike-ocp rider fit on FIT or TCX files of the rider's rides")
    return (f"the ride went beyond this rider's power-duration curve: its fatigue state SOF "
            f"reached 1 at km {cap['first_route_m'] / 1000:.1f} "
            f"({format_duration(cap['first_elapsed_s'])} in) and was capped at 1 for "
            f"{format_duration(cap['capped_s'])}, {how_far}; the rest starts from SOF "
            f"{sof_end:.3f}: whoever rode it is stronger than this rider ({fit}, or "
            "--rider)")


def continue_decline(p: Params, elapsed_s: float, horizon_s: float) -> tuple[Params, dict]:
    """``p`` with the critical-power rider refitted so that its CP(t) equals the original's
    CP(elapsed_s + t) for t in [0, horizon_s]: (CP, A, onset, B, tau) of both long-ride terms
    (OmPD's and the late drop of durable long-ride power) by least squares, within the
    parameters' ranges. Returns the new parameters and what was fitted (the largest error, W).
    Riders without a long-ride decline are returned unchanged (and None)."""
    from scipy.optimize import least_squares

    r = p.rider
    if not rider_model(p).uses_elapsed_time:
        return p, {}
    if not all(hasattr(r, f) for f in _DECLINE_FIELDS[:3]):
        raise InputError(f"rider model {r.model!r}: its long-ride decline cannot be continued "
                         "from a partial ride")
    t = np.linspace(0.0, horizon_s, 400)
    target = np.asarray(cp_at_time_w(elapsed_s + t, r), dtype=float)
    b0 = float(getattr(r, "late_decline_w", 0.0))
    tau0 = float(getattr(r, "late_decline_time_s", LATE_DECLINE_TIME_S))

    def rider_with(x: np.ndarray) -> Any:
        return SimpleNamespace(**dict(zip(_DECLINE_FIELDS, (float(v) for v in x), strict=True)))

    def resid(x: np.ndarray) -> np.ndarray:
        return np.asarray(cp_at_time_w(t, rider_with(x)), dtype=float) - target

    # A and B within the validator's shares of the new CP (about target[0] = CP(elapsed))
    a_hi = max(0.97 * MAX_DECLINE_PER_CP * float(target[0]), 1e-3)
    b_hi = max(0.97 * MAX_LATE_DECLINE_PER_CP * float(target[0]), 1e-3)
    x0 = np.array([target[0], min(max(float(r.decline_w), 1e-3), 0.5 * a_hi),
                   max(0.5 * horizon_s, 600.0), min(max(b0, 1e-3), 0.5 * b_hi),
                   max(tau0 - elapsed_s, 3600.0)])
    lo = np.array([30.0, 0.0, 60.0, 0.0, 1800.0])
    hi = np.array([700.0, a_hi, 36000.0, b_hi, 86400.0])
    fit = least_squares(resid, np.clip(x0, lo, hi), bounds=(lo, hi),
                        x_scale=[10.0, 5.0, 600.0, 5.0, 1800.0])
    err = float(np.max(np.abs(resid(fit.x))))
    new = p.replace(rider=dict(zip(_DECLINE_FIELDS, (float(v) for v in fit.x), strict=True)))
    return new, {
        "elapsed_s": elapsed_s, "horizon_s": horizon_s,
        "cp_w": float(r.cp_w), "decline_w": float(r.decline_w),
        "decline_onset_s": float(r.decline_onset_s),
        "late_decline_w": b0, "late_decline_time_s": tau0,
        "fitted_cp_w": float(fit.x[0]), "fitted_decline_w": float(fit.x[1]),
        "fitted_decline_onset_s": float(fit.x[2]),
        "fitted_late_decline_w": float(fit.x[3]), "fitted_late_decline_time_s": float(fit.x[4]),
        "cp_at_ride_end_w": float(target[0]), "cp_at_horizon_w": float(target[-1]),
        "max_cp_error_w": err,
    }


_DECLINE_FIELDS = ("cp_w", "decline_w", "decline_onset_s", "late_decline_w",
                   "late_decline_time_s")


def decline_error_w(decline: dict[str, Any], duration_s: float) -> float:
    """The refitted rider's largest CP(t) error over the first ``duration_s`` of the rest,
    W (the fit's own figure is over its horizon)."""
    t = np.linspace(0.0, duration_s, 400)
    given = SimpleNamespace(**{f: decline[f] for f in _DECLINE_FIELDS if f in decline})
    fitted = SimpleNamespace(**{f: decline["fitted_" + f] for f in _DECLINE_FIELDS
                                if "fitted_" + f in decline})
    return float(np.max(np.abs(cp_at_time_w(t, fitted)
                               - cp_at_time_w(decline["elapsed_s"] + t, given))))


def ride_state(route: Route, p: Params, rec: Recording, soc: float | None = None) -> RideState:
    """Where the partial ride ``rec`` of ``route`` left the rider (see the module).

    Raises:
        InputError: the route or the ride has no positions, the ride is on another road,
            reaches the finish, or records no SOC and none is given.
    """
    if route.lat_deg is None or route.lon_deg is None:
        raise InputError(f"route {route.name} has no positions: a ride cannot be placed on it")
    al = align_ride(route.distance_m, route.lat_deg, route.lon_deg, rec.time_s, rec.lat_deg,
                    rec.lon_deg)
    notes = list(rec.notes)
    if soc is not None:
        if not 0.0 <= soc <= 1.0:
            raise InputError(f"replan.soc {soc:g}: the state of charge lies in [0, 1]")
        soc_value, soc_source = float(soc), "--soc"
    elif rec.battery_soc is not None and np.isfinite(rec.battery_soc).any():
        soc_value = float(rec.battery_soc[np.isfinite(rec.battery_soc)][-1])
        soc_source = "the ride file (its last ebike_battery_level)"
    else:
        raise InputError(f"{rec.path}: the ride records no battery state of charge; give "
                         "replan.soc X (0-1)")
    grid, power, speed = _power_1s(rec)
    dt = np.diff(rec.time_s)
    moving_s = float(np.sum(np.where(np.diff(rec.distance_m) >= MOVING_MPS * dt, dt, 0.0)))
    cap = None
    if rec.has_power:
        sofs, beyond = sof_record(p, grid, power, speed)
        sof = float(sofs[-1])
        cap = sof_capped(p, grid, sofs, beyond, np.interp(grid, rec.time_s, al.route_m))
        if cap is not None:
            notes.append(_capped_note(cap, str(rec.path), sof))
        model = rider_model(p)
        sof_source = (f"the ride's recorded power through the {model.name} rider "
                      f"({model.state_meaning})")
        mean_power = float(np.sum(power) / moving_s) if moving_s > 0 else None
    else:
        sof, mean_power = 0.0, None
        sof_source = "assumed fresh (SOF 0): the ride records no power"
        notes.append("the ride records no power: the rider is assumed fresh")
    lim = p.limits
    tail = rec.time_s >= rec.time_s[-1] - END_WINDOW_S
    v_end = float(np.median(rec.speed()[tail]))
    v0 = min(max(v_end, lim.v_min_mps), lim.v_max_mps)
    if v0 != v_end:
        notes.append(f"the ride ends at {v_end * 3.6:.1f} km/h; the rest starts at "
                     f"{v0 * 3.6:.1f} km/h (the bike's speed limits)")
    return RideState(
        ride_file=str(rec.path), ridden_from_m=float(al.route_m[0]),
        ridden_to_m=float(al.route_m[-1]), elapsed_s=rec.elapsed_s, moving_s=moving_s,
        v_mps=v0, sof=sof, soc=soc_value, sof_source=sof_source, soc_source=soc_source,
        median_offset_m=al.median_offset_m, mean_power_w=mean_power, sof_capped=cap,
        notes=notes)


def replan_inputs(route: Route, p: Params, rec: Recording,
                  soc: float | None = None) -> tuple[Route, Params, RideState]:
    """The rest of ``route``, the parameters to plan it with (the start state set, the
    decline continued) and the ride's state."""
    state = ride_state(route, p, rec, soc)
    rest = rest_of_route(route, state.ridden_to_m)
    p_rest = p.replace(initial={"v_mps": state.v_mps, "sof": state.sof, "soc": state.soc})
    if rider_model(p).uses_elapsed_time:
        speed = (state.ridden_to_m - state.ridden_from_m) / max(state.moving_s, 1.0)
        horizon = HORIZON_FACTOR * rest.total_distance_m / max(speed, 3.0)
        p_rest, state.decline = continue_decline(p_rest, state.elapsed_s, horizon)
    return rest, p_rest, state

