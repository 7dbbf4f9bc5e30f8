"""The data studies return and reports render (no solver, no simulator here: importing this
module loads neither CasADi's NLP builder nor the simulator; the import-linter contracts in
pyproject.toml hold it to that)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.stats import ReplanRecord
from ebike_ocp.routes import Route


@dataclass
class Validation:
    """Everything the report shows."""

    route: str
    distance_m: float
    climbing_m: float
    nlp: Plan
    dp: Plan
    dp_rows: list[dict[str, Any]]
    nlp_rows: list[dict[str, Any]]
    checks: dict[str, dict[str, float]]
    constraints: dict[str, dict[str, float]]
    command: str = ""
    notes: list[str] = field(default_factory=list)

    @property
    def gap(self) -> float:
        """(DP - NLP) / NLP travel time at the paper's resolution."""
        return (self.dp.travel_time_s - self.nlp.travel_time_s) / self.nlp.travel_time_s


def hmm(seconds: float) -> str:
    """'h:mm' (the paper's Table IV format)."""
    if not math.isfinite(seconds):
        return "n/a"
    m = round(seconds / 60.0)
    return f"{m // 60}:{m % 60:02d}"


@dataclass
class Ride:
    """One closed-loop ride (:func:`ebike_ocp.studies.closed_loop.ride`): the ridden plan and
    step log of the simulator, its counters, the wall time (s) and the constraint breaches."""

    name: str
    label: str
    plan: Plan
    log: pd.DataFrame
    counters: dict[str, int]
    finished: bool
    wall_time_s: float
    breaches: dict[str, Any] = field(default_factory=dict)

    @property
    def travel_time_s(self) -> float:
        return float(self.plan.summary["travel_time_s"])


@dataclass
class MpcRun:
    """An MPC ride (:func:`ebike_ocp.studies.closed_loop.run_mpc`): the ride, the trace (the
    ridden plan with the plan in force, the first plan and the SOF estimate), the summary,
    every re-plan attempt, and the plans the controller used (start position m, plan)."""

    ride: Ride
    trace: Plan
    summary: dict[str, Any]
    records: list[ReplanRecord]
    plans: list[tuple[float, Plan]]
    first_plan: Plan


@dataclass
class ClosedLoopComparison:
    """Every strategy ridden on one scenario's plant
    (:func:`ebike_ocp.studies.closed_loop.compare_closed_loop`). ``scenario``: the scenario's
    fields (``Scenario.to_dict()``: name, description, the disturbances)."""

    route: Route
    scenario: dict[str, Any]
    rides: dict[str, Ride]
    mpc: MpcRun
    open_loop_plan: Plan
    notes: list[str] = field(default_factory=list)

    def table(self) -> pd.DataFrame:
        """One row per strategy: status, travel time (s), against the open loop (%), final SOC,
        the rider's over-asks, the battery's empty time (s) and place (km), wall time (s)."""
        rows = []
        ref = self.rides["open-loop"].travel_time_s
        for name, r in self.rides.items():
            b = r.breaches
            rows.append({
                "strategy": name,
                "label": r.label,
                "status": r.plan.summary["status"],
                "travel_time_s": r.travel_time_s,
                "vs_open_loop_pct": 100.0 * (r.travel_time_s / ref - 1.0),
                "final_soc": float(r.plan.summary["final_soc"]),
                "rider_overask_steps": b["rider_overask_steps"],
                "rider_overask_time_s": b["rider_overask_time_s"],
                "rider_overask_over_1pct_steps": b["rider_overask_over_1pct_steps"],
                "rider_overask_over_5pct_steps": b["rider_overask_over_5pct_steps"],
                "rider_overask_max_pct": 100.0 * b["rider_overask_max_rel"],
                "battery_empty_time_s": b["battery_empty_time_s"],
                "battery_empty_at_km": b["battery_empty_at_km"],
                "forced_rests": b["forced_rests"],
                "wall_time_s": r.wall_time_s,
            })
        return pd.DataFrame(rows)
