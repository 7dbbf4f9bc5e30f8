"""One step of the plant: ``BikePlant.step(state, action, dt)`` (the ``make_step`` idea of
do-mpc), which the simulator's ride loop, and through it the MPC's plant, advance by.

The step holds the delivered forces (already clipped by
:func:`ebike_ocp.model.clip_actuators`) and integrates Eq. 1-6 with the explicit midpoint rule:

- the motor power is scaled down if the battery would empty (fill) within the step, so that
  it ends at SOC 0 (1);
- speed is kept in [0, v_max]: a stopped rider holds the bicycle, and above v_max the rider
  brakes (the extra brake force is reported);
- SOF takes the rider model's midpoint step with the pedal force held, SOC the motor model's
  rate at the midpoint motor power.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ebike_ocp.model import (
    acceleration_mps2,
    crank_power_w,
    motor_model,
    motor_power_delivered_w,
    rider_model,
    wheel_force_n,
)
from ebike_ocp.params import Params
from ebike_ocp.sim.cadence_table import CadenceTable


# The step's records are plain (slotted) dataclasses, not frozen ones: the ride loop makes
# several every step, and a frozen dataclass's __init__ costs 4-5 times as much (each field
# set through object.__setattr__). Nothing changes one once made.
@dataclass(slots=True)
class RideState:
    """The plant's state: time s, position m, speed m/s, SOF, SOC."""

    t_s: float
    x_m: float
    v_mps: float
    sof: float
    soc: float


@dataclass(slots=True)
class Action:
    """What is held over a step: delivered pedal force N, motor power at the wheel W, brake
    force N, and the road under the wheels (grade, headwind m/s)."""

    f_rider_n: float
    p_em_w: float
    brake_n: float
    grade: float
    headwind_mps: float


@dataclass(slots=True)
class StepOutcome:
    """The state after a step and what the plant did over it (midpoint values)."""

    state: RideState
    dt_s: float
    dx_m: float
    v_mid_mps: float
    p_em_w: float  # held motor power after the battery limit
    p_em_mid_w: float  # at the midpoint speed (the motor's force is capped below v_min)
    p_batt_w: float
    p_rider_mid_w: float
    extra_brake_n: float  # the rider's own braking at v_max
    battery_limited: bool
    speed_limited: bool


