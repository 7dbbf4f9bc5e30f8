"""review.html: the plan and the ride side by side on the route's profile, and the sections.

One self-contained page (inline SVG and a few lines of script, no network): the profile with
the sections shaded by the time won or lost, the planned and ridden speed, the planned and
ridden power (when recorded), the running time gap; below, the section table. Renders the
numbers of :class:`ebike_ocp.ride.review.Review`; computes nothing.
"""

from __future__ import annotations

import html
import math
from typing import Any

import numpy as np
import pandas as pd

from ebike_ocp.io.json_text import json_text
from ebike_ocp.support.durations import format_duration

W, H = 1300, 560  # the profile's drawing area, px
PAD_L, PAD_R, PAD_T = 60, 20, 10
PANELS = (("elevation", 170), ("speed", 130), ("power", 110), ("gap", 100))


def _px(km: float, span: tuple[float, float]) -> float:
    """The page's x of a distance, km, on the profile spanning ``span`` km."""
    return PAD_L + (W - PAD_L - PAD_R) * (km - span[0]) / ((span[1] - span[0]) or 1.0)


def _path(x: np.ndarray, y: np.ndarray, span: tuple[float, float], y_lo: float, y_hi: float,
          top: float, height: float) -> str:
    y_span = (y_hi - y_lo) or 1.0
    pts = []
    pen = "M"
    for xi, yi in zip(x, y, strict=True):
        if not math.isfinite(float(yi)):
            pen = "M"
            continue
        px = _px(xi, span)
        py = top + height * (1.0 - (yi - y_lo) / y_span)
        pts.append(f"{pen}{px:.1f},{py:.1f}")
        pen = "L"
    return " ".join(pts)


def _limits(*arrays: Any) -> tuple[float, float]:
    vals = np.concatenate([np.asarray(a, dtype=float) for a in arrays])
    vals = vals[np.isfinite(vals)]
    if vals.size == 0:
        return 0.0, 1.0
    lo, hi = np.percentile(vals, [1, 99])
    return float(lo), float(hi if hi > lo else lo + 1.0)


