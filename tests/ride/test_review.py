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
from ebike_ocp.export.sections import Section, plan_sections
from ebike_ocp.model import drive_power_w, resistance_force_n, steady_speed_mps
from ebike_ocp.params import Params, load_params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.ride.fit_drag import params_for_mass
from ebike_ocp.ride.review import POWER_TOLERANCE, cause, moving_shares_s, normalized_power_w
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
    # where the plan pedals harder than 120 W, that is a cause, and its motor, which the
    # unassisted ride lacked, the other; where it pedals less, the ride was above plan
    below = table["plan_p_rider_w"] > 120.0 / (1 - POWER_TOLERANCE)
    assert below.any() and (~below).any()
    assert table["cause"][below].str.match(r"power below plan \(120 W for \d+ W: lost ").all()
    assert table["cause"][below].str.contains("; the plan's motor added ").all()
    assert table["cause"][~below].str.match(r"power above plan \(12\d W for \d+ W: won .*\) "
                                            "and still slower: ").all()
    np.testing.assert_allclose(table["ride_p_w"], 120.0, atol=1.5)  # a section edge
    np.testing.assert_allclose(table["ride_np_w"], 120.0, atol=1.5)
    # the ride is the plan's model of the bike, unassisted, 9 kg lighter: where it pedals
    # less than planned and lacks the motor, those two explain the time lost while moving
    climb = table[below].iloc[0]
    assert climb["lost_to_power_s"] > 0.0 and climb["lost_to_motor_s"] > 0.0
    moving_lost = climb["ride_moving_s"] - climb["plan_time_s"]
    assert climb["lost_to_power_s"] + climb["lost_to_motor_s"] == pytest.approx(
        moving_lost, rel=0.2)
    assert climb["lost_to_rest_s"] == pytest.approx(
        moving_lost - climb["lost_to_power_s"] - climb["lost_to_motor_s"], abs=0.1)


def review_at(plan_dir: Path, route_csv: Path, tmp: Path, watts: float) -> pd.DataFrame:
    """review.csv of a synthetic ride of the whole planned road at ``watts``."""
    path = write_ride_gpx(synthetic(route_csv, watts), tmp / f"at{watts:.0f}.gpx")
    out = tmp / f"review{watts:.0f}"
    assert main(["review", str(plan_dir), str(path), "--out", str(out)]) == 0
    return pd.read_csv(out / "review.csv")


def test_above_plan_and_still_slower_names_the_motor(short_plan_dir: Path,
                                                     short_climb_csv: Path,
                                                     tmp_path: Path) -> None:
    climb = next(s for s in plan_sections(Plan.read(short_plan_dir)) if s.kind == "climb")
    assert climb.p_em_w > 100.0  # the plan's climb is assisted
    table = review_at(short_plan_dir, short_climb_csv, tmp_path, 1.25 * climb.p_rider_w)
    row = table[table["section"] == climb.index].iloc[0]
    assert row["time_lost_s"] > 0.0 and row["ride_p_w"] > 1.2 * climb.p_rider_w
    # more rider power than planned won time; the missing motor lost more than all of it
    assert row["lost_to_power_s"] < 0.0 < row["time_lost_s"] < row["lost_to_motor_s"]
    assert row["cause"].startswith(
        f"power above plan ({row['ride_p_w']:.0f} W for {climb.p_rider_w:.0f} W: won "
        f"{abs(row['lost_to_power_s']) / 60:.1f} min) and still slower: the plan's motor added "
        f"{climb.p_em_w:.0f} W, not in the ride file (lost "
        f"{row['lost_to_motor_s'] / 60:.1f} min)")


