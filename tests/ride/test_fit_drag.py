"""CdA and Crr by the virtual-elevation method: recovered from synthetic rides of known drag
over a real road (with braking and a gusty stretch left out), refused without power or
elevation, and the CLI's JSON and parameter file."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from ebike_ocp.cli import main
from ebike_ocp.errors import InputError
from ebike_ocp.model import elevation_change_from_energy_m, resistance_force_n
from ebike_ocp.params import Params, load_params
from ebike_ocp.ride.fit_drag import Estimate, fit_drag, params_for_mass, with_drag
from ebike_ocp.ride.recording import read_recording

from .conftest import MASS_KG, ride_file


@pytest.mark.parametrize(("cda", "crr"), [(0.32, 0.0045), (0.25, 0.003), (0.40, 0.006)])
def test_known_drag_is_recovered_on_a_real_road(century_route, tmp_path: Path,
                                                paper: Params, cda: float, crr: float) -> None:
    fit = fit_drag([read_recording(ride_file(century_route, tmp_path, cda, crr))], MASS_KG,
                   paper)
    assert abs(fit.cda.value / cda - 1.0) < 0.03
    assert abs(fit.crr.value / crr - 1.0) < 0.15
    assert fit.excluded_s["braking"] > 0  # the descent's braking was found and left out
    lo, hi = fit.cda.ci95
    assert lo < fit.cda.value < hi and hi - lo < 0.1 * cda
    assert fit.rms_m < 0.5


def test_a_gusty_stretch_is_left_out(century_route, tmp_path: Path, paper: Params) -> None:
    def gust(x_m: float) -> float:
        return 5.0 if 20000.0 < x_m < 24000.0 else 0.0

    path = ride_file(century_route, tmp_path, 0.32, 0.0045, headwind=gust)
    fit = fit_drag([read_recording(path)], MASS_KG, paper)
    assert fit.excluded_s["outlier_segments"] > 300
    assert abs(fit.cda.value / 0.32 - 1.0) < 0.03


def test_virtual_elevation_step_is_the_rise_at_steady_speed(paper: Params) -> None:
    # holding 8 m/s on a 5 % climb takes the resistance times v; the energy balance then says
    # the road rose by the climb, whatever CdA is (the rolling term at cos(theta) = 1)
    p = params_for_mass(paper, 90.0)
    v, grade = 8.0, 0.05
    for cda in (0.2, 0.5):
        q = with_drag(p, cda, 0.004)
        p_wheel = float(resistance_force_n(v, grade, 0.0, q)) * v
        rise = float(elevation_change_from_energy_m(v, v, p_wheel / 0.95, 0.0, 1.0, 0.0, q))
        expected = v * grade / np.sqrt(1 + grade**2)
        # the road force has the rolling term times cos(theta): the level one is 0.1 % off
        assert rise == pytest.approx(expected + v * 0.004 * (1 / np.sqrt(1 + grade**2) - 1),
                                     rel=1e-9)


def test_a_ride_without_power_or_elevation_is_refused(century_route, tmp_path: Path,
                                                      paper: Params, capsys) -> None:
    no_power = ride_file(century_route, tmp_path, 0.3, 0.004, power=False)
    with pytest.raises(InputError, match="no power"):
        fit_drag([read_recording(no_power)], MASS_KG, paper)
    no_ele = tmp_path / "no_ele.gpx"
    no_ele.write_text(no_power.read_text().replace("<ele>", "<!--").replace("</ele>", "-->"))
    code = main(["bike", "fit", str(no_ele), "--mass", "85"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "power" in err
    code = main(["bike", "fit", str(no_power), "--mass", "85", "--out",
                 str(tmp_path / "x.toml")])
    err = capsys.readouterr().err
    assert code == 2 and "no power" in err and not (tmp_path / "x.toml").exists()


def test_cli_json_and_params_file_round_trip(century_route, tmp_path: Path, capsys) -> None:
    path = ride_file(century_route, tmp_path, 0.30, 0.004)
    out = tmp_path / "fitted.toml"
    code = main(["bike", "fit", str(path), "--mass", str(MASS_KG), "--json", "--out", str(out)])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert {"cda_m2", "crr", "cda_se_m2", "crr_se", "cda_ci95_m2", "crr_ci95"} <= set(d)
    p = load_params(out)  # what optimize --params reads
    assert p.bike.frontal_area_m2 == Params().bike.frontal_area_m2  # A kept, C_d = CdA / A
    assert p.bike.drag_coefficient * p.bike.frontal_area_m2 == pytest.approx(d["cda_m2"])
    assert p.bike.rolling_resistance == pytest.approx(d["crr"])
    assert abs(d["cda_m2"] / 0.30 - 1) < 0.03
    assert out.with_suffix(".png").stat().st_size > 10000


FIELD = Path(__file__).parents[1] / "riders" / "data" / "p_edge810_vector_power_78min.fit"
INDOOR = FIELD.with_name("p_indoor_trainer_power_38min.fit")


def test_the_field_file_fits_with_an_honest_interval(paper: Params) -> None:
    # a real 78-min ride with a power meter (two laps of one loop, barometric elevation):
    # the fit runs, the interval holds the estimate, and a wide one is said to be uncertain
    fit = fit_drag([read_recording(FIELD)], 85.0, paper)
    assert fit.cda.ci95[0] < fit.cda.value < fit.cda.ci95[1]
    assert fit.crr.ci95[0] < fit.crr.value < fit.crr.ci95[1]
    assert 0.05 < fit.cda.value < 0.8 and fit.n_segments >= 10
    assert fit.used_s > 0.8 * fit.total_s
    assert any("uncertain" in n for n in fit.notes)


def test_the_indoor_file_is_refused(capsys) -> None:
    assert main(["bike", "fit", str(INDOOR), "--mass", "85"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "neither positions nor a distance" in err


def test_on_the_elevation_the_rider_climbed_the_fit_is_exact(century_route, tmp_path: Path,
                                                             paper: Params) -> None:
    # the remaining bias above is the model's slope geometry (Eq. 1 climbs sin(theta) per
    # metre of route distance, the route's elevation rises tan(theta)), not the fit: recorded
    # as the model's rider climbed it (no braking, the true speed: FIT), the fit is exact
    from ebike_ocp.ride.synthetic import climbed_elevation_m, simulate_ride, write_ride_fit

    truth = with_drag(params_for_mass(paper, MASS_KG), 0.32, 0.0045)
    ride = simulate_ride(century_route, truth, 10000.0, 40000.0, v_brake_mps=30.0)
    climbed = dataclasses.replace(ride, elevation_m=climbed_elevation_m(century_route, ride,
                                                                        truth))
    fit = fit_drag([read_recording(write_ride_fit(climbed, tmp_path / "c.fit"))], MASS_KG,
                   paper)
    assert abs(fit.cda.value / 0.32 - 1.0) < 0.003
    assert abs(fit.crr.value / 0.0045 - 1.0) < 0.01
    assert fit.cda.ci95[0] < 0.32 < fit.cda.ci95[1]


def test_an_estimate_holds_its_draws_spread_and_writes_its_interval() -> None:
    draws = np.random.default_rng(1).normal(0.32, 0.01, 4000)
    est = Estimate.from_draws(0.321, draws)
    assert est.value == 0.321 and est.se == pytest.approx(0.01, rel=0.05)
    lo, hi = est.ci95
    assert lo == pytest.approx(0.32 - 1.96 * 0.01, abs=1e-3)
    assert hi == pytest.approx(0.32 + 1.96 * 0.01, abs=1e-3)
    assert est.interval(3) == f"{lo:.3f} .. {hi:.3f}"
    assert est.interval(4, ", ") == f"{lo:.4f}, {hi:.4f}"


def test_a_crr_beyond_paved_road_is_said_and_a_road_one_is_not(
        century_route, tmp_path: Path, paper: Params) -> None:
    rough = fit_drag([read_recording(ride_file(century_route, tmp_path, 0.32, 0.02,
                                               name="rough.gpx"))], MASS_KG, paper)
    assert rough.crr.value > 0.012
    assert any("more than a bicycle's on paved road" in n for n in rough.notes)
    road = fit_drag([read_recording(ride_file(century_route, tmp_path, 0.32, 0.0045,
                                              name="road.gpx"))], MASS_KG, paper)
    assert not any("paved road" in n for n in road.notes)
