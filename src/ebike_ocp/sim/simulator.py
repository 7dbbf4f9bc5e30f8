"""The forward simulator: any :class:`~ebike_ocp.sim.strategy.Strategy` rides a route on the
shared model, in time.

Each step of ``SimSettings.dt_s`` seconds the strategy sees an
:class:`~ebike_ocp.sim.strategy.Observation` (position, time, measured speed, SOF estimate,
SOC, the grade under the wheels and, if it is allowed, the route) and returns a
:class:`~ebike_ocp.sim.strategy.Command` (rider power or pedal force, motor power at the
wheel, brake). The simulator turns the command into forces, clips what the rider or the motor
cannot deliver (:func:`ebike_ocp.model.clip_actuators`, and counts the clipped steps), and
advances the plant by one :meth:`ebike_ocp.sim.step.BikePlant.step` (the forces held, Eq. 1-6
with the explicit midpoint rule). The ride loop of :func:`simulate` is: decide (ask and clip),
land on the output
grid, step, book (counters, energies, log), handle stops and stalls.

Eq. 1 is used in its force form, so the bicycle may stop: the rider's force at the ground is
eta_g F_rider l_c / (G r_w) (equal to eta_g P_rider / v when v > 0), the motor's is
P_EM / max(v, v_min) (the model's P_EM / v, capped at the speed ``limits.v_min_mps`` below which
the NLP never goes, so a stalled hub motor does not produce an infinite force). Speed never goes
below zero (a stopped rider holds the bicycle) nor above ``limits.v_max_mps`` (the rider brakes:
the simulator adds the brake force the strategy did not and counts those steps).

Steps are shortened to land on the output grid (``SimSettings.sample_m``), so each row of the
returned plan is an exact instant of the simulation: its state, and the controls applied from it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ebike_ocp.errors import InputError
from ebike_ocp.mesh.road import Road, UniformRoadLookup
from ebike_ocp.metrics.followable import CLIMB_GRADE, allowed_step_w, is_limited, limits_of
from ebike_ocp.model import (
    battery_chemical_power_w,
    battery_loss_w,
    crank_power_w,
    mode_ratio,
    motor_model,
    motor_power_delivered_w,
    pedal_force_n,
    resistance_force_n,
    rider_model,
)
from ebike_ocp.model.actuators import clip_actuators
from ebike_ocp.model.motor_thermal import derate_factor, temp_step_c, thermal_of
from ebike_ocp.params import Params, ebike_summary
from ebike_ocp.params.components import DRIVETRAIN_MODELS
from ebike_ocp.plan.assist_modes import add_assist_modes
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.stats import RideFigures, SimStats
from ebike_ocp.plan.status import Status
from ebike_ocp.plan.summary import CommonFigures, PlanSummary
from ebike_ocp.plan.table import make_plan_table, ride_columns
from ebike_ocp.routes import Route
from ebike_ocp.sim.cadence_table import CadenceTable
from ebike_ocp.sim.step import Action, BikePlant, RideState, StepOutcome
from ebike_ocp.sim.strategy import Command, Observation, Strategy, StrategyContext

FINISHED = Status.FINISHED.value
DID_NOT_FINISH = Status.DID_NOT_FINISH.value
J_PER_WH = 3600.0


@dataclass(frozen=True)
class SimSettings:
    """How the ride is simulated.

    dt_s: control and integration step, s (shortened where a step would pass an output node);
    sample_m: spacing of the rows of the output plan, m; drivetrain: "gears" (the real cassette
    and shifting rule) or "smooth" (the NLP's); max_time_s: give up (status "did not finish")
    after this ride time; max_stall_s: give up after standing still this long in one go;
    stall_detect_s / stall_rest_s: a rider who stands still this long unable to move off (too
    tired for the grade) gets off and rests this long, whatever the strategy asks (a rider at
    SOF = 1 pushing F_max at zero cadence is in equilibrium and would otherwise never recover).
    """

    dt_s: float = 0.5
    sample_m: float = 50.0
    drivetrain: str = "gears"
    max_time_s: float = 48.0 * 3600.0
    max_stall_s: float = 3600.0
    stall_detect_s: float = 5.0
    stall_rest_s: float = 120.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.dt_s) and 0.01 <= self.dt_s <= 10.0):
            raise InputError(f"simulation step must lie between 0.01 and 10 s, got {self.dt_s:g}")
        if not (math.isfinite(self.sample_m) and 1.0 <= self.sample_m <= 5000.0):
            raise InputError(
                f"output sample spacing must lie between 1 and 5000 m, got {self.sample_m:g}"
            )
        if self.drivetrain not in DRIVETRAIN_MODELS:
            raise InputError(
                f"drivetrain must be one of {', '.join(DRIVETRAIN_MODELS)}, "
                f"got {self.drivetrain!r}"
            )
        if not (self.max_time_s > 0 and self.max_stall_s > 0 and self.stall_detect_s > 0
                and self.stall_rest_s >= 0):
            raise InputError("max_time_s, max_stall_s and stall_detect_s must be positive")


@dataclass
class SimResult:
    """A simulated ride: the plan (rows on the distance grid), every step, and the counters."""

    plan: Plan
    log: pd.DataFrame
    counters: dict[str, int] = field(default_factory=dict)
    stats: SimStats | None = None  # also serialised into plan.summary

    @property
    def finished(self) -> bool:
        return self.plan.summary.get("status") == FINISHED


def simulate(
    route: Route,
    params: Params,
    strategy: Strategy,
    settings: SimSettings | None = None,
    *,
    headwind_offset_mps: Callable[[float, float], float] | None = None,
) -> SimResult:
    """Ride ``route`` with ``strategy``; return the plan (plan.csv schema) and the step log.

    ``headwind_offset_mps(t_s, x_m)``, if given, adds a headwind along the heading (> 0 against
    the rider) to the route's wind: a plant disturbance the strategy is not told about (used by
    :mod:`ebike_ocp.mpc` scenarios). None (the default) changes nothing.
    """
    s = settings or SimSettings()
    p = params
    cad = CadenceTable(p, s.drivetrain)
    length = route.total_distance_m
    n_rows = max(1, math.ceil(length / s.sample_m - 1e-9))
    nodes = np.linspace(0.0, length, n_rows + 1)
    strategy.reset(
        StrategyContext(
            params=p,
            total_distance_m=length,
            dt_s=s.dt_s,
            cadence=cad,
            route=route if strategy.sees_route else None,
        )
    )
    counters = dict.fromkeys(_COUNTERS, 0)
    decide = _Decider(route, p, strategy, cad, headwind_offset_mps, counters, nodes)

    t, x, v = 0.0, 0.0, float(p.initial.v_mps)
    sof, soc = float(p.initial.sof), float(p.initial.soc)
    energy = dict.fromkeys(_ENERGIES, 0.0)
    log: dict[str, list[Any]] = {k: [] for k in _LOG_COLUMNS}
    rows: list[tuple[float, ...]] = []
    stalls = _Stalls(s, counters)
    next_node = 0
    status = FINISHED

    plant = BikePlant(p, cad)
    books = _Books(counters, energy, log, p)
    decision = decide(t, x, v, sof, soc, stalls.forced_rest_until)
    while True:
        action, omega = decision.action, decision.cadence_radps
        f_rider, pem, brake = action.f_rider_n, action.p_em_w, action.brake_n
        if next_node <= n_rows and x >= nodes[next_node] - 1e-3:
            p_row = float(crank_power_w(f_rider, omega, p))
            rows.append((nodes[next_node], t, v, sof, soc, p_row,
                         motor_power_delivered_w(pem, v, p), brake, omega, decide.temp_c))
            decide.follow.reached(min(next_node, n_rows - 1), p_row)
            next_node += 1
        if x >= length - 1e-3:
            break
        if t >= s.max_time_s or stalls.stall_time >= s.max_stall_s:
            status = DID_NOT_FINISH
            break
        state = RideState(t, x, v, sof, soc)
        a0 = plant.accel_of(state, action)  # (once: the landing and the step both need it)
        dt = plant.landing_step_s(state, action, s.dt_s, nodes[min(next_node, n_rows)], a0)
        out = plant.step(state, action, dt, a0)
        books.record(state, action, out, decision)
        v_new = out.state.v_mps
        stalls.record(t, dt, v, v_new, f_rider, out.p_em_w, decision.rest)
        # --- advance (snapped onto the output node the step was shortened to land on)
        t, x = out.state.t_s, out.state.x_m
        if abs(x - nodes[min(next_node, n_rows)]) < 1e-3:
            x = float(nodes[min(next_node, n_rows)])
        v, sof, soc = v_new, out.state.sof, out.state.soc
        decide.heat(out.p_em_mid_w, dt)
        decision = decide(t, x, v, sof, soc, stalls.forced_rest_until)

    log_df = pd.DataFrame(log)
    stats = _sim_stats(route, p, strategy, s, log_df, counters, energy, stalls, soc)
    plan = _make_plan(rows, route, p, strategy, status, t, x, stats, log_df)
    plan.summary["final_soc"] = float(soc)  # the end state (a rider who gave up: where they are)
    plan.summary["final_sof"] = float(sof)
    return SimResult(plan=plan, log=log_df, counters=counters, stats=stats)


# the ride's counters, energies (J) and step log columns
_COUNTERS = (
    "steps", "rider_clipped_steps", "rider_force_clipped_steps", "rider_power_clipped_steps",
    "motor_clipped_steps", "motor_derated_steps", "rider_step_limited_steps",
    "battery_limited_steps",
    "speed_limit_brake_steps", "stops", "forced_rests",
)
_ENERGIES = (
    "rider_work_j", "motor_work_j", "motor_assist_j", "motor_regen_j", "battery_terminal_j",
    "battery_discharged_j", "battery_charged_j", "battery_chemical_j", "battery_loss_j",
    "brake_j", "resistance_j",
)
_LOG_COLUMNS = (
    "time_s", "distance_m", "v_mps", "sof", "soc", "grade", "p_rider_w", "f_rider_n",
    "f_max_n", "cadence_radps", "p_em_w", "p_batt_w", "brake_n", "dt_s", "mode",
    "rider_clipped", "motor_clipped",
)


@dataclass
class _Stalls:
    """Stops, stalls and rests so far: the time at rest (the bicycle standing), the rider's
    rest time, the current stall (standing with force asked for) and the forced rest a stall
    of ``settings.stall_detect_s`` starts (``settings.stall_rest_s`` long)."""

    settings: SimSettings
    counters: dict[str, int]
    rest_time: float = 0.0
    rider_rest_time: float = 0.0
    stall_time: float = 0.0
    stuck_time: float = 0.0
    forced_rest_until: float = -1.0

    def record(self, t: float, dt: float, v: float, v_new: float, f_rider: float,
               p_em_w: float, rest: bool) -> None:
        """Book a step of ``dt`` from time ``t`` and speed ``v`` to speed ``v_new``."""
        s = self.settings
        if v > 0.0 and v_new <= 0.0:
            self.counters["stops"] += 1
        if v_new <= 0.0 and v <= 0.0:
            self.rest_time += dt
            self.stall_time += dt
            if t >= self.forced_rest_until and (f_rider > 0.0 or p_em_w > 0.0):
                self.stuck_time += dt
                if self.stuck_time >= s.stall_detect_s:
                    self.forced_rest_until = t + dt + s.stall_rest_s
                    self.counters["forced_rests"] += 1
                    self.stuck_time = 0.0
        else:
            self.stall_time = 0.0
            self.stuck_time = 0.0
        if rest or f_rider <= 0.0:
            self.rider_rest_time += dt


class _Decider:
    """Asks the strategy and clips its command: the forces to hold and what was done. It
    carries the motor's windings (model.motor_thermal): the drive derates its power as they
    heat."""

    def __init__(self, route: Route, p: Params, strategy: Strategy, cad: CadenceTable,
                 headwind_offset_mps: Callable[[float, float], float] | None,
                 counters: dict[str, int], nodes: np.ndarray) -> None:
        self.route, self.p, self.strategy, self.cad = route, p, strategy, cad
        self.headwind_offset_mps = headwind_offset_mps
        self.counters = counters
        self.rider, self.motor = rider_model(p), motor_model(p)
        self.look = UniformRoadLookup(Road.from_route(route, p, step_m=None))
        self.cad_floor = cad.cadence(p.limits.v_min_mps)
        self.thermal = thermal_of(p.motor)
        self.temp_c = float(self.thermal.ambient_c)
        self.follow = _Follow(p, route, nodes, counters)

    def heat(self, p_em_w: float, dt: float) -> None:
        """Step the windings' temperature over ``dt`` at the delivered motor power (exact)."""
        self.temp_c = float(temp_step_c(self.temp_c, p_em_w, dt, self.p.motor.p_rated_w,
                                        self.thermal))

    def __call__(self, t: float, x: float, v: float, sof: float, soc: float,
                 forced_rest_until: float) -> _Decision:
        p, cad, look, strategy = self.p, self.cad, self.look, self.strategy
        i = look.index(x)
        grade, hw = look.grade[i], look.headwind[i]
        if self.headwind_offset_mps is not None:
            hw += float(self.headwind_offset_mps(t, x))
        omega = cad.cadence(v)
        g = cad.gear_ratio(v)
        f_max = float(self.rider.max_pedal_force_n(sof, omega, t))
        cmd = strategy.control(
            Observation(t, x, v, sof, soc, grade, hw, omega, g, f_max,
                        self.route if strategy.sees_route else None, self.temp_c)
        )
        if cmd.f_rider_n is not None:
            f_req = float(cmd.f_rider_n)
        elif cmd.p_rider_w is not None and cmd.p_rider_w > 0.0:
            f_req = float(pedal_force_n(float(cmd.p_rider_w), max(omega, self.cad_floor), p))
        else:
            f_req = 0.0
        if self.follow.on and v > p.limits.v_min_mps:
            f_req = self.follow.force_n(f_req, float(cmd.p_em_w), v, x,
                                        max(omega, self.cad_floor))
        if t < forced_rest_until:
            f_req, cmd = 0.0, Command(p_em_w=0.0, rest=True, mode="forced rest")
        ratio = None if not cmd.assist_mode else mode_ratio(p.motor, cmd.assist_mode)
        # the drive's thermal derate caps the motor's power (its peak x the derate factor)
        cap = float(derate_factor(self.temp_c, self.thermal)) * p.motor.p_motoring_max_w
        p_em_req = float(cmd.p_em_w)
        derated = p_em_req > cap + 1e-6 and cap < p.motor.p_motoring_max_w
        if derated:
            self.counters["motor_derated_steps"] += 1
            p_em_req = cap
        act = clip_actuators(f_req, p_em_req, f_max, omega, v, soc, p, self.motor,
                             assist_ratio=ratio)
        brake = max(float(cmd.brake_n), 0.0)
        return _Decision(Action(act.f_rider_n, act.p_em_w, brake, grade, hw), omega, f_max,
                         act.force_clipped, act.power_clipped, act.motor_clipped or derated,
                         bool(cmd.rest), cmd.mode)


