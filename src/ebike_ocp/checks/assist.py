"""Check a plan (any method's) against its e-bike's assist rules, row by row.

Each row is an instant: its speed and the motor's power at the wheel then (the plan table's
convention). The checks, each the worst excess in W over all rows (0 where it holds):

* assist above the cut-off: P_EM at rows faster than the cut-off by more than ``speed_tol``;
* motor above its peak: P_EM - P_mot_max;
* assist above the ratio: P_EM - r eta_g P_rider, r the row's mode ratio (the plan's
  ``assist_mode`` column) or the bike's (``model.ratio_bound``);
* assist without pedalling: P_EM at rows where the rider delivers at most ``pedal_tol_w``
  (pedelecs);
* regeneration on a drive that cannot: -P_EM - P_gen_max.

A rule that does not apply to the bike reports 0.
"""

from __future__ import annotations

import math

import numpy as np

from ebike_ocp.model import (
    cutoff_speed_mps,
    has_speed_cutoff,
    mode_ratio,
    ratio_bound,
    ratio_power_limit_w,
)
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan

CUTOFF_SPEED_TOL = 0.005  # rows 0.5 % above the cut-off must not be assisted
PEDAL_TOL_W = 1.0


def assist_report(plan: Plan, p: Params, *, speed_tol: float = CUTOFF_SPEED_TOL,
                  pedal_tol_w: float = PEDAL_TOL_W) -> dict[str, float]:
    """The worst excess of each assist rule over the plan's rows, W (see the module)."""
    t, m = plan.table, p.motor
    v = t["v_mps"].to_numpy(float)
    pem = t["p_em_w"].to_numpy(float)
    pr = t["p_rider_w"].to_numpy(float)

    def worst(excess: np.ndarray) -> float:
        return max(float(np.max(excess, initial=0.0)), 0.0)

    out = {
        "assist above the cut-off (W)": 0.0,
        "motor above its peak (W)": worst(pem - m.p_motoring_max_w),
        "assist above the ratio (W)": 0.0,
        "assist without pedalling (W)": 0.0,
        "regeneration on a drive that cannot (W)": worst(-pem - m.p_regen_max_w),
    }
    if has_speed_cutoff(m):
        fast = v > cutoff_speed_mps(m) * (1.0 + speed_tol)
        out["assist above the cut-off (W)"] = worst(np.where(fast, pem, 0.0))
    if "assist_mode" in t.columns:
        ratio = np.array([mode_ratio(m, str(name)) for name in t["assist_mode"]])
    else:
        ratio = np.full(len(t), ratio_bound(m))
    if np.all(np.isfinite(ratio)):
        out["assist above the ratio (W)"] = worst(pem - ratio_power_limit_w(pr, ratio, p))
    if m.pedal_required:
        out["assist without pedalling (W)"] = worst(np.where(pr <= pedal_tol_w, pem, 0.0))
    return out


def max_violation_w(report: dict[str, float]) -> float:
    """The largest entry of :func:`assist_report`, W."""
    return max(report.values()) if report else 0.0


def assist_above_cutoff_rows(plan: Plan, p: Params, *, speed_tol: float = CUTOFF_SPEED_TOL,
                             ) -> int:
    """How many rows are faster than the cut-off (by more than ``speed_tol``), -."""
    if not math.isfinite(p.motor.assist_cutoff_kmh):
        return 0
    v = plan.table["v_mps"].to_numpy(float)
    return int(np.sum(v > cutoff_speed_mps(p.motor) * (1.0 + speed_tol)))