def test_at_plan_power_the_missing_motor_is_the_cause(short_plan_dir: Path,
                                                      short_climb_csv: Path,
                                                      tmp_path: Path) -> None:
    climb = next(s for s in plan_sections(Plan.read(short_plan_dir)) if s.kind == "climb")
    table = review_at(short_plan_dir, short_climb_csv, tmp_path, climb.p_rider_w)
    row = table[table["section"] == climb.index].iloc[0]
    assert abs(row["lost_to_power_s"]) < 0.02 * row["time_lost_s"]
    assert row["lost_to_motor_s"] == pytest.approx(row["time_lost_s"], rel=0.2)
    assert row["cause"] == (
        f"slower at equal rider power ({row['ride_p_w']:.0f} W for {climb.p_rider_w:.0f} W): "
        f"the plan's motor added {climb.p_em_w:.0f} W, not in the ride file (lost "
        f"{row['lost_to_motor_s'] / 60:.1f} min)")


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
    # 10 min stopped, and slower while moving: below the plan's rider power, or at it, and
    # the plan's motor helped, whichever the plan says
    moving = (f"power below plan ({at['ride_p_w']:.0f} W for {at['plan_p_rider_w']:.0f} W: "
              if at["plan_p_rider_w"] > 250.0 / (1 - POWER_TOLERANCE) else
              f"slower at equal rider power ({at['ride_p_w']:.0f} W for "
              f"{at['plan_p_rider_w']:.0f} W): ")
    assert at["cause"].startswith(moving) and at["cause"].endswith(", and stops (10 min)")
    assert f"the plan's motor added {at['plan_p_em_w']:.0f} W, not in the ride file" in at["cause"]
    # the stop is not the ride's power nor the motor: the shares are of the moving time
    assert at["lost_to_power_s"] + at["lost_to_motor_s"] + at["lost_to_rest_s"] == \
        pytest.approx(at["time_lost_s"] - at["ride_stopped_s"], abs=0.1)
    assert t["ride_elapsed_s"] - t["ride_moving_s"] == pytest.approx(600.0, abs=3.0)
    assert abs(t["sections_vs_moving_pct"]) < 2.0


def test_a_plan_without_its_parameters_tells_the_causes_in_words(
        short_plan_dir: Path, short_climb_csv: Path, tmp_path: Path, capsys) -> None:
    import shutil

    plan_dir = tmp_path / "plan"
    shutil.copytree(short_plan_dir, plan_dir)
    summary = json.loads((plan_dir / "summary.json").read_text())
    del summary["params"]
    (plan_dir / "summary.json").write_text(json.dumps(summary))
    table = review_at(plan_dir, short_climb_csv, tmp_path, 120.0)
    assert "lost_to_motor_s" not in table
    assert table["cause"].str.match(r"power (below|above) plan \(12\d W for \d+ W\)").all()
    assert "causes are told without the time each cost" in capsys.readouterr().out


REST = "more drag, wind or weight than planned, or braking"


def test_causes_with_the_models_shares() -> None:
    # the user's Edge 810 ride, section 3: above plan, and still slower (the plan's motor)
    assert cause(195.0, 0.0, 247.0, 312.0, 12.1, 9.4, 258.0, (-57.0, 211.0)) == (
        "power above plan (312 W for 247 W: won 57 s) and still slower: the plan's motor "
        f"added 258 W, not in the ride file (lost 3.5 min); {REST} (lost 41 s)")
    # section 1: below plan, and the plan's motor too; the rest is named
    assert cause(409.0, 12.0, 284.0, 253.0, 12.2, 7.7, 211.0, (28.0, 178.0)) == (
        "power below plan (253 W for 284 W: lost 28 s); the plan's motor added 211 W, not in "
        f"the ride file (lost 3.0 min); {REST} (lost 3.2 min)")
    # at plan: the motor, the rest too small to name (9 s of 120 s)
    assert cause(120.0, 0.0, 200.0, 202.0, 8.0, 7.0, 150.0, (1.0, 110.0)) == (
        "slower at equal rider power (202 W for 200 W): the plan's motor added 150 W, not in "
        "the ride file (lost 1.8 min)")
    # at plan, unassisted: only the rest is left
    assert cause(60.0, 0.0, 200.0, 200.0, 8.0, 7.0, 0.0, (0.0, 0.0)) == (
        f"slower at equal power (200 W for 200 W): {REST} (lost 1.0 min)")
    # above plan, unassisted: the rest, with the power's gain
    assert cause(60.0, 0.0, 200.0, 230.0, 8.0, 7.0, 0.0, (-20.0, 0.0)) == (
        f"power above plan (230 W for 200 W: won 20 s) and still slower: {REST} (lost 1.3 min)")
    # below plan, unassisted: the power explains it all, or more (the rest then won time)
    assert cause(60.0, 0.0, 200.0, 150.0, 8.0, 7.0, 0.0, (55.0, 0.0)) == (
        "power below plan (150 W for 200 W: lost 55 s)")
    assert cause(100.0, 0.0, 200.0, 150.0, 8.0, 7.0, 0.0, (140.0, 0.0)) == (
        "power below plan (150 W for 200 W: lost 2.3 min); less drag, wind or weight than "
        "planned (won 40 s)")
    # the shares are of the time lost while moving: the stops come on top
    assert cause(300.0, 200.0, 200.0, 200.0, 8.0, 7.0, 150.0, (0.0, 100.0)) == (
        "stops (3 min), and slower at equal rider power (200 W for 200 W): the plan's motor "
        "added 150 W, not in the ride file (lost 1.7 min)")