class _Follow:
    """A plan a rider can follow (``metrics.followable``): the rider's power changes from
    one row to the next by at most ``limits.rider_step_max_w`` (plus what a grade change of a
    point or more asks), and rider + motor deliver at least ``limits.climb_min_power_w`` on a
    climb, whatever the strategy asks (``rider_step_limited_steps`` counts the steps changed).
    Off (``on`` False) without the limits."""

    def __init__(self, p: Params, route: Route, nodes: np.ndarray,
                 counters: dict[str, int]) -> None:
        self.p, self.nodes, self.counters = p, nodes, counters
        self.on = is_limited(p)
        self.row_grades = route.segment_grades(nodes) if self.on else np.zeros(len(nodes))
        self.last_row, self.last_p_w = -1, math.nan

    def reached(self, row: int, p_rider_w: float) -> None:
        """The ride reached ``row`` with the rider at ``p_rider_w``."""
        self.last_row, self.last_p_w = row, p_rider_w

    def force_n(self, f_req: float, p_em_w: float, v: float, x: float, omega: float) -> float:
        """The pedal force ``f_req`` at cadence ``omega`` with the limits: its power within
        the allowed step of the last row's and, on a climb, at least the floor less the
        motor's."""
        p = self.p
        p_req = float(crank_power_w(f_req, omega, p))
        r = min(int(np.searchsorted(self.nodes, x + 1e-6, side="right")) - 1,
                len(self.nodes) - 2)
        step_max, floor = limits_of(p)
        p_new = p_req
        if math.isfinite(step_max) and self.last_row >= 0:
            dg = float(self.row_grades[r] - self.row_grades[self.last_row])
            allowed = float(allowed_step_w(p, v, dg))
            p_new = min(max(p_req, self.last_p_w - allowed), self.last_p_w + allowed)
        if floor > 0.0 and self.row_grades[r] > CLIMB_GRADE:
            p_new = max(p_new, floor - max(p_em_w, 0.0))
        if p_new != p_req:
            self.counters["rider_step_limited_steps"] += 1
        return float(pedal_force_n(p_new, omega, p)) if p_new > 0.0 else 0.0


