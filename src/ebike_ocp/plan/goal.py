"""Ride goals: what a plan optimises, as a documented choice of the problem (docs/goals.md).

* ``fastest`` (the paper's problem): the least travel time, the battery's final SOC at least
  ``soc_final`` if given;
* ``target-time``: the least rider effort that finishes within ``target_time_s``; effort is
  the rider's mechanical work at the crank, W_rider = integral of P_rider dt, J (what a power
  meter counts; the fatigue model then says how tired that work leaves the rider). A target
  faster than the fastest ride is infeasible and names the fastest time;
* ``effort``: the fastest ride that uses at most the fraction ``effort`` of the rider's
  capacity, in the rider model's own terms (``RiderModel.effort_sof_max`` and
  ``effort_margins``): the paper's rider is bounded to SOF <= effort (SOF is the used
  fraction of the fatigable force, MVC - F_th_iso); the critical-power rider to W' use
  <= effort and a mean power over the ride of at most ``effort`` times his power for the
  ride's duration (his power-duration curve). :func:`effort_report` checks a ridden plan.

Every goal keeps every constraint of the model (the rider's force limit, the motor's limits,
the speed limits, SOC >= 0 and ``soc_final`` if given).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

from ebike_ocp.errors import InputError

J_PER_WH = 3600.0

GOALS = ("fastest", "target-time", "effort")

# --easy-start's default share of FTP: the top of Coggan's endurance zone (level 2, 56-75 % of
# FTP; Allen & Coggan 2010)
EASY_START_SHARE = 0.75


@dataclass(frozen=True)
class IntensityGoal:
    """A coach's bounds on a ride (docs/goals.md, "Intensity goals"): ``if_max`` bounds the
    plan's intensity factor NP / FTP (``--target-if``), ``tss_max`` its training stress score
    (``--target-tss``), both through NP's upper bound (the 4th-power mean of the rider's power
    over T - 30 s, ``ebike_ocp.metrics.intensity``); ``easy_start_s``: the first seconds of
    the ride at most ``easy_start_share`` x FTP (``--easy-start``). They combine with the
    fastest ride and with ``--target-time``."""

    if_max: float | None = None
    tss_max: float | None = None
    easy_start_s: float | None = None
    easy_start_share: float = EASY_START_SHARE
    #: the FTP the bounds divide by, W; None: the rider's (:func:`intensity_ftp_w`). Set for
    #: the rest of a ride (``--from-ride``), whose rider is refitted to continue his
    #: long-ride decline (a lower CP at its own start) while his FTP stays his.
    ftp_w: float | None = None

    def __post_init__(self) -> None:
        if self.if_max is not None and not (math.isfinite(self.if_max)
                                            and 0.0 < self.if_max <= 1.5):
            raise InputError.bad_value("goal.intensity.if_max", self.if_max, "must lie in (0, 1.5]")
        if self.tss_max is not None and not (math.isfinite(self.tss_max)
                                             and 0.0 < self.tss_max <= 2000.0):
            raise InputError.bad_value("goal.intensity.tss_max", self.tss_max,
                                       "must lie in (0, 2000]")
        if self.easy_start_s is not None and not (math.isfinite(self.easy_start_s)
                                                  and self.easy_start_s > 0.0):
            raise InputError.bad_value("goal.intensity.easy_start_s", self.easy_start_s,
                                       "must be a positive duration")
        if not (math.isfinite(self.easy_start_share) and 0.0 < self.easy_start_share <= 1.5):
            raise InputError.bad_value("goal.intensity.easy_start_share", self.easy_start_share,
                                       "must lie in (0, 1.5]")

    @property
    def active(self) -> bool:
        return any(v is not None for v in (self.if_max, self.tss_max, self.easy_start_s))

    def describe(self) -> str:
        from ebike_ocp.support.durations import format_duration

        parts = ([f"IF <= {self.if_max:g}"] if self.if_max is not None else []) + (
            [f"TSS <= {self.tss_max:g}"] if self.tss_max is not None else []) + (
            [f"the first {format_duration(self.easy_start_s)} at most "
             f"{self.easy_start_share:.0%} of FTP"] if self.easy_start_s is not None else [])
        return ", ".join(parts)

    def to_dict(self) -> dict[str, Any]:
        return {"if_max": self.if_max, "tss_max": self.tss_max,
                "easy_start_s": self.easy_start_s,
                "easy_start_share": self.easy_start_share if self.easy_start_s else None}


@dataclass(frozen=True)
class RideGoal:
    """What to optimise; see the module docstring. ``soc_final``: a lower bound on the final
    SOC for any goal (None: none)."""

    kind: str = "fastest"
    target_time_s: float | None = None
    effort: float | None = None
    soc_final: float | None = None
    intensity: IntensityGoal | None = None

    def __post_init__(self) -> None:
        if self.intensity is not None and self.intensity.active and self.kind == "effort":
            raise InputError("goal.intensity.if_max, goal.intensity.tss_max and "
                             "goal.intensity.easy_start_s bound the ride as goal.effort does: "
                             "give them with the fastest ride or goal.target_time_s, not with "
                             "goal.effort")
        if self.kind not in GOALS:
            raise InputError(f"goal must be one of {', '.join(GOALS)}, got {self.kind!r}")
        if self.kind == "target-time":
            t = self.target_time_s
            if t is None or not (math.isfinite(t) and t > 0.0):
                raise InputError.bad_value("goal.target_time_s", t, "must be a positive duration")
        if self.kind == "effort":
            e = self.effort
            if e is None or not (math.isfinite(e) and 0.0 < e <= 1.0):
                raise InputError.bad_value("goal.effort", e, "must lie in (0, 1]")
        if self.soc_final is not None and not (
            math.isfinite(self.soc_final) and 0.0 <= self.soc_final <= 1.0
        ):
            raise InputError.bad_value("goal.soc_final", self.soc_final,
                                       "must lie between 0 and 1", shown=f"{self.soc_final:g}")

    @classmethod
    def from_options(cls, target_time: str | None, effort: float | None,
                     soc_final: float | None, *, target_if: float | None = None,
                     target_tss: float | None = None, easy_start: str | None = None,
                     easy_start_share: float | None = None) -> RideGoal:
        """The goal of the command-line options (at most one of target time and effort; the
        intensity bounds with either of the others)."""
        if target_time is not None and effort is not None:
            raise InputError("give goal.target_time_s or goal.effort, not both")
        if easy_start_share is not None and easy_start is None:
            raise InputError("goal.intensity.easy_start_share applies only with "
                             "goal.intensity.easy_start_s")
        caps = IntensityGoal(
            if_max=target_if, tss_max=target_tss,
            easy_start_s=None if easy_start is None else parse_duration(
                easy_start, option="goal.intensity.easy_start_s", short=True),
            easy_start_share=EASY_START_SHARE if easy_start_share is None else easy_start_share)
        caps_or_none = caps if caps.active else None
        if target_time is not None:
            return cls("target-time", target_time_s=parse_duration(target_time),
                       soc_final=soc_final, intensity=caps_or_none)
        if effort is not None:
            return cls("effort", effort=effort, soc_final=soc_final, intensity=caps_or_none)
        return cls(soc_final=soc_final, intensity=caps_or_none)

    def describe(self) -> str:
        """One line for the output, e.g. 'goal fastest ride' or 'goal least effort by 3:45:00'."""
        from ebike_ocp.support.durations import format_duration

        soc = "" if self.soc_final is None else f", final SOC >= {self.soc_final:g}"
        caps = (f", {self.intensity.describe()}" if self.intensity is not None
                and self.intensity.active else "")
        if self.kind == "target-time":
            assert self.target_time_s is not None
            return (f"goal least rider effort (work) finishing within "
                    f"{format_duration(self.target_time_s)}{caps}{soc}")
        if self.kind == "effort":
            return f"goal fastest ride at most {self.effort:.0%} of the rider's capacity{soc}"
        return f"goal fastest ride{caps}{soc}"

    def to_dict(self) -> dict[str, Any]:
        """For summary.json."""
        return {
            "kind": self.kind,
            "target_time_s": self.target_time_s,
            "effort": self.effort,
            "soc_final": self.soc_final,
            "objective": {
                "fastest": "travel time",
                "target-time": "rider work, J (time <= target)",
                "effort": "travel time (the rider model's effort bound, docs/goals.md)",
            }[self.kind],
            "description": self.describe(),
            "intensity": None if self.intensity is None else self.intensity.to_dict(),
        }


STRATEGY_GOALS = {
    "aggressive": "the rule-based aggressive strategy (full assist while it lasts), no plan",
    "conservative": "the rule-based conservative strategy (assist rationed), no plan",
    "even": "the rule-based even assist, the largest constant assist the battery sustains "
            "for the whole ride",
    "even-no-regen": "the rule-based even assist without regeneration, calibrated to empty "
                     "the battery at the finish",
}


def strategy_goal(strategy: str, plan_goal: dict[str, Any] | None = None) -> dict[str, Any]:
    """The goal of a ride in the simulator (``simulate``), for its first lines and
    summary.json: a rule-based strategy's, or the goal of the plan it follows."""
    if strategy == "plan":
        inner = (plan_goal or {}).get("description", "")
        inner = inner[len("goal "):] if inner.startswith("goal ") else inner
        desc = (f"goal ride the plan (its goal: {inner})" if inner
                else "goal ride the plan (its summary.json names no goal)")
    else:
        desc = f"goal ride {STRATEGY_GOALS.get(strategy, f'the strategy {strategy}')}"
    return {"kind": "strategy", "strategy": strategy, "plan_goal": plan_goal,
            "objective": None, "description": desc}


