"""The cue sheet: one line per section in the units a rider reads (km, %, W, km/h, h:mm:ss).

The same :class:`CueSheet` feeds ``cues.csv``, the printable sheets (Markdown, HTML) and every
export, so a target on the bike computer is the target printed on the sheet.
"""

from __future__ import annotations

import datetime as dt
import html
import io
import math
from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from ebike_ocp.day import Daylight, RideStart, daylight_at, start_at
from ebike_ocp.errors import InputError
from ebike_ocp.export.darkness import darkness_notes
from ebike_ocp.export.sections import (
    DEFAULT_MAX_LENGTH_M,
    DEFAULT_MIN_LENGTH_M,
    Section,
    plan_sections,
)
from ebike_ocp.plan.plan import Plan
from ebike_ocp.routes.climbs import MIN_GAIN_M
from ebike_ocp.support.durations import format_duration

#: Rider-parameter keys that hold a threshold power (W), in order of preference, with the
#: label the cue sheet gives the percentage.
THRESHOLD_KEYS = (("cp_w", "CP"), ("critical_power_w", "CP"), ("ftp_w", "FTP"))

def start_position(plan: Plan, track: pd.DataFrame | None = None) -> tuple[float, float] | None:
    """(lat, lon) degrees of the plan's first row (or of its track), or None without positions."""
    for table in (plan.table, track):
        if table is not None and "lat_deg" in table and "lon_deg" in table:
            lat, lon = float(table["lat_deg"].iloc[0]), float(table["lon_deg"].iloc[0])
            if math.isfinite(lat) and math.isfinite(lon):
                return lat, lon
    return None


def parse_start(text: str | None, position: tuple[float, float] | None = None,
                today: dt.date | None = None) -> RideStart | None:
    """The ride's start from ``--start`` at the route's start ``position`` (None for a plan
    without positions), by the rule of the plan-writing commands
    (:func:`ebike_ocp.day.start_at`); None for None.

    Raises:
        InputError: not an accepted form, a local time on a plan without positions (give the
            offset), or a local time that does not exist at the route.
    """
    if text is None:
        return None
    return start_at(text, position, today)


def format_clock(seconds_after_midnight: float, *, seconds: bool = False) -> str:
    """'HH:MM' (or 'HH:MM:SS') of a time of day given in seconds after midnight; wraps at 24 h."""
    s = round(seconds_after_midnight) % 86400
    text = f"{s // 3600:02d}:{(s % 3600) // 60:02d}"
    return f"{text}:{s % 60:02d}" if seconds else text


def target_w(power_w: float) -> int:
    """The whole-watt target shown for a mean power (the one rounding every export uses)."""
    return max(0, round(power_w))


def threshold_power(summary: dict[str, Any]) -> tuple[float, str] | None:
    """(threshold power W, 'CP' or 'FTP') from the plan's rider, or None: a critical-power
    rider's FTP (= CP, summary.json's ``rider.ftp_w``: his own, also on the rest of a ride,
    whose parameters hold a CP refitted to continue the long-ride decline), else the rider
    parameters' threshold."""
    block = summary.get("rider") or {}
    ftp = block.get("ftp_w")
    if (block.get("model") == "critical-power" and isinstance(ftp, int | float)
            and math.isfinite(ftp) and ftp > 0):
        return float(ftp), "CP"
    rider = (summary.get("params") or {}).get("rider") or {}
    for key, label in THRESHOLD_KEYS:
        value = rider.get(key)
        if isinstance(value, int | float) and math.isfinite(value) and value > 0:
            return float(value), label
    return None


def grade_pct(grade: float) -> float:
    """A grade (rise over run) in percent to 0.1, as the cue sheet prints it; a grade that
    rounds to zero is 0.0, never -0.0 (a flat section must not read as a descent)."""
    return round(100.0 * grade, 1) + 0.0  # -0.0 + 0.0 == +0.0


