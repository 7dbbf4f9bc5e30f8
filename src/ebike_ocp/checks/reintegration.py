"""Independent checks of a plan: fine-step re-integration and constraint audit.

The re-integration drives the shared model with the plan's segment controls, held constant on
each segment, with classical RK4 at a step much finer than the mesh: a different integrator
from the collocation that made the plan, so a plan that exploits its discretisation shows up.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ebike_ocp.mesh import Road
from ebike_ocp.mesh.road import RoadSteps
from ebike_ocp.model import (
    motor_model,
    pedal_force_n,
    rider_model,
)
from ebike_ocp.model.drivetrain import CADENCE_MODELS
from ebike_ocp.model.integrate import interval_steps_m, rk4_distance_step
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.routes import Route


@dataclass(frozen=True)
class IntegrationCheck:
    """Re-integrated travel time and final states against the plan's."""

    travel_time_s: float
    plan_travel_time_s: float
    max_abs_soc_error: float
    max_abs_sof_error: float
    max_abs_v_error_mps: float
    substeps: int
    # Extremes along the whole ride (every RK4 step, not only the rows): what Eq. 8 bounds.
    max_v_mps: float = float("nan")
    min_v_mps: float = float("nan")
    max_sof: float = float("nan")
    min_sof: float = float("nan")
    max_soc: float = float("nan")
    min_soc: float = float("nan")
    max_force_excess_n: float = float("nan")  # max over the ride of F_rider - F_max

    @property
    def travel_time_rel_error(self) -> float:
        return abs(self.travel_time_s - self.plan_travel_time_s) / self.plan_travel_time_s

    def as_dict(self) -> dict[str, float]:
        """JSON-ready: every field under its summary name, and the relative travel-time
        error."""
        out = {_SUMMARY_NAMES.get(f.name, f.name): getattr(self, f.name) for f in fields(self)}
        out["travel_time_rel_error"] = self.travel_time_rel_error
        return out


#: The summary's names of the fields that it names otherwise (the rest keep their own).
_SUMMARY_NAMES = {"travel_time_s": "integrated_travel_time_s",
                  "substeps": "substeps_per_segment"}


def _steps(plan: Plan, params: Params, road: Road, step_m: float) -> RoadSteps:
    """The re-integration's steps: each segment cut at the road's cell edges (no step
    straddles a grade), in steps of at most ``step_m`` and, at walking pace on a ramp, of
    at most what RK4 rides stably (:func:`~ebike_ocp.model.integrate.interval_steps_m`)."""
    t = plan.table
    wheel_w = (t["p_rider_w"] + t["p_em_w"]).to_numpy(float)[:-1]
    return road.steps(t["distance_m"].to_numpy(float),
                      interval_steps_m(t["v_mps"].to_numpy(float), wheel_w, step_m, params))


