"""The sweep spec: what it accepts, how it expands, and a one-line error for each mistake."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ebike_ocp.errors import InputError
from ebike_ocp.studies.sweep import load_spec
from ebike_ocp.studies.sweep.cases import case_params, expand_cases, read_route_source


def test_grid_is_the_product_of_its_axes_and_dotted_keys_are_parameter_paths(
        tmp_path: Path, routes_dir: Path, write_spec, nlp_grid_spec) -> None:
    spec = load_spec(write_spec(tmp_path, nlp_grid_spec))
    assert [r.name for r in spec.routes] == ["hill", "steep"]
    assert spec.override_keys == ("battery.capacity_ah", "motor.p_motoring_max_w")
    assert len(spec.overrides) == 6 and spec.n_cases == 12
    p = case_params(spec, spec.overrides[1])
    assert p.battery.capacity_ah == 0.3 and p.motor.p_motoring_max_w == 400.0


def test_listed_cases_combine_with_the_grid_and_presets_are_override_keys(
        tmp_path: Path, routes_dir: Path, write_spec, nlp_grid_spec) -> None:
    spec = load_spec(write_spec(tmp_path, """
[routes]
bundled = ["mt-tam-climb"]
files = ["routes/hill.csv"]
[grid]
base = ["paper", "paper-70rpm"]
[[cases]]
"rider.mass_kg" = 70.0
[[cases]]
rider = { mass_kg = 90.0 }
[methods.simulate]
strategies = ["aggressive", "even"]
"""))
    assert len(spec.overrides) == 4 and len(spec.methods) == 2 and spec.n_cases == 16
    params = [case_params(spec, o) for o in spec.overrides]
    assert [p.rider.mass_kg for p in params] == [70.0, 90.0, 70.0, 90.0]
    cadence = [p.drivetrain.preferred_cadence_radps for p in params]
    assert cadence[2] < cadence[0]  # paper-70rpm
    cases = expand_cases(spec, {r.name: read_route_source(r) for r in spec.routes})
    assert len({c.key for c in cases}) == 16  # every case its own content key


def test_content_key_follows_the_inputs_not_the_way_they_are_written(
        tmp_path: Path, routes_dir: Path, write_spec, nlp_grid_spec) -> None:
    a = load_spec(write_spec(tmp_path, nlp_grid_spec, "a.toml"))
    b = load_spec(write_spec(tmp_path, nlp_grid_spec.replace(
        "[grid]", "[[cases]]\n\"rider.mass_kg\" = 81.6\n[grid]"), "b.toml"))  # the default
    keys = [{c.key for c in expand_cases(s, {r.name: read_route_source(r) for r in s.routes})}
            for s in (a, b)]
    assert keys[0] == keys[1]
    (routes_dir / "hill.csv").write_text(
        (routes_dir / "hill.csv").read_text().replace("0.0,0.000", "0.0,1.000"))
    c = {c.key for c in expand_cases(a, {r.name: read_route_source(r) for r in a.routes})}
    assert len(c & keys[0]) == 6  # the edited route's six cases have new keys, steep's do not


@pytest.mark.parametrize(("body", "message"), [
    ("[routes]\nbundled=['nowhere']\n[methods.nlp]\n", "unknown bundled route 'nowhere'"),
    ("[routes]\nfolders=['nope']\n[methods.nlp]\n", "is not a folder"),
    ("[routes]\nbundled=['mt-tam-climb']\n", "has no [methods] table"),
    ("[routes]\nbundled=['mt-tam-climb']\n[methods.mpc]\n", "unknown method 'mpc'"),
    ("[routes]\nbundled=['mt-tam-climb']\n[methods.nlp]\ndx_m=0.1\n",
     "dx_m = 0.1: must lie between 1 and 5000 m"),
    ("[routes]\nbundled=['mt-tam-climb']\n[methods.nlp]\ndxm=100\n", "unknown setting 'dxm'"),
    ("[routes]\nbundled=['mt-tam-climb']\n[methods.simulate]\nstrategies=['fast']\n",
     "unknown strategy 'fast'"),
    ("[routes]\nbundled=['mt-tam-climb']\n[grid]\nbattery.size=[1.0]\n[methods.nlp]\n",
     "unknown parameter 'battery.size'"),
    ("[routes]\nbundled=['mt-tam-climb']\n[grid]\nbattery.capacity_ah=[4.0, -1.0]\n"
     "[methods.nlp]\n", "battery.capacity_ah must be > 0, got -1.0"),
    ("[routes]\nbundled=['mt-tam-climb']\n[grid]\nbattery.capacity_ah=[]\n[methods.nlp]\n",
     "must be a non-empty list"),
    ("[routes]\nbundled=['mt-tam-climb']\n[grid]\nbase=['fast']\n[methods.nlp]\n",
     "unknown base preset 'fast'"),
    ("[routes]\nbundled=['mt-tam-climb']\n[methods.nlp]\n[run]\ntime_limit_s=0\n",
     "run.time_limit_s: must be a positive number"),
    ("[routes]\nbundled=['mt-tam-climb']\n[methods.nlp]\n[run]\nretries=2\n",
     "unknown key 'retries'"),
    ("routes = 3\n[methods.nlp]\n", "[routes]: must be a table"),
    ("[routes\n", "is not valid TOML"),
])
def test_every_mistake_is_one_line_naming_it(tmp_path: Path, body: str, message: str,
                                            write_spec) -> None:
    with pytest.raises(InputError) as err:
        load_spec(write_spec(tmp_path, body))
    assert message in str(err.value) and "\n" not in str(err.value)


def test_a_missing_spec_file_is_an_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        load_spec(tmp_path / "none.toml")


_AXES = {
    "battery.capacity_ah": st.floats(0.5, 30.0),
    "motor.p_motoring_max_w": st.floats(0.0, 900.0),
    "rider.mass_kg": st.floats(40.0, 120.0),
    "environment.wind_speed_mps": st.floats(0.0, 10.0),
    "base": st.sampled_from(["paper", "paper-70rpm"]),
}


@settings(max_examples=40, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(grid=st.dictionaries(st.sampled_from(sorted(_AXES)), st.just(None), max_size=4).flatmap(
    lambda keys: st.fixed_dictionaries(
        {k: st.lists(_AXES[k], min_size=1, max_size=3, unique=True) for k in keys})))
def test_the_grid_expands_to_every_combination_once(grid: dict, tmp_path: Path) -> None:
    from ebike_ocp.studies.sweep import parse_spec

    data = {"routes": {"bundled": ["mt-tam-climb"]}, "grid": grid, "methods": {"nlp": {}}}
    spec = parse_spec(data, tmp_path)
    n = 1
    for values in grid.values():
        n *= len(values)
    assert len(spec.overrides) == n == spec.n_cases
    assert spec.override_keys == tuple(grid)
    assert len({tuple(sorted(o.items())) for o in spec.overrides}) == n
    for o in spec.overrides:
        p = case_params(spec, o)
        for k, v in o.items():
            if k != "base":
                section, name = k.split(".")
                assert getattr(getattr(p, section), name) == v


def test_the_example_spec_of_docs_sweep_md_is_valid_and_expands_as_it_says(
        tmp_path: Path, routes_dir: Path) -> None:
    import re
    import shutil

    doc = (Path(__file__).resolve().parents[3] / "docs" / "sweep.md").read_text()
    example = re.search(r"## The spec\n\n```toml\n(.*?)```", doc, re.S).group(1)
    (tmp_path / "spec.toml").write_text(example)
    (tmp_path / "my_bike.toml").write_text("[rider]\nmass_kg = 75.0\n")
    shutil.copytree(routes_dir, tmp_path / "rides")  # hill.csv, steep.csv
    (tmp_path / "commute.gpx").write_text(
        "<?xml version='1.0'?><gpx version='1.1' creator='t' "
        "xmlns='http://www.topografix.com/GPX/1/1'><trk><trkseg>"
        "<trkpt lat='37.0' lon='-122.0'><ele>10</ele></trkpt>"
        "<trkpt lat='37.01' lon='-122.0'><ele>30</ele></trkpt>"
        "</trkseg></trk></gpx>")
    spec = load_spec(tmp_path / "spec.toml")
    # the doc: "1 + 1 + (files in rides/) routes, 3 x 3 x 2 = 18 parameter combinations and
    # 1 + 1 + 4 = 6 methods"
    assert [r.name for r in spec.routes] == ["mt-tam-climb", "commute", "hill", "steep"]
    assert len(spec.overrides) == 18 and len(spec.methods) == 6
    assert "1 + 1 + (files in `rides/`) routes, 3 x 3 x 2 = 18" in doc.replace("\n", " ")
    assert case_params(spec, spec.overrides[-1]).environment.wind_speed_mps == 4.0
    assert case_params(spec, spec.overrides[0]).rider.mass_kg == 70.0  # the case over the file
    assert case_params(spec, spec.overrides[0]).battery.capacity_ah == 4.8


def test_a_file_named_in_files_and_in_a_folder_is_one_route(tmp_path: Path, routes_dir: Path,
                                                            write_spec) -> None:
    spec = load_spec(write_spec(tmp_path, """
[routes]
files = ["routes/hill.csv"]
folders = ["routes"]
[methods.nlp]
"""))
    assert [r.name for r in spec.routes] == ["hill", "steep"]
