"""Fitting a critical-power rider to activity files: synthetic and real data, the CLI."""

from __future__ import annotations

import datetime as dt
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ebike_ocp.cli import main
from ebike_ocp.errors import InputError
from ebike_ocp.model import critical_power as cpm
from ebike_ocp.params.cp_rider import CpRider
from ebike_ocp.params.riders import load_rider
from ebike_ocp.riders.activity import Activity, read_activity
from ebike_ocp.riders.fit import fit_rider
from ebike_ocp.riders.mmp import activity_mmp_w, mean_maximal_power_w

DATA = Path(__file__).parent / "data"
EDGE = DATA / "p_edge810_vector_power_78min.fit"
INDOOR = DATA / "p_indoor_trainer_power_38min.fit"
TRUE = CpRider(cp_w=280.0, w_prime_j=22000.0, p_max_w=1150.0, decline_w=15.0, mass_kg=72.0)


def all_out_ride(r: CpRider, seconds: int, noise: float = 0.01, seed: int = 1) -> np.ndarray:
    """1-Hz power of an all-out ride from fresh under the model, with relative noise: every
    prefix is a maximal effort, so its MMP is the model's power-duration curve."""
    sof, p = 0.0, np.empty(seconds)
    for i in range(seconds):
        p[i] = float(cpm.available_power_w(sof, i + 0.5, r))
        sof = float(cpm.sof_step(sof, p[i], i + 0.5, 1.0, r))
    rng = np.random.default_rng(seed)
    return p * (1.0 + noise * rng.standard_normal(seconds))


def write_tcx(path: Path, power: np.ndarray, cadence: float = 88.0) -> None:
    t0 = dt.datetime(2024, 5, 1, 8, 0, tzinfo=dt.UTC)
    points = "".join(
        f"<Trackpoint><Time>{(t0 + dt.timedelta(seconds=i)).isoformat()}</Time>"
        f"<Cadence>{cadence:.0f}</Cadence><Extensions><ns3:TPX><ns3:Watts>{p:.0f}</ns3:Watts>"
        "</ns3:TPX></Extensions></Trackpoint>"
        for i, p in enumerate(power)
    )
    path.write_text(
        '<?xml version="1.0" encoding="UTF-8"?>'
        '<TrainingCenterDatabase xmlns="http://www.garmin.com/xmlschemas/TrainingCenterDatabase/v2"'
        ' xmlns:ns3="http://www.garmin.com/xmlschemas/ActivityExtension/v2"><Activities>'
        f'<Activity Sport="Biking"><Lap><Track>{points}</Track></Lap></Activity>'
        "</Activities></TrainingCenterDatabase>"
    )


def test_mmp_of_a_known_series() -> None:
    p = np.array([100.0] * 60 + [400.0] * 30 + [0.0] * 30)
    mmp = activity_mmp_w(p, np.array([10, 30, 60, 120]))
    np.testing.assert_allclose(mmp, [400.0, 400.0, 250.0, (6000 + 12000) / 120])
    # Irregular intervals (a plan): the energy is integrated exactly.
    t = np.array([0.0, 45.0, 60.0, 100.0])
    m = mean_maximal_power_w(t, np.array([200.0, 500.0, 100.0]), np.array([15.0, 100.0]))
    np.testing.assert_allclose(m, [500.0, (9000 + 7500 + 4000) / 100])


@pytest.mark.parametrize("hours", [3.0, 0.5])
def test_fit_recovers_cp_and_w_prime_from_a_synthetic_ride(hours: float) -> None:
    power = all_out_ride(TRUE, int(hours * 3600))
    fit = fit_rider([Activity(path=Path("synthetic"), power_w=power, cadence_rpm=None,
                              n_samples=power.size)])
    assert fit.rider.cp_w == pytest.approx(TRUE.cp_w, rel=0.05)
    assert fit.rider.w_prime_j == pytest.approx(TRUE.w_prime_j, rel=0.05)
    assert fit.rider.p_max_w == pytest.approx(TRUE.p_max_w, rel=0.05)
    # the long-ride term is never fitted (easy long rides show pacing): assumed, and said so
    assert not fit.decline_fitted and fit.labels["decline_w"][0] == "assumed"
    assert fit.maximal_efforts and fit.rms_residual_pct < 1.5
    assert {fit.labels[k][0] for k in ("cp_w", "w_prime_j", "p_max_w")} == {"fitted"}
    assert not fit.refusals


