"""The ride held against its plan: synthetic rides of the planned road (the model's rider at a
known power) reviewed section by section; times cross-checked against the ride's own clock;
causes; a ride on another road refused; the page in headless Chromium."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ebike_ocp.cli import main
from ebike_ocp.export.browser import chromium_page, unavailable_reason
from ebike_ocp.params import load_params
from ebike_ocp.ride.fit_drag import params_for_mass
from ebike_ocp.ride.review import POWER_TOLERANCE, cause, normalized_power_w
from ebike_ocp.ride.synthetic import SyntheticRide, simulate_ride, write_ride_gpx
from ebike_ocp.routes import load_route


def synthetic(short_climb_csv: Path, watts: float) -> SyntheticRide:
    route = load_route(short_climb_csv)
    return simulate_ride(route, params_for_mass(load_params(), 85.0), 0.0,
                         route.total_distance_m - 1.0, power=lambda _g, _t: watts)


@pytest.fixture(scope="module")
def weak_review(short_plan_dir: Path, short_climb_csv: Path, tmp_path_factory) -> tuple:
    ride = synthetic(short_climb_csv, 120.0)
    tmp = tmp_path_factory.mktemp("weak")
    path = write_ride_gpx(ride, tmp / "weak.gpx")
    out = tmp / "review"
    assert main(["review", str(short_plan_dir), str(path), "--out", str(out)]) == 0
    return ride, out


def test_section_times_are_the_rides_own(weak_review, short_plan_dir: Path) -> None:
    ride, out = weak_review
    table = pd.read_csv(out / "review.csv")
    summary = json.loads((out / "summary.json").read_text())
    assert table["ridden"].all() and len(table) == summary["totals"]["sections"]
    # the ride's own clock at each section's ends (its distance is the route's, from 0)
    expected = (np.interp(table["end_m"], ride.x_m, ride.time_s)
                - np.interp(table["start_m"], ride.x_m, ride.time_s))
    np.testing.assert_allclose(table["ride_time_s"], expected, atol=3.0)
    t = summary["totals"]
    assert abs(t["sections_vs_elapsed_pct"]) < 2.0
    assert t["sections_elapsed_s"] + t["before_first_section_s"] + t["after_last_section_s"] \
        == pytest.approx(t["ride_elapsed_s"], abs=1.0)
    plan_t = pd.read_csv(short_plan_dir / "plan.csv")["time_s"].iloc[-1]
    assert t["time_lost_s"] == pytest.approx(t["sections_elapsed_s"] - plan_t, abs=2.0)


def test_power_below_plan_is_told(weak_review) -> None:
    _, out = weak_review
    table = pd.read_csv(out / "review.csv")
    assert (table["time_lost_s"] > 0).all()
    # where the plan pedals harder than 120 W, that is the cause; where it pedals as little
    # and its motor did the work, the motor is named
    below = table["plan_p_rider_w"] > 120.0 / (1 - POWER_TOLERANCE)
    assert below.any()
    assert table["cause"][below].str.startswith("power below plan (120 W").all()
    assert table["cause"][~below].str.startswith("slower at equal rider power: the plan's "
                                                 "motor added").all()
    np.testing.assert_allclose(table["ride_p_w"], 120.0, atol=1.5)  # a section edge
    np.testing.assert_allclose(table["ride_np_w"], 120.0, atol=1.5)


def test_a_ride_on_another_road_is_refused(short_plan_dir: Path, short_climb_csv: Path,
                                           tmp_path: Path, capsys) -> None:
    ride = synthetic(short_climb_csv, 200.0)
    moved = SyntheticRide(**{**ride.__dict__, "lat_deg": ride.lat_deg + 0.05})
    path = write_ride_gpx(moved, tmp_path / "elsewhere.gpx")
    code = main(["review", str(short_plan_dir), str(path), "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert "not on this route" in err and " km from it" in err
    assert not (tmp_path / "r").exists()


def test_a_stop_is_told_and_moving_time_kept(short_plan_dir: Path, short_climb_csv: Path,
                                             tmp_path: Path) -> None:
    ride = synthetic(short_climb_csv, 250.0)
    paused = ride.time_s + np.where(ride.x_m > 2600.0, 600.0, 0.0)  # 10 min at km 2.6
    path = write_ride_gpx(SyntheticRide(**{**ride.__dict__, "time_s": paused}),
                          tmp_path / "stop.gpx")
    assert main(["review", str(short_plan_dir), str(path), "--out", str(tmp_path / "r")]) == 0
    table = pd.read_csv(tmp_path / "r" / "review.csv")
    t = json.loads((tmp_path / "r" / "summary.json").read_text())["totals"]
    at = table[(table["start_m"] < 2600.0) & (table["end_m"] > 2600.0)].iloc[0]
    assert at["ride_stopped_s"] == pytest.approx(600.0, abs=3.0)
    # 10 min stopped, and slower: below the plan's rider power, or at it (the plan's motor
    # helped), whichever the plan says
    moving = (f"power below plan ({at['ride_p_w']:.0f} W for {at['plan_p_rider_w']:.0f} W)"
              if at["plan_p_rider_w"] > 250.0 / (1 - POWER_TOLERANCE) else
              f"slower at equal rider power: the plan's motor added {at['plan_p_em_w']:.0f} W "
              "(not in the ride file), or more drag or wind")
    assert at["cause"] == f"{moving}, and stops (10 min)"
    assert t["ride_elapsed_s"] - t["ride_moving_s"] == pytest.approx(600.0, abs=3.0)
    assert abs(t["sections_vs_moving_pct"]) < 2.0


def test_causes_in_words() -> None:
    assert cause(-5.0, 0.0, 200.0, 230.0, 8.0, 9.0) == "ahead of plan (power above plan)"
    assert cause(60.0, 50.0, 200.0, 200.0, 8.0, 8.5) == "stops (50 s)"
    assert cause(900.0, 600.0, 200.0, 200.0, 8.0, 8.5) == "stops (10 min)"
    assert cause(60.0, 0.0, 200.0, 150.0, 8.0, 7.0) == "power below plan (150 W for 200 W)"
    assert cause(60.0, 0.0, 200.0, 200.0, 8.0, 7.0).startswith("slower at equal power")
    assert cause(60.0, 0.0, 200.0, 200.0, 8.0, 7.0, 150.0).startswith(
        "slower at equal rider power: the plan's motor added 150 W")
    assert cause(60.0, 20.0, 200.0, 150.0, 8.0, 7.0) == ("power below plan (150 W for 200 W)"
                                                         ", and stops (20 s)")
    assert cause(60.0, 5.0, 200.0, 150.0, 8.0, 7.0) == "power below plan (150 W for 200 W)"
    assert "no power recorded" in cause(60.0, 0.0, 200.0, None, 8.0, 7.0)


def test_normalized_power() -> None:
    assert normalized_power_w(np.full(600, 250.0)) == pytest.approx(250.0)
    blocks = np.tile(np.r_[np.zeros(60), np.full(60, 400.0)], 10)  # mean 200 W
    assert 250.0 < normalized_power_w(blocks) < 400.0


REASON = unavailable_reason()


@pytest.mark.skipif(REASON is not None, reason=f"no browser: {REASON}")
def test_page_shows_plan_and_ride_on_the_profile(weak_review) -> None:
    _, out = weak_review
    table = pd.read_csv(out / "review.csv")
    with chromium_page() as (pg, errors):
        requests: list[str] = []
        pg.on("request", lambda r: requests.append(r.url))
        pg.goto((out / "review.html").resolve().as_uri())
        pg.wait_for_load_state("load")
        assert errors == []
        assert all(u.startswith(("file:", "data:", "about:")) for u in requests)
        for line in ("elevation", "line-plan-speed", "line-ride-speed", "line-plan-power",
                     "line-ride-power", "line-gap"):
            el = pg.locator(f"#profile #{line}")
            assert el.count() == 1 and el.bounding_box()["width"] > 500, line
        assert pg.locator("#sections tbody tr").count() == len(table)
        assert pg.locator("#profile rect.sec").count() == len(table)
        data = json.loads(pg.locator("#review-data").text_content())
        assert data["n_sections"] == len(table)
