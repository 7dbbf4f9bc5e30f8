"""Parameter sets: defaults with sources, TOML overrides, validation messages."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from ebike_ocp.errors import InputError
from ebike_ocp.params import PARAMETER_SETS, Params, get_parameter_set, load_params


def test_paper_values_are_the_default() -> None:
    p = Params()
    assert p.total_mass_kg == pytest.approx(100.6)
    assert (p.rider.fatigue_k_per_s, p.rider.recovery_r_per_s, p.rider.mvc_n) == (
        0.0153, 0.0063, 1000.0,
    )
    assert (p.rider.p_max_w, p.motor.p_motoring_max_w, p.limits.v_max_mps) == (500, 800, 14)


def test_every_field_names_its_source_and_assumptions_say_so() -> None:
    p = Params()
    for section in dataclasses.fields(p):
        if section.name in ("name", "ebike"):
            continue
        for f in dataclasses.fields(getattr(p, section.name)):
            source = f.metadata["source"]
            assert source, f"{section.name}.{f.name} has no source"
    battery_src = dataclasses.fields(p.battery)[1].metadata["source"]
    assert battery_src.startswith("assumption")


def test_toml_overrides_fields(tmp_path: Path) -> None:
    f = tmp_path / "p.toml"
    f.write_text('name = "light"\n[rider]\nmass_kg = 70.0\n[battery]\ncapacity_ah = 14\n')
    p = load_params(f)
    assert p.rider.mass_kg == 70.0
    assert p.battery.capacity_ah == 14.0
    assert p.name == "light"
    assert p.bike == Params().bike


def test_toml_can_start_from_another_named_set(tmp_path: Path) -> None:
    f = tmp_path / "p.toml"
    f.write_text('base = "paper-70rpm"\n[rider]\np_max_w = 450\n')
    p = load_params(f)
    assert p.drivetrain == PARAMETER_SETS["paper-70rpm"].drivetrain
    assert p.rider.p_max_w == 450


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("[rider]\nmass_kg = -3\n", "rider.mass_kg must be > 0, got -3"),
        ("[rider]\nmass_kg = nan\n", "rider.mass_kg must be finite"),
        ("[battery]\ncapacity_ah = 0\n", "battery.capacity_ah must be > 0, got 0"),
        ("[rider]\nmas_kg = 70\n", "unknown parameter rider.mas_kg"),
        ("[rotor]\nx = 1\n", "unknown parameter section 'rotor'"),
        ("[rider]\nmass_kg = \"heavy\"\n", "rider.mass_kg must be a number, got 'heavy'"),
        ("[motor]\nefficiency = 1.5\n", "motor.efficiency must be <= 1, got 1.5"),
        ("[battery]\ninternal_resistance_ohm = 0.5\n", "internal_resistance_ohm (0.5) is too high"),
        ("[rider\n", "is not valid TOML"),
        ("[drivetrain]\ncassette_teeth = []\n", "drivetrain.cassette_teeth must be a non-empty"),
    ],
)
def test_invalid_files_name_field_and_value(tmp_path: Path, text: str, fragment: str) -> None:
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(InputError) as err:
        load_params(f)
    assert fragment in str(err.value)
    assert "\n" not in str(err.value)


def test_missing_file_and_unknown_set_are_input_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        load_params(tmp_path / "nope.toml")
    with pytest.raises(InputError, match="unknown parameter set 'fast'"):
        get_parameter_set("fast")


def test_to_dict_round_trips_through_overrides() -> None:
    p = PARAMETER_SETS["paper-70rpm"]
    d = p.to_dict()
    again = Params().replace(**{k: v for k, v in d.items() if k not in ("name", "ebike")})
    assert again.to_dict() | {"name": d["name"]} == d


def test_docs_list_every_parameter_with_its_source() -> None:
    doc = (Path(__file__).resolve().parents[2] / "docs" / "model.md").read_text(encoding="utf-8")
    p = Params()
    for section in dataclasses.fields(p):
        if section.name in ("name", "ebike"):
            continue
        for f in dataclasses.fields(getattr(p, section.name)):
            name = f"{section.name}.{f.name}"
            assert f"`{name}`" in doc, f"docs/model.md lacks {name}"


@pytest.mark.parametrize("name", sorted(PARAMETER_SETS))
def test_toml_template_round_trips(tmp_path: Path, name: str) -> None:
    from ebike_ocp.params import params_to_toml

    f = tmp_path / "p.toml"
    f.write_text(params_to_toml(PARAMETER_SETS[name]))
    assert load_params(f).to_dict() == PARAMETER_SETS[name].to_dict()


def test_a_rider_table_that_only_names_the_model_stands(tmp_path: Path) -> None:
    """``[rider] model = "force-fatigue"`` is the paper's rider (the base set's values): it
    was taken for no rider table and the default preset (critical power) rode instead."""
    from ebike_ocp.cli.common import resolve_rider_params

    f = tmp_path / "p.toml"
    f.write_text('[rider]\nmodel = "force-fatigue"\n')
    params, spec = resolve_rider_params(f, None)
    assert params.rider.model == "force-fatigue" and spec.name.startswith("rider of")
    f.write_text("[battery]\ncapacity_ah = 10.0\n")  # no [rider]: the default preset rides
    params, _ = resolve_rider_params(f, None)
    assert params.rider.model == "critical-power"


def test_a_bike_without_modes_offers_only_the_free_split(tmp_path: Path) -> None:
    """The paper's bike has no assist modes: 'auto' (a mode per section) is not offered."""
    f = tmp_path / "p.toml"
    f.write_text('[motor]\nassist_mode = "foo"\n')
    with pytest.raises(InputError, match=r"known: '' \(free split\)\)$"):
        load_params(f)


def test_a_named_sets_own_values_carry_their_own_sources(tmp_path: Path) -> None:
    """The exported template writes beside each value the source of that value: a named set's
    change its own (70 rpm, not the default's "90 rpm"), a value from a file "override"."""
    from ebike_ocp.params import params_to_toml

    def line(text: str, key: str) -> str:
        return next(ln for ln in text.splitlines() if ln.startswith(f"{key} = "))

    cadence = line(params_to_toml(PARAMETER_SETS["paper-70rpm"]), "preferred_cadence_radps")
    assert "70 rpm" in cadence and "90 rpm" not in cadence
    assert "90 rpm" in line(params_to_toml(PARAMETER_SETS["paper"]), "preferred_cadence_radps")
    f = tmp_path / "p.toml"
    f.write_text("[bike]\nrolling_resistance = 0.008\n")
    crr = line(params_to_toml(load_params(f)), "rolling_resistance")
    default = repr(Params().bike.rolling_resistance)
    assert crr.startswith(f"rolling_resistance = 0.008  # override of the default ({default}: ")
    assert "override" not in params_to_toml(Params())
