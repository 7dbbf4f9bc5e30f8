"""The DP feedback table as a closed-loop controller (the paper's proposal): look up the
control from the measured speed and SOC and the estimated SOF."""

from __future__ import annotations

import math
from typing import Any

from ebike_ocp.model import pedal_force_n, power_limit_force_n, rider_force_limit_n
from ebike_ocp.mpc.estimator import SofEstimator
from ebike_ocp.params import Params
from ebike_ocp.sim import Command, Observation, StrategyContext


class DPTableStrategy:
    """The DP feedback table as the paper proposes it: look up the control for the segment
    from the measured speed and SOC and the *estimated* SOF (the paper's estimator: the nominal
    rider's fatigue model on the measured force), and hold it until the next look-up.

    Look-ups happen at each new segment and every ``redecide_s`` within one. As for the MPC,
    the rider is never asked for more than ``rider_margin`` of the F_max the estimate implies,
    and where the table has no feasible decision (a state the nominal model says cannot finish,
    e.g. a rider slower than the table assumed on a climb) the motor gives full assist while
    the battery lasts and the rider rides at that cap: the table's best guess of survival.
    No regeneration below ``min_regen_speed_mps``.
    """

    sees_route = True
    hides_true_sof = True

    def __init__(self, table: Any, nominal: Params, name: str = "dp-table",
                 redecide_s: float = 2.0, rider_margin: float = 0.99,
                 min_regen_speed_mps: float = 4.0) -> None:
        self.redecide_s = redecide_s
        self.min_regen_speed_mps = min_regen_speed_mps
        self.rider_margin = rider_margin
        self.table = table
        self.nominal = nominal
        self.name = name

    def reset(self, ctx: StrategyContext) -> None:
        self.estimator = SofEstimator(self.nominal.rider, sof0=self.nominal.initial.sof,
                                      factor_levels=None, params=self.nominal)
        self.cad_floor = float(ctx.cadence.cadence(self.nominal.limits.v_min_mps))
        self._segment = -1
        self._t_decided = -math.inf
        self._dec: Any = None

    def measure(self, f_delivered_n: float, f_requested_n: float, cadence_radps: float) -> None:
        self.estimator.measure(f_delivered_n, f_requested_n, cadence_radps,
                               power_limit_force_n(cadence_radps, self.nominal))

    def control(self, obs: Observation) -> Command:
        sof = self.estimator.advance(obs.t_s)
        seg = self.table.segment_of(obs.x_m)
        # look up at every new segment, and again every few seconds within one (a bicycle that
        # has slowed or stopped inside a segment needs a new decision, not the held one)
        if seg != self._segment or obs.t_s - self._t_decided >= self.redecide_s:
            self._segment = seg
            self._t_decided = obs.t_s
            try:  # the table's SOF axis ends at 1
                self._dec = self.table(obs.x_m, max(obs.v_mps, self.nominal.limits.v_min_mps),
                                       min(sof, 1.0), obs.soc)
            except (IndexError, ValueError):
                self._dec = None
        omega = max(obs.cadence_radps, self.cad_floor)
        f_cap = rider_force_limit_n(self.rider_margin * self.estimator.f_max_n(omega), omega,
                                    self.nominal)
        dec = self._dec
        if dec is None:
            p_em = self.nominal.motor.p_motoring_max_w if obs.soc > 0.0 else 0.0
            return Command(f_rider_n=max(f_cap, 0.0), p_em_w=p_em,
                           mode="dp: no feasible decision")
        f_req = (float(pedal_force_n(dec.p_rider_w, omega, self.nominal))
                 if dec.p_rider_w > 0 else 0.0)
        p_em = dec.p_em_w
        if p_em < 0.0 and obs.v_mps < self.min_regen_speed_mps:
            # a held decision to regenerate (the table expected the segment to run downhill
            # faster) must not brake a slow bicycle to a standstill on the real road
            p_em = 0.0
        return Command(f_rider_n=min(f_req, max(f_cap, 0.0)), p_em_w=p_em,
                       brake_n=dec.brake_n, mode="dp")