class BikePlant:
    """The bicycle, rider and battery of ``p`` with the drivetrain ``cadence``."""

    def __init__(self, p: Params, cadence: CadenceTable) -> None:
        self.p = p
        self.cad = cadence
        self.rider = rider_model(p)
        self.motor = motor_model(p)
        self.v_floor = p.limits.v_min_mps
        self.v_max = p.limits.v_max_mps
        self.m = p.total_mass_kg

    def accel(self, v: float, f_rider: float, pem: float, brake: float, grade: float,
              hw: float) -> float:
        """dv/dt, m/s^2, of Eq. 1 in force form at speed ``v`` (which may be 0)."""
        drive = wheel_force_n(f_rider, self.cad.gear_ratio(v), pem, v, self.p)
        return float(acceleration_mps2(v, drive, brake, grade, hw, self.p))

    def soc_rate(self, pem_w: float) -> tuple[float, float]:
        """dSOC/dt, 1/s, and the battery power, W, for motor power ``pem_w`` at the wheel."""
        pb = float(self.motor.battery_power_w(pem_w))
        return float(self.motor.dsoc_dt_per_s(pb)), pb

    def _battery_limited(self, soc: float, pem: float, dt: float) -> float:
        """The fraction of ``pem`` that takes SOC exactly to 0 (1) at the end of the step."""
        d_est, _pb = self.soc_rate(pem)
        goal = 0.0 if pem > 0.0 else 1.0
        lo, hi = 0.0, 1.0
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            d_mid, _pb = self.soc_rate(pem * mid)
            if abs(soc + dt * d_mid - goal) > 0.0 and (soc + dt * d_mid - goal) * (
                soc + dt * d_est - goal
            ) > 0:
                hi = mid
            else:
                lo = mid
        return lo

    def accel_of(self, state: RideState, action: Action) -> float:
        """dv/dt, m/s^2, at the start of a step from ``state`` with ``action`` held."""
        return self.accel(state.v_mps, action.f_rider_n, action.p_em_w, action.brake_n,
                          action.grade, action.headwind_mps)

    def step(self, state: RideState, action: Action, dt: float,
             a0_mps2: float | None = None) -> StepOutcome:
        """Advance ``state`` by ``dt`` seconds with ``action`` held (``a0_mps2``: its
        :meth:`accel_of`, if the caller has it already)."""
        v, sof, soc = state.v_mps, state.sof, state.soc
        f_rider, pem, brake = action.f_rider_n, action.p_em_w, action.brake_n
        grade, hw = action.grade, action.headwind_mps
        a0 = self.accel_of(state, action) if a0_mps2 is None else a0_mps2
        # the battery empties (fills) within the step: scale the motor power down
        d_est, _pb = self.soc_rate(pem)
        battery_limited = (soc + dt * d_est < 0.0 and pem > 0.0) or (
            soc + dt * d_est > 1.0 and pem < 0.0)
        if battery_limited:
            pem *= self._battery_limited(soc, pem, dt)
            a0 = self.accel(v, f_rider, pem, brake, grade, hw)
        # midpoint step with the forces held; speed kept in [0, v_max]
        stopped_still = v <= 0.0 and a0 <= 0.0
        extra_brake = 0.0
        v_mid = v_new = 0.0
        for _ in range(3):
            if stopped_still:
                v_mid, v_new = 0.0, 0.0
                break
            b_tot = brake + extra_brake
            a0b = a0 if extra_brake == 0.0 else self.accel(v, f_rider, pem, b_tot, grade, hw)
            v_mid = max(v + 0.5 * dt * a0b, 0.0)
            a_mid = self.accel(v_mid, f_rider, pem, b_tot, grade, hw)
            v_new = v + a_mid * dt
            if v_new > self.v_max + 1e-9:
                extra_brake += self.m * (v_new - self.v_max) / dt
                continue
            break
        if extra_brake > 0.0:
            v_new = min(v_new, self.v_max)
        v_new = max(v_new, 0.0)
        dx = 0.5 * (v + v_new) * dt
        # fatigue (the held pedal force) and battery (motor power at the midpoint speed)
        omega = self.cad.cadence(v)
        sof_new = float(self.rider.sof_step_force(sof, f_rider, omega, dt, state.t_s))
        pem_mid = motor_power_delivered_w(pem, v_mid, self.p)
        dsoc, pb = self.soc_rate(pem_mid)
        soc_new = min(max(soc + dt * dsoc, 0.0), 1.0)
        sof_new = min(max(sof_new, 0.0), 1.0)
        omega_mid = self.cad.cadence(v_mid)
        p_r_mid = float(crank_power_w(f_rider, omega_mid, self.p)) if v_mid > 0 else 0.0
        return StepOutcome(
            state=RideState(state.t_s + dt, state.x_m + dx, v_new, sof_new, soc_new),
            dt_s=dt, dx_m=dx, v_mid_mps=v_mid, p_em_w=pem, p_em_mid_w=pem_mid, p_batt_w=pb,
            p_rider_mid_w=p_r_mid, extra_brake_n=extra_brake, battery_limited=battery_limited,
            speed_limited=extra_brake > 0.0,
        )

    def landing_step_s(self, state: RideState, action: Action, dt: float,
                       target_x_m: float, a0_mps2: float | None = None) -> float:
        """``dt``, shortened so the step ends on ``target_x_m`` if it would pass it (the
        simulator's output grid; ``a0_mps2`` as for :meth:`step`)."""
        v = state.v_mps
        a0 = self.accel_of(state, action) if a0_mps2 is None else a0_mps2
        gap = target_x_m - state.x_m
        reach = v * dt + 0.5 * a0 * dt * dt
        if reach > gap and (v > 0.0 or a0 > 0.0):
            if abs(a0) < 1e-9:
                dt_land = gap / v
            else:
                disc = v * v + 2.0 * a0 * gap
                dt_land = (-v + math.sqrt(disc)) / a0 if disc > 0 else dt
            dt = min(dt, max(dt_land, 1e-4))
        return dt
