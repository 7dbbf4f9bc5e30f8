"""The sweep's tidy table (one row per case) and the files it is written to.

``results.parquet`` and ``results.csv`` hold the same table: the case's inputs (route, method,
one column per override key), its status and reason, travel time, energy figures, solve times
and the worker that ran it. ``failures.md`` lists the failed cases by reason; the trade-off
figures are drawn by :mod:`ebike_ocp.studies.sweep.figures`. Each file is written atomically.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from ebike_ocp.io.atomic import write_json_atomic, write_text_atomic, write_with_atomic
from ebike_ocp.studies.sweep.cases import Case, package_version
from ebike_ocp.studies.sweep.spec import SweepSpec
from ebike_ocp.studies.sweep.worker import OK_STATUSES

if TYPE_CHECKING:
    from ebike_ocp.studies.sweep.engine import SweepRun

#: Result columns, in table order (after the inputs); absent figures are empty.
RESULT_COLUMNS = (
    "status", "ok", "reason", "travel_time_s", "final_soc", "max_sof", "battery_capacity_wh",
    "battery_energy_wh", "battery_loss_wh", "rider_work_wh", "motor_work_wh", "distance_m",
    "climbing_m", "solver_status", "iterations", "iterations_total", "constraint_violation",
    "n_intervals", "refine_rounds", "uniform_travel_time_s", "build_time_s",
    "solve_time_s", "case_time_s", "cpu_time_s", "warm_started", "warm_start_failed",
    "nlp_reused", "worker", "pid", "from_store", "key",
)


def _cell(value: Any) -> Any:
    return json.dumps(value) if isinstance(value, list | tuple | dict) else value


def sweep_table(spec: SweepSpec, cases: list[Case], rows: dict[int, dict[str, Any]],
                stored: set[int]) -> pd.DataFrame:
    """One row per case, in spec order."""
    records = []
    for c in cases:
        row = rows[c.index]
        rec: dict[str, Any] = {"case": c.index, "route": c.route.name, "method": c.method.name}
        for k in spec.override_keys:
            rec[k] = _cell(c.override.get(k))
        for col in RESULT_COLUMNS:
            rec[col] = _cell(row.get(col))
        rec["ok"] = row.get("status") in OK_STATUSES
        rec["from_store"] = c.index in stored
        rec["key"] = c.key
        records.append(rec)
    cols = ["case", "route", "method", *spec.override_keys, *RESULT_COLUMNS]
    table = pd.DataFrame.from_records(records, columns=cols)
    for col in ("warm_started", "warm_start_failed", "nlp_reused"):
        table[col] = table[col].astype("boolean")
    return table


def failure_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Failed cases grouped by status and reason: how many, and which."""
    failed = table[~table["ok"]]
    if failed.empty:
        return pd.DataFrame(columns=["status", "reason", "n_cases", "cases"])
    g = failed.groupby(["status", "reason"], dropna=False, sort=True)["case"]
    out = g.agg(n_cases="count", cases=lambda s: ", ".join(str(i) for i in s)).reset_index()
    return out.sort_values("n_cases", ascending=False, kind="stable")


def write_results(run: SweepRun) -> dict[str, Path]:
    """Write the table (Parquet, CSV), the failure summary, a manifest and the figures."""
    from ebike_ocp.studies.sweep.figures import failures_markdown, write_tradeoff_figures

    out = run.out_dir
    table = run.table
    paths = {"parquet": out / "results.parquet", "csv": out / "results.csv",
             "failures": out / "failures.md", "manifest": out / "sweep.json"}
    write_with_atomic(paths["parquet"], lambda fh: table.to_parquet(fh, index=False))
    write_text_atomic(paths["csv"], table.to_csv(index=False, float_format="%.6g"))
    write_text_atomic(paths["failures"], failures_markdown(failure_summary(table), len(table)))
    write_json_atomic(paths["manifest"], {
        "name": run.spec.name, "spec": run.spec.source, "n_cases": len(table),
        "n_failed": run.n_failed, "n_from_store": run.n_stored, "n_computed": run.n_computed,
        "workers": run.workers, "version": package_version(),
        "routes": [r.name for r in run.spec.routes],
        "methods": [m.name for m in run.spec.methods],
        "override_keys": list(run.spec.override_keys),
    })
    for name, path in write_tradeoff_figures(table, list(run.spec.override_keys), out).items():
        paths[name] = path
    return paths
