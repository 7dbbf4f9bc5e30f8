"""The one result type every method produces: a per-node table plus a summary.

Rows are mesh nodes. State columns (``time_s, v_mps, sof, soc``) are values at the node;
control columns (``p_rider_w, p_em_w, p_batt_w, f_rider_n, f_max_n, cadence_radps, brake_n``)
and ``grade`` describe the segment that starts at the node (the last row repeats the last
segment's). ``p_em_w`` > 0 is assist, < 0 regeneration; ``p_batt_w`` > 0 discharges.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ebike_ocp.errors import InputError
from ebike_ocp.io.atomic import write_text_atomic
from ebike_ocp.plan.status import MESSAGES, Status
from ebike_ocp.plan.summary import write_summary

PLAN_COLUMNS: tuple[str, ...] = (
    "distance_m",
    "elevation_m",
    "grade",
    "time_s",
    "v_mps",
    "sof",
    "soc",
    "p_rider_w",
    "p_em_w",
    "p_batt_w",
    "f_rider_n",
    "f_max_n",
    "cadence_radps",
    "brake_n",
)

#: Optional columns: the position of each row (degrees WGS84), when the route has positions.
POSITION_COLUMNS: tuple[str, ...] = ("lat_deg", "lon_deg")

CONVERGED_STATUSES = tuple(s.value for s in Status if s.converged)
"""Summary ``status`` values of a solve that may be used as a plan."""


def plan_csv_text(table: pd.DataFrame) -> str:
    """A plan table as plan.csv's text: 6 significant digits, but distance and time to the
    mm and ms (6 digits would round a distance beyond 100 km to 1 m, so rows closer than that
    would repeat it, and a time beyond 27.8 h to 1 s) and positions to 7 decimals (~1 cm)."""
    table = table.assign(**{c: table[c].map("{:.3f}".format)
                            for c in ("distance_m", "time_s") if c in table})
    if any(c in table for c in POSITION_COLUMNS):
        table = table.assign(**{c: table[c].map("{:.7f}".format)
                                for c in POSITION_COLUMNS if c in table})
    return table.to_csv(index=False, float_format="%.6g")


@dataclass
class Plan:
    """A ride over a route: per-node table (SI units) and a JSON-ready summary.

    ``summary`` always holds ``method``, ``status``, ``travel_time_s``, ``final_soc``,
    ``max_sof``, ``distance_m``, ``climbing_m`` and ``params`` (nested by component).
    ``power_record``: the rider power at the method's own time steps when they are finer than
    the rows (the simulator's step log: ``(time_s, p_rider_w)``, the times one longer, each
    power held from its time to the next), the account the method's work figures come from;
    None where the rows are the method's controls (NLP, DP) or a plan read from files. Not
    written: plan.csv holds the rows.
    """

    table: pd.DataFrame
    summary: dict[str, Any] = field(default_factory=dict)
    power_record: tuple[np.ndarray, np.ndarray] | None = field(
        default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        missing = [c for c in PLAN_COLUMNS if c not in self.table.columns]
        if missing:
            raise ValueError(f"plan table lacks columns {missing}")

    @property
    def travel_time_s(self) -> float:
        return float(self.table["time_s"].iloc[-1])

    @property
    def converged(self) -> bool:
        return self.summary.get("status") in CONVERGED_STATUSES

    @property
    def status(self) -> Status:
        """How the run that made this plan ended (``summary["status"]``)."""
        return Status.parse(self.summary.get("status"))

    @property
    def success(self) -> bool:
        """The plan may be used (a solve that converged, a ride that finished)."""
        return self.status.success

    @property
    def message(self) -> str:
        """One line on how the run ended: ``summary["message"]`` if the method wrote one."""
        return str(self.summary.get("message") or MESSAGES[self.status])

    def column(self, name: str) -> np.ndarray:
        return self.table[name].to_numpy(dtype=float)

    def rider_power_record(self) -> tuple[np.ndarray, np.ndarray, str]:
        """The rider power a summary's intensity figures (NP, IF, TSS, VI, work) are taken on,
        and what it is: ``power_record`` if the method kept one, else the rows (``time_s``,
        ``p_rider_w`` held over each row's segment). One ride, one account: a simulated ride's
        ``rider_work_kj`` is its step account's ``rider_work_wh``, where its 50 m rows (each
        the power at the instant the row's node was passed) missed it by up to 1.5 %."""
        if self.power_record is not None:
            t, p = self.power_record
            return t, p, "the method's own time steps"
        return self.column("time_s"), self.column("p_rider_w"), "the plan's rows"

    def write(self, out_dir: str | Path, *, table_csv: str | None = None) -> dict[str, Path]:
        """Write ``plan.csv`` and ``summary.json`` into ``out_dir`` (each atomically);
        ``table_csv``: the table's CSV text if already made (:func:`plan_csv_text`)."""
        out = Path(out_dir)
        paths = {"plan": out / "plan.csv", "summary": out / "summary.json"}
        write_text_atomic(paths["plan"], plan_csv_text(self.table) if table_csv is None
                          else table_csv)
        write_summary(paths["summary"], self.summary)
        return paths

    @classmethod
    def read(cls, path: str | Path) -> Plan:
        """Read a plan from its folder (or its ``plan.csv``); ``summary.json`` if present."""
        p = Path(path)
        csv_path = p / "plan.csv" if p.is_dir() else p
        if not csv_path.is_file():
            raise InputError(f"plan file {csv_path} does not exist")
        try:
            table = pd.read_csv(csv_path)
        except (OSError, ValueError, pd.errors.ParserError) as exc:
            raise InputError(f"cannot read plan {csv_path}: {' '.join(str(exc).split())}") \
                from None
        missing = [c for c in PLAN_COLUMNS if c not in table.columns]
        if missing:
            raise InputError(f"plan {csv_path} lacks columns: {', '.join(missing)}")
        for col in PLAN_COLUMNS:
            values = pd.to_numeric(table[col], errors="coerce")
            bad = np.flatnonzero(~np.isfinite(values.to_numpy(dtype=float)))
            if bad.size:
                j = int(bad[0])
                raise InputError(
                    f"plan {csv_path}: line {j + 2}: {col} is not a finite number: "
                    f"{str(table[col].iloc[j])[:30]!r}"
                )
            table[col] = values.astype(float)
        if len(table) < 2:
            raise InputError(f"plan {csv_path} has fewer than two rows")
        steps = np.diff(table["distance_m"].to_numpy(dtype=float))
        if np.any(steps <= 0.0):
            j = int(np.flatnonzero(steps <= 0.0)[0]) + 1
            raise InputError(f"plan {csv_path}: line {j + 2}: distance_m does not increase")
        summary_path = csv_path.with_name("summary.json")
        summary: dict[str, Any] = {}
        if summary_path.is_file():
            try:
                summary = json.loads(summary_path.read_text(encoding="utf-8"))
            except (OSError, ValueError, RecursionError) as exc:
                raise InputError(f"cannot read {summary_path}: {exc}") from None
            if not isinstance(summary, dict):
                raise InputError(
                    f"{summary_path}: must hold a JSON object (a plan summary), "
                    f"not a {type(summary).__name__}"
                )
        return cls(table=table, summary=summary)
