"""E-bike classes: named sets with sources, files, TOML overrides, validation."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from ebike_ocp.errors import InputError
from ebike_ocp.params import (
    EBIKE_CLASSES,
    Params,
    describe_ebike,
    load_ebike,
    load_params,
    params_to_toml,
    with_ebike,
)

EXPECTED = {"paper", "eu-pedelec", "us-class-1", "us-class-2", "us-class-3", "s-pedelec"}


def test_the_classes_and_their_legal_limits() -> None:
    assert set(EBIKE_CLASSES) == EXPECTED
    m = {n: c.motor for n, c in EBIKE_CLASSES.items()}
    assert m["eu-pedelec"].assist_cutoff_kmh == 25.0 and m["eu-pedelec"].p_rated_w == 250.0
    assert m["us-class-1"].assist_cutoff_kmh == pytest.approx(32.187, abs=1e-3)
    assert m["us-class-3"].assist_cutoff_kmh == pytest.approx(45.062, abs=1e-3)
    assert m["s-pedelec"].assist_cutoff_kmh == 45.0
    assert all(m[n].p_rated_w <= 750.0 for n in ("us-class-1", "us-class-2", "us-class-3"))
    assert all(m[n].p_motoring_max_w <= 750.0 for n in ("us-class-1", "us-class-2", "us-class-3"))
    assert not m["us-class-2"].pedal_required
    assert all(m[n].pedal_required for n in EXPECTED - {"paper", "us-class-2"})
    assert m["eu-pedelec"].p_regen_max_w == 0.0 and m["s-pedelec"].p_regen_max_w > 0.0


def test_paper_class_is_the_papers_bike_exactly() -> None:
    assert EBIKE_CLASSES["paper"].apply(Params()) == Params()
    assert math.isinf(Params().motor.assist_cutoff_kmh)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_value_of_every_class_has_a_source(name: str) -> None:
    c = EBIKE_CLASSES[name]
    for section in ("motor", "battery"):
        for f in dataclasses.fields(getattr(c, section)):
            assert c.sources.get(f"{section}.{f.name}"), f"{name}: {section}.{f.name} unsourced"


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_class_round_trips_through_toml(tmp_path: Path, name: str) -> None:
    p = EBIKE_CLASSES[name].apply(Params())
    f = tmp_path / "p.toml"
    f.write_text(params_to_toml(p))
    assert load_params(f) == p
    assert describe_ebike(p).startswith(f"bike {name}:")


def test_toml_accepts_a_cutoff_override(tmp_path: Path) -> None:
    f = tmp_path / "p.toml"
    f.write_text("[motor]\nassist_cutoff_kmh = 25\n")
    assert load_params(f).motor.assist_cutoff_kmh == 25.0
    f.write_text('ebike = "eu-pedelec"\n[motor]\nassist_mode = "tour"\n')
    p = load_params(f)
    assert p.ebike == "eu-pedelec" and p.motor.assist_mode == "tour"
    assert p.motor.p_rated_w == 250.0


def test_ebike_file(tmp_path: Path) -> None:
    f = tmp_path / "my-bike.toml"
    f.write_text(
        'base = "eu-pedelec"\n[motor]\nassist_cutoff_kmh = 20\n[battery]\ncapacity_ah = 20\n'
    )
    c = load_ebike(f)
    assert c.name == "my-bike" and c.motor.assist_cutoff_kmh == 20.0
    assert c.battery.capacity_ah == 20.0 and c.motor.p_rated_w == 250.0
    assert c.sources["motor.assist_cutoff_kmh"] == "my-bike.toml"
    p = with_ebike(Params(), f)
    assert p.ebike == "my-bike"


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("[motor]\nassist_cutoff_kmh = -5\n", "motor.assist_cutoff_kmh must be > 0, got -5"),
        ("[motor]\nassist_cutoff_kmh = nan\n", "motor.assist_cutoff_kmh must be finite or inf"),
        ("[motor]\np_rated_w = inf\n", "motor.p_rated_w must be finite, got inf"),
        ("[motor]\npedal_required = 1\n", "motor.pedal_required must be true or false, got 1"),
        ("[motor]\nassist_mode = 3\n", "motor.assist_mode must be a string, got 3"),
        ('[motor]\nassist_mode = "boost"\n', "motor.assist_mode 'boost' is not a mode"),
        ("[motor]\nassist_mode_ratios = [1.0]\n", "assist_mode_names has 4 entries but"),
        ("[motor]\nassist_mode_ratios = [1, 2, 3, 9]\n", "ratio 9 is above motor.assist_ratio_max"),
        ("[motor]\nassist_ratio_max = inf\n", "assist_ratio_max must be finite when"),
        ("[motor]\nassist_taper_kmh = 30\n", "assist_taper_kmh (30) must be below"),
        ("[motor]\nassist_mode_names = ['a', '']\nassist_mode_ratios = [1, 2]\n",
         "list of non-empty strings"),
        ("[motor]\nassist_cutof_kmh = 25\n", "unknown parameter motor.assist_cutof_kmh"),
        ("[motor]\nassist_cutoff_kmh = 500\n", "motor.assist_cutoff_kmh must be <= 200, got 500"),
        ("[motor]\nassist_ratio_max = 1e6\n", "motor.assist_ratio_max must be <= 100"),
    ],
)
def test_bad_values_name_field_and_value(tmp_path: Path, text: str, fragment: str) -> None:
    f = tmp_path / "bad.toml"
    f.write_text('ebike = "eu-pedelec"\n' + text)
    with pytest.raises(InputError, match=None) as info:
        load_params(f)
    assert fragment in str(info.value)


def test_unknown_class_and_bad_files(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="unknown e-bike class 'moped'"):
        load_ebike("moped")
    with pytest.raises(InputError, match="does not exist"):
        load_ebike(tmp_path / "nope.toml")
    f = tmp_path / "x.toml"
    f.write_text("[rider]\nmass_kg = 60\n")
    with pytest.raises(InputError, match="holds only \\[motor\\] and \\[battery\\]"):
        load_ebike(f)
    f.write_text("[motor\n")
    with pytest.raises(InputError, match="not valid TOML"):
        load_ebike(f)


def test_template_of_a_class_names_the_class_sources(tmp_path: Path) -> None:
    p = with_ebike(Params(), "eu-pedelec").replace(motor={"efficiency": 0.75})
    text = params_to_toml(p)
    assert "p_regen_max_w = 0.0  # a mid-drive drives the chain through the freewheel" in text
    assert "efficiency = 0.75  # override of the e-bike class" in text
    f = tmp_path / "p.toml"
    f.write_text(text)
    assert load_params(f) == p
    # a bike from a file: its values round-trip (the label is a comment)
    bike = tmp_path / "mine.toml"
    bike.write_text('base = "eu-pedelec"\n[motor]\nassist_cutoff_kmh = 20\n')
    q = with_ebike(Params(), bike)
    f.write_text(params_to_toml(q))
    again = load_params(f)
    assert again.motor == q.motor and again.battery == q.battery


def test_a_peak_lowered_below_its_rating_is_said_to_have_no_heat_limit() -> None:
    p = Params().replace(motor={"p_motoring_max_w": 500.0})  # the paper's 800 W rating kept
    line = describe_ebike(p)
    assert "500 W peak (below its 800 W rating: no heat limit)" in line
    assert "W rated" not in line
    assert "800 W peak / 800 W rated" in describe_ebike(Params())
