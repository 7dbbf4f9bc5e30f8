"""Sections and the cue sheet: terrain sections, fixed sections, time-weighted targets, clock
times, the optional % of threshold and assist-mode columns."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ebike_ocp.errors import InputError
from ebike_ocp.export.cues import CueSheet, format_clock, parse_start
from ebike_ocp.export.sections import CLIMB_GRADE, SHORT_GAP_M, classify_grade, plan_sections
from ebike_ocp.plan.plan import PLAN_COLUMNS, Plan
from ebike_ocp.routes.climbs import find_climbs

from .conftest import START


def synthetic_plan(grades: list[tuple[float, float]], step_m: float = 100.0,
                   v_mps: float = 8.0, p_rider_w: float | np.ndarray = 200.0,
                   extra: dict | None = None) -> Plan:
    """A plan over (length m, grade) pieces at constant speed; rider power per row."""
    lengths = [n for n, _ in grades]
    d = np.arange(0.0, sum(lengths) + 0.5 * step_m, step_m)
    slope = np.concatenate([np.full(round(n / step_m), g) for n, g in grades])
    e = np.concatenate(([100.0], 100.0 + np.cumsum(slope * step_m)))
    n = d.size
    cols = {c: np.zeros(n) for c in PLAN_COLUMNS}
    cols.update(distance_m=d, elevation_m=e, grade=np.append(slope, slope[-1]),
                time_s=d / v_mps, v_mps=np.full(n, v_mps), soc=np.linspace(1, 0.2, n),
                sof=np.linspace(0, 0.5, n), p_rider_w=np.broadcast_to(p_rider_w, (n,)).copy())
    cols.update(extra or {})
    return Plan(table=pd.DataFrame(cols), summary={"route": "synthetic", "final_soc": 0.2})


def test_terrain_sections_find_the_climb_and_the_descent() -> None:
    plan = synthetic_plan([(5000, 0.0), (4000, 0.06), (3000, -0.05), (4000, 0.0)])
    kinds = [(s.kind, round(s.start_m), round(s.end_m)) for s in plan_sections(plan)]
    assert kinds == [("flat", 0, 5000), ("climb", 5000, 9000), ("descent", 9000, 12000),
                     ("flat", 12000, 16000)]


def test_short_bumps_are_merged_into_their_surroundings() -> None:
    # a 300 m kicker inside a 6 km flat is not a section of its own
    plan = synthetic_plan([(3000, 0.0), (300, 0.08), (3000, 0.0)])
    secs = plan_sections(plan, min_length_m=2000.0)
    assert len(secs) == 1 and secs[0].kind == "flat"
    assert secs[0].grade == pytest.approx(300 * 0.08 / 6300)


def test_long_sections_are_cut_and_fixed_sections_on_request() -> None:
    plan = synthetic_plan([(25000, 0.0)])
    cut = plan_sections(plan, max_length_m=10000)
    assert len(cut) == 3 and all(8300 <= s.length_m <= 8400 for s in cut)  # nearest rows
    fixed = plan_sections(plan, every_m=5000)
    assert [round(s.start_m) for s in fixed] == [0, 5000, 10000, 15000, 20000]


def test_section_power_is_time_weighted() -> None:
    # rider power alternates per row; rows of the slow half last twice as long
    plan = synthetic_plan([(4000, 0.0)], p_rider_w=np.tile([100.0, 300.0], 21)[:41])
    t = plan.column("time_s").copy()
    t[1:] = np.cumsum(np.where(np.arange(40) % 2 == 0, 20.0, 10.0))  # 100 W rows: 20 s
    plan.table["time_s"] = t
    (s,) = plan_sections(plan, every_m=1e6)
    assert s.p_rider_w == pytest.approx((100 * 20 + 300 * 10) / 30)
    assert s.split_s == pytest.approx(t[-1])
    assert s.v_mps == pytest.approx(4000 / t[-1])


@given(st.lists(st.tuples(st.integers(1, 40), st.floats(-0.12, 0.12)), min_size=1,
                max_size=12),
       st.floats(500.0, 4000.0))
def test_sections_tile_the_route(pieces: list[tuple[int, float]], min_len: float) -> None:
    plan = synthetic_plan([(100.0 * n, g) for n, g in pieces])
    d, e = plan.column("distance_m"), plan.column("elevation_m")
    for gain in (None, 150.0):
        secs = plan_sections(plan, min_length_m=min_len, max_length_m=4 * min_len,
                             climb_gain_m=gain)
        assert secs[0].start_m == 0.0 and secs[-1].end_m == d[-1]
        for a, b in itertools.pairwise(secs):
            assert a.end_row == b.start_row
        assert sum(s.split_s for s in secs) == pytest.approx(plan.travel_time_s)
        for s in secs:
            assert s.kind == classify_grade(s.grade)
        if gain is None:  # by grade alone: no section under the minimum
            if len(secs) > 1:
                assert min(s.length_m for s in secs) >= min_len - 100.0  # one row of snapping
        else:  # each climb's top is a section's end, its foot one's start (or the start)
            rows = {s.start_row for s in secs} | {secs[-1].end_row}
            for c in find_climbs(d, e, min_gain_m=gain):
                assert c.end in rows or d[-1] - d[c.end] < SHORT_GAP_M  # near the finish
                assert c.start in rows or d[c.start] - d[max(r for r in rows if r <= c.start)
                                                         ] < SHORT_GAP_M


def test_classify_grade_threshold() -> None:
    assert classify_grade(CLIMB_GRADE) == "climb"
    assert classify_grade(-CLIMB_GRADE) == "descent"
    assert classify_grade(0.0199) == "flat"


@pytest.mark.parametrize("text", ["7:30x", "24:00", "07:60", "", "0730", "noon"])
def test_bad_start_times_are_refused(text: str) -> None:
    with pytest.raises(InputError, match="HH:MM"):
        parse_start(text)


def test_a_local_start_needs_the_plans_position() -> None:
    """Without positions there is no zone to read a local time in: refused, not taken as UTC."""
    for text in ("07:30", "2027-05-10T07:30"):
        with pytest.raises(InputError, match=r"no positions; give the UTC offset"):
            parse_start(text)
    start = parse_start("07:30Z")
    assert start is not None and start.zone == "UTC+00:00"


def _clock_s(text: str) -> int:
    start = parse_start(f"{text}Z")  # a bare clock time at UTC (no position: no zone)
    assert start is not None
    return start.seconds_after_midnight


def test_clock_wraps_past_midnight() -> None:
    assert format_clock(_clock_s("23:30") + 3600) == "00:30"
    assert _clock_s("7:05") == 7 * 3600 + 5 * 60


def test_last_clock_time_is_start_plus_travel_time(climb_plan_dir: Path) -> None:
    """From `ebike-ocp optimize mt-tam-climb --export all --start 07:30`: the cues.csv clock
    of the last section is 07:30 plus the plan's travel time."""
    cues = pd.read_csv(climb_plan_dir / "cues.csv")
    travel_s = pd.read_csv(climb_plan_dir / "plan.csv")["time_s"].iloc[-1]
    assert cues["clock"].iloc[-1] == format_clock(_clock_s(START) + travel_s, seconds=True)
    h, m, s = (int(x) for x in cues["clock"].iloc[-1].split(":"))
    assert (3600 * h + 60 * m + s) - 7.5 * 3600 == pytest.approx(travel_s, abs=0.5)
    # and every clock is the start plus that section's elapsed time
    for clock, elapsed in zip(cues["clock"], cues["elapsed"], strict=True):
        ch, cm, cs = (int(x) for x in clock.split(":"))
        eh, em, es = (int(x) for x in elapsed.split(":"))
        assert (3600 * ch + 60 * cm + cs) - 7.5 * 3600 == pytest.approx(
            3600 * eh + 60 * em + es, abs=1)


