"""Why a minimum-time problem has no solution, in a rider's words, and where it bites.

Called where the CLI raises the failure (exit 3); it reads the failed solve and, where that is
not enough, re-solves with a relaxed bound:

1. **The speed floor** (a certain cause, independent of the solver,
   :func:`ebike_ocp.checks.feasibility.speed_floor_shortfall`): on some stretch, holding
   ``limits.v_min_mps`` needs more energy than rider and motor at full power and the kinetic
   energy can give. Named with the km and the grade.
2. **The final-SOC bound**: the problem without it is solved; if that succeeds, the bound is
   the cause, and the highest final SOC that can be met is found by bisection between the
   unconstrained plan's final SOC and the requested one (a few re-solves).
3. Otherwise: where the solver's closest point runs out (battery empty, speed at its floor),
   with IPOPT's status and the most violated constraint group.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from ebike_ocp.checks.feasibility import speed_floor_shortfall
from ebike_ocp.ocp.diagnostics import describe_failure

if TYPE_CHECKING:
    from ebike_ocp.ocp.settings import OcpSettings
    from ebike_ocp.ocp.solve import OcpResult
    from ebike_ocp.params import Params
    from ebike_ocp.routes import Route

#: Re-solves of the bisection for the highest feasible final SOC.
SOC_BISECTION_STEPS = 5


def highest_final_soc(
    route: Route, params: Params, settings: OcpSettings, result: OcpResult
) -> tuple[float, float] | None:
    """(highest final SOC found feasible, lowest found infeasible), or None if the problem is
    infeasible without the final-SOC bound too."""
    from ebike_ocp.ocp.solve import solve_route

    free = solve_route(route, params, dataclasses.replace(settings, soc_final_min=None),
                       raise_on_failure=False)
    if not free.plan.converged:
        return None
    lo = float(free.plan.summary["final_soc"])
    hi = float(settings.soc_final_min) if settings.soc_final_min is not None else 1.0
    for _ in range(SOC_BISECTION_STEPS):
        if hi - lo < 1e-3:
            break
        mid = 0.5 * (lo + hi)
        trial = solve_route(route, params, dataclasses.replace(settings, soc_final_min=mid),
                            raise_on_failure=False)
        if trial.plan.converged:
            lo = max(mid, float(trial.plan.summary["final_soc"]))
        else:
            hi = mid
    return lo, hi


def explain_failure(
    result: OcpResult, route: Route, params: Params, settings: OcpSettings
) -> str:
    """One line for a rider: the physical cause, where (km) it bites, and what is feasible."""
    solver = describe_failure(result.plan.summary, settings)
    short = speed_floor_shortfall(route, params)
    if short is not None:
        return f"{short.describe(params)} [{solver}]"
    if settings.soc_final_min is not None:
        found = highest_final_soc(route, params, settings, result)
        if found is not None:
            lo, hi = found
            return (
                f"infeasible: the battery cannot end at SOC >= {settings.soc_final_min:g} on "
                f"this route (from initial.soc {params.initial.soc:g}); the highest final SOC "
                f"found feasible is {lo:.3f} (infeasible from {hi:.3f}): use --soc-final "
                f"{np.floor(lo * 1000 + 1e-6) / 1000:.3f} or less [{solver}]"
            )
    table = result.plan.table
    x_km = table["distance_m"].to_numpy(dtype=float) / 1000.0
    soc = table["soc"].to_numpy(dtype=float)
    v = table["v_mps"].to_numpy(dtype=float)
    where = []
    empty = np.flatnonzero(soc <= 1e-3)
    if empty.size:
        where.append(f"the battery is empty from km {x_km[empty[0]]:.2f}")
    floor = np.flatnonzero(v <= params.limits.v_min_mps * 1.001)
    if floor.size:
        where.append(f"the speed is at its floor ({params.limits.v_min_mps:g} m/s) at km "
                     f"{x_km[floor[0]]:.2f}")
    detail = "; in the solver's closest point " + " and ".join(where) if where else ""
    if result.plan.summary.get("status") != "infeasible":
        return f"{solver}{detail}"
    return (
        "infeasible: the rider's fatigue and the battery cannot carry the bicycle over the "
        f"route within the limits{detail} [{solver}]"
    )
