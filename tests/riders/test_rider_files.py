"""Rider presets and rider files: round trip, FTP conversion, bad files (exit 2)."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ebike_ocp.cli import main
from ebike_ocp.errors import InputError
from ebike_ocp.model.fatigue import sustainable_pedal_force_n
from ebike_ocp.params import Params
from ebike_ocp.params.cp_rider import MAX_CP_W_PER_KG, MAX_PEAK_W_PER_KG, CpRider
from ebike_ocp.params.riders import (
    CRITICAL_POWER,
    FORCE_FATIGUE,
    RIDER_PRESETS,
    load_rider,
    load_rider_file,
    rider_to_toml,
)
from ebike_ocp.riders.calibration import calibrate_force_fatigue, time_to_exhaustion_s


def test_presets_have_sources_for_every_figure() -> None:
    for name, spec in RIDER_PRESETS.items():
        if spec.model == FORCE_FATIGUE:
            assert name == "paper" and spec.force_fatigue is None  # the paper's rider as is
            continue
        for key in ("cp_w", "w_prime_j", "p_max_w", "mass_kg", "decline_w", "late_decline_w"):
            assert spec.sources.get(key), f"{name}.{key} has no source"
    cps = [RIDER_PRESETS[n].cp.cp_w / RIDER_PRESETS[n].cp.mass_kg
           for n in ("recreational", "trained-amateur", "elite")]
    assert cps == sorted(cps) and cps[0] < 2.5 and cps[-1] > 5.5  # recreational .. elite


def test_rider_file_round_trip(tmp_path: Path) -> None:
    spec = RIDER_PRESETS["elite"]
    path = tmp_path / "elite.toml"
    path.write_text(rider_to_toml(spec))
    back = load_rider(str(path))
    assert back.model == CRITICAL_POWER and back.cp == spec.cp and back.name == "elite"
    # every figure in the file says where it comes from (its own source or its default's)
    rider_table = path.read_text().split("[rider.sources]")[0]
    figures = [ln for ln in rider_table.splitlines()
               if "=" in ln and not ln.startswith(("name", "model", "notes", "#", "["))]
    assert len(figures) == len(spec.cp.to_dict())
    assert all("  # " in ln for ln in figures), figures
    # the notes and each figure's source load back as they were written
    assert back.notes == spec.notes
    assert all(back.sources[k] == v for k, v in spec.sources.items() if k in spec.cp.to_dict())


@given(
    cp=st.floats(100, 450), w=st.floats(8000, 35000), over=st.floats(300, 1200),
    mass=st.floats(45, 120), a=st.floats(0, 0.1),
)
def test_rider_file_round_trip_property(cp: float, w: float, over: float, mass: float,
                                        a: float) -> None:
    import tempfile

    rider = CpRider(cp_w=cp, w_prime_j=w, p_max_w=cp + over, mass_kg=mass,
                     decline_w=a * cp)
    spec = RIDER_PRESETS["elite"].__class__(name="x", model=CRITICAL_POWER, cp=rider)
    human = cp / mass <= MAX_CP_W_PER_KG and (cp + over) / mass <= MAX_PEAK_W_PER_KG
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "x.toml"
        path.write_text(rider_to_toml(spec))
        if not human:  # beyond any human per kilogram: refused, naming the figure
            with pytest.raises(InputError, match="W/kg"):
                load_rider_file(path)
            return
        back = load_rider_file(path).cp
    for key, value in rider.to_dict().items():
        assert getattr(back, key) == pytest.approx(value, abs=0.051)


def test_ftp_is_converted_and_the_conversion_named(tmp_path: Path) -> None:
    path = tmp_path / "me.toml"
    path.write_text("[rider]\nmass_kg = 70\nftp_w = 280\nw_prime_j = 18000\n")
    spec = load_rider(str(path))
    assert spec.cp.cp_w == pytest.approx(280.0)
    assert "FTP" in spec.sources["cp_w"] and "Allen & Coggan" in spec.sources["cp_w"]
    assert any("taken from the trained-amateur preset" in n for n in spec.notes)
    path.write_text("[rider]\nmass_kg = 70\nftp_w = 280\nftp_to_cp = 0.95\n")
    assert load_rider(str(path)).cp.cp_w == pytest.approx(266.0)


def test_force_fatigue_calibration_holds_cp_and_w_prime() -> None:
    """The paper's equations calibrated to a CP rider: CP is sustained exactly at the
    cadence, and the times to exhaustion above CP are within 20 % of the CP model's."""
    cp = RIDER_PRESETS["trained-amateur"].cp
    cal = calibrate_force_fatigue(cp, Params().rider)
    p = Params(rider=cal.rider)
    omega = p.drivetrain.preferred_cadence_radps
    f = sustainable_pedal_force_n(omega, p)
    assert f * p.bike.crank_length_m * omega == pytest.approx(cp.cp_w, rel=1e-6)
    for power, t_cp in ((cp.cp_w + cp.w_prime_j / 240.0, 240.0),
                        (cp.cp_w + cp.w_prime_j / 720.0, 720.0)):
        t_ff = time_to_exhaustion_s(power, cal.rider, omega, p.bike.crank_length_m)
        assert abs(t_ff / t_cp - 1.0) < 0.2
    assert time_to_exhaustion_s(0.99 * cp.cp_w, cal.rider, omega, p.bike.crank_length_m) == (
        float("inf"))


