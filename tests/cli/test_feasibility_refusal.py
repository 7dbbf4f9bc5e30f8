"""The up-front feasibility check (checks.feasibility): a climb no rider of the model can hold
the speed floor on is refused before any solve, naming the km and the watts (exit 3, nothing
written); the bundled routes are refused for no preset rider and no e-bike class."""

from __future__ import annotations

import re
from functools import cache
from pathlib import Path

import pytest

from ebike_ocp.cli import main
from ebike_ocp.cli.common import check_speed_floor, resolve_rider_params, resolve_route
from ebike_ocp.params.ebike import EBIKE_CLASSES
from ebike_ocp.params.riders import RIDER_PRESETS
from ebike_ocp.routes import Route

SHARED = Path(__file__).resolve().parents[2].parent / "shared" / "routes"
MOJSTROVKA = SHARED / "c4_mojstrovka_hike_dup_times.gpx"


def _no_solve(monkeypatch: pytest.MonkeyPatch) -> None:
    """Any solve fails the test: the refusal must come before one."""
    import ebike_ocp.dp as dp
    import ebike_ocp.ocp.solve as ocp_solve

    monkeypatch.setattr(ocp_solve, "solve_mesh", lambda *a, **k: pytest.fail("NLP solved"))
    monkeypatch.setattr(dp, "solve_route_dp", lambda *a, **k: pytest.fail("DP solved"))


def _no_motor(tmp_path: Path) -> Path:
    path = tmp_path / "nomotor.toml"
    path.write_text("[motor]\np_motoring_max_w = 0.0\n")
    return path


def _refused(err: str) -> dict[str, float]:
    """The figures of a sustained-power refusal's one line."""
    assert err.count("\n") == 1 and err.startswith("error: infeasible: from km "), err
    m = re.search(r"from km ([\d.]+) to km ([\d.]+) .* takes up to (\d+) min and needs (\d+) W "
                  r"at the wheel .* average at most (\d+) W over \d+ min.* the motor at most "
                  r"(\d+) W .*: (\d+) W at the wheel together", err)
    assert m is not None, err
    keys = ("start_km", "end_km", "minutes", "need_w", "rider_w", "motor_w", "available_w")
    return dict(zip(keys, map(float, m.groups()), strict=True))


@pytest.mark.parametrize("command", ["dp", "optimize"])
def test_a_climb_beyond_sustained_power_is_refused_before_any_solve(
        command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """1.2 km at 30 % after 300 m of flat, no motor, the recreational rider (CP 170 W,
    W' 14 kJ, P_max 750 W): 20 minutes at 1 m/s need about 290 W at the wheel, within P_max
    at every moment (the check of P_max alone passed it) but not for 20 minutes."""
    _no_solve(monkeypatch)
    route = tmp_path / "wall.csv"
    route.write_text("distance_m,elevation_m\n0,0\n300,0\n1500,360\n1800,360\n")
    out = tmp_path / "o"
    code = main([command, str(route), "--params", str(_no_motor(tmp_path)), "--rider",
                 "recreational", "--out", str(out), "-q"])
    err = capsys.readouterr().err
    assert code == 3, err
    f = _refused(err)
    assert 0.2 <= f["start_km"] <= 0.35 and 1.45 <= f["end_km"] <= 1.55
    assert 19 <= f["minutes"] <= 21 and f["motor_w"] == 0.0
    assert 175 <= f["rider_w"] <= 190 and f["need_w"] > 1.4 * f["available_w"]
    assert re.search(r"km at a mean grade of (29|30)\.\d %", err), err
    assert not out.exists()


@pytest.mark.skipif(not MOJSTROVKA.is_file(), reason=f"no shared routes at {SHARED}")
def test_the_new_users_mojstrovka_without_a_motor_is_refused_with_km_and_watts(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The defect's repro: exit 3 with only "DP: no feasible ride from the initial state on
    this grid" before, no km, no grade, no power."""
    _no_solve(monkeypatch)
    out = tmp_path / "infdp"
    code = main(["dp", str(MOJSTROVKA), "--params", str(_no_motor(tmp_path)), "--rider",
                 "recreational", "--out", str(out), "-q"])
    err = capsys.readouterr().err
    assert code == 3, err
    f = _refused(err)
    assert f["start_km"] < 0.2 and 1.2 < f["end_km"] < 1.4 and f["minutes"] >= 18
    assert f["need_w"] > 300 and f["available_w"] < 180 and f["motor_w"] == 0.0
    assert not out.exists()


@pytest.mark.parametrize("motor", [None, "none"])
@pytest.mark.parametrize("ebike", sorted(EBIKE_CLASSES))
@pytest.mark.parametrize("rider", sorted(RIDER_PRESETS))
@pytest.mark.parametrize("route", ["mt-tam-century", "mt-tam-climb"])
def test_the_bundled_routes_are_refused_for_no_preset_rider_and_no_ebike(
        route: str, rider: str, ebike: str, motor: str | None, tmp_path: Path) -> None:
    """Every preset rider on every e-bike class (and without its motor) rides the bundled
    routes (the NLP solves them): the check refuses none (the hardest stretch asks for at
    most about half of what the recreational rider sustains, without a motor)."""
    params_file = _no_motor(tmp_path) if motor == "none" else None
    params, _ = resolve_rider_params(params_file, rider, ebike=ebike)
    check_speed_floor(_route(route), params)


@cache
def _route(name: str) -> Route:
    """A bundled route, loaded once."""
    return resolve_route(name)