def _sim_stats(route: Route, p: Params, strategy: Strategy, s: SimSettings,
               log_df: pd.DataFrame, counters: dict[str, int], energy: dict[str, float],
               stalls: _Stalls, soc: float) -> SimStats:
    """The ride's figures: counters, energies in Wh, the energy account's residual."""
    from ebike_ocp.sim.energy import energy_account

    acct = energy_account(log_df, p, soc_final=soc)
    wh = {k.replace("_j", "_wh"): v / J_PER_WH for k, v in energy.items()}
    return SimStats(
        strategy=strategy.name,
        dt_s=s.dt_s,
        sample_m=s.sample_m,
        drivetrain_model=s.drivetrain,
        stops=counters["stops"],
        rest_time_s=float(stalls.rest_time),
        rider_rest_time_s=float(stalls.rider_rest_time),
        clipped_steps=counters["rider_clipped_steps"] + counters["motor_clipped_steps"],
        counters=dict(counters),
        energy_wh=wh,
        battery_energy_wh=wh["battery_terminal_wh"],
        rider_work_wh=wh["rider_work_wh"],
        energy_residual_rel=acct.battery_residual_rel,
        route_distance_m=route.total_distance_m,
    )


@dataclass(slots=True)  # (not frozen: made every step, like sim.step's records)
class _Decision:
    """The strategy's command for one step, clipped to what the rider and the motor deliver:
    the action to hold, the state's cadence and force limit, which limits cut the request."""

    action: Action
    cadence_radps: float
    f_max_n: float
    force_clipped: bool
    power_clipped: bool
    motor_clipped: bool
    rest: bool
    mode: str


