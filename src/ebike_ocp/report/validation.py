"""The DP-vs-NLP validation report: renders what :func:`ebike_ocp.studies.validation.
run_validation` returns (a :class:`~ebike_ocp.plan.results.Validation`):
:func:`write_validation` writes ``report.md``, its figures and a self-contained
``report.html`` (figures inlined). Runs nothing.
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path
from typing import Any

from ebike_ocp.io.atomic import write_text_atomic
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.results import Validation
from ebike_ocp.plan.status import status_label
from ebike_ocp.report.figures import MPS_TO_KMH, plt, save_figure
from ebike_ocp.support.durations import format_duration

# --------------------------------------------------------------------------------------------
# Figures


def trajectories_figure(nlp: Plan, dp: Plan, title: str = ""):
    """Speed, SOF, SOC, rider power and motor power against distance, both methods."""
    fig, axes = plt.subplots(6, 1, figsize=(11, 13), sharex=True, constrained_layout=True)
    base = nlp.table
    km = base["distance_m"] / 1000.0
    axes[0].fill_between(km, base["elevation_m"], base["elevation_m"].min(), color="0.85")
    axes[0].plot(km, base["elevation_m"], color="0.3", lw=0.8)
    axes[0].set_ylabel("elevation (m)")
    panels = [
        ("v_mps", "speed (km/h)", MPS_TO_KMH, False),
        ("sof", "SOF (-)", 1.0, False),
        ("soc", "SOC (-)", 1.0, False),
        ("p_rider_w", "rider power (W)", 1.0, True),
        ("p_em_w", "motor power (W)", 1.0, True),
    ]
    for plan, label, style in ((nlp, "NLP", "-"), (dp, "DP", "--")):
        t = plan.table
        x = t["distance_m"] / 1000.0
        tag = f"{label} ({format_duration(plan.travel_time_s)})"
        for ax, (col, _, scale, step) in zip(axes[1:], panels, strict=True):
            y = t[col] * scale
            if step:
                ax.step(x, y, where="post", lw=0.6, ls=style, label=tag)
            else:
                ax.plot(x, y, lw=0.8, ls=style, label=tag)
    for ax, (_, ylabel, _, _) in zip(axes[1:], panels, strict=True):
        ax.set_ylabel(ylabel)
    axes[1].legend(loc="lower right", fontsize=8)
    axes[-1].set_xlabel("distance (km)")
    for ax in axes:
        ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    return fig


def convergence_figure(v: Validation):
    """Travel time of each DP grid against its SOC spacing, with the NLP's."""
    fig, ax = plt.subplots(figsize=(6, 3.6), constrained_layout=True)
    dsoc = [r["dsoc"] for r in v.dp_rows]
    ax.plot(dsoc, [r["travel_time_s"] / 3600 for r in v.dp_rows], "o-", label="DP (forward pass)")
    for r in v.dp_rows:
        ax.annotate(r["grid"], (r["dsoc"], r["travel_time_s"] / 3600), fontsize=8,
                    textcoords="offset points", xytext=(4, 4))
    for r in v.nlp_rows:
        ax.axhline(r["travel_time_s"] / 3600, lw=0.7, ls=":", color="0.4")
    ax.axhline(v.nlp.travel_time_s / 3600, color="C1", lw=1.0, label="NLP, dx 125 m")
    ax.set_xlabel("DP grid: dSOC (dv, dSOF refined alike)")
    ax.set_ylabel("travel time (h)")
    ax.invert_xaxis()
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


# --------------------------------------------------------------------------------------------
# Rendering


def _fmt(x: Any, spec: str = ".1f") -> str:
    if isinstance(x, float):
        return format(x, spec) if math.isfinite(x) else "n/a"
    return str(x)


