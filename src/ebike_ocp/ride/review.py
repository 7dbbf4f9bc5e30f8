"""The plan held against the ride, section by section of the cue sheet.

The ride is placed on the route by projection (:mod:`ebike_ocp.ride.align`); the time at which
it first reached each distance gives each section's actual time, the recorded speed and power
between those times its actual speed, power and normalized power. A step of the ride is
*moving* when the odometer shows at least :data:`MOVING_MPS`; the rest is stopped time.
The cause of time lost is told where the data can tell it: the stops, the ride's power against
the plan's rider power (below, at or above it), the plan's motor power that a ride file does not
show, and what is left (more drag or wind than planned). With the plan's parameters (its
summary.json), the time lost while moving is shared out by the model
(:func:`ebike_ocp.model.steady_speed_mps`, :func:`moving_shares_s`); the rest is arithmetic
on recorded and planned numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from ebike_ocp.errors import InputError
from ebike_ocp.export.sections import Section, plan_sections
from ebike_ocp.model import drive_power_w, steady_speed_mps
from ebike_ocp.params import Params
from ebike_ocp.plan.made_with import recorded_params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.ride.align import align_ride
from ebike_ocp.ride.recording import Recording

MOVING_MPS = 0.5  # slower than this (odometer over a step) is stopped (GPS drift)
POWER_TOLERANCE = 0.05  # power within 5 % of the plan counts as "at plan"
NP_WINDOW_S = 30  # normalized power: 30-s rolling mean, 4th-power mean (Coggan)
MIN_STOP_SHARE = 0.2  # stops are named when they are at least this share of the time lost
MOTOR_W = 5.0  # a plan's motor power above this is assistance a ride file does not show
ENDS_M = 100.0  # a section counts as ridden if the ride covers it to within this, m
SERIES_STEP_M = 100.0
STOPPED_NOISE_S = 1e-6  # a section's stopped time below this is rounding: 0
#: What the time lost while moving is, beyond the ride's power and the plan's motor: what the
#: plan's model of the bike did not know (its drag, the wind, the mass), and braking.
REST_MORE = "more drag, wind or weight than planned, or braking"
REST_LESS = "less drag, wind or weight than planned"


@dataclass(frozen=True)
class Review:
    """Per-section rows (SI units), the totals, and series along the route for the page."""

    sections: pd.DataFrame
    totals: dict[str, Any]
    series: pd.DataFrame
    notes: list[str]


def _first_reach(route_m: NDArray, values: NDArray) -> tuple[NDArray, NDArray]:
    """(distance, value) at the points where the ride first got further along the route."""
    first = np.concatenate(([True], np.diff(route_m) > 0.0))
    return route_m[first], values[first]


def _power_grid(rec: Recording) -> NDArray[np.float64] | None:
    """Power on a 1-s grid (each reading held up to 5 s, longer gaps zero), W."""
    if not rec.has_power:
        return None
    t, pw = rec.time_s, rec.power_w
    ok = np.isfinite(pw)
    grid = np.arange(0.0, np.floor(t[-1]) + 1.0)
    idx = np.clip(np.searchsorted(t[ok], grid, side="right") - 1, 0, int(ok.sum()) - 1)
    live = grid - t[ok][idx] <= 5.0
    return np.where(live, pw[ok][idx], 0.0)


def normalized_power_w(power_1s: NDArray[np.float64]) -> float:
    """Normalized power of a 1-s series, W: the 4th-power mean of its 30-s rolling mean
    (the plain mean for a series shorter than the window)."""
    if power_1s.size < NP_WINDOW_S:
        return float(np.mean(power_1s)) if power_1s.size else float("nan")
    roll = np.convolve(power_1s, np.ones(NP_WINDOW_S) / NP_WINDOW_S, mode="valid")
    return float(np.mean(roll**4) ** 0.25)


def plan_params(plan: Plan) -> Params | None:
    """The parameters ``plan`` was made with (:func:`ebike_ocp.plan.made_with.recorded_params`);
    None for a plan whose summary has none or none this version reads."""
    try:
        return recorded_params(plan.summary)
    except InputError:
        return None


def moving_shares_s(sec: Section, p_ride_w: float, p: Params) -> tuple[float, float]:
    """The model's share of a section's time lost while moving (s, < 0 for time won) to the
    ride's rider power ``p_ride_w`` (W) in place of the plan's, and to riding without the
    plan's motor power (a ride file shows none).

    The steady speed of each of the four combinations (plan's or ride's rider power, plan's
    motor or none) on the section's mean grade in still air (:func:`steady_speed_mps`, within
    the plan's speed limits) gives its time over the section, scaled so that the plan's own
    combination takes the plan's time; each change is the mean of its effect taken first and
    taken second (the shares then add up to the model's whole difference)."""
    pr = np.array([sec.p_rider_w, p_ride_w, sec.p_rider_w, p_ride_w])
    em = np.array([sec.p_em_w, sec.p_em_w, 0.0, 0.0])
    v = steady_speed_mps(drive_power_w(pr, em, p), np.full(4, sec.grade), np.zeros(4), p)
    v = np.clip(v, p.limits.v_min_mps, p.limits.v_max_mps)
    t_plan, t_power, t_motor, t_both = sec.split_s * v[0] / v
    power = 0.5 * ((t_power - t_plan) + (t_both - t_motor))
    motor = 0.5 * ((t_motor - t_plan) + (t_both - t_power))
    return float(power), float(motor)


def _minutes(lost_s: float) -> str:
    """'lost 3.2 min', 'won 40 s': a share of time lost (s; < 0 won)."""
    word = "lost" if lost_s >= 0.0 else "won"
    x = abs(lost_s)
    return f"{word} {x / 60:.1f} min" if x >= 60.0 else f"{word} {x:.0f} s"


def _moving_cause(lost_s: float, moving_lost_s: float, p_plan_w: float, p_ride_w: float,
                  p_em_plan_w: float, shares: tuple[float, float] | None) -> str:
    """Why the ride was slower while moving: its power against the plan's rider power, the
    plan's motor it lacked, and more (or less) drag or wind than planned; with the model's
    ``shares`` (:func:`moving_shares_s`) each with the time it cost."""
    watts = f"{p_ride_w:.0f} W for {p_plan_w:.0f} W"
    level = ("below" if p_ride_w < (1 - POWER_TOLERANCE) * p_plan_w else
             "above" if p_ride_w > (1 + POWER_TOLERANCE) * p_plan_w else "at")
    motor = p_em_plan_w > MOTOR_W
    if shares is None:  # words only: a plan without its parameters
        if level == "below":
            return f"power below plan ({watts})" + (
                f", and the plan's motor added {p_em_plan_w:.0f} W (not in the ride file)"
                if motor else "")
        why = (f"the plan's motor added {p_em_plan_w:.0f} W (not in the ride file), or "
               + REST_MORE if motor else REST_MORE)
        return (f"power above plan ({watts}) and still slower: {why}" if level == "above" else
                f"slower at equal {'rider ' if motor else ''}power: {why}")
    power_s, motor_s = shares
    rest_s = moving_lost_s - power_s - motor_s
    why = [f"the plan's motor added {p_em_plan_w:.0f} W, not in the ride file "
           f"({_minutes(motor_s)})"] if motor else []
    if abs(rest_s) >= MIN_STOP_SHARE * lost_s or (not why and level != "below"):
        why.append((REST_MORE if rest_s >= 0 else REST_LESS) + f" ({_minutes(rest_s)})")
    if level == "below":
        return f"power below plan ({watts}: {_minutes(power_s)})" + "".join(
            f"; {w}" for w in why)
    head = (f"power above plan ({watts}: {_minutes(power_s)}) and still slower"
            if level == "above" else
            f"slower at equal {'rider ' if motor else ''}power ({watts})")
    return f"{head}: {'; '.join(why)}"


def cause(lost_s: float, stopped_s: float, p_plan_w: float, p_ride_w: float | None,
          v_plan_mps: float, v_moving_mps: float, p_em_plan_w: float = 0.0,
          shares: tuple[float, float] | None = None) -> str:
    """Why a section took longer (or shorter) than planned, in words: the stops (when they
    account for at least :data:`MIN_STOP_SHARE` of the time lost ``lost_s``, s) and why the
    ride was slower while moving, the larger share first. Powers in W, speeds in m/s.
    ``p_em_plan_w``: the plan's mean motor power there (a ride file records no motor power,
    so an assisted plan is faster for that reason too); ``shares``: the model's shares of the
    time lost while moving to the ride's power and to the missing motor, s
    (:func:`moving_shares_s`; None: the causes without figures)."""
    if lost_s <= 0.0:
        return "ahead of plan" + (" (power above plan)" if p_ride_w is not None
                                  and p_ride_w > (1 + POWER_TOLERANCE) * p_plan_w else "")
    moving: str | None = None
    if v_moving_mps < v_plan_mps:
        if p_ride_w is None:
            moving = "slower while moving (no power recorded: cause not told)"
        else:
            moving = _moving_cause(lost_s, lost_s - stopped_s, p_plan_w, p_ride_w,
                                   p_em_plan_w, shares)
    length = f"{stopped_s / 60:.0f} min" if stopped_s >= 60.0 else f"{stopped_s:.0f} s"
    stops = f"stops ({length})" if stopped_s >= MIN_STOP_SHARE * lost_s else None
    parts = [x for x in ((stops, moving) if stopped_s >= 0.5 * lost_s else (moving, stops)) if x]
    return ", and ".join(parts) if parts else "stops and slow stretches"


def review_ride(plan: Plan, track: pd.DataFrame, rec: Recording) -> Review:
    """Hold ``rec`` against ``plan`` (with its route's ``track``)."""
    al = align_ride(track["distance_m"].to_numpy(float), track["lat_deg"].to_numpy(float),
                    track["lon_deg"].to_numpy(float), rec.time_s, rec.lat_deg, rec.lon_deg)
    t = rec.time_s
    dt = np.diff(t)
    moving = np.diff(rec.distance_m) >= MOVING_MPS * dt
    moving_cum = np.concatenate(([0.0], np.cumsum(np.where(moving, dt, 0.0))))
    x_first, t_first = _first_reach(al.route_m, t)
    _, m_first = _first_reach(al.route_m, moving_cum)
    power = _power_grid(rec)
    s0, s1 = float(al.route_m[0]), float(al.route_m[-1])
    params = plan_params(plan)
    rows = [_section_row(sec, x_first, t_first, m_first, power, (s0, s1), params)
            for sec in plan_sections(plan)]
    table = pd.DataFrame(rows)
    totals = _totals(table, rec, moving_cum, al.median_offset_m, s0, s1, plan, power)
    ridden = table[table["ridden"]]
    t_start, t_end = np.interp([float(ridden["start_m"].min()), float(ridden["end_m"].max())],
                               x_first, t_first)
    totals["before_first_section_s"] = float(t_start - t[0])
    totals["after_last_section_s"] = float(t[-1] - t_end)
    notes = [] if power is not None else ["the ride records no power: the causes that need "
                                          "power are not told"]
    if power is not None and params is None:
        notes.append("the plan's summary.json holds no parameters this version reads: the "
                     "causes are told without the time each cost")
    notes += rec.notes
    return Review(sections=table, totals=totals,
                  series=_series(plan, x_first, t_first, power, s1), notes=notes)


def _section_row(sec: Section, x_first, t_first, m_first, power, span: tuple[float, float],
                 params: Params | None) -> dict[str, Any]:
    """A section's row: the plan's figures and, when the ride covers the section (``span``:
    the route's distances it spans, m), the ride's, the time lost and its cause (with the
    model's shares of it when the ride has power and ``params``, the plan's, are known)."""
    s0, s1 = span
    row: dict[str, Any] = {
        "section": sec.index, "kind": sec.kind, "start_m": sec.start_m, "end_m": sec.end_m,
        "grade": sec.grade, "plan_time_s": sec.split_s, "plan_v_mps": sec.v_mps,
        "plan_p_rider_w": sec.p_rider_w, "plan_p_em_w": sec.p_em_w}
    ridden = sec.start_m >= s0 - ENDS_M and sec.end_m <= s1 + ENDS_M
    row["ridden"] = bool(ridden)
    if not ridden:
        return row
    ta, tb = np.interp([sec.start_m, sec.end_m], x_first, t_first)
    ma, mb = np.interp([sec.start_m, sec.end_m], x_first, m_first)
    elapsed, moving = float(tb - ta), float(mb - ma)
    # the difference of two interpolations of the same clock: rounding (2e-13 s), not a stop
    stopped = elapsed - moving if elapsed - moving > STOPPED_NOISE_S else 0.0
    row.update(ride_time_s=elapsed, ride_moving_s=moving, ride_stopped_s=stopped,
               ride_v_mps=sec.length_m / elapsed if elapsed > 0 else float("nan"),
               ride_v_moving_mps=sec.length_m / moving if moving > 0 else float("nan"),
               time_lost_s=elapsed - sec.split_s)
    p_ride, shares = None, None
    if power is not None:
        seg = power[int(np.floor(ta)):int(np.ceil(tb))]
        riding = seg[seg > 0.0]
        p_ride = float(np.sum(seg) / moving) if moving > 0 else float("nan")
        row.update(ride_p_w=p_ride, ride_np_w=normalized_power_w(seg),
                   ride_pedalling_s=float(riding.size))
        if params is not None and np.isfinite(p_ride):
            shares = moving_shares_s(sec, p_ride, params)
            row.update(lost_to_power_s=shares[0], lost_to_motor_s=shares[1],
                       lost_to_rest_s=moving - sec.split_s - sum(shares))
    row["cause"] = cause(row["time_lost_s"], row["ride_stopped_s"], sec.p_rider_w, p_ride,
                         sec.v_mps, row["ride_v_moving_mps"], sec.p_em_w, shares)
    return row


def _totals(table: pd.DataFrame, rec: Recording, moving_cum, offset_m: float, s0: float,
            s1: float, plan: Plan, power) -> dict[str, Any]:
    ridden = table[table["ridden"]]
    if ridden.empty:
        raise InputError(f"the ride covers no whole section of the plan (it spans "
                         f"{s0 / 1000:.1f} to {s1 / 1000:.1f} km of the route)")
    elapsed, moving = rec.elapsed_s, float(moving_cum[-1])
    sec_elapsed = float(ridden["ride_time_s"].sum())
    sec_moving = float(ridden["ride_moving_s"].sum())
    out: dict[str, Any] = {
        "sections": len(table), "sections_ridden": len(ridden),
        "route_m": float(plan.column("distance_m")[-1]), "ride_from_m": s0, "ride_to_m": s1,
        "median_offset_from_route_m": offset_m,
        "plan_time_s": float(ridden["plan_time_s"].sum()),
        "ride_elapsed_s": elapsed, "ride_moving_s": moving,
        "sections_elapsed_s": sec_elapsed, "sections_moving_s": sec_moving,
        "sections_vs_elapsed_pct": 100.0 * (sec_elapsed / elapsed - 1.0),
        "sections_vs_moving_pct": 100.0 * (sec_moving / moving - 1.0),
        "time_lost_s": float(ridden["time_lost_s"].sum()),
        "stopped_s": float(ridden["ride_stopped_s"].sum()),
        "plan_travel_time_s": float(plan.column("time_s")[-1]),
    }
    if power is not None:
        out["ride_mean_power_w"] = float(np.sum(power) / moving) if moving > 0 else None
        out["ride_np_w"] = normalized_power_w(power)
    for share in ("lost_to_power_s", "lost_to_motor_s", "lost_to_rest_s"):
        if share in ridden:  # the model's shares of the time lost while moving
            out[share] = float(ridden[share].sum())
    return out


def _series(plan: Plan, x_first, t_first, power, s1: float) -> pd.DataFrame:
    """Plan and ride every :data:`SERIES_STEP_M` along the route (the page's lines)."""
    d = plan.column("distance_m")  # a plan of a route's rest starts where the rest does
    x = d[0] + np.arange(0.0, d[-1] - d[0] + 1e-6, SERIES_STEP_M)
    t_plan = np.interp(x, d, plan.column("time_s"))
    t_ride = np.where(x <= s1, np.interp(x, x_first, t_first), np.nan)
    t_ride = t_ride - t_ride[0]
    out = pd.DataFrame({"distance_m": x, "elevation_m": np.interp(x, d, plan.column(
        "elevation_m")), "plan_time_s": t_plan, "ride_time_s": t_ride,
        "plan_p_rider_w": pd.Series(np.interp(x, d, plan.column("p_rider_w"))).rolling(
            5, center=True, min_periods=1).mean()})
    win = 5  # 500 m means of speed and power
    out["plan_v_mps"] = SERIES_STEP_M / pd.Series(np.gradient(t_plan)).rolling(
        win, center=True, min_periods=1).mean()
    dt = np.gradient(t_ride)
    out["ride_v_mps"] = SERIES_STEP_M / pd.Series(dt).rolling(win, center=True,
                                                              min_periods=1).mean()
    if power is not None:
        ta = np.nan_to_num(t_ride, nan=0.0).astype(int).clip(0, power.size - 1)
        energy = np.concatenate(([0.0], np.cumsum(power)))[ta]
        de = pd.Series(np.gradient(energy)).rolling(win, center=True, min_periods=1).mean()
        out["ride_p_w"] = de / pd.Series(dt).rolling(win, center=True, min_periods=1).mean()
    return out
