"""A GPX 1.1 track of the plan with its targets, written with gpxpy.

The track has one point per plan row (position, elevation, time = start + plan time); each
section start is also a waypoint whose name is the cue ('3 Climb 185W') and whose description
says the rest. Each track point carries the plan's targets in an extension of this project's
namespace, ``<ocp:target_w>`` (the section's rider target) and ``<ocp:motor_w>`` (the plan's
motor power at that row), which GPX readers that do not know them ignore.
"""

from __future__ import annotations

import datetime as dt
import xml.etree.ElementTree as ET

import gpxpy.gpx
import numpy as np

from ebike_ocp.export.cues import CueSheet, target_w
from ebike_ocp.export.fit import stamp_at, start_datetime
from ebike_ocp.export.positions import plan_track

#: XML namespace of the plan's track-point extensions.
OCP_NAMESPACE = "urn:ebike-ocp:gpx:1"  # an identifier, not a document to fetch


def plan_gpx(sheet: CueSheet, *, today: dt.date | None = None) -> str:
    """The GPX document (text) of the plan; needs a plan with positions."""
    track = plan_track(sheet.plan, "a GPX track", sheet.track)
    t0 = start_datetime(sheet, today)
    plan_d = sheet.plan.column("distance_m")
    # the motor's power at each point: that of the plan segment the point lies on
    seg = np.clip(np.searchsorted(plan_d, track.distance_m, side="right") - 1, 0,
                  plan_d.size - 1)
    motor = sheet.plan.column("p_em_w")[seg]
    starts = np.array([s.start_m for s in sheet.sections])
    section_of = np.clip(np.searchsorted(starts, track.distance_m, side="right") - 1, 0,
                         len(sheet.sections) - 1)
    targets = [target_w(s.p_rider_w) for s in sheet.sections]

    gpx = gpxpy.gpx.GPX()
    gpx.creator = "ebike-ocp"
    gpx.nsmap["ocp"] = OCP_NAMESPACE
    gpx.name = f"{sheet.title} (ebike-ocp plan)"
    gpx.description = sheet.heading()
    for s in sheet.sections:
        lat, lon = track.position_at(s.start_m)
        gpx.waypoints.append(gpxpy.gpx.GPXWaypoint(
            latitude=lat, longitude=lon,
            elevation=float(np.interp(s.start_m, track.distance_m, track.elevation_m)),
            time=stamp_at(t0, s.start_time_s),
            name=sheet.label(s), description=sheet.describe(s), type=s.kind,
        ))
    trk = gpxpy.gpx.GPXTrack(name=sheet.title)
    seg = gpxpy.gpx.GPXTrackSegment()
    for i in range(track.distance_m.size):
        pt = gpxpy.gpx.GPXTrackPoint(
            latitude=float(track.lat_deg[i]), longitude=float(track.lon_deg[i]),
            elevation=float(track.elevation_m[i]),
            time=stamp_at(t0, track.time_s[i]),
        )
        for tag, value in (("target_w", targets[section_of[i]]), ("motor_w", round(motor[i]))):
            el = ET.Element(f"{{{OCP_NAMESPACE}}}{tag}")
            el.text = str(value)
            pt.extensions.append(el)
        seg.points.append(pt)
    trk.segments.append(seg)
    gpx.tracks.append(trk)
    return gpx.to_xml(version="1.1")
