"""The shrinking-horizon MPC as a strategy of the shared simulator.

The controller plans with the *nominal* parameters on its own mesh (``MpcConfig.dx_m``, by
default the reference plan's 125 m; 250 m halves the cost of a re-plan but its piecewise-constant
controls ride about 1 % slower on the century), with NLPs built once before the ride
(:class:`~ebike_ocp.ocp.receding.ShrinkingHorizonPlanner` and its ladder of tail NLPs, so
re-plans get cheaper as the ride proceeds). Between re-plans
it rides the plan in force with :class:`~ebike_ocp.sim.PlanFollower` (feed-forward powers plus
speed tracking), capping the rider's force a margin below the limit its SOF *estimate* implies
(:class:`~ebike_ocp.mpc.estimator.SofEstimator`: it never reads the plant's SOF).

Re-plans happen when the bicycle crosses a mesh node and either ``replan_every_m`` metres have
passed since the last one or the measured state (speed, SOC, estimated SOF) has drifted from the
plan by more than a threshold. Each re-plan fixes the ridden intervals, sets the state at that
node to the measurement (speed, SOC, the SOF estimate and, where the NLP carries it, the
motor's winding temperature as the drive reports it), starts its clock at the measured time
(a critical-power rider's long-ride decline is taken at the ride's elapsed time, not at the
one the old plans expected there) and warm-starts IPOPT (primal and dual) from the last good
solution; a re-plan that fails or exceeds its budget (``max_iter`` IPOPT iterations) is
logged and the last good plan stays in force. The budget is counted in iterations, not
seconds, so that a scenario and seed give the same ride on any machine under any load; the
wall time of each re-plan is recorded (and benchmarked by ``benchmarks/mpc_century.py``) but
decides nothing.
"""

from __future__ import annotations

import bisect
import dataclasses
import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ebike_ocp.errors import InfeasibleError, InputError
from ebike_ocp.model import (
    crank_power_w,
    pedal_force_n,
    power_limit_force_n,
    rider_force_limit_n,
)
from ebike_ocp.mpc.estimator import DEFAULT_FACTOR_LEVELS, SofEstimator
from ebike_ocp.mpc.wind import HeadwindEstimator
from ebike_ocp.ocp import OcpSettings
from ebike_ocp.ocp.receding import ShrinkingHorizonPlanner
from ebike_ocp.ocp.settings import check_mesh_step
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.stats import ReplanRecord
from ebike_ocp.routes import Route
from ebike_ocp.sim import Command, Observation, PlanFollower, StrategyContext
from ebike_ocp.sim.strategies import FollowerConfig

log = logging.getLogger("ebike_ocp.mpc")
WIND_MIN_SAMPLES = 120  # a minute of riding before the wind estimate is planned with
WIND_STEP_MPS = 0.5  # the wind is planned with in steps of this

# Re-plans are superseded a kilometre later: a looser tolerance than the reference solve's.
# From a warm start near the solution a fixed small barrier parameter (monotone) takes fewer
# iterations than the adaptive rule of the reference solve: on the century under `power-bias`
# the median re-plan needs 4 iterations instead of 6 and the 95th percentile 13 instead of 23.
REPLAN_IPOPT_OPTIONS: dict[str, Any] = {
    "mu_strategy": "monotone",
    "mu_init": 1e-5,
    "tol": 1e-5,
    "acceptable_tol": 1e-3,
    "acceptable_constr_viol_tol": 1e-5,
    "acceptable_iter": 1,
}


