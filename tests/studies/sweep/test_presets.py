"""Rider presets and e-bike classes as sweep axes: names or files, validated, applied as the
riding commands apply ``--ebike``, ``--params`` and ``--rider``, and part of the content key."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ebike_ocp.cli import main
from ebike_ocp.cli.common import resolve_rider_params
from ebike_ocp.errors import InputError
from ebike_ocp.params.ebike import EBIKE_CLASSES
from ebike_ocp.params.riders import RIDER_PRESETS
from ebike_ocp.studies.sweep import SweepSpec, load_spec, parse_spec, run_sweep
from ebike_ocp.studies.sweep.cases import case_params, expand_cases, read_route_source

ROUTES = {"bundled": ["mt-tam-climb"]}
NLP = {"nlp": {"dx_m": 500.0}}


def _spec(grid: dict, root: Path = Path("."), **top) -> SweepSpec:
    return parse_spec({"routes": ROUTES, "grid": grid, "methods": NLP, **top}, root)


def test_rider_x_ebike_x_battery_is_a_grid_of_the_commands_parameters() -> None:
    spec = _spec({"rider": ["recreational", "elite"], "ebike": ["paper", "eu-pedelec"],
                  "battery": {"capacity_ah": [4.0, 9.6]}})
    assert spec.n_cases == 8 and spec.override_keys == ("rider", "ebike", "battery.capacity_ah")
    for o in spec.overrides:
        p = case_params(spec, o)
        # what `optimize --rider R --ebike E` rides, with the battery override on top
        cli, _ = resolve_rider_params(None, o["rider"], ebike=o["ebike"])
        assert p == cli.replace(battery={"capacity_ah": o["battery.capacity_ah"]})
        assert p.rider.cp_w == RIDER_PRESETS[o["rider"]].cp.cp_w
        assert p.ebike == o["ebike"]
        assert p.motor.assist_cutoff_kmh == EBIKE_CLASSES[o["ebike"]].motor.assist_cutoff_kmh
        assert p.battery.capacity_ah == o["battery.capacity_ah"]  # a field wins over a preset
    eu = case_params(spec, spec.overrides[2])
    assert eu.battery.open_circuit_voltage_v == 36.0 and eu.motor.p_regen_max_w == 0.0
    assert math.isinf(case_params(spec, spec.overrides[0]).motor.assist_cutoff_kmh)


def test_the_paper_rider_preset_keeps_the_paper_rider_and_no_axis_keeps_the_base_rider() -> None:
    spec = _spec({"rider": ["paper"]})
    assert case_params(spec, spec.overrides[0]) == case_params(_spec({}), {})
    # and a CP rider's own fields are override keys once the rider axis gives him
    spec = _spec({"rider": ["elite"], "rider.cp_w": [380.0, 420.0]})
    assert [case_params(spec, o).rider.cp_w for o in spec.overrides] == [380.0, 420.0]


def test_presets_are_applied_as_the_commands_apply_them(tmp_path: Path) -> None:
    """--ebike, then the parameter file, then --rider: the file's motor wins over the class,
    the rider preset over the file's rider."""
    (tmp_path / "bike.toml").write_text("[motor]\np_motoring_max_w = 400.0\n"
                                        "[rider]\nmass_kg = 95.0\n", encoding="utf-8")
    spec = _spec({"ebike": ["eu-pedelec"], "rider": ["paper", "elite"]}, tmp_path,
                 params="bike.toml")
    paper, elite = (case_params(spec, o) for o in spec.overrides)
    for p, rider in ((paper, "paper"), (elite, "elite")):
        cli, _ = resolve_rider_params(tmp_path / "bike.toml", rider, ebike="eu-pedelec")
        assert p == cli
    assert paper.motor.p_motoring_max_w == 400.0 and paper.motor.assist_cutoff_kmh == 25.0
    assert paper.rider.mass_kg == 95.0  # the paper preset leaves the file's rider
    assert elite.rider.mass_kg == RIDER_PRESETS["elite"].cp.mass_kg


