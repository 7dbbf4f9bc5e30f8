"""The aggressive rule-based strategy (paper Sec. IV-A, Fig. 3, thresholds of Table III).

Two state machines, one for the rider and one for the motor, stepped once per control step.
The paper lists the rules and draws Fig. 3; it gives neither the force the rider holds nor the
motor's power in each state, nor how a state is left. What this module assumes is marked
"reading" below and exposed in :class:`AggressiveConfig`.

Rider (states ``pedal`` / ``rest``):
- pedal -> rest when the speed is at or above v_max, or SOF > SOF_high;
- rest -> pedal when v < v_min or SOF < SOF_low (and the speed is below v_max: otherwise the
  first rule would send the rider straight back to rest).

Motor (states ``idle`` / ``assist`` / ``generate``), rules in the paper's order of precedence
(reading: the speed rules first, as Fig. 3 draws them on the outer arcs):
1. at or above v_max: generate if SOC < SOC_high, else idle;
2. v < v_min: assist;
3. SOF > SOF_high and SOC >= SOC_med: assist;
4. SOC < SOC_low and SOF <= SOF_med: generate;
5. otherwise (reading: hysteresis, so the states of rules 3 and 4 last): an ``assist`` entered for
   fatigue holds while SOF > SOF_med and SOC >= SOC_low; a ``generate`` entered for a low battery
   holds while SOC < SOC_med and SOF <= SOF_med; any other state returns to ``idle``.
"""

from __future__ import annotations

from dataclasses import dataclass

from ebike_ocp.model import pedal_force_n
from ebike_ocp.sim.strategy import Command, Observation, StrategyContext

PEDAL, REST = "pedal", "rest"
IDLE, ASSIST, GENERATE = "idle", "assist", "generate"


@dataclass(frozen=True)
class Levels:
    """A state's three thresholds in Table III (fractions, low < med < high)."""

    low: float
    med: float
    high: float


@dataclass(frozen=True)
class AggressiveConfig:
    """Thresholds (Table III: ``sof`` and ``soc``, each a :class:`Levels`) and the levels the
    paper leaves open.

    rider_force_n: the constant pedal force (reading: None = the force of a P_rider_max effort
    at the preferred cadence, 308 N with the defaults: "constant pedaling force to reach the
    maximum velocity"); p_assist_w: motor power when assisting (None = P_mot_max);
    p_regen_vmax_w: regeneration at the speed limit (None = P_gen_max); p_recharge_w:
    regeneration while riding on a low battery (a guess: 200 W, 40 % of a full rider effort);
    v_max_tol_mps: how close to v_max counts as "above v_max" (the simulator never lets the
    speed exceed it).
    """

    sof: Levels = Levels(low=0.2, med=0.45, high=0.85)
    soc: Levels = Levels(low=0.25, med=0.4, high=0.95)
    v_min_mps: float = 5.0
    v_max_mps: float = 14.0
    rider_force_n: float | None = None
    p_assist_w: float | None = None
    p_regen_vmax_w: float | None = None
    p_recharge_w: float = 200.0
    v_max_tol_mps: float = 0.01


def next_rider_state(state: str, v: float, sof: float, cfg: AggressiveConfig) -> str:
    """The rider's state after one step of Fig. 3."""
    at_vmax = v >= cfg.v_max_mps - cfg.v_max_tol_mps
    if state == PEDAL:
        return REST if (at_vmax or sof > cfg.sof.high) else PEDAL
    if (v < cfg.v_min_mps or sof < cfg.sof.low) and not at_vmax:
        return PEDAL
    return REST


def next_motor_state(
    state: str, reason: str, v: float, sof: float, soc: float, cfg: AggressiveConfig
) -> tuple[str, str]:
    """The motor's (state, reason) after one step; ``reason`` names the rule that holds it."""
    if v >= cfg.v_max_mps - cfg.v_max_tol_mps:
        return (GENERATE, "vmax") if soc < cfg.soc.high else (IDLE, "vmax")
    if v < cfg.v_min_mps and soc > 0.0:
        return ASSIST, "vmin"
    if sof > cfg.sof.high and soc >= cfg.soc.med:
        return ASSIST, "fatigue"
    if soc < cfg.soc.low and sof <= cfg.sof.med:
        return GENERATE, "low_soc"
    if state == ASSIST and reason == "fatigue" and sof > cfg.sof.med and soc >= cfg.soc.low:
        return ASSIST, "fatigue"
    if state == GENERATE and reason == "low_soc" and soc < cfg.soc.med and sof <= cfg.sof.med:
        return GENERATE, "low_soc"
    return IDLE, ""


class AggressiveStrategy:
    """Fig. 3 as a controller; no terrain preview."""

    name = "aggressive"
    sees_route = False

    def __init__(self, config: AggressiveConfig | None = None) -> None:
        self.config = config or AggressiveConfig()
        self.rider_state = PEDAL
        self.motor_state, self.motor_reason = IDLE, ""
        self._force = 0.0
        self._assist = self._regen_vmax = 0.0

    def reset(self, ctx: StrategyContext) -> None:
        p, cfg = ctx.params, self.config
        self.rider_state = PEDAL
        self.motor_state, self.motor_reason = IDLE, ""
        self._force = (
            cfg.rider_force_n
            if cfg.rider_force_n is not None
            else float(pedal_force_n(p.rider.p_max_w, p.drivetrain.preferred_cadence_radps, p))
        )
        self._assist = cfg.p_assist_w if cfg.p_assist_w is not None else p.motor.p_motoring_max_w
        self._regen_vmax = (
            cfg.p_regen_vmax_w if cfg.p_regen_vmax_w is not None else p.motor.p_regen_max_w
        )

    def control(self, obs: Observation) -> Command:
        cfg = self.config
        self.rider_state = next_rider_state(self.rider_state, obs.v_mps, obs.sof, cfg)
        self.motor_state, self.motor_reason = next_motor_state(
            self.motor_state, self.motor_reason, obs.v_mps, obs.sof, obs.soc, cfg
        )
        force = self._force if self.rider_state == PEDAL else 0.0
        if self.motor_state == ASSIST:
            p_em = self._assist
        elif self.motor_state == GENERATE:
            p_em = -(self._regen_vmax if self.motor_reason == "vmax" else cfg.p_recharge_w)
        else:
            p_em = 0.0
        return Command(
            f_rider_n=force,
            p_em_w=p_em,
            rest=self.rider_state == REST,
            mode=f"{self.rider_state}/{self.motor_state}",
        )
