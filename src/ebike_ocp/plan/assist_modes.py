"""Assist modes in a plan: which mode to set on the display in each section of the route.

For a bike with modes (``motor.assist_mode_names`` / ``assist_mode_ratios``), a mode caps the
motor at its ratio times the rider's power (``model.assist``). With the mode fixed
(``motor.assist_mode = "tour"``) the plan is solved under that cap and every row rides it.
Otherwise (``""`` or ``"auto"``) the plan is solved with the strongest mode's cap and each
section of ``MODE_SECTION_M`` gets the weakest mode that covers the assist the plan asks for
there (``"off"`` where it asks for none). That per-section choice is optimal, not a rounding:
the caps are upper bounds, so the section-wise weakest covering modes admit the very plan
that was optimal under the loosest cap, and no choice of modes can beat that plan.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ebike_ocp.model import (
    OFF_MODE,
    has_speed_cutoff,
    mode_ratio,
    ratio_power_limit_w,
    smallest_mode,
)
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan

MODE_SECTION_M = 2000.0  # a rider changes mode at most every 2 km (assumption)
ASSIST_THRESHOLD_W = 1.0  # less assist than this needs no mode


def has_modes(p: Params) -> bool:
    return bool(p.motor.assist_mode_names)


def row_modes(table: Any, p: Params, section_m: float = MODE_SECTION_M,
              command_w: Any = None) -> list[str]:
    """The assist mode of every row (each row's segment): the fixed mode, or the weakest mode
    covering its section's largest assist ratio P / (eta_g P_rider), P the motor's command
    over the row's segment (``command_w``; default the row's ``p_em_w``). The command, not the
    power at the row's instant: a segment that starts above the cut-off may be assisted once
    it slows below it."""
    m = p.motor
    n = len(table)
    if m.assist_mode not in ("", "auto"):
        return [m.assist_mode] * n
    pem = np.asarray(table["p_em_w"] if command_w is None else command_w, dtype=float)
    pr = np.asarray(table["p_rider_w"], dtype=float)
    if len(pem) == n - 1:  # per segment: the last row repeats the last segment's
        pem = np.append(pem, pem[-1])
    with np.errstate(divide="ignore", invalid="ignore"):
        # the ratio each row's assist needs: P_mot over what a ratio of 1 allows (eta_g P_rider)
        per_ratio = ratio_power_limit_w(np.maximum(pr, 0.0), 1.0, p)
        need = np.where(pem > ASSIST_THRESHOLD_W, pem / per_ratio, 0.0)
    need = np.where(np.isnan(need), math.inf, need)
    x = np.asarray(table["distance_m"], dtype=float)
    section = np.floor((x - x[0]) / section_m).astype(int)
    section[-1] = section[-2] if n > 1 else section[-1]  # the last row repeats its segment's
    out: list[str] = [OFF_MODE] * n
    for s in np.unique(section):
        rows = section == s
        mode = smallest_mode([float(np.max(need[rows]))], m)[0]
        for i in np.flatnonzero(rows):
            out[i] = mode
    return out


def add_assist_modes(plan: Plan, p: Params, section_m: float = MODE_SECTION_M,
                     command_w: Any = None) -> Plan:
    """``plan`` with an ``assist_mode`` column and a summary list of the sections' modes
    (``assist_modes``: start and end km, mode, its ratio), for a bike with modes."""
    if command_w is not None and has_speed_cutoff(p.motor):
        # the motor's command over each row's segment: what re-integrations hold (faded by
        # the cut-off as the speed changes), where p_em_w is the power at the row's instant
        cmd = np.asarray(command_w, dtype=float)
        plan.table["p_motor_command_w"] = np.append(cmd, cmd[-1]) if len(cmd) < len(
            plan.table) else cmd
    if not has_modes(p):
        return plan
    modes = row_modes(plan.table, p, section_m, command_w)
    plan.table["assist_mode"] = modes
    x = plan.table["distance_m"].to_numpy(float)
    sections = []
    start = 0
    for i in range(1, len(modes) + 1):
        if i == len(modes) or modes[i] != modes[start]:
            end = min(i, len(modes) - 1)
            sections.append({"start_km": x[start] / 1000.0, "end_km": x[end] / 1000.0,
                             "mode": modes[start], "ratio": mode_ratio(p.motor, modes[start])})
            start = i
    plan.summary["assist_modes"] = sections
    plan.summary["assist_mode_section_m"] = section_m
    return plan
