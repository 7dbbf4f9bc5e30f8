"""Can a rider follow the plan? (issue 23, item 5): summary.json's ``rider_power_steps``.

Counted on every plan's rows, whatever the method: the jumps of rider power of more than
:data:`STEP_W` between neighbouring rows where the grade changes by less than
:data:`GRADE_CHANGE` (the road does not ask for them), and the rows where rider and motor both
drop to zero on a climb (grade over :data:`CLIMB_GRADE`). Where the parameters limit the steps
(``limits.rider_step_max_w``, ``limits.climb_min_power_w``), the NLP enforces them
(``ocp.transcription``: a path constraint on each interval's rider power and the one before
it; the MPC's re-plans are that NLP, stepping from the last plan's power). The DP's state has
no previous power: its forward pass rides each of the value function's candidate decisions of a
stage also a way that steps from the last row within the limits (``dp.ride.LIMITED``), and keeps
the fastest ride whose steps keep within them (:func:`step_excess_w`). The
simulator limits the rate at which its rider changes power, whatever the strategy asks (the
same allowance, row to row).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ebike_ocp.io.json_text import number_or

STEP_W = 50.0  # issue 23: a jump a rider cannot follow
GRADE_CHANGE = 0.01  # 1 point of grade: the road asks for a change
CLIMB_GRADE = 0.02
ZERO_W = 1.0  # "zero": below 1 W
TOL_W = 0.1  # a step at the limit to the solver's tolerance is within it


def limits_of(p: Any) -> tuple[float, float]:
    """``(limits.rider_step_max_w, limits.climb_min_power_w)`` of a Params (inf, 0: off)."""
    return float(p.limits.rider_step_max_w), float(p.limits.climb_min_power_w)


def is_limited(p: Any) -> bool:
    """True if the parameters ask for a plan a rider can follow."""
    step_max, floor = limits_of(p)
    return math.isfinite(step_max) or floor > 0.0


def allowed_step_w(p: Any, v_mps: Any, grade_change: Any) -> np.ndarray:
    """The largest change of rider power from one row to the next, W: the step limit where the
    grade changes by less than :data:`GRADE_CHANGE`, and where it changes more, plus what the
    change asks of the power at speed ``v_mps`` (m g v |grade change|: the road asks). The NLP's
    constraint is the same (``ocp.transcription.step_and_floor_w``)."""
    step_max = limits_of(p)[0]
    dg = np.abs(np.asarray(grade_change, dtype=float))
    road = p.total_mass_kg * p.environment.gravity_mps2 * np.asarray(v_mps, dtype=float) * dg
    return np.where(dg < GRADE_CHANGE, step_max, step_max + road)


def step_excess_w(p: Any, p_rider_w: Any, p_motor_w: Any, grade: Any, v_mps: Any) -> float:
    """How far a run of rows breaks the limits, W (0: within them): the largest rider-power step
    beyond :func:`allowed_step_w` between neighbouring rows, or the largest shortfall of rider +
    motor power below ``limits.climb_min_power_w`` on a row steeper than :data:`CLIMB_GRADE`.
    ``v_mps``: the speed at each row's start."""
    pr = np.asarray(p_rider_w, dtype=float)
    g = np.asarray(grade, dtype=float)
    excess = 0.0
    if pr.size > 1 and math.isfinite(limits_of(p)[0]):
        allowed = allowed_step_w(p, np.asarray(v_mps, dtype=float)[1:], np.diff(g))
        excess = float(np.max(np.abs(np.diff(pr)) - allowed, initial=0.0))
    floor = limits_of(p)[1]
    if floor > 0.0:
        short = np.where(g > CLIMB_GRADE, floor - pr - np.asarray(p_motor_w, dtype=float), 0.0)
        excess = max(excess, float(np.max(short, initial=0.0)))
    return max(excess, 0.0)


def rider_power_steps(table: Any, method: str = "", limits: dict[str, Any] | None = None
                      ) -> dict[str, Any]:
    """The plan's rider-power steps and coasting rows on climbs, and whether the method
    limited them."""
    p = table["p_rider_w"].to_numpy(dtype=float)
    g = table["grade"].to_numpy(dtype=float)
    m = table["p_em_w"].to_numpy(dtype=float)
    n = len(p) - 1  # the last row is the finish: its controls are not ridden
    step = np.abs(np.diff(p[: n + 1]))[: max(n - 1, 0)]
    steady = np.abs(np.diff(g[: n + 1]))[: max(n - 1, 0)] < GRADE_CHANGE
    jumps = step[steady] > STEP_W + TOL_W
    coast = (p[:n] < ZERO_W) & (m[:n] < ZERO_W) & (g[:n] > CLIMB_GRADE)
    lim = limits or {}
    step_max = number_or(lim.get("rider_step_max_w"), math.inf)  # null in a file: no limit
    floor = number_or(lim.get("climb_min_power_w"), 0.0)
    limited = math.isfinite(step_max) or floor > 0.0
    if not limited:
        how = ("not limited: the fastest plan (limits.rider_step_max_w = inf); --followable "
               "(or limits.rider_step_max_w and limits.climb_min_power_w in a parameter file) "
               "for a plan a rider can follow")
    elif method.startswith("dp"):
        how = ("applied by the DP's forward pass, not its value function (its state v, SOF, "
               "SOC has no previous rider power): each stage rides the fastest of the value "
               "function's candidates whose steps keep within the limits, each candidate "
               "also ridden stepping from the last row; the NLP (optimize) enforces them")
    elif method.startswith("sim"):
        how = (f"applied by the simulator: its rider changes power by at most {step_max:g} W "
               "from one row to the next at steady grade (the strategy's command is limited), "
               f"and pedals at least {floor:g} W less the motor's on climbs over 2 %")
    elif method.startswith("mpc"):
        how = (f"enforced by each re-plan's NLP (at most {step_max:g} W between intervals of "
               "steady grade, from the last plan's power at the re-plan's start; at least "
               f"{floor:g} W of rider + motor on climbs over 2 %); the ridden trace follows "
               "the plans")
    else:
        how = (f"enforced by the NLP: rider power changes by at most {step_max:g} W between "
               f"intervals of steady grade, and rider + motor deliver at least {floor:g} W on "
               "climbs over 2 %")
    return {
        "step_w": STEP_W,
        "grade_change": GRADE_CHANGE,
        "jumps_over_step": int(np.sum(jumps)),
        "largest_steady_grade_jump_w": float(step[steady].max(initial=0.0)),
        "zero_rows_on_climbs": int(np.sum(coast)),
        "limited": limited,
        "how": how,
    }


def attach_rider_power_steps(table: Any, summary: dict, params: Any = None) -> None:
    """summary.json's ``rider_power_steps`` (in place); the limits from ``params`` or, without
    them, from the summary's own ``params``."""
    if len(table) < 3 or "p_rider_w" not in table or "grade" not in table:
        return
    limits = ((summary.get("params") or {}).get("limits") if params is None else
              {"rider_step_max_w": params.limits.rider_step_max_w,
               "climb_min_power_w": params.limits.climb_min_power_w})
    summary["rider_power_steps"] = rider_power_steps(table, str(summary.get("method", "")),
                                                     limits)
