"""Figures and the failure summary of a sweep (renders a sweep's table; runs nothing)."""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

from ebike_ocp.io.atomic import write_with_atomic

MAX_SERIES = 12  # lines per panel; more values of the second axis are thinned out


def failures_markdown(summary: pd.DataFrame, n_cases: int) -> str:
    """The failed cases by status and reason (``summary`` from ``failure_summary``)."""
    n_failed = int(summary["n_cases"].sum()) if len(summary) else 0
    lines = ["# Failed cases", "", f"{n_failed} of {n_cases} cases failed.", ""]
    if n_failed:
        lines += ["| status | reason | cases | case numbers |", "|---|---|---:|---|"]
        for r in summary.itertuples(index=False):
            reason = str(r.reason).replace("|", "\\|")
            lines.append(f"| {r.status} | {reason} | {r.n_cases} | {r.cases} |")
        lines.append("")
    return "\n".join(lines)


def _numeric_keys(table: pd.DataFrame, keys: list[str]) -> list[str]:
    out = []
    for k in keys:
        col = pd.to_numeric(table[k], errors="coerce")
        if col.notna().all() and col.nunique() > 1:
            out.append(k)
    return out


def _slug(key: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", key).strip("_")


def _save(fig: plt.Figure, path: Path) -> None:
    write_with_atomic(path, lambda fh: fig.savefig(fh, format="png", dpi=110))
    plt.close(fig)


def _shown(value: object) -> str:
    return f"{value:g}" if isinstance(value, int | float) else str(value)


def _varying_keys(table: pd.DataFrame, keys: list[str]) -> list[str]:
    """The override keys with more than one value in ``table``."""
    return [k for k in keys if table[k].astype(str).nunique() > 1]


def tradeoff_figure(table: pd.DataFrame, x_key: str,
                    series_keys: str | list[str] | None) -> plt.Figure:
    """Travel time against ``x_key``, one panel per route, one line per method (and per value
    of the ``series_keys``: numbers or preset names); failed cases are left out of the lines
    and marked at the bottom."""
    if isinstance(series_keys, str):
        series_keys = [series_keys]
    series_keys = list(series_keys or [])
    routes = list(dict.fromkeys(table["route"]))
    fig, axes = plt.subplots(1, len(routes), figsize=(4.2 * len(routes) + 1.5, 3.6),
                             squeeze=False, sharey=False)
    for ax, route in zip(axes[0], routes, strict=True):
        sub = table[table["route"] == route]
        groups = ["method", *series_keys]
        parts = list(sub.groupby(groups, sort=True, dropna=False))
        step = max(1, -(-len(parts) // MAX_SERIES))
        for gk, sel in parts[::step]:
            sel = sel.assign(_x=pd.to_numeric(sel[x_key])).sort_values("_x")
            ok = sel[sel["ok"]]
            label = " ".join([str(gk[0])] + [f"{k}={_shown(v)}"
                                             for k, v in zip(series_keys, gk[1:], strict=True)])
            ax.plot(ok["_x"], ok["travel_time_s"] / 60.0, marker="o", ms=3, label=label)
            bad = sel[~sel["ok"]]
            if len(bad):
                ax.plot(bad["_x"], [ax.get_ylim()[0]] * len(bad), "x", color="red")
        ax.set_title(str(route))
        ax.set_xlabel(x_key)
        ax.set_ylabel("travel time, min")
        ax.grid(alpha=0.3)
    axes[0][-1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.tight_layout()
    return fig


def write_tradeoff_figures(table: pd.DataFrame, override_keys: list[str], out: Path
                           ) -> dict[str, Path]:
    """``tradeoff_<key>.png`` for each numeric override key with more than one value (lines
    per value of the next numeric key and of every preset axis that varies), and
    ``time_vs_energy.png``; returns their paths."""
    paths: dict[str, Path] = {}
    ok = table[table["ok"]]
    if ok.empty:
        return paths
    numeric = _numeric_keys(table, override_keys)
    named = [k for k in _varying_keys(table, override_keys) if k not in numeric]
    for i, key in enumerate(numeric):
        others = [k for k in numeric if k != key]
        series = named + others[:1]
        path = out / f"tradeoff_{_slug(key)}.png"
        _save(tradeoff_figure(table, key, series), path)
        paths[f"tradeoff_{i}"] = path
    if ok["battery_energy_wh"].notna().any():
        fig, ax = plt.subplots(figsize=(5.5, 3.8))
        for (route, method), sel in ok.groupby(["route", "method"], sort=True):
            ax.scatter(sel["battery_energy_wh"], sel["travel_time_s"] / 60.0, s=10,
                       label=f"{route} {method}")
        ax.set_xlabel("battery energy used, Wh")
        ax.set_ylabel("travel time, min")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        path = out / "time_vs_energy.png"
        _save(fig, path)
        paths["time_vs_energy"] = path
    return paths
