"""Infeasibility in words: the speed-floor bound and the highest feasible final SOC."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ebike_ocp.checks.feasibility import speed_floor_shortfall
from ebike_ocp.cli import main
from ebike_ocp.params import Params
from ebike_ocp.routes import Route

WEAK = {"rider": {"p_max_w": 100.0}, "motor": {"p_motoring_max_w": 0.0}}


def _ramp(length_m: float, rise_m: float, flat_m: float = 500.0) -> Route:
    d = np.array([0.0, flat_m, flat_m + length_m, 2 * flat_m + length_m])
    e = np.array([0.0, 0.0, rise_m, rise_m])
    return Route.from_profile(d, e, name="ramp", smoothing_window_m=0.0)


def test_a_long_climb_beyond_rider_and_motor_is_found_with_its_km() -> None:
    weak = Params().replace(**WEAK)
    short = speed_floor_shortfall(_ramp(2000.0, 400.0), weak)  # 20 % for 2 km
    assert short is not None
    assert 0.4 <= short.start_km <= 0.6 and 2.4 <= short.end_km <= 2.6
    assert short.grade == pytest.approx(0.2, abs=0.02)
    # 100.6 kg x 9.81 x (0.2 + 0.0032) / 1.02 at 1 m/s is about 197 W, less the kinetic energy
    assert 180.0 < short.need_w < 200.0 and short.available_w == pytest.approx(95.0)
    assert "from km 0.50 to km 2.50" in short.describe(weak)


def test_a_short_ramp_ridden_on_momentum_is_not_flagged() -> None:
    # 5 m up over 20 m needs 4.9 kJ; arriving at 14 m/s brings 9.8 kJ
    weak = Params().replace(**WEAK)
    assert speed_floor_shortfall(_ramp(20.0, 5.0), weak) is None
    # the same ramp 100 m high is not
    assert speed_floor_shortfall(_ramp(400.0, 100.0), weak) is not None


def test_default_bicycle_holds_the_floor_on_the_bundled_climb(climb_route: Route) -> None:
    assert speed_floor_shortfall(climb_route, Params()) is None


def test_cli_refuses_before_solving_with_exit_3(tmp_path: Path, capsys, monkeypatch) -> None:
    import ebike_ocp.ocp.solve as ocp_solve

    monkeypatch.setattr(ocp_solve, "solve_mesh", lambda *a, **k: pytest.fail("solved"))
    route = tmp_path / "steep.csv"
    route.write_text("distance_m,elevation_m\n0,0\n500,0\n2500,400\n3000,400\n")
    params = tmp_path / "weak.toml"
    params.write_text("[rider]\np_max_w = 100\n[motor]\np_motoring_max_w = 0\n")
    code = main(["optimize", str(route), "--params", str(params), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 3 and err.count("\n") == 1
    assert "holding the minimum speed" in err and "rider.p_max_w 100 W" in err
    assert not (tmp_path / "o").exists()


def test_unreachable_final_soc_names_the_highest_feasible(tmp_path: Path, capsys) -> None:
    route = tmp_path / "flat.csv"
    route.write_text("distance_m,elevation_m\n0,0\n500,0\n1000,0\n")
    params = tmp_path / "p.toml"
    params.write_text("[initial]\nsoc = 0.4\n")
    code = main(["optimize", str(route), "--params", str(params), "--soc-final", "1.0",
                 "--dx", "100", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 3 and "the battery cannot end at SOC >= 1" in err
    found = float(err.split("highest final SOC found feasible is ")[1].split()[0])
    assert 0.4 < found < 1.0
    # and that value is feasible
    code = main(["optimize", str(route), "--params", str(params), "--soc-final",
                 f"{found - 0.001:.3f}", "--dx", "100", "--out", str(tmp_path / "o2")])
    assert code == 0, capsys.readouterr().err


def _no_motor(rider: str) -> Params:
    from ebike_ocp.params.riders import RIDER_PRESETS

    return RIDER_PRESETS[rider].apply(Params()).replace(motor={"p_motoring_max_w": 0.0})


def test_a_climb_beyond_the_riders_sustained_power_is_found_with_its_km() -> None:
    """1.2 km at 30 % without a motor: 20 minutes at 1 m/s, within P_max (750 W) at every
    moment but far above what the recreational rider averages over 20 minutes."""
    from ebike_ocp.checks.feasibility import SustainedPowerShortfall, peak_power_shortfall

    p = _no_motor("recreational")
    ramp = _ramp(1200.0, 360.0, flat_m=300.0)
    assert peak_power_shortfall(ramp, p) is None  # the bound of P_max alone passes it
    short = speed_floor_shortfall(ramp, p)
    assert isinstance(short, SustainedPowerShortfall)
    assert 0.2 <= short.start_km <= 0.35 and short.end_km >= 1.45
    assert short.grade == pytest.approx(0.3, abs=0.02)
    assert short.duration_s == pytest.approx(1000 * (short.end_km - short.start_km), rel=1e-6)
    # the rider's 20-minute power from the curve: CP 170 W plus W' / 1,200 s, about 181 W
    assert 175.0 < short.rider_w < 190.0 and short.motor_w == 0.0
    assert short.need_w > 270.0 and short.available_w < 0.5 * (short.need_w + 180.0)
    text = short.describe(p)
    assert "takes up to 20 min" in text and "power-duration curve" in text
    assert "motor at most 0 W (motor.p_motoring_max_w)" in text


def test_the_battery_bounds_the_motor_on_a_long_climb() -> None:
    """8 km at 30 %: the 800 W motor would do, its 250 Wh over 2 h 17 min do not."""
    from ebike_ocp.params.riders import RIDER_PRESETS

    p = RIDER_PRESETS["recreational"].apply(Params())
    short = speed_floor_shortfall(_ramp(8000.0, 2400.0, flat_m=300.0), p)
    assert short is not None and getattr(short, "battery_bound", False)
    assert "the battery's 250 Wh over 137 min" in short.describe(p)


@pytest.mark.parametrize(("grade", "feasible"), [(0.25, True), (0.32, False)])
def test_the_sustained_bound_never_refuses_what_the_nlp_rides(grade: float,
                                                             feasible: bool) -> None:
    """2 km without a motor, the trained amateur: at 25 % (the energy needed 0.87 of the
    bound) the NLP rides it and the check passes; at 32 % (1.1 of it) the check refuses, and
    the NLP finds no ride either. (At 27 %, 0.93 of the bound, the NLP still rides it: the
    bound is close to the model's own limit.)"""
    from ebike_ocp.ocp.solve import solve_route

    p = _no_motor("trained-amateur")
    ramp = _ramp(2000.0, 2000.0 * grade, flat_m=300.0)
    short = speed_floor_shortfall(ramp, p)
    assert (short is None) == feasible
    assert solve_route(ramp, p, raise_on_failure=False).plan.converged == feasible


def test_a_drive_that_cannot_regenerate_has_only_its_starting_charge() -> None:
    """2.9 km at 30 % on the EU pedelec (no regeneration, 482 Wh), the recreational rider:
    started full the motor's peak and battery would hold the floor, started at 10 % its 48 Wh
    do not, and the check says so before any solve (it bounded the motor by the full battery
    and let the NLP find no ride, with no km in its words). A drive that regenerates may fill
    its battery before a climb: its whole capacity stays the bound."""
    from ebike_ocp.checks.feasibility import SustainedPowerShortfall
    from ebike_ocp.params import with_ebike
    from ebike_ocp.params.riders import RIDER_PRESETS

    p = with_ebike(RIDER_PRESETS["recreational"].apply(Params()), "eu-pedelec")
    ramp = _ramp(3000.0, 900.0, flat_m=300.0)
    assert speed_floor_shortfall(ramp, p) is None
    low = p.replace(initial={"soc": 0.1})
    short = speed_floor_shortfall(ramp, low)
    assert isinstance(short, SustainedPowerShortfall) and short.battery_bound
    assert short.battery_wh == pytest.approx(0.1 * 482.0, rel=0.01)  # the class's 482 Wh
    assert "48 Wh at its starting charge, initial.soc 0.1" in short.describe(low)
    regen = low.replace(motor={"p_regen_max_w": 250.0})
    assert speed_floor_shortfall(ramp, regen) is None