class _Books:
    """The ride's counters, energy account and step log, kept step by step."""

    def __init__(self, counters: dict[str, int], energy: dict[str, float],
                 log: dict[str, list[Any]], p: Params) -> None:
        self.counters, self.energy, self.log, self.p = counters, energy, log, p
        self.append = tuple(log[k].append for k in _LOG_COLUMNS)  # in _LOG_COLUMNS' order

    def record(self, state: RideState, action: Action, out: StepOutcome,
               decision: _Decision) -> None:
        """Book one step: state at its start, controls held over it, midpoint energies."""
        fclip, pclip, mclip = decision.force_clipped, decision.power_clipped, decision.motor_clipped
        p, c, e, dt, dx = self.p, self.counters, self.energy, out.dt_s, out.dx_m
        pem_mid, pb, p_r_mid = out.p_em_mid_w, out.p_batt_w, out.p_rider_mid_w
        brake = action.brake_n + out.extra_brake_n
        c["battery_limited_steps"] += int(out.battery_limited)
        c["speed_limit_brake_steps"] += int(out.speed_limited)
        e["rider_work_j"] += p_r_mid * dt
        e["motor_work_j"] += pem_mid * dt
        e["motor_assist_j"] += max(pem_mid, 0.0) * dt
        e["motor_regen_j"] += max(-pem_mid, 0.0) * dt
        e["battery_terminal_j"] += pb * dt
        e["battery_discharged_j"] += max(pb, 0.0) * dt
        e["battery_charged_j"] += max(-pb, 0.0) * dt
        e["battery_chemical_j"] += float(battery_chemical_power_w(pb, p)) * dt
        e["battery_loss_j"] += float(battery_loss_w(pb, p)) * dt
        e["brake_j"] += brake * dx
        e["resistance_j"] += float(resistance_force_n(out.v_mid_mps, action.grade,
                                                      action.headwind_mps, p)) * dx
        c["steps"] += 1
        c["rider_force_clipped_steps"] += int(fclip)
        c["rider_power_clipped_steps"] += int(pclip)
        c["rider_clipped_steps"] += int(fclip or pclip)
        c["motor_clipped_steps"] += int(mclip)
        # one append per column (no row dict: this runs at every step)
        (a_t, a_x, a_v, a_sof, a_soc, a_grade, a_pr, a_fr, a_fmax, a_cad, a_pem, a_pb, a_brake,
         a_dt, a_mode, a_rclip, a_mclip) = self.append
        a_t(state.t_s)
        a_x(state.x_m)
        a_v(state.v_mps)
        a_sof(state.sof)
        a_soc(state.soc)
        a_grade(action.grade)
        a_pr(p_r_mid)
        a_fr(action.f_rider_n)
        a_fmax(decision.f_max_n)
        a_cad(decision.cadence_radps)
        a_pem(pem_mid)
        a_pb(pb)
        a_brake(brake)
        a_dt(dt)
        a_mode(decision.mode)
        a_rclip(bool(fclip or pclip))
        a_mclip(bool(mclip))


