"""The options a plan's exports are rendered with, as a result set records them.

Every export of a plan folder depends on them: the start (the cue sheet's clock column, the
timestamps of ``course.fit`` and ``plan.gpx``, the page), the sections (every file: one cue,
course point, waypoint, workout step or Zwift block each) and, for ``plan.zwo``, the FTP. An
export that changes them while other exports of the folder were rendered with others would
leave files that disagree (a course whose virtual partner starts 14 h off the cue sheet), so
the folder's manifest records them (``export`` in ``.ebike-ocp-set.json``,
:meth:`ExportOptions.record`) and ``ebike-ocp export`` re-renders the folder's other exports
when they change (:mod:`ebike_ocp.cli.export_cmd`).

Light at import: no renderer, no pandas (the command line reads these before any work).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ebike_ocp.day import RideStart

#: The defaults of the command line: the sections' shortest and longest, km (the figures
#: ``export.sections.DEFAULT_MIN_LENGTH_M`` and ``DEFAULT_MAX_LENGTH_M`` take), and the gain
#: of a climb, m (``routes.climbs.MIN_GAIN_M``'s, which routes/ keeps below export/; a test
#: holds the two equal).
MIN_SECTION_KM = 2.0
MAX_SECTION_KM = 10.0
CLIMB_GAIN_M = 150.0

#: The keys of a record besides the start, in the command line's units (its option names).
_NUMBERS = ("min_section_km", "max_section_km", "section_km", "climb_gain_m", "ftp_w")


@dataclass(frozen=True)
class ExportOptions:
    """``export``'s options: the start (``--start`` as typed, a resolved start, or None: the
    one summary.json records), the sections by terrain (``--min-section-km``,
    ``--max-section-km``, ``--climb-gain-m``: 0 none) or of a fixed length (``--section-km``),
    and the FTP of the Zwift workout (``--ftp``; None: the rider's)."""

    start: str | RideStart | None = None
    min_section_km: float = MIN_SECTION_KM
    max_section_km: float = MAX_SECTION_KM
    section_km: float | None = None
    climb_gain_m: float = CLIMB_GAIN_M
    ftp_w: float | None = None

    def given(self, **options: Any) -> ExportOptions:
        """These options with those given (not None) in their place; ``section_km`` 0: by
        terrain, ``ftp_w`` 0: the rider's (the defaults, which a record would keep else)."""
        ftp = options.get("ftp_w")
        if ftp is not None and not (math.isfinite(ftp) and ftp >= 0.0):  # kept: checked now
            from ebike_ocp.errors import InputError

            raise InputError.bad_value("export.ftp_w", ftp, "must be a positive number of "
                                       "watts (0: the rider's)")
        out = dataclasses.replace(self, **{k: v for k, v in options.items() if v is not None})
        return dataclasses.replace(out, section_km=out.section_km or None,
                                   ftp_w=out.ftp_w or None)

    def render_options(self) -> dict[str, Any]:
        """The keyword arguments of :func:`ebike_ocp.export.writer.render_plan_exports`."""
        return {"start": self.start, "min_length_m": 1000.0 * self.min_section_km,
                "max_length_m": 1000.0 * self.max_section_km,
                "every_m": 1000.0 * self.section_km if self.section_km is not None else None,
                "climb_gain_m": self.climb_gain_m if self.climb_gain_m != 0.0 else None,
                "ftp_w": self.ftp_w}

    def record(self, start: RideStart | None) -> dict[str, Any]:
        """What the manifest records of exports rendered with these options and the cue
        sheet's resolved ``start`` (None: no clock times): the start as summary.json writes
        it (``start_time``, ``time_zone``, ``time_zone_source``) and the numbers."""
        when = None if start is None else {"start_time": start.iso(), "time_zone": start.zone,
                                           "time_zone_source": start.note}
        return {"start": when, **{k: getattr(self, k) for k in _NUMBERS}}

    @classmethod
    def from_record(cls, record: Any) -> ExportOptions | None:
        """The options a manifest's ``export`` record holds (the start resolved, as it was
        rendered); None for a record this version cannot read (or none)."""
        from ebike_ocp.day import RideStart
        from ebike_ocp.errors import InputError

        if not isinstance(record, Mapping) or not all(k in record for k in ("start", *_NUMBERS)):
            return None
        numbers = {k: record[k] for k in _NUMBERS}
        optional = ("section_km", "ftp_w")
        if not all((isinstance(v, int | float) and not isinstance(v, bool))
                   or (v is None and k in optional) for k, v in numbers.items()):
            return None
        start = record["start"]
        try:
            when = RideStart.from_summary(dict(start)) if isinstance(start, Mapping) else None
        except InputError:
            return None
        if start is not None and when is None:
            return None
        return cls(start=when, **{k: None if v is None else float(v) for k, v in numbers.items()})


#: The formats whose file depends on the FTP (the others on the start and the sections only).
FTP_FORMATS = frozenset({"zwo"})


def differences(before: Mapping[str, Any] | None, after: Mapping[str, Any],
                fmt: str | None = None) -> list[str]:
    """What changed between two records that the export ``fmt`` depends on (None: any
    export), in words ('the new start (2027-06-15 20:00 -> 2027-06-15 06:00)', 'the new
    sections', 'the new FTP'; none: the same); ``before`` None: the folder recorded none."""
    if before is None:
        return ["this export's options (the folder's manifest recorded none)"]
    out = []
    b, a = before.get("start"), after.get("start")
    if _instant(b) != _instant(a):
        out.append(f"the new start ({_clock(b)} -> {_clock(a)})")
    if any(before.get(k) != after.get(k) for k in _NUMBERS[:4]):
        out.append("the new sections")
    if before.get("ftp_w") != after.get("ftp_w") and (fmt is None or fmt in FTP_FORMATS):
        out.append("the new FTP")
    return out


def _instant(start: Any) -> tuple[Any, Any] | None:
    """A recorded start's time and zone (how it was found aside), or None."""
    return (start.get("start_time"), start.get("time_zone")) if isinstance(start, Mapping) \
        else None


def _clock(start: Any) -> str:
    """A recorded start as '2027-06-15 20:00' (its local time), or 'none'."""
    if not isinstance(start, Mapping) or not isinstance(start.get("start_time"), str):
        return "none"
    text = start["start_time"]
    return f"{text[:10]} {text[11:16]}"
