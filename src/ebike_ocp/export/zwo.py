"""A Zwift workout (``.zwo``) for rehearsing the plan indoors.

Zwift steps are timed and their power is a fraction of the rider's FTP as set in Zwift, so
each section becomes a ``<SteadyState>`` of the section's split time at ``target / FTP``,
with a text message naming the section. The FTP used is the rider's threshold power when the
plan's rider has one, else the one given (``--ftp``), else the plan's mean rider power
(an assumption, stated in the workout's description: set Zwift's FTP to it and the steps are
the plan's watts).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from ebike_ocp.errors import InputError
from ebike_ocp.export.cues import CueSheet, target_w


def reference_ftp_w(sheet: CueSheet, ftp_w: float | None = None) -> tuple[int, str]:
    """(FTP W, where it came from) for the workout's relative powers."""
    if ftp_w is not None:
        if not (np.isfinite(ftp_w) and ftp_w > 0):
            raise InputError.bad_value("export.ftp_w", ftp_w, "must be a positive number of watts")
        return round(ftp_w), "given"
    if sheet.threshold is not None:
        return round(sheet.threshold[0]), f"the rider's {sheet.threshold[1]}"
    t = sheet.plan.column("time_s")
    p = sheet.plan.column("p_rider_w")
    mean = float(np.sum(p[:-1] * np.diff(t)) / max(float(t[-1] - t[0]), 1e-9))
    return max(1, round(mean)), "the plan's mean rider power (assumed)"


def plan_zwo(sheet: CueSheet, *, ftp_w: float | None = None) -> str:
    """The ``.zwo`` XML text of the plan."""
    ftp, origin = reference_ftp_w(sheet, ftp_w)
    root = ET.Element("workout_file")
    ET.SubElement(root, "author").text = "ebike-ocp"
    ET.SubElement(root, "name").text = f"{sheet.title} plan"
    ET.SubElement(root, "description").text = (
        f"{sheet.heading()}. Powers are fractions of FTP {ftp} W ({origin}): set your Zwift"
        " FTP to it to ride the plan's watts. Each step is one section of the cue sheet.")
    ET.SubElement(root, "sportType").text = "bike"
    ET.SubElement(root, "tags")
    workout = ET.SubElement(root, "workout")
    for s in sheet.sections:
        step = ET.SubElement(workout, "SteadyState", {
            "Duration": str(max(1, round(s.split_s))),
            "Power": f"{target_w(s.p_rider_w) / ftp:.4f}",
        })
        ET.SubElement(step, "textevent", {"timeoffset": "0",
                                          "message": f"{sheet.label(s)}: {sheet.describe(s)}"})
    ET.indent(root)
    return ET.tostring(root, encoding="unicode", xml_declaration=False) + "\n"