def _make_plan(
    rows: list[tuple[float, ...]],
    route: Route,
    p: Params,
    strategy: Strategy,
    status: str,
    t_end: float,
    x_end: float,
    stats: SimStats,
    log: pd.DataFrame,
) -> Plan:
    arr = np.array(rows, dtype=float)
    if len(arr) < 2:
        # Did not reach the first node beyond the start: close the table where the ride ended
        # (time and distance must still increase from row to row).
        arr = np.vstack([arr, arr])
        arr[-1, 0] = max(x_end, arr[0, 0] + 1e-6)
        arr[-1, 1] = max(t_end, arr[0, 1] + 1e-6)
    x_nodes = arr[:, 0]
    # the rows: distance, the states (t, v, SOF, SOC), the controls, cadence, motor temperature
    table = make_plan_table(
        distance_m=x_nodes, elevation_m=route.elevation_at(x_nodes),
        grade=route.segment_grades(x_nodes), **ride_columns(arr[:, 1:5], arr[:, 5:8]),
        cadence_radps=arr[:, 8], params=p)
    table["motor_temp_c"] = arr[:, 9]  # the motor's windings, ridden (model.motor_thermal)
    common = CommonFigures(f"sim:{strategy.name}", status, RideFigures(
        travel_time_s=float(t_end), final_soc=float(table["soc"].iloc[-1]),
        max_sof=float(table["sof"].max()), distance_m=float(x_end),
        climbing_m=float(route.climbing_m), route=route.name))
    chosen = {"strategy_settings": _describe(strategy), "ebike": ebike_summary(p),
              "params": p.to_dict()}
    figures = {
        "motor_heat_how": ("ridden by the simulator: the windings' temperature stepped exactly "
                           "each step on the delivered motor power, and the drive's power "
                           "capped at its peak x the linear derate factor (counters' "
                           "motor_derated_steps)"),
    }
    summary = PlanSummary(common, stats, chosen, figures).to_dict()
    # the intensity figures' record: the steps, whose work is the account's (not the rows')
    steps = (None if log.empty else (np.append(log["time_s"].to_numpy(float), t_end),
                                     log["p_rider_w"].to_numpy(float)))
    return add_assist_modes(Plan(table=table, summary=summary, power_record=steps), p)


def _describe(strategy: Strategy) -> dict[str, Any]:
    cfg = getattr(strategy, "config", None)
    if cfg is None:
        return {}
    import dataclasses

    if dataclasses.is_dataclass(cfg):
        out: dict[str, Any] = {}
        for f in dataclasses.fields(cfg):
            val = getattr(cfg, f.name)
            if dataclasses.is_dataclass(val):
                val = {g.name: getattr(val, g.name) for g in dataclasses.fields(val)}
            out[f.name] = val
        return out
    return {}
