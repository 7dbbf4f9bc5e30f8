"""Typed results: one status vocabulary for every method, and the statistics of each method
as dataclasses that serialise into a plan's ``summary`` (``summary.json``) under the keys
docs/cli.md documents."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from enum import StrEnum
from typing import Any


class Status(StrEnum):
    """How a method's run ended. The value is what ``summary["status"]`` holds; ``label`` is
    what people read.

    ``locally_optimal``: IPOPT's convergence test passed (``Solve_Succeeded``): IPOPT is a
    local method, so that is a local optimum, no more. ``optimal_on_grid``: the DP's backward
    pass, a global search over its grid of states and controls (optimal for the discretised
    problem, within the grid error of the continuous one). ``acceptable``: IPOPT's looser
    tolerances. ``finished`` / ``did not finish``: a simulated ride. ``infeasible``: the
    solver found the problem infeasible. ``failed``: anything else (iteration limit,
    numerical trouble). ``optimal``: no method writes it any more; it is read from the
    summaries of older versions (their NLP and DP plans), which stay usable.
    """

    LOCALLY_OPTIMAL = "locally_optimal"
    OPTIMAL_ON_GRID = "optimal_on_grid"
    OPTIMAL = "optimal"
    ACCEPTABLE = "acceptable"
    FINISHED = "finished"
    DID_NOT_FINISH = "did not finish"
    INFEASIBLE = "infeasible"
    FAILED = "failed"

    @property
    def label(self) -> str:
        """The status as printed ("locally optimal", "optimal on its grid", ...)."""
        return LABELS.get(self, self.value.replace("_", " "))

    @property
    def converged(self) -> bool:
        """A solver's result that may be used as a plan (not a simulated ride)."""
        return self in CONVERGED

    @property
    def success(self) -> bool:
        """A result that may be used as a plan (or a ride that reached the finish)."""
        return self in _SUCCESS

    @classmethod
    def parse(cls, value: Any) -> Status:
        """The status named ``value`` (a Status or its string); unknown strings are FAILED."""
        try:
            return cls(value)
        except ValueError:
            return cls.FAILED


CONVERGED = frozenset({Status.LOCALLY_OPTIMAL, Status.OPTIMAL_ON_GRID, Status.OPTIMAL,
                       Status.ACCEPTABLE})
_SUCCESS = CONVERGED | {Status.FINISHED}

LABELS: dict[Status, str] = {
    Status.LOCALLY_OPTIMAL: "locally optimal",
    Status.OPTIMAL_ON_GRID: "optimal on its grid",
    Status.OPTIMAL: "optimal (written by an older version)",
}

MESSAGES: dict[Status, str] = {
    Status.OPTIMAL: "the solver converged (a summary of an older version)",
    Status.LOCALLY_OPTIMAL: "a local optimum: the NLP's solver (IPOPT, a local method) converged",
    Status.OPTIMAL_ON_GRID: "the DP's global optimum over its grid of states and controls "
                            "(within the grid error of the continuous problem)",
    Status.ACCEPTABLE: "the solver stopped at its acceptable tolerances",
    Status.FINISHED: "the ride reached the finish",
    Status.DID_NOT_FINISH: "the ride did not reach the finish",
    Status.INFEASIBLE: "the solver found the problem infeasible",
    Status.FAILED: "the solver did not converge",
}


class _Stats:
    """Serialisation shared by the statistics dataclasses."""

    def as_dict(self) -> dict[str, Any]:
        """The summary keys and values (JSON-ready)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}  # type: ignore[arg-type]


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


def status_label(value: Any) -> str:
    """A summary's ``status`` as people read it ("locally optimal"); an unknown or missing
    value is shown as it is (never mistaken for "failed")."""
    try:
        return Status(value).label
    except ValueError:
        return "" if value is None else str(value)
