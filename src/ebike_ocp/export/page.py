"""The interactive plan page: one self-contained HTML file (no network, no external files).

* the route's trace as an inline SVG map (equirectangular projection about the route's mean
  latitude), coloured by section kind;
* the profile: elevation, then the rider's and the motor's power, the speed, and SOC / SOF,
  on one distance axis, with the sections shaded;
* the cue sheet.

The SVG is drawn here, so the page shows its trace and profile even with scripts off; a small
inline script links them: hovering the profile moves a marker on the map (and a cursor through
every panel, with a readout in human units), hovering the map moves the cursor to the nearest
point of the route, hovering a cue-sheet row highlights that section on both. The page must
render without network access, so map tiles (OpenStreetMap) are loaded only when the reader
ticks the box under the map.
"""

from __future__ import annotations

import html
from collections.abc import Callable
from typing import Any

import numpy as np

from ebike_ocp.export.cues import CUE_TABLE_CSS, CueSheet
from ebike_ocp.export.positions import plan_track
from ebike_ocp.io.json_text import json_text
from ebike_ocp.support.durations import format_duration

#: Map and profile drawing sizes (SVG user units).
MAP_W, MAP_H, MAP_PAD = 460.0, 460.0, 14.0
PROF_W, PROF_LEFT, PROF_RIGHT = 900.0, 56.0, 12.0
#: Profile panels: (key, title, top, height).
PANELS = (
    ("elevation", "elevation m", 14.0, 144.0),
    ("power", "power W (rider, motor)", 180.0, 110.0),
    ("speed", "speed km/h", 312.0, 80.0),
    ("state", "SOC, SOF %", 414.0, 80.0),
)
PROF_H = 520.0
#: At most this many points on the map trace (the track is thinned evenly beyond it).
MAX_TRACE_POINTS = 2500
#: Optional background map tiles (only when the reader ticks the box: the page itself makes no
#: request). OpenStreetMap's standard tiles; their attribution is shown with them.
TILE_URL = "https://tile.openstreetmap.org/{z}/{x}/{y}.png"
TILE_ATTRIBUTION = "© OpenStreetMap contributors"


def _fmt(values: np.ndarray) -> list[float]:
    return [round(float(v), 1) for v in values]


def _path(xs: np.ndarray, ys: np.ndarray) -> str:
    pts = " ".join(f"{x:.1f},{y:.1f}" for x, y in zip(xs, ys, strict=True))
    return f"M{pts}" if pts else ""