@dataclass
class CueSheet:
    """The sections of a plan with everything printed about them.

    Attributes:
        plan: the plan the sheet summarises.
        sections: its sections, in order.
        start: the ride's start (date, time, zone), or None (no clock column).
        daylight: sunrise and sunset at the start on that day, or None (no start or no
            position).
        threshold: the rider's (threshold power W, label), or None (no % column).
        track: the route's own positions (``track.csv``), which exports follow, or None.
    """

    plan: Plan
    sections: list[Section]
    start: RideStart | None = None
    daylight: Daylight | None = None
    threshold: tuple[float, str] | None = None
    title: str = field(default="")
    track: pd.DataFrame | None = None

    @classmethod
    def from_plan(
        cls,
        plan: Plan,
        *,
        start: str | RideStart | None = None,
        today: dt.date | None = None,
        min_length_m: float = DEFAULT_MIN_LENGTH_M,
        max_length_m: float = DEFAULT_MAX_LENGTH_M,
        every_m: float | None = None,
        track: pd.DataFrame | None = None,
        climb_gain_m: float | None = MIN_GAIN_M,
    ) -> CueSheet:
        """Cut ``plan`` into sections (see :func:`plan_sections`); ``start`` is ``--start``
        (:func:`parse_start`) or a resolved start; without it, the start summary.json
        recorded (``start_time``), if any; ``track`` the route's positions
        (:func:`ebike_ocp.export.positions.read_track`)."""
        position = start_position(plan, track)
        ride_start = (start if isinstance(start, RideStart) else parse_start(start, position, today)
                      if start is not None else RideStart.from_summary(plan.summary))
        daylight = (daylight_at(*position, ride_start)
                    if ride_start is not None and position is not None else None)
        sections = plan_sections(plan, min_length_m=min_length_m, max_length_m=max_length_m,
                                 every_m=every_m, climb_gain_m=climb_gain_m)
        route = plan.summary.get("route", "route")
        return cls(plan=plan, sections=sections, start=ride_start, daylight=daylight,
                   threshold=threshold_power(plan.summary), title=str(route), track=track)

    # ------------------------------------------------------------------ values
    @property
    def has_modes(self) -> bool:
        """Whether the plan has assist modes (an ``assist_mode`` column)."""
        return any(s.assist_mode is not None for s in self.sections)

    @property
    def travel_time_s(self) -> float:
        """Travel time of the plan, s."""
        return self.plan.travel_time_s

    @property
    def start_s(self) -> int | None:
        """Local clock time of the start, s after midnight, or None without a start."""
        return self.start.seconds_after_midnight if self.start is not None else None

    def clock_at(self, elapsed_s: float) -> str | None:
        """Local clock time 'HH:MM:SS' after ``elapsed_s`` of riding, or None without a start."""
        if self.start is None:
            return None
        return self.start.at(round(elapsed_s)).strftime("%H:%M:%S")  # to the nearest second

    def label(self, s: Section) -> str:
        """Short cue for a bike computer: '3 Climb 185W' (number, kind, rider target)."""
        return f"{s.index} {s.kind.capitalize()} {target_w(s.p_rider_w)}W"

    def describe(self, s: Section) -> str:
        """One sentence for a GPX waypoint or a Zwift message."""
        motor = (f"motor +{s.p_em_w:.0f} W" if s.p_em_w >= 0.5
                 else f"motor regenerates {-s.p_em_w:.0f} W" if s.p_em_w <= -0.5 else "no motor")
        mode = f" ({s.assist_mode})" if s.assist_mode is not None else ""
        return (f"{s.kind} {s.length_m / 1000:.1f} km at {grade_pct(s.grade):+.1f} %: ride "
                f"{target_w(s.p_rider_w)} W, {motor}{mode}, about {3.6 * s.v_mps:.0f} km/h")

    def rows(self) -> list[dict[str, Any]]:
        """One dict per section, keys in cue-sheet order, human units (km, %, W, km/h)."""
        out = []
        for s in self.sections:
            row: dict[str, Any] = {
                "section": s.index,
                "kind": s.kind,
                "start_km": round(s.start_m / 1000.0, 2),
                "length_km": round(s.length_m / 1000.0, 2),
                "grade_pct": grade_pct(s.grade),
                "rider_w": target_w(s.p_rider_w),
            }
            if self.threshold is not None:
                value, label = self.threshold
                row[f"rider_pct_{label.lower()}"] = round(100.0 * s.p_rider_w / value)
            row["motor_w"] = round(s.p_em_w)
            if self.has_modes:
                row["assist_mode"] = s.assist_mode
            row["speed_kmh"] = round(3.6 * s.v_mps, 1)
            row["split"] = format_duration(s.split_s)
            row["elapsed"] = format_duration(s.end_time_s)
            if self.start_s is not None:
                row["clock"] = self.clock_at(s.end_time_s)
            row["soc_end_pct"] = round(100.0 * s.soc_end)
            row["sof_end_pct"] = round(100.0 * s.sof_end)
            out.append(row)
        return out

    def frame(self) -> pd.DataFrame:
        """:meth:`rows` as a table (the content of ``cues.csv``)."""
        return pd.DataFrame(self.rows())

    # ------------------------------------------------------------------ renderings
    def to_csv(self) -> str:
        """``cues.csv``: one row per section, columns named with their units."""
        buf = io.StringIO()
        self.frame().to_csv(buf, index=False)
        return buf.getvalue()

    def _headers(self) -> list[tuple[str, str]]:
        """(key, printed header) of the printed columns."""
        cols = [("section", "#"), ("kind", "section"), ("start_km", "from km"),
                ("length_km", "km"), ("grade_pct", "grade %"), ("rider_w", "ride W")]
        if self.threshold is not None:
            label = self.threshold[1]
            cols.append((f"rider_pct_{label.lower()}", f"% {label}"))
        cols.append(("motor_w", "motor W"))
        if self.has_modes:
            cols.append(("assist_mode", "mode"))
        cols += [("speed_kmh", "km/h"), ("split", "split"), ("elapsed", "elapsed")]
        if self.start_s is not None:
            cols.append(("clock", "clock"))
        cols += [("soc_end_pct", "SOC %"), ("sof_end_pct", "SOF %")]
        return cols

    @staticmethod
    def _cell(key: str, value: Any) -> str:
        if key == "clock":
            return str(value)[:5]  # HH:MM on paper; the CSV keeps the seconds
        if key == "motor_w":
            return f"{value:+d}" if value else "0"
        if key in ("start_km", "length_km"):
            return f"{value:.1f}"
        if key == "grade_pct":
            return f"{value:+.1f}"
        return str(value)

    def heading(self) -> str:
        """One line: route, distance, travel time, start and arrival."""
        s = self.plan.summary
        d = self.plan.column("distance_m")  # a rest's plan starts mid-route
        dist_km = (d[-1] - d[0]) / 1000.0
        parts = [f"{self.title}: {dist_km:.1f} km",
                 f"travel time {format_duration(self.travel_time_s)}"]
        if self.start is not None:
            t0, t1 = self.start.time, self.start.at(self.travel_time_s)
            arrive = t1.strftime("%H:%M") if t1.date() == t0.date() else \
                t1.strftime("%a %Y-%m-%d %H:%M")
            parts.append(f"start {t0.strftime('%a %Y-%m-%d %H:%M')} ({self.start.zone}), "
                         f"arrive {arrive}")
        if "final_soc" in s:
            parts.append(f"battery at the end {100 * s['final_soc']:.0f} %")
        return ", ".join(parts)

    def warnings(self) -> list[str]:
        """Lines warning of riding in the dark (see :mod:`ebike_ocp.export.darkness`)."""
        return darkness_notes(self)

    def warnings_html(self) -> str:
        """:meth:`warnings` as ``<p class="dark">`` paragraphs (empty in daylight)."""
        return "".join(f'<p class="dark">{html.escape(w)}</p>' for w in self.warnings())

    def to_markdown(self) -> str:
        """The cue sheet as a Markdown table (for the terminal and for notes)."""
        cols = self._headers()
        lines = [f"# Cue sheet: {self.heading()}", "",
                 *[f"**{w}**" for w in self.warnings()], *([""] if self.warnings() else []),
                 "| " + " | ".join(h for _, h in cols) + " |",
                 "|" + "|".join("---:" if k not in ("kind", "assist_mode") else "---"
                                for k, _ in cols) + "|"]
        for row in self.rows():
            lines.append("| " + " | ".join(self._cell(k, row[k]) for k, _ in cols) + " |")
        lines += ["", self.legend()]
        return "\n".join(lines) + "\n"

    def legend(self) -> str:
        """What the columns mean (printed under the table)."""
        text = ("ride W: the power to hold over the section (time-weighted mean of the plan); "
                "motor W: the motor's mean power (+ assist, - regeneration); km/h: the "
                "expected mean speed; split: time on the section; elapsed")
        text += " and clock: at the section's end" if self.start_s is not None else \
            ": at the section's end"
        return text + "; SOC / SOF: battery charge and rider fatigue at the section's end."

    def table_html(self) -> str:
        """The cue sheet as an HTML ``<table id="cues">`` (rows carry ``data-section``)."""
        cols = self._headers()
        head = "".join(f"<th>{html.escape(h)}</th>" for _, h in cols)
        body = []
        for row in self.rows():
            cells = "".join(
                f'<td class="{k}">{html.escape(self._cell(k, row[k]))}</td>' for k, _ in cols)
            body.append(f'<tr data-section="{row["section"]}" class="{row["kind"]}">{cells}</tr>')
        return (f'<table id="cues"><thead><tr>{head}</tr></thead>'
                f'<tbody>{"".join(body)}</tbody></table>')

    def to_html(self) -> str:
        """A printable, self-contained one-page cue sheet (A4, no scripts, no network)."""
        return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>Cue sheet: {html.escape(self.title)}</title>
