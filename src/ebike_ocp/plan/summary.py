"""The one summary every method's plan carries (NLP, DP, simulator, MPC), typed, and its one
serialiser to ``summary.json``.

A :class:`PlanSummary` holds four sections:

- ``common``: :class:`CommonFigures`, what every method says of its ride (the method, its
  status and the :class:`~ebike_ocp.plan.stats.RideFigures`); the same key set for every
  method (``COMMON_KEYS``);
- ``stats``: the method's run statistics (:class:`~ebike_ocp.plan.stats.NlpStats`,
  :class:`~ebike_ocp.plan.stats.DpStats`, :class:`~ebike_ocp.plan.stats.SimStats`);
- ``settings``: what the user chose and the method ran with (its settings, the goal, the
  e-bike and the parameter set): never written by a run;
- ``figures``: what else the run computed (mesh, energies, notes).

:meth:`PlanSummary.to_dict` flattens them into the summary's keys as docs/cli.md documents
them (a plan's ``summary`` stays a JSON-ready dict: the metrics add their keys to it after the
plan is made); :func:`write_summary` writes it, for every method.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ebike_ocp.io.atomic import write_json_atomic
from ebike_ocp.plan.stats import RideFigures, _Stats

RIDE_KEYS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(RideFigures))

#: The keys of the common section: every method's summary.json holds them.
COMMON_KEYS: tuple[str, ...] = ("method", "status", *RIDE_KEYS)

#: Summary keys that are settings (what the user chose), whichever method wrote them; a
#: summary read back (:meth:`PlanSummary.from_dict`) sorts them into ``settings``.
SETTINGS_KEYS: frozenset[str] = frozenset({
    "collocation", "soc_final_min", "sof_max", "goal", "secondary_criterion", "settings",
    "forward_law", "strategy_settings", "scenario", "mpc_config", "first_plan_dx_m", "ebike",
    "params",
})


@dataclass(frozen=True)
class CommonFigures:
    """What every method's summary says of its ride: the method (``nlp``, ``dp``,
    ``sim:<strategy>``, ``mpc``), how the run ended (a ``plan.status`` value) and the ride's
    figures."""

    method: str
    status: str
    ride: RideFigures

    def as_dict(self) -> dict[str, Any]:
        """The summary keys of the section (``COMMON_KEYS``), JSON-ready."""
        return {"method": self.method, "status": self.status, **self.ride.as_dict()}

    @classmethod
    def from_summary(cls, summary: Mapping[str, Any]) -> CommonFigures | None:
        """The common section a summary holds; None if it lacks one of its keys."""
        if not all(k in summary for k in COMMON_KEYS):
            return None
        return cls(method=str(summary["method"]), status=str(summary["status"]),
                   ride=RideFigures(**{k: summary[k] for k in RIDE_KEYS}))


@dataclass(frozen=True)
class PlanSummary:
    """A plan's summary: the common section, the method's statistics, the settings it ran
    with and what else the run computed (module docstring)."""

    common: CommonFigures
    stats: _Stats | None = None
    settings: dict[str, Any] = field(default_factory=dict)
    figures: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        keys = [set(self.common.as_dict()), set(self.stats.as_dict() if self.stats else ()),
                set(self.settings), set(self.figures)]
        seen: set[str] = set()
        for k in keys:
            if seen & k:
                raise ValueError(f"summary keys in two sections: {sorted(seen & k)}")
            seen |= k

    def to_dict(self) -> dict[str, Any]:
        """The flat summary (summary.json's keys): common, statistics, figures, settings;
        the parameter set last."""
        settings = dict(self.settings)
        params = settings.pop("params", None)
        out: dict[str, Any] = {**self.common.as_dict(),
                               **(self.stats.as_dict() if self.stats else {}),
                               **self.figures, **settings}
        if params is not None:
            out["params"] = params
        return out

    @classmethod
    def from_dict(cls, summary: Mapping[str, Any],
                  stats: type[_Stats] | None = None) -> PlanSummary:
        """A flat summary (a plan's, or summary.json's) read back into its sections: the
        ``stats`` type's keys into ``stats`` (when the summary holds them all), the
        ``SETTINGS_KEYS`` into ``settings``, the rest into ``figures``."""
        common = CommonFigures.from_summary(summary)
        if common is None:
            missing = [k for k in COMMON_KEYS if k not in summary]
            raise ValueError(f"summary lacks its common keys {missing}")
        rest = {k: v for k, v in summary.items() if k not in COMMON_KEYS}
        typed: _Stats | None = None
        if stats is not None:
            names = list(getattr(stats, "__dataclass_fields__", {}))
            if all(n in rest for n in names):
                typed = stats(**{n: rest.pop(n) for n in names})
        return cls(common=common, stats=typed,
                   settings={k: v for k, v in rest.items() if k in SETTINGS_KEYS},
                   figures={k: v for k, v in rest.items() if k not in SETTINGS_KEYS})


def write_summary(path: str | Path, summary: PlanSummary | Mapping[str, Any]) -> Path:
    """Write a plan's summary to ``path`` (summary.json), atomically: the one serialiser of
    every method's summary."""
    data = summary.to_dict() if isinstance(summary, PlanSummary) else dict(summary)
    write_json_atomic(path, data)
    return Path(path)
