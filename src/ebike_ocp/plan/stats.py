"""The statistics of each method as dataclasses that serialise into a plan's ``summary``
(``summary.json``) under the keys docs/cli.md documents (the status vocabulary they share is
``plan.status``)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any


class _Stats:
    """Serialisation shared by the statistics dataclasses."""

    def as_dict(self) -> dict[str, Any]:
        """The summary keys and values (JSON-ready)."""
        # (the ignore below: _Stats is a mixin of dataclasses: fields(self) is right, its stub wants
        # one)
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}  # type: ignore[arg-type]


@dataclass(frozen=True)
class RideFigures(_Stats):
    """What every method's plan says of its ride (keys of every ``summary.json``: NLP, DP,
    simulator, MPC): the travel time, s; the final SOC and the highest SOF; how far the ride
    got, m; the route's climbing, m, and its name."""

    travel_time_s: float
    final_soc: float
    max_sof: float
    distance_m: float
    climbing_m: float
    route: str

    @classmethod
    def of(cls, time_s: Any, sof: Any, soc: Any, *, distance_m: float, climbing_m: float,
           route: str) -> RideFigures:
        """The figures of the rows' times, SOF and SOC (arrays, the ride's end last)."""
        return cls(travel_time_s=float(time_s[-1]), final_soc=float(soc[-1]),
                   max_sof=float(sof.max()), distance_m=float(distance_m),
                   climbing_m=float(climbing_m), route=route)


@dataclass(frozen=True)
class NlpStats(_Stats):
    """What one IPOPT run reports (keys of ``summary.json`` of ``ebike-ocp optimize``)."""

    solver: str
    solver_status: str
    iterations: int
    build_time_s: float
    guess_time_s: float
    solve_time_s: float
    n_variables: int
    constraint_violation: float
    constraint_violation_by_group: dict[str, float]
    max_simultaneous_motor_generator_w: float


@dataclass(frozen=True)
class DpStats(_Stats):
    """What one DP run reports (keys of ``summary.json`` of ``ebike-ocp dp``)."""

    solver: str
    dp_value_s: float
    grid: dict[str, Any]
    transitions_per_stage: int
    solve_time_s: float
    backward_time_s: float
    forward_time_s: float
    kernel_threads: int | None
    memory_estimate_mb: float
    value_function_mb: float
    dp_traced_peak_mb: float
    peak_memory_mb: float



@dataclass(frozen=True)
class SimStats(_Stats):
    """What one simulated ride reports (keys of ``summary.json`` of ``ebike-ocp simulate``, of
    every ridden row of ``compare`` and of the ride of ``ebike-ocp mpc``).

    ``dt_s``: time step, s; ``sample_m``: plan-row spacing, m; ``drivetrain_model``: ``gears``
    or ``smooth``; ``stops``: standstills; ``rest_time_s``: time at a standstill, s;
    ``rider_rest_time_s``: time the rider did not pedal, s; ``clipped_steps``: steps in which
    the rider's or the motor's request was clipped; ``counters``: every step counter;
    ``energy_wh``: the step account (rider, motor, battery, brake, resistance), Wh;
    ``battery_energy_wh`` / ``rider_work_wh``: its battery terminal energy and rider work, Wh;
    ``energy_residual_rel``: the battery account's closure (SOC drop against the integrated
    battery power), relative; ``route_distance_m``: the route's length, m (``distance_m`` of
    the summary is how far the ride got)."""

    strategy: str
    dt_s: float
    sample_m: float
    drivetrain_model: str
    stops: int
    rest_time_s: float
    rider_rest_time_s: float
    clipped_steps: int
    counters: dict[str, int]
    energy_wh: dict[str, float]
    battery_energy_wh: float
    rider_work_wh: float
    energy_residual_rel: float
    route_distance_m: float

    @classmethod
    def from_summary(cls, summary: dict[str, Any]) -> SimStats | None:
        """The statistics a ride's summary holds; None for a summary that is not a ride's
        (an NLP or DP plan)."""
        names = [f.name for f in dataclasses.fields(cls)]
        if not all(n in summary for n in names):
            return None
        return cls(**{n: summary[n] for n in names})


@dataclass(frozen=True)
class ReplanRecord:
    """One re-plan attempt of the MPC (a row of ``replans.csv``): where (m) and when (s) it
    happened, why, what IPOPT said, and whether the last good plan was kept (``fallback``).
    Here, not beside the controller, so that a report renders it without loading the NLP."""

    x_m: float
    t_s: float
    node: int
    reason: str
    converged: bool
    solver_status: str
    iterations: int
    solve_time_s: float
    wall_time_s: float
    fallback: bool
    planned_finish_s: float
    recovery: bool = False  # IPOPT's adaptive barrier rule (the warm start was a poor one)