def rider_work_j(table: Any) -> float:
    """The rider's work over a plan, J: the effort of the target-time goal. Each row's crank
    power held over its segment (the plan table's convention), times the segment's time."""
    import numpy as np  # here: a goal is parsed and checked before NumPy is imported

    t = np.asarray(table["time_s"], dtype=float)
    p_r = np.asarray(table["p_rider_w"], dtype=float)
    return float(np.sum(p_r[:-1] * np.diff(t)))


def battery_used_wh(table: Any, p: Any) -> float:
    """Battery energy used over a plan, Wh: the SOC drop times the nominal energy V_oc Q
    (chemical energy, internal losses included; what the SOC gauge shows)."""
    # imported here: a goal is parsed and checked before NumPy and the model (CasADi)
    import numpy as np

    from ebike_ocp.model.battery import energy_capacity_j

    soc = np.asarray(table["soc"], dtype=float)
    return float(soc[0] - soc[-1]) * energy_capacity_j(p) / J_PER_WH  # V_oc Q


EFFORT_SOF_TOL = 1e-6  # the NLP's bound, to its constraint tolerance
EFFORT_WORK_TOL_REL = 1e-6  # the NLP's whole-ride margins, to its tolerance, of the work


def effort_margins_j(p: Any, effort: float, table: Any) -> list[float]:
    """The rider model's whole-ride effort margins (>= 0 where met), J, of a plan or a ridden
    plan: its travel time and the rider's work (:func:`rider_work_j`)."""
    import numpy as np

    from ebike_ocp.model import rider_model

    t = np.asarray(table["time_s"], dtype=float)
    margins = rider_model(p).effort_margins(effort, float(t[-1] - t[0]), rider_work_j(table))
    return [float(m) for m in margins]