def test_real_files_give_a_plausible_fit_with_honest_statements() -> None:
    fit = fit_rider([read_activity(EDGE), read_activity(INDOOR)])
    r = fit.rider
    assert 200.0 < r.cp_w < 360.0  # the 78-min ride averages 275 W
    assert r.cp_w < float(np.max(fit.mmp_w))
    assert fit.rms_residual_pct < 6.0
    assert not fit.decline_fitted
    # Neither file holds a CP test: the fit must say its figures are uncertain or low.
    assert not fit.maximal_efforts
    assert any("W'" in s for s in fit.statements)
    indoor = fit_rider([read_activity(INDOOR)])
    assert not indoor.maximal_efforts and any("sprint" in s for s in indoor.statements)
    # no effort of 3-20 min: CP is labelled a lower bound, with the reason
    label, why = indoor.labels["cp_w"]
    assert label == "lower bound" and "between 3 and 20 min" in why
    # P_max near the best 5 s is a lower bound (the outdoor ride: 5 s 591 W)
    edge = fit_rider([read_activity(EDGE)])
    assert edge.labels["p_max_w"][0] == "lower bound"
    assert edge.rider.p_max_w < 1.15 * float(edge.mmp_w[0])


def test_cli_fit_writes_a_usable_rider_file_and_figure(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]
                                                       ) -> None:
    ride = tmp_path / "ride.tcx"
    write_tcx(ride, all_out_ride(TRUE, 1500))
    out = tmp_path / "me.toml"
    assert main(["rider", "fit", str(ride), "--out", str(out), "--mass", "72"]) == 0
    text = capsys.readouterr().out
    assert "CP " in text and "residuals" in text
    spec = load_rider(str(out))
    assert spec.cp.cp_w == pytest.approx(TRUE.cp_w, rel=0.05)
    assert spec.cp.mass_kg == 72.0
    assert (tmp_path / "me.png").stat().st_size > 20_000
    assert read_activity(ride).cadence_rpm is not None


