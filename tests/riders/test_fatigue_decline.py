"""Durable long-ride power (issue 23, item 2): the late decline of model/fatigue_decline.py, its
numpy and CasADi evaluations, its wiring into the CP rider, and the presets' and fitted riders'
curves."""

from __future__ import annotations

import dataclasses
import json

import casadi as ca
import numpy as np
import pytest

from ebike_ocp.cli import main
from ebike_ocp.errors import InputError
from ebike_ocp.model import critical_power as cpm
from ebike_ocp.model.fatigue_decline import late_cp_drop_w, late_decline_w
from ebike_ocp.params.cp_rider import CpRider
from ebike_ocp.params.riders import RIDER_PRESETS, rider_from_mapping

H = 3600.0
TA = RIDER_PRESETS["trained-amateur"].cp


def test_the_cp_rider_carries_the_late_term() -> None:
    """model/critical_power.py adds it to both long-ride functions, with the running-mean
    relation between them."""
    off = dataclasses.replace(TA, late_decline_w=0.0)
    for T in (H, 8 * H, 24 * H):
        assert float(cpm.cp_at_time_w(T, off) - cpm.cp_at_time_w(T, TA)) == pytest.approx(
            float(late_cp_drop_w(T, TA)), rel=1e-12)
        assert float(cpm.pd_decline_w(T, TA) - cpm.pd_decline_w(T, off)) == pytest.approx(
            float(late_decline_w(T, TA)), rel=1e-12)
    t = np.linspace(0.0, 24 * H, 200001)
    cp = np.asarray(cpm.cp_at_time_w(t, TA))
    mean = np.concatenate([[cp[0]], np.cumsum(0.5 * (cp[1:] + cp[:-1]) * np.diff(t))[:] / t[1:]])
    assert mean[-1] == pytest.approx(float(cpm.mean_cp_w(24 * H, TA)), rel=1e-6)
    assert np.all(np.diff(cp) <= 1e-12)  # CP(t) nonincreasing


def test_the_mean_decline_is_the_running_mean_of_the_cp_drop() -> None:
    t = np.linspace(0.0, 30 * H, 300001)
    c = late_cp_drop_w(t, TA)
    running = np.concatenate([[0.0], np.cumsum(0.5 * (c[1:] + c[:-1]) * np.diff(t))])
    for T in (600.0, H, 3 * H, 8 * H, 24 * H):
        i = int(np.searchsorted(t, T))
        assert late_decline_w(t[i], TA) == pytest.approx(running[i] / t[i], rel=1e-6, abs=1e-9)
    assert np.all(np.diff(c) >= 0.0)  # CP(t) stays nonincreasing
    assert c[0] == 0.0 and late_cp_drop_w(1e7, TA) == pytest.approx(TA.late_decline_w)


def test_hand_values_and_the_small_duration_series() -> None:
    # x = T / tau = 1: D2 = B (1 - (2 - 3/e)) = B (3/e - 1); c = B (1 - 2/e)
    b, tau = TA.late_decline_w, TA.late_decline_time_s
    assert late_decline_w(tau, TA) == pytest.approx(b * (3 / np.e - 1), rel=1e-12)
    assert late_cp_drop_w(tau, TA) == pytest.approx(b * (1 - 2 / np.e), rel=1e-12)
    # either side of the switch to the series the two forms agree
    x = np.array([0.999e-3, 1.001e-3]) * tau
    d = late_decline_w(x, TA)
    assert d[1] / d[0] == pytest.approx((1.001 / 0.999) ** 2, rel=1e-4)
    assert late_decline_w(0.0, TA) == 0.0
    # a rider without the fields (a duck-typed curve) has no late term
    assert late_decline_w(24 * H, object()) == 0.0


def test_casadi_and_numpy_agree() -> None:
    t = ca.SX.sym("t")
    f = ca.Function("f", [t], [late_decline_w(t, TA), late_cp_drop_w(t, TA)])
    for T in (60.0, H, 5 * H, 24 * H):
        d, c = (float(v) for v in f(T))
        assert d == pytest.approx(late_decline_w(T, TA), rel=1e-12)
        assert c == pytest.approx(late_cp_drop_w(T, TA), rel=1e-12)


@pytest.mark.parametrize("name", ["recreational", "trained-amateur", "elite"])
def test_every_preset_holds_at_most_78_pct_at_8_h_and_67_pct_at_24_h(name: str) -> None:
    r = RIDER_PRESETS[name].cp
    pd = {h: float(cpm.power_duration_w(h * H, r)) / r.cp_w for h in (1, 4, 8, 24)}
    assert pd[8] <= 0.78 and pd[24] <= 0.67, pd
    # the tested hour hardly moves: within 1 % of the OmPD curve without the late term
    off = dataclasses.replace(r, late_decline_w=0.0)
    assert pd[1] == pytest.approx(float(cpm.power_duration_w(H, off)) / r.cp_w, abs=0.01)
    # and the 8 h power is not absurdly low: 65-80 % of CP (Ironman legs 70-75 % of FTP)
    assert pd[8] >= 0.65


@pytest.mark.parametrize("name", ["recreational", "trained-amateur", "elite"])
def test_the_presets_sources_state_the_models_own_curve(name: str) -> None:
    spec = RIDER_PRESETS[name]
    r = spec.cp
    assert r is not None
    a_alone = dataclasses.replace(r, late_decline_w=0.0)
    r4 = float(cpm.power_duration_w(4 * H, a_alone) / cpm.power_duration_w(H, a_alone))
    r8, r24 = (float(cpm.power_duration_w(h * H, r)) / r.cp_w for h in (8, 24))
    assert f"4-h power is {r4:.0%} of the 1-h power" in spec.sources["decline_w"]
    late = spec.sources["late_decline_w"]
    assert f"B = {r.late_decline_w / r.cp_w:.2f} x CP" in late
    assert f"for 8 h is {r8:.0%} and for 24 h {r24:.0%} of CP" in late


def test_a_rider_file_without_the_term_scales_it_with_cp() -> None:
    spec = rider_from_mapping({"mass_kg": 70, "cp_w": 400}, origin="t", default_name="t")
    assert spec.cp is not None
    assert spec.cp.late_decline_w == pytest.approx(400 * TA.late_decline_w / TA.cp_w)
    assert "late_decline_w" in spec.sources and "x CP" in spec.sources["late_decline_w"]
    # a fitted-like rider (A and B as the fit sets them) meets the bounds too
    pd8 = float(cpm.power_duration_w(8 * H, spec.cp)) / 400
    assert pd8 <= 0.78


def test_the_late_term_is_validated() -> None:
    with pytest.raises(InputError, match="late_decline_w"):
        CpRider(cp_w=200.0, late_decline_w=90.0)
    with pytest.raises(InputError, match="late_decline_time_s"):
        CpRider(late_decline_time_s=60.0)


def test_rider_show_json_prints_cp_and_the_curve_from_1_s_to_24_h(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["rider", "show", "elite", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["cp_w"] == 400.0 and data["parameters"]["late_decline_w"] == 124.0
    pts = np.array(data["power_duration"])
    assert pts[0, 0] == 1.0 and pts[-1, 0] == 86400.0
    assert np.all(np.diff(pts[:, 1]) < 0.0)  # the curve falls with duration
    assert pts[-1, 1] / 400.0 <= 0.67