def test_cue_sheet_files_and_human_units(climb_plan_dir: Path) -> None:
    cues = pd.read_csv(climb_plan_dir / "cues.csv")
    assert list(cues.columns) == [
        "section", "kind", "start_km", "length_km", "grade_pct", "rider_w", "rider_pct_cp",
        "motor_w", "speed_kmh", "split", "elapsed", "clock", "soc_end_pct", "sof_end_pct"]
    # the default rider (trained-amateur) has a critical power: the target as % of it
    cp_w = json.loads((climb_plan_dir / "summary.json").read_text())["rider"]["parameters"]["cp_w"]
    assert cues["rider_pct_cp"].to_numpy() == pytest.approx(
        100.0 * cues["rider_w"].to_numpy() / cp_w, abs=1.0)
    assert cues["length_km"].sum() == pytest.approx(20.0, abs=0.05)
    md = (climb_plan_dir / "cues.md").read_text()
    assert md.count("\n| ") == len(cues) + 1 and "07:30" in md
    html = (climb_plan_dir / "cues.html").read_text()
    assert html.count("<tr data-section=") == len(cues) and "@page" in html
    assert "<script" not in html and "http" not in html.split("<body>")[1]


def test_threshold_and_mode_columns_appear_only_when_the_plan_has_them() -> None:
    base = synthetic_plan([(3000, 0.0), (3000, 0.05)])
    assert "assist_mode" not in CueSheet.from_plan(base).frame()
    n = base.table.shape[0]
    modes = np.where(np.arange(n) < n // 2, "eco", "turbo")
    with_modes = synthetic_plan([(3000, 0.0), (3000, 0.05)], extra={"assist_mode": modes})
    with_modes.summary["params"] = {"rider": {"cp_w": 250.0}}
    frame = CueSheet.from_plan(with_modes).frame()
    assert list(frame["assist_mode"]) == ["eco", "turbo"]
    assert list(frame["rider_pct_cp"]) == [80, 80]  # 200 W of a 250 W CP
    assert "mode" in CueSheet.from_plan(with_modes).to_markdown()


@given(st.integers(0, 23), st.integers(0, 59), st.floats(0.0, 3 * 86400.0))
def test_clock_round_trip(h: int, m: int, elapsed: float) -> None:
    start = _clock_s(f"{h}:{m:02d}")
    assert start == _clock_s(f"{h:02d}:{m:02d}") == 3600 * h + 60 * m
    assert format_clock(start) == f"{h:02d}:{m:02d}"
    clock = format_clock(start + elapsed, seconds=True)
    hh, mm, ss = (int(x) for x in clock.split(":"))
    assert (3600 * hh + 60 * mm + ss - start - round(elapsed)) % 86400 == 0


@pytest.mark.parametrize(("min_m", "max_m", "every_m"), [(10.0, 20.0, None), (1.0, 1.0, None),
                                                        (1.0, 1e9, 30.0), (1.0, 1e9, 1e9)])
def test_sections_shorter_than_a_row_are_never_empty(min_m, max_m, every_m) -> None:
    plan = synthetic_plan([(1000, 0.0), (1000, 0.05)])
    secs = plan_sections(plan, min_length_m=min_m, max_length_m=max_m, every_m=every_m)
    assert all(s.length_m > 0 and s.split_s > 0 for s in secs)
    assert sum(s.length_m for s in secs) == pytest.approx(2000.0)


def test_a_tiny_negative_grade_prints_as_zero_not_minus_zero() -> None:
    """-0.03 % rounds to 0.0 %: the cue sheet says +0.0 (flat), never -0.0, in every file."""
    sheet = CueSheet.from_plan(synthetic_plan([(3000, -0.0003), (3000, 0.05)]))
    first = sheet.rows()[0]
    assert first["kind"] != "climb" and first["grade_pct"] == 0.0
    assert str(first["grade_pct"]) == "0.0"  # not "-0.0"
    for text in (sheet.to_csv(), sheet.to_markdown(), sheet.describe(sheet.sections[0])):
        assert "-0.0" not in text, text
    assert "+0.0 %" in sheet.describe(sheet.sections[0])
    assert sheet.rows()[1]["grade_pct"] == 5.0  # real grades are untouched
