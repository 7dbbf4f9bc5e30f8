"""The state equations of the human-electric bicycle, in time and in distance.

State (v, SOF, SOC); controls rider crank power P_rider, motor power at the wheel P_EM
(> 0 assist, < 0 regeneration) and brake force F_b; road grade and headwind as inputs.
Eq. 1 with the rider's force at the ground eta_g P_rider / v and the motor's P_EM / v.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from ebike_ocp.model.forces import resistance_force_n, road_force_n
from ebike_ocp.model.motor import motor_model
from ebike_ocp.model.rider import RiderModel, rider_model
from ebike_ocp.params import Params


class Rates(NamedTuple):
    """Time derivatives of the state: dv/dt m/s^2, dSOF/dt 1/s, dSOC/dt 1/s."""

    dv_dt: Any
    dsof_dt: Any
    dsoc_dt: Any


def acceleration_mps2(
    v_mps: Any, drive_force_n: Any, brake_n: Any, grade: Any, headwind_mps: Any, p: Params
) -> Any:
    """dv/dt, m/s^2 (Eq. 1), for a total propulsive force at the wheel ``drive_force_n``."""
    net = drive_force_n - resistance_force_n(v_mps, grade, headwind_mps, p) - brake_n
    return net / p.total_mass_kg


def drive_power_w(p_rider_w: Any, p_em_w: Any, p: Params) -> Any:
    """Propulsive power at the wheel, W: eta_g P_rider + P_EM (Eq. 1's drive terms times v)."""
    return p.bike.drivetrain_efficiency * p_rider_w + p_em_w


def drive_force_n(v_mps: Any, p_rider_w: Any, p_em_w: Any, p: Params) -> Any:
    """Propulsive force at the wheel, N, of crank power and motor power at speed v > 0."""
    return drive_power_w(p_rider_w, p_em_w, p) / v_mps


def rider_power_for_wheel_w(p_wheel_w: Any, p: Params) -> Any:
    """Crank power, W, that puts ``p_wheel_w`` on the road through the drivetrain (the inverse
    of the rider's term of :func:`drive_power_w`)."""
    return p_wheel_w / p.bike.drivetrain_efficiency


def required_drive_force_n(v_mps: Any, dv_dt_mps2: Any, grade: Any, headwind_mps: Any,
                           p: Params) -> Any:
    """Drive force at the wheel, N, for the acceleration ``dv_dt_mps2`` without braking: Eq. 1
    solved for the drive force, m dv/dt + F_aero + F_road."""
    return p.total_mass_kg * dv_dt_mps2 + resistance_force_n(v_mps, grade, headwind_mps, p)


def brake_power_w(brake_n: Any, v_mps: Any) -> Any:
    """Power the brake takes from the bike, W: F_b v (what a plan's brake energy sums)."""
    return brake_n * v_mps


def rider_ground_force_n(f_rider_n: Any, gear_ratio: Any, p: Params) -> Any:
    """The rider's propulsive force at the wheel, N (Eq. 1's first term, force form):
    eta_g F_rider l_c / (G r_w). Equal to eta_g P_rider / v whenever v > 0."""
    b = p.bike
    return b.drivetrain_efficiency * f_rider_n * b.crank_length_m / (gear_ratio * b.wheel_radius_m)


def motor_force_n(p_em_w: Any, v_mps: Any, p: Params) -> Any:
    """The motor's force at the wheel, N: P_EM / max(v, v_min) (the model's P_EM / v, capped at
    the speed ``limits.v_min_mps`` below which the NLP never goes, so that a stalled hub motor
    does not produce an infinite force). Numpy scalars."""
    return p_em_w / max(v_mps, p.limits.v_min_mps)


def motor_power_delivered_w(p_em_w: float, v_mps: float, p: Params) -> float:
    """The motor's power at the wheel, W, at speed v >= 0: :func:`motor_force_n` times v, so
    P_EM at or above ``limits.v_min_mps`` and less below it (the force is capped there: a
    stalled motor delivers no power). What the simulator books and the battery supplies."""
    return p_em_w * v_mps / max(v_mps, p.limits.v_min_mps)


def wheel_force_n(f_rider_n: float, gear_ratio: float, p_em_w: float, v_mps: float,
                  p: Params) -> float:
    """Eq. 1's propulsive force in force form, N: the rider's pedal force through the gear
    plus the motor's (the simulator, the strategies and the wind estimator; v may be 0)."""
    return rider_ground_force_n(f_rider_n, gear_ratio, p) + motor_force_n(p_em_w, v_mps, p)


def drag_from_balance_n(v_dot_mps2: float, drive_n: float, brake_n: float, grade: float,
                        p: Params) -> float:
    """Eq. 1 solved for the aerodynamic drag, N: what is left of the propulsive force after
    the brake, the road force and the acceleration (the wind estimator's sample)."""
    return drive_n - brake_n - float(road_force_n(grade, p)) - p.total_mass_kg * v_dot_mps2


def kinetic_energy_change_j(v0_mps: Any, v1_mps: Any, p: Params) -> Any:
    """m (v1^2 - v0^2) / 2, J (rotating inertia neglected, as in Eq. 1)."""
    return 0.5 * p.total_mass_kg * (v1_mps * v1_mps - v0_mps * v0_mps)


def elevation_change_from_energy_m(v0_mps: Any, v1_mps: Any, p_rider_w: Any, p_em_w: Any,
                                   dt_s: Any, headwind_mps: Any, p: Params) -> Any:
    """Rise of the road, m, that Eq. 1's energy balance implies over a step of ``dt_s`` s from
    speed ``v0_mps`` to ``v1_mps`` with crank power ``p_rider_w`` and motor power ``p_em_w``
    held (Chung's virtual elevation step): the drive work (:func:`drive_power_w`) less the
    kinetic energy gained, the drag and the rolling resistance on the level at the mean speed,
    over m g. Energy the balance does not know of shows as a departure from the road: braking
    as a rise, a headwind not in ``headwind_mps`` as a drop."""
    v_mean = 0.5 * (v0_mps + v1_mps)
    work_j = (drive_power_w(p_rider_w, p_em_w, p) * dt_s
              - kinetic_energy_change_j(v0_mps, v1_mps, p)
              - resistance_force_n(v_mean, 0.0, headwind_mps, p) * v_mean * dt_s)
    return work_j / (p.total_mass_kg * p.environment.gravity_mps2)


def dt_dx_s_per_m(v_mps: Any) -> Any:
    """The spatial transform, s/m: dt/dx = 1 / v."""
    return 1.0 / v_mps


def per_metre(rates: Rates, v_mps: Any) -> Rates:
    """The state's derivatives in distance, d/dx = (d/dt) / v (v > 0)."""
    return Rates(rates.dv_dt / v_mps, rates.dsof_dt / v_mps, rates.dsoc_dt / v_mps)


def time_rates(
    v_mps: Any,
    sof: Any,
    soc: Any,
    p_rider_w: Any,
    p_em_w: Any,
    brake_n: Any,
    cadence_radps: Any,
    grade: Any,
    headwind_mps: Any,
    p: Params,
    p_batt_w: Any = None,
    rider: RiderModel | None = None,
    elapsed_s: Any = None,
    excess_w: Any = None,
) -> Rates:
    """Time derivatives of (v, SOF, SOC) for v > 0. ``cadence_radps`` is the cadence of the
    caller's drivetrain model at speed v; ``soc`` is carried for symmetry (Eq. 6 does not
    depend on it). ``p_batt_w`` defaults to the motor model's battery power for ``p_em_w``;
    the NLP passes the power of its motor/generator split. ``rider`` defaults to the rider
    model of ``p`` (the NLP passes one whose identified parameters are NLP parameters);
    ``excess_w``: the NLP's lifted excess power (:attr:`RiderModel.lifts_excess_power`)."""
    del soc
    if p_batt_w is None:
        p_batt_w = motor_model(p).battery_power_w(p_em_w)
    rider = rider_model(p) if rider is None else rider
    dv = acceleration_mps2(
        v_mps, drive_force_n(v_mps, p_rider_w, p_em_w, p), brake_n, grade, headwind_mps, p
    )
    return Rates(
        dv_dt=dv,
        dsof_dt=(rider.dsof_dt_per_s(sof, p_rider_w, cadence_radps, elapsed_s)
                 if excess_w is None else
                 rider.dsof_dt_per_s(  # type: ignore[call-arg]  # only a model that
                     sof, p_rider_w, cadence_radps, elapsed_s,  # lifts_excess_power takes it
                     excess_w=excess_w)),
        dsoc_dt=motor_model(p).dsoc_dt_per_s(p_batt_w),
    )


def force_limit_margin_n(sof: Any, cadence: Any, p_rider_w: Any, p: Params) -> Any:
    """>= 0 where the rider can deliver ``p_rider_w`` at this cadence (Eq. 8); the rider
    model's margin (the paper's rider: F_max - F_rider, N)."""
    return rider_model(p).limit_margin(sof, p_rider_w, cadence)
