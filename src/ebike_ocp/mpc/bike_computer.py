"""What a rider's bike computer shows a rule-based strategy: the MPC's information, no more.

:class:`BikeComputer` wraps any simulator strategy. The strategy sees the speed, the battery's
SOC, the grade (from a GPS head unit's elevation), the cadence and gear and the motor's
temperature (the drive reports it over the bus) as before, but not the rider's true state of
fatigue, his true force limit or the true wind:

- SOF and F_max are the paper's estimate (:class:`~ebike_ocp.mpc.estimator.SofEstimator` with
  the nominal rider, the one the MPC and the DP table use), run on the power meter's reading
  of the pedal force (what the rider delivered: the request, clipped at his true limit);
- the headwind is 0: no bike computer measures it (the MPC plans with the route's wind model
  only where a scenario's forecast gives one, and learns the rest from the power balance).

So a comparison rides every strategy with the same information: a rule that fatigues the rider
past his limit because it trusted an estimate pays for it in the ride, as the MPC would.
"""

from __future__ import annotations

from ebike_ocp.model import pedal_force_n, power_limit_force_n
from ebike_ocp.mpc.estimator import SofEstimator
from ebike_ocp.params import Params
from ebike_ocp.sim.strategy import Command, Observation, StrategyContext


class BikeComputer:
    """``inner`` riding on a bike computer's view (see the module docstring).

    In the MPC's plant (:class:`~ebike_ocp.mpc.plant.PlantRider`) the power meter's reading
    arrives through :meth:`measure`; in the plain simulator the wrapper reads it itself."""

    hides_true_sof = True

    def __init__(self, inner: object, nominal: Params) -> None:
        self.inner = inner
        self.nominal = nominal
        self.name = getattr(inner, "name", "strategy")
        self.sees_route = bool(getattr(inner, "sees_route", False))

    def reset(self, ctx: StrategyContext) -> None:
        self.estimator = SofEstimator(self.nominal.rider, sof0=self.nominal.initial.sof,
                                      factor_levels=None)
        self.cad_floor = float(ctx.cadence.cadence(self.nominal.limits.v_min_mps))
        self._metered = False  # a plant feeds the power meter's readings (measure)
        # (the ignore below: the inner strategy is any Strategy; its protocol has no reset)
        self.inner.reset(ctx)  # type: ignore[attr-defined]

    def measure(self, f_delivered_n: float, f_requested_n: float, cadence_radps: float) -> None:
        """Power meter reading (delivered pedal force) of the step just commanded."""
        self._metered = True
        self.estimator.measure(f_delivered_n, f_requested_n, cadence_radps,
                               power_limit_force_n(cadence_radps, self.nominal))

    def control(self, obs: Observation) -> Command:
        sof = self.estimator.advance(obs.t_s)
        omega = obs.cadence_radps
        # (built field by field: dataclasses.replace costs as much as the estimator's step)
        seen = Observation(obs.t_s, obs.x_m, obs.v_mps, min(sof, 1.0), obs.soc, obs.grade, 0.0,
                           omega, obs.gear_ratio, self.estimator.f_max_n(omega), obs.route,
                           obs.motor_temp_c)
        # (the ignore below: likewise control: the Strategy protocol does not declare it)
        cmd = self.inner.control(seen)  # type: ignore[attr-defined]
        if self._metered:
            return cmd
        # the power meter: the force the rider delivers, the request clipped at his limit
        if cmd.f_rider_n is not None:
            f_req = max(float(cmd.f_rider_n), 0.0)
        elif cmd.p_rider_w is not None and cmd.p_rider_w > 0.0:
            f_req = float(pedal_force_n(float(cmd.p_rider_w), max(omega, self.cad_floor),
                                        self.nominal))
        else:
            f_req = 0.0
        # a request beyond the rider's power limit is his power limit (it says nothing of
        # his fatigue); what he delivers is that, clipped at his true force limit
        f_pow = power_limit_force_n(omega, self.nominal)
        f_req = min(f_req, f_pow)
        delivered = min(f_req, obs.f_max_n)
        self.estimator.measure(delivered, f_req, omega, f_pow)
        return cmd

    def __getattr__(self, name: str) -> object:  # the inner strategy's figures (levels, ...)
        if name == "inner":
            raise AttributeError(name)
        return getattr(self.inner, name)