def integrate_plan(
    plan: Plan,
    params: Params,
    *,
    road: Road | None = None,
    step_m: float = 2.0,
    cadence_model: str | None = None,
    limiter: bool = False,
    restart: bool = False,
) -> IntegrationCheck:
    """Integrate the model in distance (RK4, about ``step_m`` per step) under the plan's
    controls, open loop from the plan's initial state, and compare node by node.
    State: (t, v, SOF, SOC). The extremes of every bound of Eq. 8 over every step are kept
    (:func:`along_road_report` judges them).

    ``limiter``: the rider also brakes wherever the speed would pass v_max (the DP's plans
    hold their cap that way inside a segment, as the simulator's rider does); the speed
    then never exceeds v_max and the check compares times and states.

    ``road``: the road the plan was computed for (e.g. ``OcpResult.mesh.road()``, the NLP's
    per-collocation-cell grades); default the plan's segment grades. Each segment is cut at
    the road's cell edges and each piece ridden in equal steps of at most ``step_m``
    (:meth:`Road.steps`). Riding a plan on the real road, with feedback, is the simulator's
    job.

    ``restart``: every segment is ridden from the plan's state at its start (speed, SOF,
    SOC; the time runs on), not from where the previous segment's ride ended: what each
    interval of the plan describes, without carrying one interval's small defect into the
    next. Where the held controls make the ride unstable (constant-power regeneration at low
    speed: docs/model.md), open loop those defects grow without bound; restarted they cannot.
    """
    model = cadence_model or plan.summary.get("drivetrain_model", "smooth")
    cadence_of = CADENCE_MODELS[model]
    t = plan.table
    x = t["distance_m"].to_numpy(float)
    pr, pem, fb = (t[c].to_numpy(float) for c in ("p_rider_w", "p_em_w", "brake_n"))
    if road is None:  # the plan's own segments as the road
        road = Road(x, t["grade"].to_numpy(float)[:-1], _headwinds(plan, params)[:-1])
    steps = _steps(plan, params, road, step_m)
    n_steps, seg, k_in = steps.count, steps.owner, steps.index_in_interval

    rider = rider_model(params)
    v_cap = params.limits.v_max_mps
    y = np.array([0.0, t["v_mps"].iloc[0], t["sof"].iloc[0], t["soc"].iloc[0]])
    path = np.empty((len(seg) + 1, 4))  # the state after every step
    path[0] = y
    start = np.stack([t[c].to_numpy(float) for c in ("v_mps", "sof", "soc")], axis=1)
    for j in range(len(seg)):
        i = seg[j]
        if restart and k_in[j] == 0:
            y = np.concatenate([y[:1], start[i]])
        y = rk4_distance_step(y, steps.h_m[j], pr[i], pem[i], fb[i], steps.grade[j],
                              steps.headwind_mps[j], cadence_of, params, rider)
        if limiter and y[1] > v_cap:
            y[1] = v_cap
        path[j + 1] = y
    states = path[np.concatenate([[0], np.cumsum(n_steps)])]
    substeps = int(np.max(n_steps))
    # The rider's force limit at every step's end, under the control of the step's segment.
    seg_end = np.concatenate([[0], seg])
    cad = cadence_of(np.maximum(path[:, 1], 1e-3), params)
    force_excess = (pedal_force_n(pr[seg_end], cad, params)
                    - rider.max_pedal_force_n(path[:, 2], cad))
    return IntegrationCheck(
        travel_time_s=float(states[-1, 0]),
        plan_travel_time_s=plan.travel_time_s,
        max_abs_soc_error=float(np.max(np.abs(states[:, 3] - t["soc"].to_numpy(float)))),
        max_abs_sof_error=float(np.max(np.abs(states[:, 2] - t["sof"].to_numpy(float)))),
        max_abs_v_error_mps=float(np.max(np.abs(states[:, 1] - t["v_mps"].to_numpy(float)))),
        substeps=substeps,
        max_v_mps=float(np.max(path[:, 1])),
        min_v_mps=float(np.min(path[:, 1])),
        max_sof=float(np.max(path[:, 2])),
        min_sof=float(np.min(path[:, 2])),
        max_soc=float(np.max(path[:, 3])),
        min_soc=float(np.min(path[:, 3])),
        max_force_excess_n=float(np.max(force_excess)),
    )


def _headwinds(plan: Plan, params: Params) -> np.ndarray:
    if "headwind_mps" in plan.table.columns:
        return plan.table["headwind_mps"].to_numpy(float)
    if params.environment.wind_speed_mps != 0.0:
        raise ValueError("the plan has no headwind_mps column but the parameters have wind")
    return np.zeros(len(plan.table))