class _Projection:
    """Degrees to map coordinates: Web Mercator (as map tiles use), north up, scaled to fit.

    ``X = lon`` and ``Y = ln tan(pi/4 + lat/2)`` (radians); map ``x = ox + (X - x0) s``,
    ``y = oy + (y1 - Y) s``. The page's optional tile layer uses the same numbers.
    """

    def __init__(self, lat: np.ndarray, lon: np.ndarray) -> None:
        ex, ny = self._mercator(lat, lon)
        self.x0, self.y1 = float(np.min(ex)), float(np.max(ny))
        span = max(float(np.max(ex)) - self.x0, self.y1 - float(np.min(ny)), 1e-12)
        self.s = (min(MAP_W, MAP_H) - 2 * MAP_PAD) / span
        self.ox = (MAP_W - (float(np.max(ex)) - self.x0) * self.s) / 2.0
        self.oy = (MAP_H - (self.y1 - float(np.min(ny))) * self.s) / 2.0

    @staticmethod
    def _mercator(lat: np.ndarray, lon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        phi = np.radians(np.clip(lat, -85.0, 85.0))
        return np.radians(lon), np.log(np.tan(np.pi / 4 + phi / 2))

    def __call__(self, lat: np.ndarray, lon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ex, ny = self._mercator(np.asarray(lat, dtype=float), np.asarray(lon, dtype=float))
        return self.ox + (ex - self.x0) * self.s, self.oy + (self.y1 - ny) * self.s

    def as_dict(self) -> dict[str, float]:
        """The numbers the page's tile layer needs."""
        return {"x0": self.x0, "y1": self.y1, "s": self.s, "ox": self.ox, "oy": self.oy,
                "w": MAP_W, "h": MAP_H}


def _scale(values: np.ndarray, lo: float, hi: float, top: float, height: float) -> np.ndarray:
    span = hi - lo if hi > lo else 1.0
    return top + height * (1.0 - (values - lo) / span)


def _nice_range(values: list[np.ndarray]) -> tuple[float, float]:
    lo = min(float(np.min(v)) for v in values)
    hi = max(float(np.max(v)) for v in values)
    if hi - lo < 1e-9:
        hi = lo + 1.0
    pad = 0.05 * (hi - lo)
    return lo - pad, hi + pad


def _profile_parts(sheet: CueSheet, ranges: dict[str, tuple[float, float]],
                   px: Callable[[np.ndarray], np.ndarray], plot_w: float,
                   length: float) -> list[str]:
    """The profile's decorations: the sections' shading, the panels with their titles and
    ticks, and the km marks."""
    parts = []
    for s in sheet.sections:
        x0, x1 = px(np.array([s.start_m, s.end_m]))
        parts.append(
            f'<rect class="band {s.kind}" data-section="{s.index}" x="{x0:.1f}" y="0" '
            f'width="{max(x1 - x0, 0.5):.1f}" height="{PROF_H - 18:.0f}"/>')
    for key, title, top, h in PANELS:
        lo, hi = ranges[key]
        parts.append(f'<rect class="panel" x="{PROF_LEFT}" y="{top}" width="{plot_w}" '
                     f'height="{h}"/>')
        parts.append(f'<text class="title" x="{PROF_LEFT}" y="{top - 3}">'
                     f'{html.escape(title)}</text>')
        parts.append(f'<text class="tick" x="{PROF_LEFT - 4}" y="{top + 9}">{hi:.0f}</text>')
        parts.append(f'<text class="tick" x="{PROF_LEFT - 4}" y="{top + h}">{lo:.0f}</text>')
    step_km = max(1, round(length / 1000.0 / 10.0 / 5.0) * 5) if length > 20000 else max(
        1, round(length / 1000.0 / 10.0))
    for km in range(0, int(length / 1000.0) + 1, step_km):
        xk = float(px(np.array([km * 1000.0]))[0])
        parts.append(f'<text class="km" x="{xk:.1f}" y="{PROF_H - 4}">{km}</text>')
    return parts


def _page_data(plan: Any, d: np.ndarray, x: np.ndarray, series: dict[str, np.ndarray],
               rows_xy: Any, projection: Any, section_of_row: list[int],
               plot_w: float) -> dict[str, Any]:
    """The rows' figures the page's script reads (its JSON payload)."""
    data = {
        "km": [round(float(v) / 1000.0, 3) for v in d],
        "x": _fmt(x),
        "elevation_m": _fmt(series["elevation"]),
        "rider_w": [round(float(v)) for v in series["rider"]],
        "motor_w": [round(float(v)) for v in series["motor"]],
        "speed_kmh": _fmt(series["speed"]),
        "soc_pct": _fmt(series["soc"]),
        "sof_pct": _fmt(series["sof"]),
        "time": [format_duration(float(t)) for t in plan.column("time_s")],
        "map_x": rows_xy[0] if rows_xy else None,
        "map_y": rows_xy[1] if rows_xy else None,
        "section_of_row": section_of_row,
        "profile": {"left": PROF_LEFT, "width": plot_w},
        "projection": projection,
        "tile_url": TILE_URL,
    }
    return data


def plan_page(sheet: CueSheet) -> str:
    """The page's HTML text. The map needs positions; without them the page says so."""
    plan = sheet.plan
    d = plan.column("distance_m")
    length = float(d[-1])
    plot_w = PROF_W - PROF_LEFT - PROF_RIGHT

    def px(dist: np.ndarray) -> np.ndarray:
        return PROF_LEFT + plot_w * dist / length

    series = {
        "elevation": plan.column("elevation_m"),
        "rider": plan.column("p_rider_w"),
        "motor": plan.column("p_em_w"),
        "speed": 3.6 * plan.column("v_mps"),
        "soc": 100.0 * plan.column("soc"),
        "sof": 100.0 * plan.column("sof"),
    }
    ranges = {
        "elevation": _nice_range([series["elevation"]]),
        "power": _nice_range([series["rider"], series["motor"], np.zeros(1)]),
        "speed": (0.0, _nice_range([series["speed"]])[1]),
        "state": (0.0, 100.0),
    }
    panel = {k: (top, h) for k, _, top, h in PANELS}
    x = px(d)
    lines: dict[str, str] = {}
    for key, panel_key in (("rider", "power"), ("motor", "power"), ("speed", "speed"),
                           ("soc", "state"), ("sof", "state")):
        lines[key] = _path(x, _scale(series[key], *ranges[panel_key], *panel[panel_key]))
    elev_y = _scale(series["elevation"], *ranges["elevation"], *panel["elevation"])
    base = panel["elevation"][0] + panel["elevation"][1]
    elevation_area = f"{_path(x, elev_y)} L{x[-1]:.1f},{base:.1f} L{x[0]:.1f},{base:.1f} Z"

    # --- map
    try:
        track = plan_track(plan, "the plan page's map", sheet.track)
    except Exception:  # a plan without positions still gets its profile and cue sheet
        track = None
    map_svg, rows_xy, projection = _map_svg(sheet, track)

    # --- profile decorations: panels, axes, section shading
    parts = _profile_parts(sheet, ranges, px, plot_w, length)
    profile_svg = f"""<svg id="profile" viewBox="0 0 {PROF_W:.0f} {PROF_H:.0f}"
 role="img" aria-label="elevation profile with power, speed, SOC and SOF">
{"".join(parts)}
<path id="elevation" d="{elevation_area}"/>
<path id="line-rider" class="line" d="{lines["rider"]}"/>
<path id="line-motor" class="line" d="{lines["motor"]}"/>
<path id="line-speed" class="line" d="{lines["speed"]}"/>
<path id="line-soc" class="line" d="{lines["soc"]}"/>
<path id="line-sof" class="line" d="{lines["sof"]}"/>
<line id="cursor" x1="{PROF_LEFT}" x2="{PROF_LEFT}" y1="0" y2="{PROF_H - 18:.0f}"/>
<rect id="profile-hit" x="{PROF_LEFT}" y="0" width="{plot_w}" height="{PROF_H - 18:.0f}"/>
</svg>"""

    data = _page_data(plan, d, x, series, rows_xy, projection, _section_of_rows(sheet, d.size),
                      plot_w)
    # strict JSON (the page reads it with JSON.parse, which refuses NaN and Infinity)
    payload = json_text(data, compact=True).replace("</", "<\\/")
    return _TEMPLATE.format(
        title=html.escape(f"Plan: {sheet.title}"),
        heading=html.escape(sheet.heading()),
        dark=sheet.warnings_html(),
        css=_CSS + CUE_TABLE_CSS,
        map_svg=map_svg,
        profile_svg=profile_svg,
        table=sheet.table_html(),
        legend=html.escape(sheet.legend()),
        attribution=html.escape(TILE_ATTRIBUTION),
        data=payload,
        script=_SCRIPT,
    )


def _section_of_rows(sheet: CueSheet, n: int) -> list[int]:
    out = [0] * n
    for s in sheet.sections:
        for i in range(s.start_row, s.end_row + 1):
            out[i] = s.index
    return out


def _map_svg(sheet: CueSheet, track) -> tuple[str, tuple[list[float], list[float]] | None,
                                              dict[str, float] | None]:
    """The map's SVG, the map coordinates of each plan row and the projection (None, None
    without positions)."""
    if track is None:
        return (f'<svg id="map" viewBox="0 0 {MAP_W:.0f} {MAP_H:.0f}"><text x="20" y="40">'
                "no positions in this plan: no map</text></svg>"), None, None
    proj = _Projection(track.lat_deg, track.lon_deg)
    keep = np.unique(np.linspace(0, track.distance_m.size - 1,
                                 min(track.distance_m.size, MAX_TRACE_POINTS)).round().astype(int))
    tx, ty = proj(track.lat_deg[keep], track.lon_deg[keep])
    td = track.distance_m[keep]
    pieces = ['<g id="tiles"></g>', f'<path id="trace" d="{_path(tx, ty)}"/>']
    for s in sheet.sections:
        sel = (td >= s.start_m) & (td <= s.end_m)
        if sel.sum() >= 2:
            pieces.append(f'<path class="sec {s.kind}" data-section="{s.index}" '
                          f'd="{_path(tx[sel], ty[sel])}"/>')
    sx, sy = proj(track.lat_deg[:1], track.lon_deg[:1])
    ex, ey = proj(track.lat_deg[-1:], track.lon_deg[-1:])
    pieces.append(f'<circle id="map-start" cx="{sx[0]:.1f}" cy="{sy[0]:.1f}" r="5"/>')
    pieces.append(f'<rect id="map-finish" x="{ex[0] - 4:.1f}" y="{ey[0] - 4:.1f}" '
                  'width="8" height="8"/>')
    pieces.append(f'<circle id="map-marker" cx="{sx[0]:.1f}" cy="{sy[0]:.1f}" r="6"/>')
    # the plan rows on the map (for the hover link): positions along the track by distance
    d = sheet.plan.column("distance_m")
    lat = np.interp(d, track.distance_m, track.lat_deg)
    lon = np.interp(d, track.distance_m, track.lon_deg)
    rx, ry = proj(lat, lon)
    svg = (f'<svg id="map" viewBox="0 0 {MAP_W:.0f} {MAP_H:.0f}" role="img" '
           f'aria-label="route trace">{"".join(pieces)}</svg>')
    return svg, (_fmt(rx), _fmt(ry)), proj.as_dict()


_CSS = """
body { font: 14px/1.35 system-ui, sans-serif; margin: 12px 18px; color: #222; }
h1 { font-size: 18px; margin: 0 0 8px; }
p.dark { font-weight: 700; color: #7b241c; margin: 0 0 8px; }
#top { display: flex; gap: 14px; align-items: flex-start; flex-wrap: wrap; }
#map { width: 460px; height: 460px; background: #f7f7f2; border: 1px solid #ccc; }
#profile { width: 900px; max-width: 100%; height: auto; border: 1px solid #ccc; }
#trace { fill: none; stroke: #e2e2dc; stroke-width: 7; stroke-linejoin: round; }
path.sec { fill: none; stroke-width: 3; stroke-linejoin: round; }
path.sec.climb { stroke: #c0392b; } path.sec.flat { stroke: #5d6d6e; }
path.sec.descent { stroke: #2471a3; }
path.sec.hl { stroke: #f1c40f; stroke-width: 8; }
#map-start { fill: #27ae60; } #map-finish { fill: #222; }
#map-marker { fill: #f1c40f; stroke: #222; stroke-width: 2; }
rect.panel { fill: none; stroke: #ccc; }
rect.band { fill: transparent; } rect.band.climb { fill: rgba(192,57,43,0.07); }
rect.band.descent { fill: rgba(36,113,163,0.07); } rect.band.hl { fill: rgba(241,196,15,0.35); }
#elevation { fill: #d5dbdb; stroke: #7f8c8d; }
path.line { fill: none; stroke-width: 1.3; }
#line-rider { stroke: #c0392b; } #line-motor { stroke: #8e44ad; }
#line-speed { stroke: #16a085; } #line-soc { stroke: #2471a3; } #line-sof { stroke: #d35400; }
#cursor { stroke: #222; stroke-width: 1; stroke-dasharray: 3 2; }
#profile-hit { fill: transparent; cursor: crosshair; }
text.title { font-size: 11px; fill: #444; } text.tick { font-size: 10px; fill: #666;
  text-anchor: end; } text.km { font-size: 10px; fill: #666; text-anchor: middle; }
#readout { font: 13px/1.4 ui-monospace, monospace; background: #fafafa; border: 1px solid #ccc;
  padding: 6px 10px; margin: 6px 0; min-height: 1.4em; }
.key span { margin-right: 12px; font-size: 12px; } .key b { display: inline-block; width: 14px;
  height: 3px; vertical-align: middle; margin-right: 4px; }
#cues tbody tr:hover, #cues tr.hl { background: #fdf2c4; cursor: default; }
p.legend { font-size: 12px; color: #555; }
#tiles-toggle { display: block; font-size: 12px; color: #555; margin-top: 4px; }
#tiles image { opacity: 0.75; }
"""

_TEMPLATE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<style>{css}</style></head><body>
<h1>{heading}</h1>
{dark}
<div id="top">
<div>{map_svg}
<label id="tiles-toggle"><input type="checkbox" id="show-tiles"> map tiles (online;
 {attribution})</label></div>
<div>
{profile_svg}
<div class="key"><span><b style="background:#c0392b"></b>rider W</span><span><b
 style="background:#8e44ad"></b>motor W (+ assist, - regeneration)</span><span><b
 style="background:#16a085"></b>speed km/h</span><span><b style="background:#2471a3"></b>SOC
 %</span><span><b style="background:#d35400"></b>SOF %</span></div>
<div id="readout">hover the profile or the map</div>
</div></div>
<h2>Cue sheet</h2>
{table}
<p class="legend">{legend}</p>
<script type="application/json" id="plan-data">{data}</script>
<script>{script}</script>
</body></html>
"""

_SCRIPT = r"""
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("plan-data").textContent);
  const n = D.km.length;
  const cursor = document.getElementById("cursor");
  const marker = document.getElementById("map-marker");
  const readout = document.getElementById("readout");
  const profile = document.getElementById("profile");
  const map = document.getElementById("map");
  function svgPoint(svg, ev) {
    const p = svg.createSVGPoint();
    p.x = ev.clientX; p.y = ev.clientY;
    return p.matrixTransform(svg.getScreenCTM().inverse());
  }
  function select(i) {
    i = Math.max(0, Math.min(n - 1, i));
    cursor.setAttribute("x1", D.x[i]); cursor.setAttribute("x2", D.x[i]);
    if (marker && D.map_x) {
      marker.setAttribute("cx", D.map_x[i]); marker.setAttribute("cy", D.map_y[i]);
    }
    readout.textContent = "km " + D.km[i].toFixed(1) + "  " + D.time[i] + "  elevation " +
      D.elevation_m[i].toFixed(0) + " m  rider " + D.rider_w[i] + " W  motor " + D.motor_w[i] +
      " W  " + D.speed_kmh[i].toFixed(1) + " km/h  SOC " + D.soc_pct[i].toFixed(0) +
      " %  SOF " + D.sof_pct[i].toFixed(0) + " %  (section " + D.section_of_row[i] + ")";
    readout.dataset.row = String(i);
    highlight(D.section_of_row[i]);
  }
  function nearestByX(x) {
    let lo = 0, hi = n - 1;
    while (hi - lo > 1) { const m = (lo + hi) >> 1; if (D.x[m] <= x) lo = m; else hi = m; }
    return (x - D.x[lo] <= D.x[hi] - x) ? lo : hi;
  }
  function nearestOnMap(x, y) {
    let best = 0, bd = Infinity;
    for (let i = 0; i < n; i++) {
      const dx = D.map_x[i] - x, dy = D.map_y[i] - y, dd = dx * dx + dy * dy;
      if (dd < bd) { bd = dd; best = i; }
    }
    return best;
  }
  let current = 0;
  function highlight(section) {
    if (section === current) return;
    document.querySelectorAll(".hl").forEach(function (el) { el.classList.remove("hl"); });
    document.querySelectorAll('[data-section="' + section + '"]').forEach(function (el) {
      el.classList.add("hl");
      if (el.tagName === "path") el.parentNode.appendChild(el);  // on top of its neighbours
    });
    if (marker) marker.parentNode.appendChild(marker);
    current = section;
  }
  profile.addEventListener("mousemove", function (ev) {
    select(nearestByX(svgPoint(profile, ev).x));
  });
  if (D.map_x) {
    map.addEventListener("mousemove", function (ev) {
      const p = svgPoint(map, ev);
      select(nearestOnMap(p.x, p.y));
    });
  }
  document.querySelectorAll("#cues tbody tr").forEach(function (tr) {
    tr.addEventListener("mouseenter", function () {
      const s = Number(tr.dataset.section);
      const i = D.section_of_row.indexOf(s);
      if (i >= 0) select(i);
      highlight(s);
    });
  });
  // optional map tiles: only on request, so the page itself needs no network
  const tiles = document.getElementById("tiles");
  const toggle = document.getElementById("show-tiles");
  function tileLayer() {
    const P = D.projection, NS = "http://www.w3.org/2000/svg";
    // the zoom whose 256-pixel tiles are about 256 map units wide
    const z = Math.max(0, Math.min(18, Math.round(Math.log2(2 * Math.PI * P.s / 256))));
    const n2 = Math.pow(2, z), size = 2 * Math.PI * P.s / n2;
    const X = function (x) { return P.x0 + (x - P.ox) / P.s; };   // map x -> mercator X
    const Y = function (y) { return P.y1 - (y - P.oy) / P.s; };
    const i0 = Math.floor((X(0) + Math.PI) / (2 * Math.PI) * n2);
    const i1 = Math.floor((X(P.w) + Math.PI) / (2 * Math.PI) * n2);
    const j0 = Math.floor((Math.PI - Y(0)) / (2 * Math.PI) * n2);
    const j1 = Math.floor((Math.PI - Y(P.h)) / (2 * Math.PI) * n2);
    for (let i = i0; i <= i1; i++) {
      for (let j = j0; j <= j1; j++) {
        const img = document.createElementNS(NS, "image");
        img.setAttribute("href", D.tile_url.replace("{z}", z).replace("{x}", i)
          .replace("{y}", j));
        img.setAttribute("x", P.ox + (-Math.PI + 2 * Math.PI * i / n2 - P.x0) * P.s);
        img.setAttribute("y", P.oy + (P.y1 - (Math.PI - 2 * Math.PI * j / n2)) * P.s);
        img.setAttribute("width", size); img.setAttribute("height", size);
        tiles.appendChild(img);
      }
    }
  }
  if (toggle) {
    if (!D.projection) toggle.disabled = true;
    toggle.addEventListener("change", function () {
      tiles.textContent = "";
      if (toggle.checked) tileLayer();
    });
  }
  window.ebikePlan = { select: select, rows: n };
})();
"""
