"""One status vocabulary for every method: how a run ended (``summary["status"]``), as
people read it and as the methods test it."""

from __future__ import annotations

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


def status_label(value: Any) -> str:
    """A summary's ``status`` as people read it ("locally optimal"); an unknown or missing
    value is shown as it is (never mistaken for "failed")."""
    try:
        return Status(value).label
    except ValueError:
        return "" if value is None else str(value)