def constraint_report(plan: Plan, params: Params, *, tol: float = 1e-4) -> dict[str, float]:
    """Worst violation of each constraint of Eq. 8 over all nodes (0 where it holds).

    Forces in N, powers in W, speeds in m/s, SOF and SOC dimensionless; ``tol`` is the
    relative slack allowed before a violation counts.
    """
    t = plan.table
    lim, rider, motor = params.limits, params.rider, motor_model(params)
    fatigue = rider_model(params)
    v, sof, soc = t["v_mps"], t["sof"], t["soc"]
    pr, pem, fb = t["p_rider_w"], t["p_em_w"], t["brake_n"]
    f_max = fatigue.max_pedal_force_n(sof.to_numpy(float), t["cadence_radps"].to_numpy(float),
                                      t["time_s"].to_numpy(float))

    def worst(excess: Any, scale: float) -> float:
        e = np.max(np.asarray(excess, dtype=float))
        return float(e) if e > tol * scale else 0.0

    return {
        "speed <= v_max (m/s)": worst(v - lim.v_max_mps, lim.v_max_mps),
        "speed >= 0 (m/s)": worst(-v, lim.v_max_mps),
        "0 <= SOF <= 1": max(worst(sof - 1.0, 1.0), worst(-sof, 1.0)),
        "0 <= SOC <= 1": max(worst(soc - 1.0, 1.0), worst(-soc, 1.0)),
        "0 <= P_rider <= P_rider_max (W)": max(
            worst(pr - rider.p_max_w, rider.p_max_w), worst(-pr, rider.p_max_w)
        ),
        "F_rider <= F_max (N)": worst(t["f_rider_n"] - f_max, fatigue.force_scale_n),
        "P_gen_max <= P_EM <= P_mot_max (W)": max(
            worst(pem - motor.motoring_limit_w(v.to_numpy(float), pr.to_numpy(float)),
                  motor.p_motoring_max_w),
            worst(-motor.regen_limit_w(v.to_numpy(float)) - pem, motor.p_regen_max_w),
        ),
        "F_b >= 0 (N)": worst(-fb, 100.0),
    }


#: Relative slack of the along-the-road audit: a plan whose controls, ridden on the
#: full-resolution road, stay within 0.5 % of each bound passes.
ALONG_ROAD_TOL = 5e-3


def along_road_check(
    plan: Plan, params: Params, route: Route, *, road_step_m: float = 10.0,
    step_m: float = 2.0, limiter: bool | None = None, restart: bool = False,
) -> IntegrationCheck:
    """The plan's interval controls, held constant, ridden open loop on ``route`` itself at
    ``road_step_m`` resolution (RK4 at about ``step_m``): the ride the plan describes on the
    real road, not on the road its optimiser saw. Every plan is audited this way.
    ``limiter``: the rider brakes at v_max inside a segment (None: as the plan says it does,
    the DP's forward pass). ``restart``: each interval from the plan's state at its start
    (:func:`integrate_plan`)."""
    if limiter is None:
        limiter = plan.summary.get("in_segment_cap") == "limiter"
    return integrate_plan(plan, params, road=Road.from_route(route, params, road_step_m),
                          step_m=step_m, limiter=limiter, restart=restart)


def along_road_report(
    check: IntegrationCheck, params: Params, *, tol: float = ALONG_ROAD_TOL
) -> dict[str, float]:
    """Worst violation of each bound of Eq. 8 along the whole re-integrated ride (0 where it
    holds within ``tol`` relative). Speeds in m/s, forces in N, SOF and SOC dimensionless."""
    lim = params.limits
    scale = rider_model(params).force_scale_n

    def excess(e: float, ref: float) -> float:
        return float(e) if e > tol * ref else 0.0

    return {
        "speed <= v_max (m/s)": excess(check.max_v_mps - lim.v_max_mps, lim.v_max_mps),
        "speed >= v_min (m/s)": excess(lim.v_min_mps - check.min_v_mps, lim.v_max_mps),
        "0 <= SOF <= 1": max(excess(check.max_sof - 1.0, 1.0), excess(-check.min_sof, 1.0)),
        "0 <= SOC <= 1": max(excess(check.max_soc - 1.0, 1.0), excess(-check.min_soc, 1.0)),
        "F_rider <= F_max (N)": excess(check.max_force_excess_n, scale),
    }