@dataclass(frozen=True)
class MpcConfig:
    """Settings of the MPC.

    dx_m: the MPC's own mesh; replan_every_m: re-plan spacing; drift_*: state drift from the
    plan that triggers an early re-plan; max_iter: budget of one re-plan in IPOPT iterations
    (beyond it the last good plan stays); max_wall_time_s: an optional wall-clock cap on top
    (None, the default: none; a cap makes the ride depend on the machine's load);
    rider_margin: the rider is asked at most this fraction of the estimated F_max
    (``rider_margin_clipped`` within the estimator's memory of
    a delivery clipped at the rider's true limit: the model then runs behind the rider);
    soc_final_min: SOC bound at the finish; soc_reserve: SOC
    floor along every plan (None: 0); shrink_ratio: ladder of tail NLPs (see
    :class:`~ebike_ocp.ocp.receding.ShrinkingHorizonPlanner`; None: full-length re-plans);
    identify_rider: run the bank of candidate riders (see
    :class:`~ebike_ocp.mpc.estimator.SofEstimator`) and plan for the most probable one (False:
    the paper's estimator, the nominal rider only); estimate_wind: estimate the headwind the
    route's wind model does not explain from the power balance
    (:class:`~ebike_ocp.mpc.wind.HeadwindEstimator`) and plan with it (re-plan early when it
    has moved by ``drift_wind_mps``; off by default: under a tailwind the wind-aware re-plans
    need about 18 iterations instead of 3, see docs/mpc.md); rider_switch_nats: the
    planned-for rider changes when another candidate is this much more probable (log
    posterior);
    min_drift_spacing_m: least distance between drift re-plans (and after a failed re-plan,
    drift re-plans wait for the next scheduled one);
    sof_plan_max: the SOF estimate handed to the planner is clipped to this;
    compensate_execution: divide the rider's request by his measured execution ratio;
    regen_lag_mps: no regeneration while the speed lags the plan's by more than this;
    follower: tracking of the plan in force;
    replan: False rides the first plan to the finish (the open-loop baseline of a rider with
    a head unit: the plan's power targets, with this controller's force cap and battery
    guards, and no re-plan).
    """

    dx_m: float = 125.0
    replan_every_m: float = 1000.0
    drift_v_mps: float = 2.0
    drift_soc: float = 0.03
    drift_sof: float = 0.10
    max_wall_time_s: float | None = None
    max_iter: int = 80
    rider_margin: float = 0.998
    rider_margin_clipped: float = 0.97
    identify_rider: bool = True
    estimate_wind: bool = False
    drift_wind_mps: float = 0.75
    rider_switch_nats: float = 2.0
    min_drift_spacing_m: float = 500.0
    soc_final_min: float | None = None
    soc_reserve: float | None = 0.02
    shrink_ratio: float | None = 0.8
    regen_lag_mps: float = 1.0
    sof_plan_max: float = 0.97
    compensate_execution: bool = True
    exec_std_min: float | None = 0.0001
    ipopt: dict[str, Any] = field(default_factory=lambda: dict(REPLAN_IPOPT_OPTIONS))
    follower: FollowerConfig = field(default_factory=FollowerConfig)
    replan: bool = True

    def __post_init__(self) -> None:
        check_mesh_step("mpc.dx_m", self.dx_m)
        if not (math.isfinite(self.replan_every_m) and self.replan_every_m > 0):
            raise InputError.bad_value("mpc.replan_every_m", self.replan_every_m,
                                       "must be positive", shown=f"{self.replan_every_m:g}")
        if not 0.0 < self.rider_margin <= 1.0:
            raise InputError(f"rider_margin must lie in (0, 1], got {self.rider_margin:g}")
        if self.max_wall_time_s is not None and not (
            math.isfinite(self.max_wall_time_s) and self.max_wall_time_s > 0
        ):
            raise InputError(f"max_wall_time_s must be positive, got {self.max_wall_time_s:g}")
        if not (isinstance(self.max_iter, int) and self.max_iter >= 1):
            raise InputError.bad_value("mpc.max_iter", self.max_iter,
                                       "(IPOPT iterations per re-plan) must be a positive "
                                       "whole number")