def effort_report(p: Any, effort: float, table: Any, *, work_rel_tol: float = 0.0,
                  sof_tol: float = 0.0) -> dict[str, Any]:
    """Does a plan (or a ride of it) keep to ``--effort``? The rider model's SOF bound and
    whole-ride margins evaluated on its table; ``ok`` within ``work_rel_tol`` of the rider's
    work and ``sof_tol`` on SOF (a ride in the simulator follows the plan only to within
    its time: the same power held a little longer spends a little more W'). For the summary
    and the checks; the NLP poses the same margins (``ebike_ocp.ocp.goals``)."""
    import numpy as np

    from ebike_ocp.model import rider_model

    rider = rider_model(p)
    sof_max = rider.effort_sof_max(effort)
    t = np.asarray(table["time_s"], dtype=float)
    work = rider_work_j(table)
    margins = effort_margins_j(p, effort, table)
    max_sof = float(np.max(np.asarray(table["sof"], dtype=float)))
    duration = float(t[-1] - t[0])
    ok = (max_sof <= sof_max + EFFORT_SOF_TOL + sof_tol
          and all(m >= -(work_rel_tol + EFFORT_WORK_TOL_REL) * work for m in margins))
    out: dict[str, Any] = {
        "effort": effort,
        "meaning": rider.effort_meaning,
        "sof_max": sof_max,
        "max_sof": max_sof,
        "mean_rider_power_w": work / duration if duration > 0 else 0.0,
        "margins_j": margins,
        "ok": bool(ok),
    }
    pd = rider.power_for_duration_w(duration) if duration > 0 else None
    if pd is not None:
        out["power_for_duration_w"] = float(pd)
        out["mean_power_over_power_for_duration"] = out["mean_rider_power_w"] / float(pd)
    return out


