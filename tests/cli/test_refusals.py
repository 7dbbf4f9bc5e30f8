"""A refusal prints nothing on stdout: the riding commands say what they plan (the bike, the
goal, the rider and, with --from-ride, the ride) only once the inputs are accepted, so a bad
option, a bad route, a ride of another road, nothing left to plan or a problem too large is
one line on stderr, exit 2, and nothing else. An infeasibility found by the solve (exit 3)
follows those lines, the same in every command; the speed floor, checked before any work, is
a refusal like the others."""

from __future__ import annotations

from pathlib import Path

import pytest

from ebike_ocp.cli import main
from ebike_ocp.params import load_params
from ebike_ocp.ride.fit_drag import params_for_mass
from ebike_ocp.ride.synthetic import SyntheticRide, simulate_ride, write_ride_gpx
from ebike_ocp.routes import Route


def refused(args: list[str], capsys: pytest.CaptureFixture[str], code: int = 2) -> str:
    """Run ``args``; assert exit ``code``, nothing on stdout, one line on stderr; its line."""
    rc = main(args)
    out, err = capsys.readouterr()
    assert rc == code, err
    assert out == "", f"stdout before the error: {out!r}"
    assert err.startswith("error: ") and err.count("\n") == 1, err
    return err


@pytest.fixture(scope="module")
def rides(short_climb: Route, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Synthetic rides of the 5-km climb: the first 2.5 km, the whole of it (nothing left),
    and the first 2.5 km moved 5.5 km north (another road)."""
    p = params_for_mass(load_params(), 85.0)
    tmp = tmp_path_factory.mktemp("rides")
    part = simulate_ride(short_climb, p, 0.0, 2500.0, power=lambda _g, _t: 250.0)
    whole = simulate_ride(short_climb, p, 0.0, short_climb.total_distance_m - 1.0,
                          power=lambda _g, _t: 250.0)
    moved = SyntheticRide(**{**part.__dict__, "lat_deg": part.lat_deg + 0.05})
    return {"part": write_ride_gpx(part, tmp / "part.gpx"),
            "whole": write_ride_gpx(whole, tmp / "whole.gpx"),
            "elsewhere": write_ride_gpx(moved, tmp / "elsewhere.gpx")}


@pytest.mark.parametrize("extra", [[], ["--from-ride", "part"]])
def test_an_out_of_range_soc_is_refused_before_any_output(
        extra: list[str], rides, short_climb_csv: Path, tmp_path: Path, capsys) -> None:
    extra = [str(rides[x]) if x in rides else x for x in extra]
    out = tmp_path / "o"
    err = refused(["optimize", str(short_climb_csv), *extra, "--soc", "1.5", "--out", str(out),
                   "-q"], capsys)
    assert "--soc must lie in [0, 1], got 1.5" in err
    assert not out.exists()


@pytest.mark.parametrize(("ride", "says"), [
    ("elsewhere", "the ride is not on this route"),
    ("whole", "nothing left to plan"),
])
def test_a_ride_refused_later_prints_no_header(ride: str, says: str, rides,
                                               short_climb_csv: Path, tmp_path: Path,
                                               capsys) -> None:
    out = tmp_path / "o"
    err = refused(["optimize", str(short_climb_csv), "--from-ride", str(rides[ride]), "--soc",
                   "0.5", "--out", str(out)], capsys)
    assert says in err and not out.exists()


def test_a_ride_accepted_prints_the_header_then_the_ride(rides, short_climb_csv: Path,
                                                         tmp_path: Path, capsys) -> None:
    assert main(["optimize", str(short_climb_csv), "--from-ride", str(rides["part"]), "--soc",
                 "0.5", "--dx", "250", "--out", str(tmp_path / "o")]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [x.split(" ")[0] for x in lines[:5]] == ["bike", "goal", "rider:", "from", "the"]
    assert lines[3].startswith("from the ride part.gpx: km 0.0-2.5 of ")


@pytest.mark.parametrize("command", ["optimize", "dp", "simulate", "compare", "validate", "mpc"])
def test_a_bad_route_prints_nothing_on_stdout(command: str, tmp_path: Path, capsys) -> None:
    bad = tmp_path / "r.csv"
    bad.write_text("distance_m,elevation_m\n0,10\n100,nan\n200,12\n")
    err = refused([command, str(bad), "--out", str(tmp_path / "o"), "-q"], capsys)
    assert "elevation_m is 'nan'" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(("command", "says"), [
    ("optimize", "NLP too large"),
    ("dp", "DP grid too large"),
])
def test_a_problem_too_large_prints_nothing_on_stdout(command: str, says: str,
                                                      short_climb_csv: Path, tmp_path: Path,
                                                      capsys) -> None:
    err = refused([command, str(short_climb_csv), "--max-memory-mb", "1", "--out",
                   str(tmp_path / "o"), "-q"], capsys)
    assert says in err


@pytest.fixture
def steep(tmp_path: Path) -> list[str]:
    """A route no ride of a weak, unassisted bike can hold the minimum speed on."""
    route = tmp_path / "steep.csv"
    route.write_text("distance_m,elevation_m\n0,0\n500,0\n2500,400\n3000,400\n")
    params = tmp_path / "weak.toml"
    params.write_text("[rider]\np_max_w = 100\n[motor]\np_motoring_max_w = 0\n")
    return [str(route), "--params", str(params), "--out", str(tmp_path / "o"), "-q"]


@pytest.mark.parametrize("command", ["optimize", "dp", "compare", "mpc"])
def test_the_speed_floor_refuses_before_any_output_in_every_command(
        command: str, steep: list[str], capsys) -> None:
    err = refused([command, *steep], capsys, code=3)
    assert "holding the minimum speed" in err


def test_an_infeasible_solve_follows_the_same_header_in_optimize_and_dp(
        tmp_path: Path, capsys) -> None:
    route = tmp_path / "flat.csv"
    route.write_text("distance_m,elevation_m\n0,0\n500,0\n1000,0\n")
    params = tmp_path / "p.toml"
    params.write_text("[initial]\nsoc = 0.4\n")
    printed = {}
    for command in ("optimize", "dp"):
        out = tmp_path / command
        rc = main([command, str(route), "--params", str(params), "--soc-final", "1.0", "--dx",
                   "100", "--out", str(out), "-q"])
        printed[command], err = capsys.readouterr()
        assert rc == 3 and err.startswith("error: ") and err.count("\n") == 1
        assert not out.exists()
    # what was solved, then why it cannot be: the inputs' three lines, nothing of a result
    lines = printed["optimize"].splitlines()
    assert [x.split(" ")[0] for x in lines] == ["bike", "goal", "rider:"]
    assert "final SOC >= 1" in lines[1]
    assert printed["dp"] == printed["optimize"]


def test_a_kernel_thread_count_out_of_range_is_refused(short_climb_csv: Path, tmp_path: Path,
                                                       capsys) -> None:
    out = tmp_path / "o"
    err = refused(["dp", str(short_climb_csv), "--threads", "0", "--out", str(out)], capsys)
    assert "--threads must lie in 1..256, got 0" in err
    assert not out.exists()
