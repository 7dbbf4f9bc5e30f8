"""The rider and motor interfaces: the paper's models through them, selection by name, and a
second rider model that plugs in by registration alone (NLP, DP, simulator and checks)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import pytest

from ebike_ocp.errors import InputError
from ebike_ocp.model import (
    MOTOR_MODELS,
    RIDER_MODELS,
    ForceFatigueRider,
    HubMotor,
    RiderModel,
    crank_power_w,
    dsof_dt_per_s,
    dynamic_force_limit_n,
    equilibrium_sof,
    motor_model,
    pedal_force_n,
    register_rider_model,
    rider_model,
)
from ebike_ocp.model.backend import fmax
from ebike_ocp.params import (
    Params,
    RiderParameters,
    load_params,
    params_to_toml,
    register_rider_parameters,
)
from ebike_ocp.params.components import param

P = Params()


def test_the_paper_models_are_the_defaults() -> None:
    assert isinstance(rider_model(P), ForceFatigueRider)
    assert isinstance(motor_model(P), HubMotor)
    assert set(RIDER_MODELS) >= {"force-fatigue"} and set(MOTOR_MODELS) >= {"hub"}
    assert P.to_dict()["rider"]["model"] == "force-fatigue"
    assert P.to_dict()["motor"]["model"] == "hub"


def test_force_fatigue_rider_is_the_papers_equations() -> None:
    r = rider_model(P)
    sof, pr, cad = np.array([0.0, 0.3, 0.9]), np.array([100.0, 300.0, 450.0]), 9.0
    f = pedal_force_n(pr, cad, P)
    assert np.array_equal(r.dsof_dt_per_s(sof, pr, cad), dsof_dt_per_s(sof, f, P.rider))
    assert np.array_equal(r.max_pedal_force_n(sof, cad), dynamic_force_limit_n(sof, cad, P.rider))
    assert r.max_crank_power_w(sof, cad) == pytest.approx(
        crank_power_w(dynamic_force_limit_n(sof, cad, P.rider), cad, P))
    assert float(r.equilibrium_sof(300.0, cad)) == pytest.approx(
        equilibrium_sof(float(pedal_force_n(300.0, cad, P)), P.rider))
    # the available-power relation inverted returns the state
    p_lim = r.max_crank_power_w(0.4, cad)
    assert float(r.sof_at_limit(p_lim, cad)) == pytest.approx(0.4)
    # the DP's exact step against a fine midpoint integration of the same rate
    s = 0.2
    for _ in range(2000):
        s = r.sof_step(s, 350.0, cad, 0.01)
    assert float(r.sof_after(0.2, 350.0, cad, 20.0)) == pytest.approx(s, abs=1e-6)
    # the sustainable power drives the rider to the state where it is exactly his limit
    p_sus = r.sustainable_power_w(cad)
    sof_eq = float(r.equilibrium_sof(p_sus, cad))
    assert 0.0 < sof_eq < 1.0
    assert float(r.limit_margin(sof_eq, p_sus, cad)) == pytest.approx(0.0, abs=1e-6)


def test_the_model_name_round_trips_and_an_unknown_one_is_an_error(tmp_path) -> None:
    f = tmp_path / "p.toml"
    f.write_text(params_to_toml(P))
    assert 'model = "force-fatigue"' in f.read_text()
    assert load_params(f) == P
    f.write_text('[rider]\nmodel = "no-such-rider"\n')
    with pytest.raises(InputError, match=r"rider\.model .no-such-rider."):
        load_params(f)


# --- a second rider model, registered here: a toy power balance (not a physiological model)


@register_rider_parameters
@dataclass(frozen=True)
class ToyRider(RiderParameters):
    """Test only: a reservoir W' drained above CP and refilled below it at the same rate."""

    model: ClassVar[str] = "test-toy"
    identified_fields: ClassVar[tuple[str, ...]] = ("cp_w", "w_prime_j")
    mass_kg: float = param(81.6, "test", lo=0.0, lo_open=True)
    p_max_w: float = param(500.0, "test", lo=0.0, lo_open=True)
    cp_w: float = param(250.0, "test", lo=0.0, lo_open=True)
    w_prime_j: float = param(20000.0, "test", lo=0.0, lo_open=True)