BAD_FILES = {
    "negative CP": ("[rider]\nmass_kg = 70\ncp_w = -5\n", "rider.cp_w"),
    "NaN": ("[rider]\nmass_kg = 70\ncp_w = nan\n", "rider.cp_w"),
    "string": ('[rider]\nmass_kg = 70\ncp_w = "fast"\n', "rider.cp_w"),
    "unknown field": ("[rider]\nmass_kg = 70\ncp_w = 250\nvo2max = 60\n", "vo2max"),
    "both CP and FTP": ("[rider]\nmass_kg = 70\ncp_w = 250\nftp_w = 260\n", "exactly one"),
    "neither": ("[rider]\nmass_kg = 70\n", "exactly one"),
    "no mass": ("[rider]\ncp_w = 250\n", "rider.mass_kg"),
    "P_max below CP": ("[rider]\nmass_kg = 70\ncp_w = 300\np_max_w = 250\n", "rider.p_max_w"),
    "decline too steep": ("[rider]\nmass_kg = 70\ncp_w = 200\ndecline_w = 60\n",
                          "rider.decline_w"),
    "bad model": ('[rider]\nmass_kg = 70\ncp_w = 250\nmodel = "magic"\n', "rider.model"),
    "not TOML": ("[rider\nmass_kg = 70\n", "not valid TOML"),
    "extra section": ("[rider]\nmass_kg = 70\ncp_w = 250\n[bike]\nmass_kg = 20\n", "bike"),
    # per kilogram beyond any human: 13 W/kg of CP, a 5-s peak of 50 W/kg
    "superhuman CP": ("[rider]\nmass_kg = 50\ncp_w = 650\np_max_w = 1200\n",
                      "rider.cp_w = 650 W is 13.0 W/kg"),
    "superhuman peak": ("[rider]\nmass_kg = 60\ncp_w = 300\np_max_w = 3000\n",
                        "rider.p_max_w = 3000 W is 50.0 W/kg"),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_rider_files_exit_2_naming_field_and_value(case: str, tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]
                                                       ) -> None:
    text, needle = BAD_FILES[case]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InputError, match=needle.replace("(", r"\(")):
        load_rider(str(path))
    assert main(["rider", "show", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err


def test_unknown_rider_name_and_missing_file_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["rider", "show", "nobody"]) == 2
    assert "trained-amateur" in capsys.readouterr().err  # lists the presets
    assert main(["rider", "show", "/nonexistent/me.toml"]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_a_parameter_files_superhuman_rider_is_refused_and_the_best_humans_load(
        tmp_path: Path) -> None:
    from ebike_ocp.errors import InputError
    from ebike_ocp.params import load_params

    bad = tmp_path / "p.toml"
    bad.write_text('[rider]\nmodel = "critical-power"\nmass_kg = 50\ncp_w = 650\n'
                   'w_prime_j = 40000\np_max_w = 2500\n')
    with pytest.raises(InputError, match=r"rider\.cp_w = 650 W is 13\.0 W/kg"):
        load_params(bad)
    best = tmp_path / "best.toml"  # a world-class 6.4 W/kg CP and a 24 W/kg sprint load
    best.write_text('[rider]\nmodel = "critical-power"\nmass_kg = 68\ncp_w = 435\n'
                    'w_prime_j = 25000\np_max_w = 1630\n')
    assert load_params(best).rider.cp_w == 435.0  # type: ignore[attr-defined]  # a CpRider