<style>
@page {{ size: A4 portrait; margin: 10mm; }}
body {{ font: 10pt/1.25 system-ui, sans-serif; margin: 0 auto; max-width: 190mm; }}
h1 {{ font-size: 12pt; margin: 0 0 4pt; }}
{CUE_TABLE_CSS}
p.legend {{ font-size: 8pt; color: #444; }}
p.dark {{ font-weight: 700; color: #7b241c; margin: 0 0 4pt; }}
</style></head><body>
<h1>{html.escape(self.heading())}</h1>
{self.warnings_html()}
{self.table_html()}
<p class="legend">{html.escape(self.legend())}</p>
</body></html>
"""


#: Styles of the cue table, shared by the printable sheet and the plan page.
CUE_TABLE_CSS = """
table#cues { border-collapse: collapse; width: 100%; font-variant-numeric: tabular-nums; }
#cues th, #cues td { border-bottom: 1px solid #ccc; padding: 1.5pt 4pt; text-align: right; }
#cues th { background: #eee; }
#cues td.kind, #cues td.assist_mode { text-align: left; }
#cues tr.climb td.kind { color: #b03a2e; font-weight: 600; }
#cues tr.descent td.kind { color: #1f618d; }
#cues tr.flat td.kind { color: #555; }
#cues td.rider_w { font-weight: 700; }
""".strip()


def check_sheet(sheet: CueSheet) -> None:
    """Raise InputError when a sheet has no sections (a plan shorter than one segment)."""
    if not sheet.sections:
        raise InputError("the plan has no sections to put on a cue sheet")