@register_rider_model
class ToyRiderModel(RiderModel):
    name = "test-toy"
    state_meaning = "SOF = 1 - W'bal / W'"
    affine_in_sof = True

    def dsof_dt_per_s(self, sof: Any, p_rider_w: Any, cadence_radps: Any,
                      elapsed_s: Any = None) -> Any:
        return (p_rider_w - self.rider.cp_w) / self.rider.w_prime_j + 0.0 * sof

    def max_crank_power_w(self, sof: Any, cadence_radps: Any, elapsed_s: Any = None) -> Any:
        # CP when empty, up to P_max fresh
        return self.rider.cp_w + (self.rider.p_max_w - self.rider.cp_w) * fmax(1.0 - sof, 0.0)

    def sustainable_power_w(self, cadence_radps: float) -> float:
        return float(self.rider.cp_w)

    def sof_at_limit(self, p_rider_w: Any, cadence_radps: Any, elapsed_s: Any = None) -> Any:
        return 1.0 - (p_rider_w - self.rider.cp_w) / (self.rider.p_max_w - self.rider.cp_w)

    def sof_after(self, sof0: Any, p_rider_w: Any, cadence_radps: Any, dt_s: Any) -> Any:
        return sof0 + dt_s * self.dsof_dt_per_s(sof0, p_rider_w, cadence_radps)


TOY = dataclasses.replace(P, rider=ToyRider())


def test_a_second_rider_model_is_selected_by_name() -> None:
    p = Params().replace(rider={"model": "test-toy", "cp_w": 200.0})
    assert isinstance(p.rider, ToyRider) and p.rider.cp_w == 200.0
    assert isinstance(rider_model(p), ToyRiderModel)
    assert p.to_dict()["rider"]["model"] == "test-toy"


def test_a_second_rider_model_rides_in_every_method() -> None:
    from ebike_ocp.checks.reintegration import constraint_report
    from ebike_ocp.dp import DPSettings, solve_route_dp
    from ebike_ocp.ocp import OcpSettings, solve_route
    from ebike_ocp.routes import Route
    from ebike_ocp.sim import SimSettings, simulate
    from ebike_ocp.sim.strategies import EvenPacingStrategy

    route = Route.from_profile([0.0, 1000.0, 2000.0], [0.0, 40.0, 40.0], name="toy", step_m=10.0)
    nlp = solve_route(route, TOY, OcpSettings(dx_m=100.0))
    assert nlp.plan.summary["status"] == "locally_optimal"
    assert constraint_report(nlp.plan, TOY) == dict.fromkeys(constraint_report(nlp.plan, TOY), 0.0)
    t = nlp.plan.table
    # the toy rider's own limit binds somewhere, and he never goes above P_max
    assert (t["p_rider_w"] <= TOY.rider.p_max_w + 1e-6).all()
    assert t["sof"].max() > 0.1
    dp = solve_route_dp(route, TOY, DPSettings(dx_m=125.0))
    assert dp.plan.travel_time_s == pytest.approx(nlp.plan.travel_time_s, rel=0.05)
    sim = simulate(route, TOY, EvenPacingStrategy(), SimSettings())
    assert sim.finished


def test_every_rider_model_states_its_power_duration_curve() -> None:
    """summary.json's curve comes from the model (RiderModel.fresh_power_for_duration_w): the
    paper's rider's is the constant power whose closed-form time to exhaustion is the duration
    (capped by P_max, floored by the sustainable power); the CP rider's is its own curve."""
    from ebike_ocp.model.critical_power import power_duration_w
    from ebike_ocp.model.fatigue import time_to_exhaustion_s
    from ebike_ocp.params.riders import load_rider

    paper = rider_model(P)
    omega, lc = P.drivetrain.preferred_cadence_radps, P.bike.crank_length_m
    curve = [paper.fresh_power_for_duration_w(d) for d in (5.0, 60.0, 600.0, 3600.0, 14400.0)]
    assert curve == sorted(curve, reverse=True)
    assert curve[0] == P.rider.p_max_w  # 500 W lasts longer than 5 s
    assert curve[-1] == pytest.approx(paper.sustainable_power_w(omega), rel=1e-6)
    w = paper.fresh_power_for_duration_w(420.0)  # 497.2 W: between P_max and the sustainable
    assert curve[-1] < w < P.rider.p_max_w
    assert time_to_exhaustion_s(w, P.rider, omega, lc) == pytest.approx(420.0, rel=1e-3)
    cp = load_rider("trained-amateur").apply(P)
    assert rider_model(cp).fresh_power_for_duration_w(1200.0) == pytest.approx(
        float(power_duration_w(1200.0, cp.rider)))


def test_a_model_without_a_power_duration_curve_reports_none() -> None:
    """summary.json's curve is optional: the toy model states none (no crash, an empty list)."""
    from ebike_ocp.riders.summary import power_duration_pairs

    toy = Params().replace(rider={"model": "test-toy"})
    with pytest.raises(NotImplementedError):
        rider_model(toy).fresh_power_for_duration_w(60.0)
    assert power_duration_pairs(toy, 600.0) == []
    assert len(power_duration_pairs(P, 600.0)) > 3  # the paper's rider states one
