"""The DP-vs-NLP validation study: both methods on one route, grid convergence of the DP,
mesh refinement of the NLP, and both plans re-checked by the independent fine integration.
Returns a :class:`~ebike_ocp.plan.results.Validation`; ``report.validation`` renders it.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from itertools import pairwise
from typing import Any

from ebike_ocp.checks.reintegration import along_road_check, constraint_report
from ebike_ocp.dp import DPSettings, solve_route_dp
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.results import Validation
from ebike_ocp.routes import Route

#: The DP grids of the convergence table: (label, dv m/s, dSOF, dSOC).
DP_GRIDS: tuple[tuple[str, float, float, float], ...] = (
    ("coarse", 0.88, 0.084, 0.048),
    ("paper", 0.44, 0.042, 0.024),
    ("fine", 0.33, 0.028, 0.012),
)
#: The NLP meshes of the refinement table, m.
NLP_DX: tuple[float, ...] = (250.0, 125.0, 50.0)
PAPER_DX = 125.0
#: The DP's stage length, m: its default (50 m), finer than the NLP's mesh, since the DP
#: cannot refine where the road asks for it (docs/model.md).
DP_DX = DPSettings().dx_m

Log = Callable[[str], None]


def _nlp_row(plan: Plan, wall: float, *, in_table: bool) -> dict[str, Any]:
    """A row of the NLP's table: its mesh, status, travel time, iterations and wall time."""
    s = plan.summary
    return {
        "dx_m": s["dx_m"],
        "n_intervals": s["n_intervals"],
        "status": s["status"],
        "travel_time_s": plan.travel_time_s,
        "iterations": s["iterations"],
        "time_s": wall,
        "in_table": in_table,
    }


def _dp_row(label: str, plan: Plan, nlp_ref: Plan) -> dict[str, Any]:
    """A row of the DP's table: its grid, travel time and gap to the NLP's, time, memory."""
    s = plan.summary
    g = s["grid"]
    return {
        "grid": label,
        "dv_mps": g["dv_mps"],
        "dsof": g["dsof"],
        "dsoc": g["dsoc"],
        "states": f"{g['n_v']} x {g['n_sof']} x {g['n_soc']}",
        "travel_time_s": plan.travel_time_s,
        "gap": (plan.travel_time_s - nlp_ref.travel_time_s) / nlp_ref.travel_time_s,
        "value_s": s["dp_value_s"],
        "solve_time_s": s["solve_time_s"],
        "memory_mb": s["dp_traced_peak_mb"],
        "value_function_mb": s["value_function_mb"],
    }


def run_validation(
    route: Route,
    params: Params,
    *,
    dp_grids: Sequence[tuple[str, float, float, float]] = DP_GRIDS,
    nlp_dx: Sequence[float] = NLP_DX,
    dx_m: float = PAPER_DX,
    dp_dx_m: float = DP_DX,
    log: Log | None = None,
    dp_progress: Callable[[str], Any] | None = None,
    command: str = "",
) -> Validation:
    """Solve the NLP on each mesh of ``nlp_dx`` and the DP on each grid of ``dp_grids`` (on
    stages of ``dp_dx_m``), and check the paper-resolution plans of both (the NLP's at
    ``dx_m``)."""
    say = log or (lambda _msg: None)
    nlp_rows: list[dict[str, Any]] = []
    nlp_ref: Plan | None = None
    for dx in sorted(set(nlp_dx) | {dx_m}, reverse=True):
        say(f"NLP, dx {dx:g} m")
        t0 = time.perf_counter()
        nlp_res = solve_route(route, params, OcpSettings(dx_m=dx))
        plan = nlp_res.plan
        wall = time.perf_counter() - t0
        nlp_rows.append(_nlp_row(plan, wall, in_table=dx in nlp_dx))
        if dx == dx_m:
            nlp_ref = plan
    assert nlp_ref is not None
    nlp_rows = [r for r in nlp_rows if r.pop("in_table")]

    dp_rows: list[dict[str, Any]] = []
    dp_ref: Plan | None = None
    for label, dv, dsof, dsoc in dp_grids:
        say(f"DP, {label} grid (dv {dv:g}, dSOF {dsof:g}, dSOC {dsoc:g})")
        settings = DPSettings(dx_m=dp_dx_m, dv_mps=dv, dsof=dsof, dsoc=dsoc)
        progress = dp_progress(label) if dp_progress else None
        res = solve_route_dp(route, params, settings, progress=progress)
        dp_rows.append(_dp_row(label, res.plan, nlp_ref))
        if label == "paper" or dp_ref is None:
            dp_ref = res.plan
        del res
    assert dp_ref is not None

    say("independent re-integration of both plans on the route at 10 m")
    # Both plans ridden the same way: their controls on the route at 10 m, with the cap as
    # each plan holds it (the DP's rider brakes at v_max inside a segment).
    checks_full = {"NLP": along_road_check(nlp_ref, params, route),
                   "DP": along_road_check(dp_ref, params, route)}
    nlp_integrated = checks_full["NLP"].travel_time_s
    for r in dp_rows:
        r["gap_integrated"] = (r["travel_time_s"] - nlp_integrated) / nlp_integrated
    checks = {k: c.as_dict() for k, c in checks_full.items()}
    constraints = {
        "NLP": constraint_report(nlp_ref, params),
        "DP": constraint_report(dp_ref, params),
    }
    val = Validation(
        route=route.name,
        distance_m=float(route.distance_m[-1]),
        climbing_m=float(route.climbing_m),
        nlp=nlp_ref,
        dp=dp_ref,
        dp_rows=dp_rows,
        nlp_rows=nlp_rows,
        checks=checks,
        constraints=constraints,
        command=command,
    )
    val.notes = _notes(val)
    return val