@pytest.mark.parametrize("where", ["folder", "under a file", "figure a folder"])
def test_cli_fit_bad_output_paths_exit_2_before_any_work(tmp_path: Path, where: str,
                                                         capsys: pytest.CaptureFixture[str]
                                                         ) -> None:
    """--out a folder, --out under a file, --figure a folder: each was a traceback (exit 1),
    the last after the rider file was written. Now one line, exit 2, nothing written."""
    ride = tmp_path / "ride.tcx"
    write_tcx(ride, all_out_ride(TRUE, 1500))
    (tmp_path / "afile").write_text("")
    args = {"folder": ["--out", str(tmp_path)],
            "under a file": ["--out", str(tmp_path / "afile" / "me.toml")],
            "figure a folder": ["--out", str(tmp_path / "new" / "me.toml"),
                                "--figure", str(tmp_path)]}[where]
    before = sorted(tmp_path.rglob("*"))
    assert main(["rider", "fit", str(ride), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and ("is a folder, not a file" in err or "not a folder" in err)
    assert sorted(tmp_path.rglob("*")) == before


def test_cli_fit_on_the_real_files_says_no_maximal_efforts(tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]
                                                           ) -> None:
    assert main(["rider", "fit", str(INDOOR)]) == 0
    out = capsys.readouterr().out
    assert "note:" in out and ("lower bound" in out or "uncertain" in out)


def test_file_without_power_exits_2_with_one_line(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    ride = tmp_path / "nopower.tcx"
    ride.write_text(
        '<TrainingCenterDatabase xmlns="http://www.garmin.com/xmlschemas/'
        'TrainingCenterDatabase/v2"><Activities><Activity><Lap><Track>'
        "<Trackpoint><Time>2024-05-01T08:00:00Z</Time></Trackpoint>"
        "<Trackpoint><Time>2024-05-01T08:00:01Z</Time></Trackpoint>"
        "</Track></Lap></Activity></Activities></TrainingCenterDatabase>"
    )
    out = tmp_path / "me.toml"
    assert main(["rider", "fit", str(ride), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no power" in err
    assert not out.exists()


@pytest.mark.parametrize("content,needle", [
    (b"\x0e\x10garbage", "FIT"), (None, "does not exist"),
])
def test_unreadable_activity_files_exit_2(tmp_path: Path, content: bytes | None, needle: str,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "x.fit"
    if content is not None:
        path.write_bytes(content)
    assert main(["rider", "fit", str(path)]) == 2
    assert needle in capsys.readouterr().err


def test_too_short_a_file_is_refused() -> None:
    with pytest.raises(InputError, match="minutes"):
        fit_rider([Activity(path=Path("s"), power_w=np.full(300, 200.0), cadence_rpm=None,
                            n_samples=300)])


@settings(max_examples=25)
@given(st.lists(st.integers(0, 2000), min_size=2, max_size=60), st.integers(1, 4))
def test_tcx_power_round_trips_on_the_1s_grid(watts: list[int], step: int) -> None:
    """Samples every ``step`` seconds (at most MAX_HOLD_S apart): each second holds the latest
    sample's power, so the energy is that of the samples held over their spacing."""
    import tempfile

    power = np.repeat(np.asarray(watts, dtype=float), step)[: (len(watts) - 1) * step + 1]
    sparse = power[::step]
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "r.tcx"
        t0 = dt.datetime(2024, 5, 1, 8, 0, tzinfo=dt.UTC)
        points = "".join(
            f"<Trackpoint><Time>{(t0 + dt.timedelta(seconds=i * step)).isoformat()}</Time>"
            f"<Extensions><ns3:TPX><ns3:Watts>{p:.0f}</ns3:Watts></ns3:TPX></Extensions>"
            "</Trackpoint>" for i, p in enumerate(sparse))
        path.write_text(
            '<TrainingCenterDatabase xmlns="http://www.garmin.com/xmlschemas/'
            'TrainingCenterDatabase/v2" xmlns:ns3="http://www.garmin.com/xmlschemas/'
            f'ActivityExtension/v2"><Activities><Activity><Lap><Track>{points}</Track></Lap>'
            "</Activity></Activities></TrainingCenterDatabase>")
        act = read_activity(path)
    np.testing.assert_array_equal(act.power_w, power)
    assert act.n_samples == len(sparse)


def test_a_lower_bound_p_max_is_not_below_the_files_best_5_s() -> None:
    """The indoor trainer file alone: the least squares gave P_max 283 W, its best 5 s is
    297 W. A lower bound below the data says less than the data: raised until the curve
    reaches the best 5 s, and the label says from what to what."""
    fit = fit_rider([read_activity(INDOOR)])
    label, why = fit.labels["p_max_w"]
    assert label == "lower bound"
    assert fit.model_w[0] >= fit.mmp_w[0] - 0.5 and fit.rider.p_max_w >= fit.mmp_w[0]
    assert "raised from the fit's" in why


def test_w_prime_beside_a_lower_bound_cp_is_not_determined_not_a_lower_bound() -> None:
    """The indoor file holds no maximal effort of 3-20 min: CP is a lower bound, and the W'
    fitted with it came out high (41 kJ, above trained riders' 10-30 kJ), so calling it a
    lower bound would say the opposite of what it is."""
    fit = fit_rider([read_activity(INDOOR)])
    assert fit.labels["cp_w"][0] == "lower bound"
    label, why = fit.labels["w_prime_j"]
    assert label == "not determined" and "too high or too low" in why
    assert not any("W' are lower bounds" in s for s in fit.statements)
