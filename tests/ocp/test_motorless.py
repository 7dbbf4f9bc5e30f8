"""A bicycle without a motor (neither motoring nor regenerating): the NLP plans it like any
other, its motor controls fixed at zero in every interval."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ebike_ocp.checks.reintegration import integrate_plan
from ebike_ocp.ocp import ipopt
from ebike_ocp.ocp.settings import OcpSettings
from ebike_ocp.ocp.solve import solve_route, solver_options
from ebike_ocp.params import Params
from ebike_ocp.params.riders import load_rider
from ebike_ocp.routes import Route

BARE = {"motor": {"p_motoring_max_w": 0.0, "p_regen_max_w": 0.0}}


def test_the_climb_without_a_motor_is_planned(climb_route: Route) -> None:
    """The trained amateur alone up mt-tam-climb: the refined mesh's windows failed to take
    a step (IPOPT took the fixed motor controls out of the problem; restoration failed at
    the first iteration), then the whole refined mesh after 90 s; now it converges in a few
    seconds, the motor never used, the charge untouched, and the plan rides again as
    planned."""
    p = load_rider("trained-amateur").apply(Params()).replace(**BARE)
    res = solve_route(climb_route, p, OcpSettings())
    plan = res.plan
    assert plan.converged and plan.summary["status"] == "locally_optimal"
    assert np.max(np.abs(plan.column("p_em_w"))) == 0.0
    # the charge untouched but for the relaxed bounds of IPOPT (2e-8 measured)
    assert np.max(np.abs(plan.column("soc") - p.initial.soc)) < 1e-6
    assert 3600.0 < plan.travel_time_s < 3800.0  # 1:01:28: the same rider with the motor 0:29:30
    # ridden again under its controls on its own mesh's road (RK4 at 2 m): -0.43 %, as with a
    # 1 W motor (an hour's ride of the critical-power rider on its fatigue limit; the
    # default century's plan -0.20 %, the climb's with the motor, under 30 min, -0.03 %)
    assert integrate_plan(plan, p, road=res.mesh.road()).travel_time_rel_error < 0.006


def test_only_a_bicycle_without_a_motor_has_its_options() -> None:
    """The relaxed fixed variables only where both motor limits are 0: every e-bike's NLP
    keeps IPOPT's default treatment (its plans the same to the bit)."""
    bare = Params().replace(**BARE)
    for p, relaxed in ((bare, True), (Params(), False),
                       (Params().replace(motor={"p_regen_max_w": 0.0}), False),
                       (Params().replace(motor={"p_motoring_max_w": 0.0}), False)):
        assert ipopt.motorless(p) == relaxed
        for opts in solver_options(p, OcpSettings()):
            assert ("fixed_variable_treatment" in opts) == relaxed


@pytest.mark.slow  # the climb's fastest plan and its target-time solve, about 8 s
def test_a_target_time_without_a_motor_is_planned(tmp_path: Path, climb_route: Route) -> None:
    """The least-effort ride within 1:10:00 on the climb: its solve failed as the fastest's
    did (Restoration_Failed at the first iteration)."""
    from ebike_ocp.cli import main

    bare = tmp_path / "bare.toml"
    bare.write_text("[motor]\np_motoring_max_w = 0.0\np_regen_max_w = 0.0\n")
    out = tmp_path / "goal"
    assert main(["optimize", "mt-tam-climb", "--params", str(bare), "--target-time",
                 "1:10:00", "--out", str(out), "-q"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "locally_optimal" and s["travel_time_s"] <= 4200.0 + 1.0