def _notes(v: Validation) -> list[str]:
    notes = []
    gaps = [r["gap_integrated"] for r in v.dp_rows]
    if len(gaps) >= 2 and not all(b <= a + 1e-4 for a, b in pairwise(gaps)):
        notes.append("The DP's travel time does not fall monotonically as its grid is refined.")
    c = v.checks["NLP"]
    if c["travel_time_rel_error"] > 1e-3:
        notes.append(
            f"The NLP's own travel time ({c['plan_travel_time_s']:.1f} s) differs from its plan "
            f"re-integrated on the same road ({c['integrated_travel_time_s']:.1f} s) by "
            f"{100 * c['travel_time_rel_error']:.2f} %: the collocation's time estimate is off "
            "by more than the DP's grid error, so the DP is also compared with the "
            "re-integrated NLP time (last gap column)."
        )
    notes.insert(0, optimality_verdict(v))
    return notes


def grid_error(dp_rows: Sequence[dict[str, Any]]) -> float:
    """The DP's grid error, relative: the change of its travel time between its two finest
    grids (NaN with a single grid)."""
    if len(dp_rows) < 2:
        return float("nan")
    a, b = dp_rows[-2]["travel_time_s"], dp_rows[-1]["travel_time_s"]
    return abs(a - b) / b


#: The DP plan's independent re-integration must reproduce its travel time to this, relative
#: (or to its grid error, if larger), for the verdict to compare it with the NLP's.
REINTEGRATION_TOL = 1e-3


def optimality_verdict(v: Validation) -> str:
    """What the DP cross-check says of the NLP's plan, in words: IPOPT finds local optima;
    a DP (global on its grid) that beats it by more than its grid error proves a better plan
    exists."""
    finest = v.dp_rows[-1]
    gap = finest["gap_integrated"]
    err = grid_error(v.dp_rows)
    err_txt = "unknown (one grid)" if err != err else f"{100 * err:.2f} %"
    dp = v.checks.get("DP")
    if dp is not None and not (float(dp["travel_time_rel_error"])
                               <= max(err if err == err else 0.0, REINTEGRATION_TOL)):
        # a DP plan that its independent ride does not reproduce compares nothing
        return (
            f"No verdict: the DP's plan ridden again independently (RK4, 2 m steps) takes "
            f"{dp['integrated_travel_time_s']:.1f} s against its own "
            f"{dp['plan_travel_time_s']:.1f} s "
            f"({100 * float(dp['travel_time_rel_error']):.2f} %, more than its grid error "
            f"{err_txt}): its time is not a ride of the model, and says nothing of the NLP's."
        )
    if err == err and gap < -err:
        return (
            f"The DP beats the NLP by {100 * -gap:.2f} %, more than its grid error ({err_txt}), "
            "both ridden on the route at 10 m: IPOPT's plan is a local optimum and NOT the "
            "best plan on this route."
        )
    return (
        f"The DP does not beat the NLP beyond its grid error (DP {100 * gap:+.2f} % against "
        f"the NLP, grid error {err_txt}, both ridden on the route at 10 m): the NLP's plan is "
        "locally optimal (IPOPT), and the DP found no better one on its grid."
    )
