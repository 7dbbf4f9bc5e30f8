"""What the rider and the motor actually deliver for a request: the one actuator clipping of
the simulator, the MPC's plant and the wind estimator."""

from __future__ import annotations

from dataclasses import dataclass

from ebike_ocp.model.assist import ratio_power_limit_w
from ebike_ocp.model.drivetrain import crank_power_w, power_limit_force_n
from ebike_ocp.model.motor import MotorModel
from ebike_ocp.params import Params

FORCE_CLIP_TOL_N = 1e-9  # a request above a limit by more than this counts as clipped
MOTOR_CLIP_TOL_W = 1e-6


def rider_force_limit_n(f_max_n: float, cadence_radps: float, p: Params) -> float:
    """The most pedal force the rider can deliver, N: his force limit ``f_max_n`` (the rider
    model's, at his state) or the force of his power limit ``rider.p_max_w``, whichever is less."""
    return min(f_max_n, power_limit_force_n(cadence_radps, p))


@dataclass(slots=True)  # (not frozen: the simulator makes one every step)
class Actuation:
    """The delivered pedal force (N) and motor power at the wheel (W), and which limit cut the
    request: the rider's force limit, his power limit, the motor (or battery)."""

    f_rider_n: float
    p_em_w: float
    force_clipped: bool
    power_clipped: bool
    motor_clipped: bool


def clip_actuators(f_request_n: float, p_em_request_w: float, f_max_n: float,
                   cadence_radps: float, v_mps: float, soc: float, p: Params,
                   motor: MotorModel, assist_ratio: float | None = None) -> Actuation:
    """Clip a request to what the rider (force and power limits) and the motor (its limits at
    this speed and rider power; none from an empty battery, none into a full one) deliver.
    ``assist_ratio``: the assist mode the rider has set caps the assist at this ratio times
    the rider's power (``model.assist``; None: the bike's own setting)."""
    f_req = max(float(f_request_n), 0.0)
    f_pow = power_limit_force_n(cadence_radps, p)
    f_rider = min(f_req, f_max_n, f_pow)
    force_clip = f_req > f_max_n + FORCE_CLIP_TOL_N and f_max_n <= f_pow
    power_clip = f_req > f_pow + FORCE_CLIP_TOL_N and f_pow < f_max_n
    pem_req = float(p_em_request_w)
    p_crank = float(crank_power_w(f_rider, cadence_radps, p))
    pem = motor.clip_w(pem_req, v_mps, p_crank, soc)
    if assist_ratio is not None and pem > 0.0:
        pem = min(pem, float(ratio_power_limit_w(p_crank, assist_ratio, p)))
    return Actuation(f_rider, pem, force_clip, power_clip, abs(pem - pem_req) > MOTOR_CLIP_TOL_W)