class MpcStrategy:
    """Shrinking-horizon MPC (see the module docstring). ``params``: the nominal parameters."""

    sees_route = True
    hides_true_sof = True  # PlantRider passes NaN for the plant's SOF and F_max

    def __init__(self, route: Route, params: Params, config: MpcConfig | None = None,
                 *, name: str = "mpc") -> None:
        self.name = name
        self.route = route
        self.nominal = params
        self.config = config or MpcConfig()
        cfg = self.config
        t0 = time.perf_counter()
        self.planner = ShrinkingHorizonPlanner(
            route, params, OcpSettings(dx_m=cfg.dx_m, soc_final_min=cfg.soc_final_min),
            max_wall_time_s=cfg.max_wall_time_s, max_iter=cfg.max_iter,
            replan_options=cfg.ipopt, shrink_ratio=cfg.shrink_ratio, soc_min=cfg.soc_reserve,
        )
        first = self.planner.initial_plan()
        if not first.plan.converged:
            raise InfeasibleError(
                f"the MPC's first plan did not converge ({first.plan.summary['solver_status']})"
            )
        self.first_plan: Plan = first.plan
        self.setup_time_s = time.perf_counter() - t0
        self.nodes = self.planner.nodes_m
        self.n_intervals = len(self.nodes) - 1

    # --- Strategy protocol
    def reset(self, ctx: StrategyContext) -> None:
        cfg = self.config
        self._ctx = dataclasses.replace(ctx, params=self.nominal)  # never the plant's
        self.cad_floor = float(ctx.cadence.cadence(self.nominal.limits.v_min_mps))
        self.estimator = SofEstimator(
            self.nominal.rider, sof0=self.nominal.initial.sof,
            exec_std_min=cfg.exec_std_min,
            factor_levels=DEFAULT_FACTOR_LEVELS if cfg.identify_rider else None,
            params=self.nominal,
        )
        self.wind = HeadwindEstimator(self.nominal) if cfg.estimate_wind else None
        self._plan_wind = 0.0  # the headwind offset the plan in force was made for
        # the candidate rider the plan in force was made for (the nominal one to begin with)
        self._plan_index = self.estimator.best_index
        self.records: list[ReplanRecord] = []
        self.messages: list[str] = []
        self.plans: list[tuple[float, Plan]] = [(0.0, self.first_plan)]
        self._set_plan(self.first_plan)
        self._node = 0
        self._x_last_replan = 0.0
        self.trace_x: list[float] = []
        self.trace_sof: list[float] = []
        self.trace_cap: list[float] = []

    def measure(self, f_delivered_n: float, f_requested_n: float, cadence_radps: float) -> None:
        """Power meter reading (delivered pedal force) of the step just commanded."""
        self.estimator.measure(f_delivered_n, f_requested_n, cadence_radps,
                               power_limit_force_n(cadence_radps, self.nominal))
        if self.wind is not None:
            self.wind.delivered(f_delivered_n)

    def control(self, obs: Observation) -> Command:
        sof = self.estimator.advance(obs.t_s)
        if self.wind is not None:
            self.wind.observe(obs.t_s, obs.v_mps)
        self.trace_x.append(obs.x_m)
        self.trace_sof.append(sof)
        k = min(int(obs.x_m / self.planner.mesh.dx_m + 1e-9), self.n_intervals)
        if k > self._node:
            self._node = k
            if k < self.n_intervals - 1:
                reason = self._replan_reason(obs)
                if reason:
                    self._replan(k, obs, reason)
        cmd = self.follower.control(obs)
        p_em = cmd.p_em_w
        if p_em < 0.0 and obs.v_mps < self.planned_state(obs.x_m)[0] - self.config.regen_lag_mps:
            # a bicycle well behind the plan's speed (the plan expected a descent here that the
            # road does not yet give) must not be braked further by regeneration
            p_em = 0.0
        reserve = self.config.soc_reserve
        if reserve and p_em > 0.0 and obs.soc < reserve:
            # below the plans' reserve (the plant used more than planned since the last
            # re-plan): taper the assist so the battery never empties (zero at reserve / 4)
            p_em *= min(max((obs.soc - 0.25 * reserve) / (0.75 * reserve), 0.0), 1.0)
        omega = obs.cadence_radps
        # below the estimated F_max, and never above the rider's power limit
        f_cap = rider_force_limit_n(self._margin(obs.t_s) * self.estimator.f_max_n(omega),
                                    omega, self.nominal)
        p_r = cmd.p_rider_w or 0.0
        f_req = (float(pedal_force_n(p_r, max(omega, self.cad_floor), self.nominal))
                 if p_r > 0.0 else 0.0)
        f_req /= self._execution()
        f_cmd = min(f_req, max(f_cap, 0.0))
        self.trace_cap.append(float(crank_power_w(f_cmd, omega, self.nominal)))
        if self.wind is not None:
            k_int = min(int(obs.x_m / self.planner.mesh.dx_m), self.n_intervals - 1)
            self.wind.hold(obs.t_s, obs.v_mps, obs.grade,
                           float(self.planner.mesh.headwind_mps[k_int]), obs.gear_ratio, p_em,
                           cmd.brake_n, obs.soc)
        return Command(f_rider_n=f_cmd, p_em_w=p_em, brake_n=cmd.brake_n,
                       rest=f_cmd <= 0.0, mode="mpc")

    # --- internals
    def _planning_candidate(self) -> int:
        """The candidate rider to plan for: the most probable one, but the plan's rider is
        kept until another is clearly (``rider_switch_nats``) more probable, so that a
        posterior wavering between grid neighbours does not re-plan for a new rider each time."""
        est = self.estimator
        best, cur = est.best_index, self._plan_index
        if best == cur:
            return cur
        lp = est.log_posterior()
        return best if lp[best] - lp[cur] > self.config.rider_switch_nats else cur

    def _wind_for_plan(self) -> float:
        """The headwind offset to plan with, m/s: the estimate in steps of ``WIND_STEP_MPS``,
        changed only when the estimate has left the plan's value by ``drift_wind_mps`` (gusts
        would otherwise move the NLP's inputs at every re-plan and spoil its warm starts);
        0 until the estimator has some samples."""
        if self.wind is None or self.wind.samples < WIND_MIN_SAMPLES:
            return 0.0
        est = self.wind.estimate_mps
        if abs(est - self._plan_wind) <= self.config.drift_wind_mps:
            return self._plan_wind
        return WIND_STEP_MPS * round(est / WIND_STEP_MPS)

    def _margin(self, t_s: float) -> float:
        """The fraction of the estimated F_max the rider is asked for at most."""
        cfg = self.config
        if self.estimator.recently_clipped(t_s):
            return min(cfg.rider_margin_clipped, cfg.rider_margin)
        return cfg.rider_margin

    def _execution(self) -> float:
        """What the rider delivers of a request, as the power meter has shown it (1 until it
        has seen enough, or without ``compensate_execution``): requests are divided by it."""
        if self.config.compensate_execution and self.estimator.exec_samples >= 20:
            return min(max(self.estimator.exec_mean, 0.5), 1.5)
        return 1.0

    def _set_plan(self, plan: Plan) -> None:
        self.plan = plan
        self.follower = PlanFollower(plan, self.config.follower, name=self.name)
        self.follower.reset(self._ctx)
        t = plan.table
        self._px = t["distance_m"].to_numpy(float)
        self._pv = t["v_mps"].to_numpy(float)
        self._psof = t["sof"].to_numpy(float)
        self._psoc = t["soc"].to_numpy(float)
        self._pt = t["time_s"].to_numpy(float)

    def planned_state(self, x_m: float) -> tuple[float, float, float]:
        """The plan in force at ``x_m``: speed, SOF, SOC."""
        return (float(np.interp(x_m, self._px, self._pv)),
                float(np.interp(x_m, self._px, self._psof)),
                float(np.interp(x_m, self._px, self._psoc)))

    def _replan_reason(self, obs: Observation) -> str:
        cfg = self.config
        if not cfg.replan:
            return ""
        if obs.x_m - self._x_last_replan >= cfg.replan_every_m - 0.5 * self.planner.mesh.dx_m:
            return "schedule"
        if obs.x_m - self._x_last_replan < cfg.min_drift_spacing_m or (
            self.records and self.records[-1].fallback
        ):
            return ""
        if self._planning_candidate() != self._plan_index:
            return "rider estimate"
        if self._wind_for_plan() != self._plan_wind:
            return "wind estimate"
        v_p, sof_p, soc_p = self.planned_state(obs.x_m)
        if abs(obs.soc - soc_p) > cfg.drift_soc:
            return "drift: SOC"
        # the plan's SOF is on the scale of the rider it was made for
        sof_planned_rider = float(self.estimator.sofs[self._plan_index])
        if abs(min(sof_planned_rider, cfg.sof_plan_max) - sof_p) > cfg.drift_sof:
            return "drift: SOF"
        if abs(obs.v_mps - v_p) > cfg.drift_v_mps:
            return "drift: speed"
        return ""

    def _replan(self, node: int, obs: Observation, reason: str) -> None:
        self._x_last_replan = obs.x_m
        t0 = time.perf_counter()
        try:
            # the planner's SOF lies in [0, 1]; an estimate at (or past) 1 is planned a little
            # below it, off the bound (the force cap keeps using the estimate itself)
            cand = self._planning_candidate()
            sof_plan = min(float(self.estimator.sofs[cand]), self.config.sof_plan_max)
            rider = self.estimator.candidate_rider(cand) if self.config.identify_rider else None
            # at the limit he gets the margin, and of it only what he delivers of a request:
            # the plan is made for that, so the ride does not fall behind it on every climb
            usable = self._margin(obs.t_s) * min(self._execution(), 1.0)
            wind = self._wind_for_plan()
            # the drive's winding temperature, as it reports it (NaN: not reported, the
            # plan's is taken; the planner drops it where its NLP does not carry it)
            measured = np.array([obs.v_mps, sof_plan, obs.soc, obs.motor_temp_c])
            rp = self.planner.replan(node, measured, rider, usable, wind, t_s=obs.t_s)
            converged, status, iters, solve_s = (rp.converged, rp.solver_status, rp.iterations,
                                                 rp.solve_time_s)
            recovery = rp.recovery
        except Exception as exc:  # a solver crash must not stop the ride: keep the last plan
            rp, converged, status, iters, solve_s = None, False, f"error: {exc}", -1, 0.0
            recovery = False
        wall = time.perf_counter() - t0
        fallback = not converged
        if fallback:
            msg = (f"replan at {obs.x_m / 1000:.2f} km ({reason}) failed: {status}, "
                   f"{iters} iterations, {wall:.2f} s; keeping the last good plan")
            log.warning(msg)
            self.messages.append(msg)
        else:
            assert rp is not None
            self._set_plan(rp.plan)
            self._plan_index = cand
            self._plan_wind = wind
            self.plans.append((obs.x_m, rp.plan))
        self.records.append(ReplanRecord(
            x_m=obs.x_m, t_s=obs.t_s, node=node, reason=reason, converged=converged,
            solver_status=status, iterations=iters, solve_time_s=solve_s, wall_time_s=wall,
            fallback=fallback, planned_finish_s=self.planned_finish_s(node, obs.t_s),
            recovery=recovery,
        ))

    def planned_finish_s(self, node: int, t_s: float) -> float:
        """When the plan in force finishes on the ride's clock, s: the measured time ``t_s``
        at mesh node ``node`` plus the plan's time from that node to the finish (the plan's
        own clock runs through the ridden part as the plans before it expected it)."""
        t_node = float(np.interp(self.nodes[node], self._px, self._pt))
        return float(t_s + self.plan.travel_time_s - t_node)

    def plan_in_force(self, x_m: np.ndarray) -> list[int]:
        """Index into :attr:`plans` of the plan in force at each position."""
        starts = [x for x, _ in self.plans]
        return [max(bisect.bisect_right(starts, float(x)) - 1, 0) for x in np.atleast_1d(x_m)]