def test_preset_files_are_relative_to_the_spec_and_their_content_is_in_the_key(
        tmp_path: Path, write_spec) -> None:
    riders = tmp_path / "riders"
    riders.mkdir()
    me = riders / "me.toml"
    me.write_text("[rider]\nmass_kg = 80.0\ncp_w = 230.0\n", encoding="utf-8")
    (tmp_path / "cargo.toml").write_text(
        "base = 'eu-pedelec'\n[battery]\ncapacity_ah = 20.0\n", encoding="utf-8")
    body = """
[routes]
bundled = ["mt-tam-climb"]
[grid]
rider = ["riders/me.toml", "elite"]
ebike = ["cargo.toml"]
[methods.nlp]
dx_m = 500.0
"""
    spec = load_spec(write_spec(tmp_path, body))
    p = case_params(spec, spec.overrides[0])
    assert p.rider.cp_w == 230.0 and p.rider.mass_kg == 80.0
    assert p.battery.capacity_ah == 20.0 and p.motor.assist_cutoff_kmh == 25.0

    def keys() -> list[str]:
        s = load_spec(tmp_path / "spec.toml")
        return [c.key for c in expand_cases(s, {r.name: read_route_source(r)
                                                for r in s.routes})]

    before = keys()
    assert keys() == before  # the same inputs, the same keys
    me.write_text("[rider]\nmass_kg = 80.0\ncp_w = 240.0\n", encoding="utf-8")
    after = keys()
    assert after[0] != before[0]  # a changed rider file re-runs its cases ...
    assert after[1] == before[1]  # ... and only those


@pytest.mark.parametrize(("grid", "message"), [
    ({"rider": ["pro"]}, "grid.rider: unknown rider preset 'pro' (known: paper, recreational"),
    ({"ebike": ["moped"]}, "grid.ebike: unknown e-bike class 'moped' (known: paper, eu-pedelec"),
    ({"ebike": ["mine.toml"]}, "grid.ebike: unknown e-bike class 'mine.toml' (no such file)"),
    ({"rider": [250]}, "grid.rider: rider must be the name of a preset, got 250"),
    ({"rider": ["elite"], "rider.cp_w": [10.0]}, "rider.cp_w must be >= 30, got 10.0"),
    ({"rider.cp_w": [250.0]}, "unknown parameter rider.cp_w"),  # the paper's rider has no CP
    ({"rider.wattage": [250.0]}, "unknown parameter 'rider.wattage'"),
])
def test_a_bad_preset_value_names_the_field_and_the_value(grid: dict, message: str) -> None:
    with pytest.raises(InputError, match=r"^sweep spec") as info:
        _spec(grid)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_bad_preset_file_is_a_spec_error(tmp_path: Path) -> None:
    (tmp_path / "bad.toml").write_text("[rider]\nmass_kg = 80.0\n", encoding="utf-8")  # no CP
    with pytest.raises(InputError, match=r"^sweep spec rider = 'bad.toml': .*bad.toml"):
        _spec({"rider": ["bad.toml"]}, tmp_path)


def test_cli_an_unknown_preset_exits_2_and_writes_nothing(tmp_path: Path, write_spec,
                                                          capsys) -> None:
    spec = write_spec(tmp_path, "[routes]\nbundled = ['mt-tam-climb']\n"
                      "[grid]\nebike = ['paper', 'eu-pedelek']\n[methods.nlp]\n")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: sweep spec grid.ebike: unknown e-bike class 'eu-pedelek'")
    assert "\n" not in err and not (tmp_path / "out").exists()


@settings(max_examples=40, deadline=None)
@given(rider=st.sampled_from(sorted(RIDER_PRESETS)), ebike=st.sampled_from(sorted(EBIKE_CLASSES)),
       junk=st.text(min_size=1, max_size=12))
def test_any_preset_pair_is_the_commands_and_any_other_name_is_refused(
        rider: str, ebike: str, junk: str) -> None:
    spec = _spec({"rider": [rider], "ebike": [ebike]})
    assert case_params(spec, spec.overrides[0]) == resolve_rider_params(None, rider,
                                                                        ebike=ebike)[0]
    if junk not in RIDER_PRESETS and not junk.endswith(".toml") and not Path(junk).exists():
        with pytest.raises(InputError, match=r"grid\.rider"):
            _spec({"rider": [junk]})


def test_a_sweep_over_riders_and_bikes_runs_and_orders_them(tmp_path: Path, routes_dir: Path,
                                                            write_spec) -> None:
    spec = load_spec(write_spec(tmp_path, """
[routes]
files = ["routes/steep.csv"]
[grid]
rider = ["recreational", "elite"]
ebike = ["paper", "eu-pedelec"]
[methods.nlp]
dx_m = 100.0
"""))
    t = run_sweep(spec, tmp_path / "out", n_workers=0).table
    assert t["ok"].all() and len(t) == 4
    time = t.set_index(["rider", "ebike"])["travel_time_s"]
    for bike in ("paper", "eu-pedelec"):
        assert time["elite", bike] < time["recreational", bike]
    for rider in ("recreational", "elite"):
        # 800 W at any speed against 570 W to 25 km/h at most 340 % of the rider's power
        assert time[rider, "paper"] < time[rider, "eu-pedelec"]