_DURATION = re.compile(r"^(\d+):([0-5]\d):([0-5]\d)$")
_SHORT_DURATION = re.compile(r"^(\d+):([0-5]\d)$")


def parse_duration(text: str, *, option: str = "goal.target_time_s",
                   short: bool = False) -> float:
    """'H:MM:SS' (and with ``short`` 'H:MM') -> seconds; InputError naming the value
    otherwise."""
    t = str(text).strip()
    m = _DURATION.match(t)
    if m:
        h, mi, s = (int(g) for g in m.groups())
    elif short and (m2 := _SHORT_DURATION.match(t)):
        h, mi, s = int(m2.group(1)), int(m2.group(2)), 0
    else:
        form = "H:MM or H:MM:SS (e.g. 0:45)" if short else "H:MM:SS (e.g. 4:30:00)"
        raise InputError.bad_value(option, text, f"must be {form}")
    total = 3600.0 * h + 60.0 * mi + s
    if total <= 0.0:
        raise InputError.bad_value(option, text, "must be a positive duration")
    return total


def intensity_ftp_w(p: Any, goal: IntensityGoal | None = None) -> float:
    """The FTP an intensity goal divides by, W: the goal's own (``goal.ftp_w``) or the rider's
    (the FTP summary.json's IF and TSS use: :func:`ebike_ocp.riders.summary.rider_ftp_w`);
    InputError for a rider without one."""
    from ebike_ocp.riders.summary import rider_ftp_w

    if goal is not None and goal.ftp_w is not None:
        return goal.ftp_w
    ftp = rider_ftp_w(p)
    if ftp is None:
        raise InputError("goal.intensity.if_max, goal.intensity.tss_max and "
                         "goal.intensity.easy_start_s need a rider with an FTP "
                         "(a power-duration curve); this rider model states none")
    return ftp[0]


def intensity_report(goal: IntensityGoal, table: Any, ftp_w: float) -> dict[str, Any]:
    """Does a plan keep its intensity goal? NP, IF and TSS computed independently of the NLP
    (on the 1-s grid, ``ebike_ocp.metrics.intensity``), the NLP's NP bound, and the easy start's
    highest power; ``ok`` to 1e-4 relative."""
    import numpy as np

    from ebike_ocp.metrics.intensity import intensity, np_upper_bound_w

    t = np.asarray(table["time_s"], dtype=float)
    p = np.asarray(table["p_rider_w"], dtype=float)
    fig = intensity(t, p, ftp_w)
    out: dict[str, Any] = {**goal.to_dict(), "ftp_w": ftp_w, "np_w": fig["np_w"],
                           "np_bound_w": np_upper_bound_w(t, p),
                           "intensity_factor": fig["intensity_factor"], "tss": fig["tss"]}
    ok = True
    if goal.if_max is not None:
        ok &= fig["intensity_factor"] <= goal.if_max * (1 + 1e-4)
    if goal.tss_max is not None:
        ok &= fig["tss"] <= goal.tss_max * (1 + 1e-4)
    if goal.easy_start_s is not None:
        early = t[:-1] < goal.easy_start_s
        top = float(np.max(p[:-1][early])) if early.any() else 0.0
        out["easy_start_max_power_w"] = top
        out["easy_start_cap_w"] = goal.easy_start_share * ftp_w
        ok &= top <= goal.easy_start_share * ftp_w * (1 + 1e-4) + 1e-3
    out["ok"] = bool(ok)
    return out