def _tables(v: Validation) -> list[tuple[str, list[str], list[list[str]]]]:
    n, d = v.nlp, v.dp
    side = [
        ["travel time", format_duration(n.travel_time_s), format_duration(d.travel_time_s)],
        ["travel time (s)", _fmt(n.travel_time_s), _fmt(d.travel_time_s)],
        ["final SOC", _fmt(n.summary["final_soc"], ".3f"), _fmt(d.summary["final_soc"], ".3f")],
        ["max SOF", _fmt(n.summary["max_sof"], ".3f"), _fmt(d.summary["max_sof"], ".3f")],
        # the NLP's every pass (as optimize prints it), not its last one's
        ["solve time (s)", _fmt(n.summary.get("solve_time_total_s", n.summary["solve_time_s"]),
                                ".2f"),
         _fmt(d.summary["solve_time_s"], ".2f")],
        ["drivetrain model", n.summary["drivetrain_model"], d.summary["drivetrain_model"]],
    ]
    dp_rows = [
        [r["grid"], f"{r['dv_mps']:.3f} / {r['dsof']:.4f} / {r['dsoc']:.4f}", r["states"],
         format_duration(r["travel_time_s"]), _fmt(r["travel_time_s"]),
         f"{100 * r['gap']:+.3f} %", f"{100 * r['gap_integrated']:+.3f} %",
         _fmt(r["solve_time_s"], ".1f"), _fmt(r["memory_mb"], ".0f")]
        for r in v.dp_rows
    ]
    nlp_rows = [
        [_fmt(r["dx_m"], ".1f"), str(r["n_intervals"]), status_label(r["status"]),
         format_duration(r["travel_time_s"]), _fmt(r["travel_time_s"]),
         f"{100 * (r['travel_time_s'] / v.nlp.travel_time_s - 1):+.3f} %",
         str(r["iterations"]), _fmt(r["time_s"], ".1f")]
        for r in v.nlp_rows
    ]
    chk = [
        [m, _fmt(c["plan_travel_time_s"]), _fmt(c["integrated_travel_time_s"]),
         f"{100 * c['travel_time_rel_error']:.4f} %", f"{c['max_abs_sof_error']:.2e}",
         f"{c['max_abs_soc_error']:.2e}", f"{c['max_abs_v_error_mps']:.2e}",
         ", ".join(k for k, e in v.constraints[m].items() if e) or "none"]
        for m, c in v.checks.items()
    ]
    return [
        (f"Travel time: NLP at dx {v.nlp.summary['dx_m']:.0f} m (refined), DP at "
         f"{v.dp.summary['dx_m']:.0f} m stages", ["", "NLP (IPOPT)", "DP (grid)"], side),
        (f"DP grid convergence (stages of {v.dp.summary['dx_m']:.0f} m; gap to the NLP)",
         ["grid", "dv / dSOF / dSOC", "states v x SOF x SOC", "travel time", "(s)",
          "gap to NLP", "gap to NLP re-integrated", "runtime (s)", "memory (MB)"], dp_rows),
        ("NLP mesh refinement", ["dx (m)", "intervals", "status", "travel time", "(s)",
                                  f"vs dx {v.nlp.summary['dx_m']:g} m", "iterations",
                                  "runtime (s)"], nlp_rows),
        ("Independent re-integration (RK4, 2 m steps) of both plans",
         ["plan", "plan time (s)", "integrated (s)", "time error", "max SOF error",
          "max SOC error", "max speed error (m/s)", "Eq. 8 violations"], chk),
    ]


def _nlp_mesh(v: Validation) -> str:
    """The NLP's mesh in words: its first mesh (intervals, mean length) and what the
    refinement along the road made of it."""
    s = v.nlp.summary
    rounds = s.get("mesh_refinement") or [{"n_intervals": s["n_intervals"]}]
    first = int(rounds[0]["n_intervals"])
    text = f"a first mesh of {first:,} intervals (mean {v.distance_m / first:.0f} m)"
    if int(s["n_intervals"]) != first:
        text += f" refined along the road to {int(s['n_intervals']):,}"
    return text


def _intro(v: Validation) -> list[str]:
    ebike = v.nlp.summary.get("ebike", {}).get("name", "?")
    goal = v.nlp.summary.get("goal", {}).get("description", "goal fastest ride")
    lines = [
        f"Bike **{ebike}**; {goal} (both methods).",
        "",
        f"Route **{v.route}**: {v.distance_m / 1000:.1f} km, {v.climbing_m:.0f} m climbing. "
        f"DP travel time {format_duration(v.dp.travel_time_s)} against the NLP's "
        f"{format_duration(v.nlp.travel_time_s)}: gap **{100 * v.gap:+.3f} %** at the paper's "
        f"grid (dV 0.44 m/s, dSOF 0.042, dSOC 0.024; the NLP on {_nlp_mesh(v)}, the DP on "
        f"stages of {v.dp.summary['dx_m']:.0f} m, both ridden on the route at 10 m).",
        "",
        "Both solve the same problem on the same road with the same cap: smooth drivetrain, "
        "the route at 10 m, v <= v_max along it (the NLP refines its mesh on the road's edges "
        "where the ride asks for it; the DP's backward pass decides on each stage's mean "
        "grade, its forward pass rides each stage's decision cell by cell on the 10 m road, "
        "dp/ride.py). The DP's travel time is that of its forward pass: the value function "
        "used as a feedback law from the actual state, integrated through the model. "
        "'memory' is the DP's traced peak (tracemalloc; the "
        "value function of every node is most of it); the process peak is larger by the "
        "interpreter and libraries (~250 MB).",
    ]
    if v.command:
        lines += ["", f"Regenerate with `{v.command}`."]
    return lines