def _profile_svg(series: pd.DataFrame, sections: pd.DataFrame) -> str:
    x = series["distance_m"].to_numpy(float) / 1000.0
    span = (float(x[0]), float(x[-1]))  # the span of the plan, km
    parts = [f'<svg id="profile" viewBox="0 0 {W} {H + 30}" width="{W}" height="{H + 30}">']
    top = PAD_T
    tops = {}
    for name, h in PANELS:
        tops[name] = (top, h - 16)
        parts.append(f'<text x="4" y="{top + 12}" class="axis">{name}</text>')
        top += h
    e_top, e_h = tops["elevation"]
    for _, s in sections.iterrows():
        x0 = _px(s["start_m"] / 1000.0, span)
        x1 = _px(s["end_m"] / 1000.0, span)
        lost = s.get("time_lost_s", float("nan"))
        colour = ("#eee" if not math.isfinite(lost) else "#f6c9c4" if lost > 0 else "#cdebd0")
        parts.append(f'<rect class="sec" data-section="{int(s["section"])}" x="{x0:.1f}" '
                     f'y="{PAD_T}" width="{max(x1 - x0, 0.5):.1f}" height="{H - PAD_T}" '
                     f'fill="{colour}" opacity="0.4"><title>section {int(s["section"])}: '
                     f'{_lost_text(lost)}</title></rect>')
    ele = series["elevation_m"].to_numpy(float)
    lo, hi = _limits(ele)
    parts.append(f'<path id="elevation" d="{_path(x, ele, span, lo, hi, e_top, e_h)}" '
                 'fill="none" stroke="#555" stroke-width="1.2"/>')
    panels = {"speed": [("plan_v_mps", "line-plan-speed", "#1f77b4", 3.6),
                        ("ride_v_mps", "line-ride-speed", "#d62728", 3.6)],
              "power": [("plan_p_rider_w", "line-plan-power", "#1f77b4", 1.0),
                        ("ride_p_w", "line-ride-power", "#d62728", 1.0)]}
    for panel, lines in panels.items():
        p_top, p_h = tops[panel]
        present = [ln for ln in lines if ln[0] in series]
        lo, hi = _limits(*[series[c].to_numpy(float) * k for c, _, _, k in present])
        for col, ident, colour, k in present:
            d = _path(x, series[col].to_numpy(float) * k, span, lo, hi, p_top, p_h)
            parts.append(f'<path id="{ident}" d="{d}" fill="none" stroke="{colour}" '
                         'stroke-width="1"/>')
        unit = "km/h" if panel == "speed" else "W"
        parts.append(f'<text x="4" y="{p_top + 26}" class="axis">{lo:.0f}-{hi:.0f} {unit}'
                     "</text>")
    g_top, g_h = tops["gap"]
    gap = (series["ride_time_s"] - series["plan_time_s"]).to_numpy(float) / 60.0
    lo, hi = _limits(gap, [0.0])
    parts.append(f'<path id="line-gap" d="{_path(x, gap, span, lo, hi, g_top, g_h)}" '
                 'fill="none" stroke="#000" stroke-width="1.2"/>')
    parts.append(f'<text x="4" y="{g_top + 26}" class="axis">{lo:+.0f}..{hi:+.0f} min</text>')
    step = max(1, int((span[1] - span[0]) // 15) or 1)
    for km in range(int(np.ceil(span[0])), int(span[1]) + 1, step):
        px = _px(km, span)
        if px > W - 90:  # the unit's place
            continue
        parts.append(f'<text x="{px:.0f}" y="{H + 20}" class="axis">{km}</text>')
    parts.append(f'<text x="{W - 60}" y="{H + 20}" class="axis">km</text></svg>')
    return "\n".join(parts)


def _lost_text(lost: float) -> str:
    if not math.isfinite(lost):
        return "not ridden"
    return f"{'lost' if lost > 0 else 'won'} {format_duration(abs(lost))}"


def _fmt(value: Any, scale: float = 1.0, digits: int = 0) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value * scale:.{digits}f}"


def _table(sections: pd.DataFrame) -> str:
    head = ("section", "kind", "km", "plan time", "ride time", "stopped", "won/lost",
            "plan km/h", "ride km/h (moving)", "plan W", "ride W", "ride NP W", "cause")
    rows = []
    for _, s in sections.iterrows():
        ridden = bool(s["ridden"])
        cells = [
            str(int(s["section"])), s["kind"],
            f"{s['start_m'] / 1000:.1f}-{s['end_m'] / 1000:.1f}",
            format_duration(s["plan_time_s"]),
            format_duration(s["ride_time_s"]) if ridden else "-",
            format_duration(s["ride_stopped_s"]) if ridden else "-",
            _lost_text(s["time_lost_s"]) if ridden else "not ridden",
            _fmt(s["plan_v_mps"], 3.6, 1), _fmt(s.get("ride_v_moving_mps"), 3.6, 1),
            _fmt(s["plan_p_rider_w"]), _fmt(s.get("ride_p_w")), _fmt(s.get("ride_np_w")),
            s.get("cause", "") if ridden else ""]
        cls = "" if not ridden else ("lost" if s["time_lost_s"] > 0 else "won")
        rows.append(f'<tr class="{cls}" data-section="{int(s["section"])}">'
                    + "".join(f"<td>{html.escape(str(c))}</td>" for c in cells) + "</tr>")
    return ('<table id="sections"><thead><tr>' + "".join(f"<th>{h}</th>" for h in head)
            + "</tr></thead><tbody>" + "\n".join(rows) + "</tbody></table>")


_SCRIPT = """
for (const row of document.querySelectorAll('#sections tbody tr')) {
  row.addEventListener('mouseenter', () => {
    for (const r of document.querySelectorAll('#profile rect.sec')) {
      r.setAttribute('stroke', r.dataset.section === row.dataset.section ? '#000' : 'none');
    }
  });
}
"""


def review_html(title: str, sections: pd.DataFrame, totals: dict[str, Any],
                series: pd.DataFrame, notes: list[str]) -> str:
    """The page as one HTML string."""
    t = totals
    facts = [
        ("plan", format_duration(t["plan_time_s"])),
        ("ride elapsed", format_duration(t["ride_elapsed_s"])),
        ("ride moving", format_duration(t["ride_moving_s"])),
        ("stopped in sections", format_duration(t["stopped_s"])),
        ("lost" if t["time_lost_s"] > 0 else "won", format_duration(abs(t["time_lost_s"]))),
        ("sections ridden", f"{t['sections_ridden']} of {t['sections']}"),
    ]
    if t.get("ride_np_w") is not None:
        facts.append(("ride NP", f"{t['ride_np_w']:.0f} W"))
    fact_html = "".join(f'<div class="fact"><b>{html.escape(k)}</b> {html.escape(v)}</div>'
                        for k, v in facts)
    data = json_text({"totals": totals, "n_sections": len(sections)}, compact=True)
    note_html = "".join(f"<li>{html.escape(n)}</li>" for n in notes)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>
body {{ font: 13px sans-serif; margin: 16px; }}
.fact {{ display: inline-block; margin-right: 18px; }}
.axis {{ font-size: 11px; fill: #444; }}
table {{ border-collapse: collapse; margin-top: 10px; }}
td, th {{ border-bottom: 1px solid #ddd; padding: 2px 6px; text-align: right; }}
td:last-child {{ text-align: left; }}
tr.lost td:nth-child(7) {{ color: #b00; }} tr.won td:nth-child(7) {{ color: #070; }}
.legend span {{ margin-right: 14px; }}
</style></head><body>
<h1>{html.escape(title)}</h1>
<div id="totals">{fact_html}</div>
<div class="legend"><span style="color:#1f77b4">&#9473; plan</span>
<span style="color:#d62728">&#9473; ride</span><span>&#9473; gap: ride - plan (min)</span>
<span style="background:#f6c9c4">section lost</span>
<span style="background:#cdebd0">section won</span></div>
{_profile_svg(series, sections)}
{_table(sections)}
<ul id="notes">{note_html}</ul>
<script type="application/json" id="review-data">{html.escape(data, quote=False)}</script>
<script>{_SCRIPT}</script>
</body></html>
"""
