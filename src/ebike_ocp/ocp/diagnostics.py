"""What went wrong in a solve: violations by constraint group, and a one-line diagnosis."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from ebike_ocp.ocp.settings import OcpSettings
    from ebike_ocp.ocp.transcription import Transcription

from ebike_ocp.ocp.transcription import state_names


def constraint_violations(tr: Transcription, raw: dict[str, Any]) -> dict[str, float]:
    """Largest violation (scaled units) of each constraint group, and of the variable bounds."""
    g, lbg, ubg = raw["g"], raw["lbg"], raw["ubg"]
    viol = np.maximum(np.maximum(lbg - g, g - ubg), 0.0).reshape(tr.n_intervals, tr.n_g)
    out: dict[str, float] = {}
    coll_rows = tr.g_groups[0][1]
    coll = viol[:, coll_rows].reshape(tr.n_intervals, -1, tr.n_states)
    for k, name in enumerate(state_names(tr.params)):
        out[f"{name} dynamics (collocation)"] = float(coll[:, :, k].max(initial=0.0))
    for name, rows in tr.g_groups[1:]:
        out[name] = float(viol[:, rows].max(initial=0.0))
    w, lbx, ubx = raw["w"], raw["lbx"], raw["ubx"]
    out["variable bounds"] = float(np.maximum(np.maximum(lbx - w, w - ubx), 0.0).max(initial=0.0))
    return out


def describe_failure(summary: dict[str, Any], settings: OcpSettings) -> str:
    """One line: IPOPT's status, the most violated constraint group, and a likely cause."""
    by_group: dict[str, float] = summary.get("constraint_violation_by_group", {})
    worst = max(by_group, key=by_group.__getitem__) if by_group else "unknown"
    msg = (
        f"the solver did not converge (IPOPT: {summary.get('solver_status')}, "
        f"{summary.get('iterations')} iterations); largest violation: {worst} "
        f"({by_group.get(worst, float('nan')):.2g})"
    )
    if settings.soc_final_min is not None:
        msg += (
            f"; the final-SOC bound SOC >= {settings.soc_final_min:g} may be unreachable "
            f"(the plan ended at {summary.get('final_soc', float('nan')):.3f})"
        )
    return msg