def render_markdown(v: Validation, figures: dict[str, str]) -> str:
    out = [f"# DP vs NLP validation: {v.route}", "", *_intro(v), ""]
    for title, head, rows in _tables(v):
        out += [f"## {title}", "", "| " + " | ".join(head) + " |",
                "|" + "---|" * len(head)]
        out += ["| " + " | ".join(r) + " |" for r in rows]
        out.append("")
    if v.notes:
        out += ["## Notes", "", *[f"- {n}" for n in v.notes], ""]
    out += ["## Figures", ""]
    for caption, name in figures.items():
        out += [f"![{caption}]({name})", "", f"*{caption}*", ""]
    return "\n".join(out)


def render_html(v: Validation, figures: dict[str, bytes]) -> str:
    def md_inline(s: str) -> str:
        s = html.escape(s)
        parts = s.split("**")
        s = "".join(f"<b>{p}</b>" if i % 2 else p for i, p in enumerate(parts))
        parts = s.split("`")
        return "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(parts))

    body = [f"<h1>DP vs NLP validation: {html.escape(v.route)}</h1>"]
    body += [f"<p>{md_inline(p)}</p>" for p in _intro(v) if p]
    for title, head, rows in _tables(v):
        body.append(f"<h2>{html.escape(title)}</h2><table><tr>"
                    + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>")
        for r in rows:
            body.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>")
        body.append("</table>")
    if v.notes:
        body.append("<h2>Notes</h2><ul>" + "".join(f"<li>{html.escape(n)}</li>" for n in v.notes)
                    + "</ul>")
    body.append("<h2>Figures</h2>")
    for caption, png in figures.items():
        b64 = base64.b64encode(png).decode("ascii")
        body.append(f'<figure><img alt="{html.escape(caption)}" '
                    f'src="data:image/png;base64,{b64}"/>'
                    f"<figcaption>{html.escape(caption)}</figcaption></figure>")
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;}"
             "table{border-collapse:collapse;margin:1em 0;}"
             "td,th{border:1px solid #bbb;padding:3px 8px;text-align:right;}"
             "img{max-width:100%;}")
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>DP vs NLP validation</title>"
            f"<style>{style}</style></head><body>" + "\n".join(body) + "</body></html>\n")


def write_validation(
    v: Validation, out_dir: str | Path, *, fig_dir: str = "", name: str = "report"
) -> dict[str, Path]:
    """Write NAME.md, NAME.html and the figures (PNG, under ``fig_dir`` inside ``out_dir``)
    atomically; the HTML has the figures inlined, so it stands alone."""
    out = Path(out_dir)
    figs = {
        "State and control trajectories, NLP (solid) and DP (dashed)": (
            "trajectories.png", trajectories_figure(v.nlp, v.dp, title=f"{v.route}: NLP vs DP")),
        "Travel time against the DP grid": ("convergence.png", convergence_figure(v)),
    }
    paths: dict[str, Path] = {}
    rel: dict[str, str] = {}
    data: dict[str, bytes] = {}
    for caption, (fname, fig) in figs.items():
        path = out / fig_dir / fname if fig_dir else out / fname
        save_figure(fig, path)
        paths[fname] = path
        rel[caption] = f"{fig_dir}/{fname}" if fig_dir else fname
        data[caption] = path.read_bytes()
    paths["report.md"] = out / f"{name}.md"
    write_text_atomic(paths["report.md"], render_markdown(v, rel))
    paths["report.html"] = out / f"{name}.html"
    write_text_atomic(paths["report.html"], render_html(v, data))
    return paths


def summary_rows(v: Validation) -> list[list[str]]:
    """The convergence table as plain rows (for the CLI's echo)."""
    return [[r["grid"], format_duration(r["travel_time_s"]), f"{100 * r['gap']:+.3f} %",
             f"({100 * r['gap_integrated']:+.3f} % re-integrated)",
             f"{r['solve_time_s']:.1f} s", f"{r['memory_mb']:.0f} MB"] for r in v.dp_rows]


__all__ = [
    "Validation",
    "convergence_figure",
    "render_html",
    "render_markdown",
    "summary_rows",
    "trajectories_figure",
    "write_validation",
]
