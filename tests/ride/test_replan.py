"""optimize --from-ride: the rest of the route planned from a partial ride's last state.

A synthetic partial ride (the model's rider on the first 2.5 km of the 5-km climb) gives the
state; the rest's plan continues the route's distances; SOF comes from the ride's power
through the rider model (checked against the model's W' balance), or the rider is fresh
without power, and says so; SOC from --soc or the file, else exit 2; the long-ride decline is
continued."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ebike_ocp.cli import main
from ebike_ocp.cli.common import resolve_rider_params
from ebike_ocp.model.critical_power import cp_at_time_w, sof_from_w_bal, w_bal_series_j
from ebike_ocp.params import load_params
from ebike_ocp.ride.fit_drag import params_for_mass
from ebike_ocp.ride.recording import read_recording
from ebike_ocp.ride.replan import continue_decline, rest_of_route, ride_state
from ebike_ocp.ride.synthetic import simulate_ride, write_ride_gpx
from ebike_ocp.routes import load_route

PARTIAL_M = 2500.0


@pytest.fixture(scope="module")
def partial(short_climb_csv: Path, tmp_path_factory) -> tuple:
    route = load_route(short_climb_csv)
    ride = simulate_ride(route, params_for_mass(load_params(), 85.0), 0.0, PARTIAL_M,
                         power=lambda _g, _t: 300.0)  # above CP 260 W: W' is spent
    tmp = tmp_path_factory.mktemp("partial")
    return route, ride, write_ride_gpx(ride, tmp / "p.gpx"), write_ride_gpx(
        ride, tmp / "nopower.gpx", with_power=False)


@pytest.fixture(scope="module")
def replan(partial, short_climb_csv: Path, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("replan") / "rest"
    assert main(["optimize", str(short_climb_csv), "--from-ride", str(partial[2]), "--soc",
                 "0.4", "--dx", "250", "--out", str(out)]) == 0
    return out


def test_the_rest_continues_the_routes_distances(replan: Path, partial) -> None:
    route, ride = partial[0], partial[1]
    plan = pd.read_csv(replan / "plan.csv")
    s = json.loads((replan / "summary.json").read_text())["from_ride"]
    assert s["ridden_to_m"] == pytest.approx(ride.x_m[-1], abs=5.0)
    assert plan["distance_m"].iloc[0] == pytest.approx(s["ridden_to_m"], abs=0.05)
    assert plan["distance_m"].iloc[-1] == pytest.approx(route.total_distance_m, abs=0.5)
    np.testing.assert_allclose(plan["elevation_m"], route.elevation_at(plan["distance_m"]),
                               atol=0.5)
    assert plan["soc"].iloc[0] == pytest.approx(0.4) and s["soc_source"] == "--soc"
    assert plan["sof"].iloc[0] == pytest.approx(s["sof"], abs=1e-6)
    assert s["finish_elapsed_s"] == pytest.approx(s["elapsed_s"] + plan["time_s"].iloc[-1])
    assert s["decline"]["max_cp_error_over_plan_w"] < 1.0  # the critical-power rider's
    track = pd.read_csv(replan / "track.csv")  # the whole route's: a later review reads it
    assert track["distance_m"].iloc[0] == 0.0


def test_the_rests_intensity_is_against_the_riders_ftp_not_the_refit(replan: Path) -> None:
    """The rest's rider is refitted to continue his long-ride decline (a lower CP at the
    rest's start); his FTP, and IF, TSS and the cue sheet's % CP with it, stay his own."""
    s = json.loads((replan / "summary.json").read_text())
    refit_cp = s["from_ride"]["decline"]["fitted_cp_w"]
    assert s["params"]["rider"]["cp_w"] == pytest.approx(refit_cp) and refit_cp < 260.0
    assert s["rider"]["ftp_w"] == 260.0  # the trained amateur's CP = FTP
    assert s["intensity"]["intensity_factor"] == pytest.approx(s["np_w"] / 260.0)
    from ebike_ocp.export.cues import threshold_power

    assert threshold_power(s) == (260.0, "CP")


def test_an_intensity_goal_on_the_rest_divides_by_the_riders_ftp(
        partial, short_climb_csv: Path, tmp_path: Path) -> None:
    out = tmp_path / "rest-if"
    assert main(["optimize", str(short_climb_csv), "--from-ride", str(partial[2]), "--soc",
                 "0.4", "--dx", "250", "--target-if", "0.7", "--out", str(out), "-q"]) == 0
    s = json.loads((out / "summary.json").read_text())
    goal = s["intensity_goal"]
    assert goal["ftp_w"] == 260.0 and goal["intensity_factor"] <= 0.7 * (1 + 1e-4)


def test_sof_is_the_models_w_balance_of_the_rides_power(partial) -> None:
    route, ride, path = partial[0], partial[1], partial[2]
    p, _ = resolve_rider_params(None, None)  # the default rider: critical power
    state = ride_state(route, p, read_recording(path), soc=0.5)
    w_bal = w_bal_series_j(ride.time_s, ride.p_rider_w, p.rider)
    expected = float(sof_from_w_bal(w_bal[-1], p.rider))
    assert 0.2 < expected < 1.0  # the ride spent a good part of W'
    assert state.sof == pytest.approx(expected, abs=0.01)
    assert state.mean_power_w == pytest.approx(300.0, abs=2.0)


def test_a_ride_within_the_riders_curve_is_not_capped(partial) -> None:
    route, path = partial[0], partial[2]
    p, _ = resolve_rider_params(None, None)
    state = ride_state(route, p, read_recording(path), soc=0.5)
    assert state.sof < 1.0 and state.sof_capped is None
    assert not any("power-duration curve" in n for n in state.notes)


def test_a_ride_beyond_the_riders_curve_is_capped_and_told(short_climb_csv: Path,
                                                           tmp_path: Path, capsys) -> None:
    route = load_route(short_climb_csv)
    ride = simulate_ride(route, params_for_mass(load_params(), 85.0), 0.0, PARTIAL_M,
                         power=lambda _g, _t: 400.0)  # 140 W above CP: W' gone in 2.4 min
    path = write_ride_gpx(ride, tmp_path / "hard.gpx")
    out = tmp_path / "rest"
    assert main(["optimize", str(short_climb_csv), "--from-ride", str(path), "--soc", "0.4",
                 "--dx", "250", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())["from_ride"]
    assert s["sof"] == 1.0 and "SOF 1.000 (from its power, capped at 1: see the note)" in printed
    # the model's own W' balance, not clipped: where it empties and how far below 0 it ends
    p, _ = resolve_rider_params(None, None)
    w_bal = w_bal_series_j(ride.time_s, ride.p_rider_w, p.rider)
    cap = s["sof_capped"]
    assert cap["first_elapsed_s"] == pytest.approx(ride.time_s[np.argmax(w_bal <= 0.0)],
                                                   abs=3.0)
    assert cap["first_route_m"] == pytest.approx(ride.x_m[np.argmax(w_bal <= 0.0)], abs=30.0)
    assert cap["w_prime_deficit_j"] == pytest.approx(-w_bal[-1], rel=0.02)
    assert cap["capped_s"] == pytest.approx(ride.time_s[-1] - cap["first_elapsed_s"], abs=3.0)
    note = next(n for n in s["notes"] if "beyond this rider's power-duration curve" in n)
    assert f"note: {note}" in printed
    assert f"{cap['w_prime_deficit_j'] / 1000:.1f} kJ of work above CP beyond the rider's W' " \
           "of 20.0 kJ" in note
    assert f"SOF reached 1 at km {cap['first_route_m'] / 1000:.1f}" in note
    assert "ebike-ocp rider fit" in note and "--rider" in note


def test_without_power_the_rider_is_fresh_and_told(partial, short_climb_csv: Path,
                                                   tmp_path: Path, capsys) -> None:
    out = tmp_path / "fresh"
    assert main(["optimize", str(short_climb_csv), "--from-ride", str(partial[3]), "--soc",
                 "1", "--dx", "250", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "assumed fresh: no power recorded" in printed
    assert "note: the ride records no power: the rider is assumed fresh" in printed
    assert pd.read_csv(out / "plan.csv")["sof"].iloc[0] == 0.0


def test_no_soc_in_the_file_nor_given_is_refused(partial, short_climb_csv: Path,
                                                 tmp_path: Path, capsys) -> None:
    out = tmp_path / "r"
    code = main(["optimize", str(short_climb_csv), "--from-ride", str(partial[2]), "--out",
                 str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "give --soc" in err
    assert not out.exists()


def test_a_ride_to_the_finish_leaves_nothing_to_plan(short_climb_csv: Path) -> None:
    route = load_route(short_climb_csv)
    with pytest.raises(Exception, match="nothing left to plan"):
        rest_of_route(route, route.total_distance_m - 200.0)


def test_the_decline_is_continued_from_the_rides_elapsed_time() -> None:
    p, _ = resolve_rider_params(None, None)
    t0, horizon = 9600.0, 7200.0
    q, info = continue_decline(p, t0, horizon)
    t = np.linspace(0.0, horizon, 50)
    err = np.abs(cp_at_time_w(t, q.rider) - cp_at_time_w(t0 + t, p.rider))
    assert err.max() == pytest.approx(info["max_cp_error_w"], abs=0.2)
    assert err.max() < 2.0  # of ~210 W
    assert cp_at_time_w(0.0, q.rider) < p.rider.cp_w - 40.0  # not a fresh rider's CP


def test_the_rests_plan_is_reviewed_against_the_whole_ride(replan: Path, short_climb_csv: Path,
                                                          tmp_path: Path) -> None:
    route = load_route(short_climb_csv)
    whole = simulate_ride(route, params_for_mass(load_params(), 85.0), 0.0,
                          route.total_distance_m - 1.0, power=lambda _g, _t: 200.0)
    path = write_ride_gpx(whole, tmp_path / "whole.gpx")
    assert main(["review", str(replan), str(path), "--out", str(tmp_path / "r")]) == 0
    table = pd.read_csv(tmp_path / "r" / "review.csv")
    assert table["ridden"].all() and table["start_m"].min() > 2400.0
    t = json.loads((tmp_path / "r" / "summary.json").read_text())["totals"]
    at_start = float(np.interp(table["start_m"].min(), whole.x_m, whole.time_s))
    assert t["before_first_section_s"] == pytest.approx(at_start, abs=3.0)


def test_distances_beyond_100_km_keep_their_order(tmp_path: Path) -> None:
    from ebike_ocp.plan.plan import PLAN_COLUMNS, Plan

    d = 100000.0 + np.array([0.0, 0.4, 0.8, 1.2, 125.0])  # a refined mesh past km 100
    table = pd.DataFrame({c: np.zeros(d.size) for c in PLAN_COLUMNS})
    table["distance_m"], table["time_s"] = d, np.arange(d.size, dtype=float)
    Plan(table, {"status": "locally_optimal"}).write(tmp_path)
    np.testing.assert_allclose(Plan.read(tmp_path).column("distance_m"), d, atol=1e-3)


def test_the_rests_cue_sheet_gives_the_rests_length(replan: Path, tmp_path: Path) -> None:
    import shutil

    plan_dir = tmp_path / "rest"
    shutil.copytree(replan, plan_dir)
    assert main(["export", str(plan_dir), "--format", "gpx"]) == 0
    heading = (plan_dir / "cues.md").read_text().splitlines()[0]
    d = pd.read_csv(plan_dir / "plan.csv")["distance_m"]
    assert f": {(d.iloc[-1] - d.iloc[0]) / 1000:.1f} km," in heading


def test_replanning_from_the_plans_own_state_gives_back_its_rest(
        short_plan_dir: Path, short_climb_csv: Path, tmp_path: Path) -> None:
    # the principle of optimality: the plan ridden to km 2.5, the rest re-planned from the
    # state the ride leaves (SOF from its power through the model, the decline continued)
    from ebike_ocp.ride.synthetic import ride_of_plan

    route = load_route(short_climb_csv)
    plan = pd.read_csv(short_plan_dir / "plan.csv")
    d, t = plan["distance_m"].to_numpy(), plan["time_s"].to_numpy()
    ride = ride_of_plan(d, t, plan["p_rider_w"].to_numpy(), route, PARTIAL_M)
    path = write_ride_gpx(ride, tmp_path / "plan_ridden.gpx")
    soc = float(np.interp(ride.x_m[-1], d, plan["soc"]))
    out = tmp_path / "rest"
    assert main(["optimize", str(short_climb_csv), "--from-ride", str(path), "--soc",
                 f"{soc:.4f}", "--dx", "250", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())["from_ride"]
    assert s["sof"] == pytest.approx(float(np.interp(s["ridden_to_m"], d, plan["sof"])),
                                     abs=0.02)
    assert s["finish_elapsed_s"] == pytest.approx(t[-1], rel=0.005)


def test_the_soc_comes_from_the_files_ebike_battery_level(partial, tmp_path: Path) -> None:
    from ebike_ocp.ride.synthetic import write_ride_fit

    route, ride = partial[0], partial[1]
    soc = np.linspace(0.9, 0.62, ride.time_s.size)
    path = write_ride_fit(ride, tmp_path / "ride.fit", battery_soc=soc)
    rec = read_recording(path)
    assert rec.battery_soc is not None and rec.speed_mps is not None
    p, _ = resolve_rider_params(None, None)
    state = ride_state(route, p, rec)
    assert state.soc == pytest.approx(0.62) and "ebike_battery_level" in state.soc_source
    assert state.ridden_to_m == pytest.approx(ride.x_m[-1], abs=5.0)
    assert ride_state(route, p, rec, soc=0.3).soc == 0.3  # the option wins
    without = read_recording(write_ride_fit(ride, tmp_path / "no_soc.fit"))
    assert without.battery_soc is None
