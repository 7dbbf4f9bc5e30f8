"""NP, IF, TSS, VI and work against hand-computed values (issue 23, item 3), and the NP bound
the NLP poses (a 4th-power mean over T - 30 s)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ebike_ocp.metrics.intensity import (
    attach_intensity,
    effort_statement,
    intensity,
    normalized_power_w,
    np_upper_bound_w,
)


def test_a_steady_hour() -> None:
    # 200 W for an hour, FTP 250 W: NP 200, IF 0.8, TSS 100 x 1 x 0.64 = 64, VI 1, 720 kJ
    t = np.array([0.0, 3600.0])
    f = intensity(t, np.array([200.0, 200.0]), 250.0)
    assert f["np_w"] == pytest.approx(200.0)
    assert f["intensity_factor"] == pytest.approx(0.8)
    assert f["tss"] == pytest.approx(64.0)
    assert f["variability_index"] == pytest.approx(1.0)
    assert f["work_kj"] == pytest.approx(720.0)


def test_thirty_seconds_hard_then_thirty_easy() -> None:
    # 30 s at 400 W, 30 s at 0: the 31 trailing 30-s windows hold 400 (30 - j) / 30 W,
    # j = 0..30, so NP^4 = 400^4 sum_k k^4 / (31 x 30^4), sum_{k=0}^{30} k^4 = 5,273,999
    t = np.array([0.0, 30.0, 60.0])
    p = np.array([400.0, 0.0, 0.0])
    hand = 400.0 * (5273999 / (31 * 30 ** 4)) ** 0.25
    assert hand == pytest.approx(270.79, abs=0.01)
    f = intensity(t, p, 300.0)
    assert f["np_w"] == pytest.approx(hand, rel=1e-12)
    assert f["mean_power_w"] == pytest.approx(200.0)
    assert f["variability_index"] == pytest.approx(hand / 200.0)
    assert f["tss"] == pytest.approx(100.0 * (60 / 3600) * (hand / 300.0) ** 2)
    assert f["work_kj"] == pytest.approx(12.0)


def test_plan_intervals_are_resampled_with_the_energy_exact() -> None:
    # intervals of 12.5 s (a plan's rows): second 12 is half 100 W, half 300 W = 200 W. The
    # record is shorter than 30 s, so NP is its mean power
    t = np.array([0.0, 12.5, 25.0])
    p = np.array([100.0, 300.0, 300.0])
    assert normalized_power_w(t, p) == pytest.approx((12 * 100 + 200 + 12 * 300) / 25)


def test_alternating_minutes_match_the_continuous_ramp_value() -> None:
    # 1 min at 300 W, 1 min at 100 W, for 2 h: per 120 s the rolling mean is 30 s at 300,
    # a 30-s ramp, 30 s at 100 and a ramp; over a ramp the mean of r^4 is
    # (300^5 - 100^5) / (5 x 200), so NP^4 = (30 300^4 + 30 100^4 + 60 x 2.42e9) / 120
    edges = np.arange(0.0, 7201.0, 60.0)
    p = np.where(np.arange(edges.size) % 2 == 0, 300.0, 100.0)
    hand = ((30 * 300.0 ** 4 + 30 * 100.0 ** 4 + 60 * (300.0 ** 5 - 100.0 ** 5) / 1000.0)
            / 120.0) ** 0.25
    assert normalized_power_w(edges, p) == pytest.approx(hand, rel=2e-3)  # discrete ramps


@given(st.lists(st.tuples(st.floats(1.0, 200.0), st.floats(0.0, 800.0)), min_size=2,
                max_size=40))
def test_the_nlp_bound_is_never_below_np(rows: list[tuple[float, float]]) -> None:
    dt, p = (np.array(v) for v in zip(*rows, strict=True))
    t = np.concatenate([[0.0], np.cumsum(dt)])
    if t[-1] < 31.0:
        return
    assert np_upper_bound_w(t, np.append(p, p[-1])) >= normalized_power_w(
        t, np.append(p, p[-1])) * (1 - 1e-9)


def test_the_summary_says_when_a_plan_is_maximal() -> None:
    t = np.array([0.0, 3600.0])
    curve = [[60.0, 400.0], [600.0, 300.0], [3600.0, 252.0]]
    hard, easy = {"rider": {"ftp_w": 260.0, "power_duration": curve}}, {"rider": {
        "ftp_w": 260.0, "power_duration": curve}}
    attach_intensity(hard, t, np.array([250.0, 250.0]))
    attach_intensity(easy, t, np.array([180.0, 180.0]))
    assert hard["intensity"]["maximal"] and "maximal effort" in hard["intensity"]["statement"]
    assert not easy["intensity"]["maximal"] and easy["intensity"]["statement"].startswith(
        "submaximal")
    assert easy["intensity_factor"] == pytest.approx(180 / 260)
    assert easy["tss"] == pytest.approx(100 * (180 / 260) ** 2)
    assert easy["rider_work_kj"] == pytest.approx(648.0)
    assert effort_statement(t, np.array([1.0, 1.0]), []) == {}
    # under the curve everywhere but W' spent (a hard climb with an easy rest): maximal too
    spent = effort_statement(t, np.array([180.0, 180.0]), curve, max_sof=0.96)
    assert spent["maximal"] and "SOF" in spent["statement"]


def test_a_ride_under_the_30_s_window_says_its_np_is_its_mean() -> None:
    short, long_ = {"rider": {"ftp_w": 260.0}}, {"rider": {"ftp_w": 260.0}}
    attach_intensity(short, np.array([0.0, 8.0]), np.array([950.0, 950.0]))
    attach_intensity(long_, np.array([0.0, 30.0]), np.array([950.0, 950.0]))
    assert short["np_w"] == pytest.approx(950.0)
    assert "under NP's 30-s window" in short["intensity"]["note"]
    assert "note" not in long_["intensity"]