def _section(grade: float, p_rider_w: float, p_em_w: float, p: Params) -> Section:
    """A 2-km section the plan rides at the model's steady speed of its powers."""
    v = float(steady_speed_mps(drive_power_w(p_rider_w, p_em_w, p), np.array([grade]),
                               np.zeros(1), p)[0])
    return Section(index=1, kind="flat", start_row=0, end_row=1, start_m=0.0, end_m=2000.0,
                   grade=grade, p_rider_w=p_rider_w, p_em_w=p_em_w, v_mps=v, start_time_s=0.0,
                   end_time_s=2000.0 / v, soc_end=0.5, sof_end=0.2)


@pytest.mark.parametrize("grade", [0.0, 0.06])
def test_the_models_shares_of_the_time_lost(grade: float) -> None:
    p = load_params()
    plan = _section(grade, 250.0, 250.0, p)
    assert moving_shares_s(_section(grade, 250.0, 0.0, p), 250.0, p) == pytest.approx(
        (0.0, 0.0), abs=1e-6)  # the ride is the plan: nothing to share
    power, motor = moving_shares_s(plan, 300.0, p)
    assert power < 0.0 < motor  # more power won time, the missing motor lost it
    # together: the time of the unassisted ride at 300 W, whose speed balances its power
    v = plan.length_m / (plan.split_s + power + motor)
    assert float(resistance_force_n(v, grade, 0.0, p)) * v == pytest.approx(
        float(drive_power_w(300.0, 0.0, p)), rel=1e-6)
    assert moving_shares_s(plan, 200.0, p)[0] > 0.0  # less power lost time
    # a plan that regenerates there (a descent): the ride without the motor's drag gains
    regen = _section(-0.03, 100.0, -150.0, p)
    assert moving_shares_s(regen, 100.0, p)[1] < 0.0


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


@pytest.mark.slow  # a 41 km plan of a real ride and its review: about 6 s
def test_a_section_without_stops_has_none_not_the_rounding_of_two_clocks(tmp_path: Path) -> None:
    """The Edge 810 ride against its own plan: section 3's stopped time was the difference of
    two interpolations of the same clock, -2.27e-13 s in review.csv; it is 0."""
    ride = Path(__file__).parents[1] / "riders" / "data" / "p_edge810_vector_power_78min.fit"
    plan, out = tmp_path / "plan", tmp_path / "review"
    assert main(["optimize", str(ride), "--dx", "500", "--out", str(plan), "-q"]) == 0
    assert main(["review", str(plan), str(ride), "--out", str(out)]) == 0
    stopped = pd.read_csv(out / "review.csv")["ride_stopped_s"]
    assert (stopped >= 0.0).all() and ((stopped == 0.0) | (stopped >= 1.0)).all()
    assert (stopped == 0.0).sum() >= 1 and stopped.max() >= 10.0  # the real stops stay
