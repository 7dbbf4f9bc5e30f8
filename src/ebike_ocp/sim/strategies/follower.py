"""Ride a plan (from ``optimize`` or ``dp``): feed-forward powers plus speed tracking.

At each step the plan's controls of the segment the bicycle is on are applied as they stand
(rider power, motor power, brake), and a proportional correction pulls the speed towards the
plan's speed at this position: the force m (v_plan - v) / tau goes to the motor first, and
what the motor cannot take at this speed and rider power (its peak, an e-bike's assist ratio
and cut-off: ``MotorModel.motoring_limit_w``) to the rider (more power, or less, then the
brake). On a bike whose assist fades at a cut-off the plan's motor *command* is held and
faded at the actual speed, as the drive does and as the plan's own physics does
(``MotorModel.faded_command_w``), not the assist the plan delivers at the row's first
instant: near the cut-off a slower bicycle gets more assist, a faster one less (the EU
pedelec's climb plan ridden: +2.1 % of travel time before, +0.35 % since). The battery is
held to the plan's budget: the energy drawn beyond the plan's SOC at this position is given
back over the next ``FollowerConfig.soc_horizon_m`` by less assist (energy left over is spent
by more), with nothing asked of the rider for it; without it a ride's speed corrections drew
the battery ahead of the plan and ran it empty before the plan did (the century at
``--effort 0.8``: max SOF 0.832 against the plan's 0.800; with it 0.811). A plan bounded
in the rider's effort (``--effort``) is ridden with the rider's power targets held and the
motor alone tracking the speed (``FollowerConfig.for_plan``).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

from ebike_ocp.errors import InputError
from ebike_ocp.model import (
    drive_force_n,
    mode_ratio,
    motor_model,
    ratio_power_limit_w,
    rider_power_for_wheel_w,
)
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.sim.strategy import Command, Observation, StrategyContext


@dataclass(frozen=True)
class FollowerConfig:
    """tau_s: time constant of the speed correction (0 disables it); correct_rider: let the
    correction move the rider's power when the motor is saturated; soc_horizon_m: the
    distance over which the battery energy drawn beyond the plan's (the measured SOC below the
    plan's at this position) is given back by less assist, or energy left over spent by more,
    m (0: no such correction). 2 km, measured (2026-12-24, the bundled century and climb):
    without it the rides drew the battery ahead of the plan and ran it empty early."""

    tau_s: float = 5.0
    correct_rider: bool = True
    soc_horizon_m: float = 2000.0

    @classmethod
    def for_plan(cls, plan: Plan) -> FollowerConfig:
        """The default way to ride ``plan``: a plan bounded in the rider's effort (``--effort``)
        is ridden with the rider holding its power targets and the motor alone tracking the
        speed. The bound is on the rider; with the rider in the speed loop (tau 5 s) the
        corrections above CP spend more W' than those below refill it (on the climb at
        --effort 0.8: max SOF 0.914 against the bound 0.8; held: 0.812, docs/goals.md)."""
        goal = plan.summary.get("goal")
        if isinstance(goal, dict) and goal.get("kind") == "effort":
            return cls(correct_rider=False)
        return cls()


class PlanFollower:
    """Follows a :class:`Plan`; sees the route (the plan is a preview of it)."""

    sees_route = True

    def __init__(self, plan: Plan, config: FollowerConfig | None = None,
                 name: str | None = None) -> None:
        self.plan = plan
        self.config = config or FollowerConfig.for_plan(plan)
        method = str(plan.summary.get("method", "plan"))
        self.name = name or f"follow:{method}"
        t = plan.table
        self.x = [float(v) for v in t["distance_m"]]
        self.v = [float(v) for v in t["v_mps"]]
        self.pr = [float(v) for v in t["p_rider_w"]]
        self.pem = [float(v) for v in t["p_em_w"]]
        self.fb = [float(v) for v in t["brake_n"]]
        self.soc = [float(v) for v in t["soc"]]  # the plan's battery budget
        # the motor's command over each row's segment, where the plan has one (a cut-off)
        self.command = ([float(v) for v in t["p_motor_command_w"]]
                        if "p_motor_command_w" in t else None)
        # the plan's assist mode per row, set on the display as the rider goes (None: none)
        self.modes = [str(m) for m in t["assist_mode"]] if "assist_mode" in t else None
        if len(self.x) < 2 or np.any(np.diff(self.x) <= 0):
            raise InputError("the plan to follow needs increasing distances on two or more rows")

    def reset(self, ctx: StrategyContext) -> None:
        self.check_fits(ctx.params, ctx.total_distance_m)
        self.params = ctx.params
        self.motor = motor_model(ctx.params)
        self.capacity_j = self.motor.energy_capacity_j()  # once, not at every step

    def check_fits(self, params: Params, length_m: float) -> None:
        """InputError unless the plan can be ridden on this bike over a route of
        ``length_m``: its assist modes are the bike's, it covers the route. The command
        that rides a plan checks this before it says what it rides; the ride, again."""
        if self.modes is not None:
            known = {"off", *params.motor.assist_mode_names}
            unknown = sorted(set(self.modes) - known)
            if unknown:
                bike = self.plan.summary.get("ebike")
                made = bike.get("name") if isinstance(bike, dict) else None
                raise InputError(
                    f"the plan's assist modes {', '.join(unknown)} are not modes of bike "
                    f"{params.ebike} ({', '.join(sorted(known))}); "
                    + (f"it was made for bike {made}: ride it on that one"
                       if isinstance(made, str) and made != params.ebike
                       else "ride it on the bike it was made for")
                )
        if abs(self.x[-1] - length_m) > max(1.0, 1e-3 * length_m):
            raise InputError(
                f"the plan covers {self.x[-1] / 1000:.2f} km but the route is "
                f"{length_m / 1000:.2f} km: ride it on the route it was made for"
            )

    def _motor_cap_w(self, v_mps: float, p_rider_w: float, i: int) -> float:
        """The most assist the drive gives at this speed and rider power, W: its limits
        (``MotorModel.motoring_limit_w``) and, with the plan's assist mode set on the display
        for row ``i``, that mode's ratio (as the simulated drive holds it)."""
        cap = float(self.motor.motoring_limit_w(v_mps, p_rider_w))
        if self.modes:
            ratio = mode_ratio(self.params.motor, self.modes[i])
            cap = min(cap, float(ratio_power_limit_w(max(p_rider_w, 0.0), ratio, self.params)))
        return cap

    def control(self, obs: Observation) -> Command:
        p, cfg = self.params, self.config
        i = min(max(bisect.bisect_right(self.x, obs.x_m) - 1, 0), len(self.x) - 2)
        f = (obs.x_m - self.x[i]) / (self.x[i + 1] - self.x[i])
        v_ref = self.v[i] + min(max(f, 0.0), 1.0) * (self.v[i + 1] - self.v[i])
        p_r, p_em, brake = self.pr[i], self.pem[i], self.fb[i]
        if self.command is not None and self.motor.fades_with_speed and self.command[i] > 0.0:
            p_em = float(self.motor.faded_command_w(self.command[i], max(obs.v_mps, 0.0)))
        if cfg.tau_s <= 0.0:
            return Command(p_rider_w=p_r, p_em_w=p_em, brake_n=brake, mode="feed-forward",
                           assist_mode=self.modes[i] if self.modes else None)
        v_eff = max(obs.v_mps, p.limits.v_min_mps)
        # a proportional correction: the wheel power that closes the speed error in tau_s
        # (a controller gain of mass / tau, not a force balance: the plan holds the rest)
        d_p = p.total_mass_kg * (v_ref - obs.v_mps) / cfg.tau_s * v_eff
        cap_w = self._motor_cap_w(v_eff, p_r, i)
        lo = -p.motor.p_regen_max_w
        p_em_lim = min(max(p_em + d_p, lo), cap_w)
        if obs.soc <= 0.0:
            p_em_lim = min(p_em_lim, 0.0)
        rest = d_p - (p_em_lim - p_em)
        p_em_new = p_em_lim
        if cfg.soc_horizon_m > 0.0:  # the battery's budget: give back what is overspent
            soc_ref = self.soc[i] + min(max(f, 0.0), 1.0) * (self.soc[i + 1] - self.soc[i])
            over_j = (soc_ref - obs.soc) * self.capacity_j
            p_em_new = min(max(p_em_lim - over_j * v_eff / cfg.soc_horizon_m, lo), cap_w)
        if obs.soc <= 0.0:
            p_em_new = min(p_em_new, 0.0)
        if cfg.correct_rider and rest != 0.0:
            p_r_new = p_r + rider_power_for_wheel_w(rest, p)
            if p_r_new < 0.0:
                brake += -drive_force_n(v_eff, p_r_new, 0.0, p)
                p_r_new = 0.0
            p_r = min(p_r_new, p.rider.p_max_w)
        return Command(p_rider_w=p_r, p_em_w=p_em_new, brake_n=brake, mode="follow",
                       assist_mode=self.modes[i] if self.modes else None)
