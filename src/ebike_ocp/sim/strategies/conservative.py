"""The conservative rule-based strategy (paper Sec. IV-B, Eqs. 9-12, Fig. 4).

A backward/forward simulation in the ADVISOR manner: each step the force that would bring the
bicycle towards v_max is computed (Eq. 9), the rider supplies the fraction C_SOF(SOF) of the
force they have (Eq. 10), the motor the rest, up to the fraction C_mot(SOC) of its power
(Eq. 11), or regenerates up to C_gen(SOC) of its generating power (Eq. 12). When rider and
motor together cannot keep the bicycle moving, the rider stops and rests two minutes.

The curves of Fig. 4 are not legible in the paper's text (only their axes and that C_SOF falls
with SOF, C_mot rises and C_gen falls with SOC survive): the default points below are
**guesses of their shape**, documented in docs/comparison.md, and are parameters. Also not
given, and parameters here: the time constant of the demanded acceleration in Eq. 9 and the
speed under which the bicycle counts as no longer moving.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ebike_ocp.model import (
    required_drive_force_n,
    resistance_force_n,
    rider_ground_force_n,
    wheel_force_n,
)
from ebike_ocp.sim.curves import Curve
from ebike_ocp.sim.strategy import Command, Observation, StrategyContext


def _c_sof() -> Curve:
    # Fig. 4(a), guessed: a fresh rider gives 90 % of F_max, an exhausted one 20 %.
    return Curve((0.0, 0.2, 0.4, 0.6, 0.8, 1.0), (0.9, 0.8, 0.65, 0.5, 0.35, 0.2))


def _c_mot() -> Curve:
    # Fig. 4(b) "EM max. motoring power factor", guessed: rises with SOC, 0 when empty.
    return Curve((0.0, 0.1, 0.3, 0.6, 1.0), (0.0, 0.2, 0.6, 0.9, 1.0))


def _c_gen() -> Curve:
    # Fig. 4(b) "EM max. generating power factor", guessed: falls with SOC, 0 when full.
    return Curve((0.0, 0.4, 0.7, 0.9, 1.0), (1.0, 0.9, 0.6, 0.2, 0.0))


@dataclass(frozen=True)
class ConservativeConfig:
    """Scaling curves and the constants Eqs. 9-12 leave open.

    demand_tau_s: Eq. 9's dv/dt is (v_max - v) / demand_tau_s; stall_v_mps: below this speed,
    with rider and motor unable to overcome the resistance, the rider stops (None:
    ``limits.v_min_mps``); rest_s: the length of a rest (the paper: 2 minutes).
    """

    c_sof: Curve = field(default_factory=_c_sof)
    c_mot: Curve = field(default_factory=_c_mot)
    c_gen: Curve = field(default_factory=_c_gen)
    v_max_mps: float | None = None
    demand_tau_s: float = 5.0
    stall_v_mps: float | None = None
    rest_s: float = 120.0


class ConservativeStrategy:
    """Eqs. 9-12 as a controller; no terrain preview."""

    name = "conservative"
    sees_route = False

    def __init__(self, config: ConservativeConfig | None = None) -> None:
        self.config = config or ConservativeConfig()
        self.rest_until = -1.0

    def reset(self, ctx: StrategyContext) -> None:
        self.ctx = ctx
        p = ctx.params
        cfg = self.config
        self.v_max = cfg.v_max_mps if cfg.v_max_mps is not None else p.limits.v_max_mps
        self.v_stall = cfg.stall_v_mps if cfg.stall_v_mps is not None else p.limits.v_min_mps
        self.rest_until = -1.0

    def demand_force_n(self, obs: Observation) -> float:
        """Eq. 9: m dv/dt + F_aero + F_road with dv/dt = (v_max - v) / tau."""
        p = self.ctx.params
        dv_dt = (self.v_max - obs.v_mps) / self.config.demand_tau_s
        return float(required_drive_force_n(obs.v_mps, dv_dt, obs.grade, obs.headwind_mps, p))

    def split(self, obs: Observation) -> tuple[float, float]:
        """(pedal force N, motor power W) of Eqs. 10-12."""
        p, cfg = self.ctx.params, self.config
        v_eff = max(obs.v_mps, p.limits.v_min_mps)
        demand = self.demand_force_n(obs)
        if demand > 0.0:
            f_rider = cfg.c_sof(obs.sof) * obs.f_max_n
            ground = rider_ground_force_n(f_rider, obs.gear_ratio, p)
            if ground > demand:  # the rider does not push harder than the demand
                f_rider *= demand / ground
                ground = demand
            f_em = min(cfg.c_mot(obs.soc) * p.motor.p_motoring_max_w / v_eff, demand - ground)
            return f_rider, max(f_em, 0.0) * v_eff
        f_em = max(-cfg.c_gen(obs.soc) * p.motor.p_regen_max_w / v_eff, demand)
        return 0.0, f_em * v_eff

    def control(self, obs: Observation) -> Command:
        p = self.ctx.params
        if obs.t_s < self.rest_until:
            return Command(f_rider_n=0.0, p_em_w=0.0, brake_n=p.limits.brake_max_n, rest=True,
                           mode="rest")
        f_rider, p_em = self.split(obs)
        if obs.v_mps < self.v_stall:
            drive = wheel_force_n(f_rider, obs.gear_ratio, p_em, obs.v_mps, p)
            res = float(resistance_force_n(obs.v_mps, obs.grade, obs.headwind_mps, p))
            if drive <= res:
                self.rest_until = obs.t_s + self.config.rest_s
                return Command(f_rider_n=0.0, p_em_w=0.0, brake_n=p.limits.brake_max_n,
                               rest=True, mode="rest")
        return Command(f_rider_n=f_rider, p_em_w=p_em, mode="ride")
