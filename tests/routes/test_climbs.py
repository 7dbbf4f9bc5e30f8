"""The climbs of a profile: hysteresis, significant gain, foot and top past the false flats,
parts where the grade changes; the cue sheet's sections at them; ``route info --json``."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from ebike_ocp.cli import main
from ebike_ocp.export.sections import plan_sections
from ebike_ocp.plan.plan import PLAN_COLUMNS, Plan
from ebike_ocp.routes.climbs import find_climbs, turning_points


def profile(*legs: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Distance and elevation every 50 m of legs (length m, grade %), from 0 m."""
    d, e = [0.0], [0.0]
    for length, grade in legs:
        n = round(length / 50.0)
        for _ in range(n):
            d.append(d[-1] + 50.0)
            e.append(e[-1] + 50.0 * grade / 100.0)
    return np.array(d), np.array(e)


def test_a_dip_under_the_hysteresis_does_not_end_a_climb() -> None:
    # 4 km at 5 % (200 m), 20 m down, 3 km at 5 % (150 m): one climb of 330 m
    d, e = profile((2000, 0), (4000, 5), (500, -4), (3000, 5), (2000, -6))
    (c,) = find_climbs(d, e)
    assert c.start_m == pytest.approx(2000.0, abs=50) and c.end_m == pytest.approx(9500, abs=50)
    assert c.gain_m == pytest.approx(330.0, abs=1.0)
    # a 40 m dip does end it: two climbs of 200 and 150 m
    d, e = profile((2000, 0), (4000, 5), (1000, -4), (3000, 5), (2000, -6))
    assert [round(c.gain_m) for c in find_climbs(d, e)] == [200, 150]
    assert turning_points(e) == [0, 120, 140, 200, 240]  # the flat start is the first low


def test_small_climbs_are_not_climbs_and_false_flats_are_trimmed() -> None:
    # 10 km at 1 % (100 m) then 2 km at 6 % (120 m): the rise is 220 m, the climb 2 km
    d, e = profile((10000, 1.0), (2000, 6.0), (3000, -7.0), (2000, 5.0), (1000, -5))
    (c,) = find_climbs(d, e)  # the 100 m rise at the end is under 150 m
    assert c.start_m == pytest.approx(10000.0, abs=100) and c.end_m == pytest.approx(12000.0)
    assert c.grade_pct == pytest.approx(6.0, abs=0.2)
    assert len(find_climbs(d, e, min_gain_m=90.0)) == 2


def test_a_long_climb_is_split_where_its_grade_changes() -> None:
    # 4 km at 8 %, 3 km at 2 %, 4 km at 8 %: parts at km 4 and 7 of the climb
    d, e = profile((1000, 0), (4000, 8), (3000, 2), (4000, 8), (3000, -10))
    (c,) = find_climbs(d, e)
    assert [round(d[i]) for i in c.boundaries()] == [1000, 5000, 8000, 12000]
    parts = c.to_dict(d, e)["parts"]
    assert [round(p["grade_pct"], 1) for p in parts] == [8.0, 2.0, 8.0]
    # an even climb is not split
    d, e = profile((1000, 0), (11000, 6), (3000, -10))
    assert find_climbs(d, e)[0].splits == ()


def plan_of(d: np.ndarray, e: np.ndarray) -> Plan:
    z = np.zeros_like(d)
    table = pd.DataFrame({c: z for c in PLAN_COLUMNS} | {
        "distance_m": d, "elevation_m": e, "time_s": d / 5.0, "v_mps": z + 5.0,
        "soc": z + 1.0})
    return Plan(table=table, summary={"travel_time_s": float(d[-1] / 5.0)})


def test_sections_start_at_the_foot_and_end_at_the_top() -> None:
    """A 13.6 km climb (7 %, 2 %, 7 %) after 3 km of flat: no section straddles its foot or
    top, and its parts are sections of their own, not two halves of 6.8 km."""
    d, e = profile((3000, 0), (5000, 7), (3600, 2), (5000, 7), (6000, -9), (4000, 0))
    (c,) = find_climbs(d, e)
    secs = plan_sections(plan_of(d, e))
    edges = [s.start_m for s in secs] + [secs[-1].end_m]
    for x in (3000.0, 8000.0, 11600.0, 16600.0):
        assert min(abs(np.array(edges) - x)) < 1.0, (x, edges)
    climbing = [s for s in secs if c.start_m <= s.start_m < c.end_m]
    assert [round(s.grade * 100) for s in climbing] == [7, 2, 7]
    # without climbs: the old cut by grade alone, which halves the 13.6 km climb
    old = plan_sections(plan_of(d, e), climb_gain_m=None)
    assert not any(abs(s.start_m - 8000.0) < 1.0 for s in old)


def test_route_info_lists_the_climbs(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["route", "info", "mt-tam-climb", "--json"]) == 0
    climbs = json.loads(capsys.readouterr().out)["climbs"]
    assert len(climbs) == 1 and set(climbs[0]) >= {"start_m", "end_m", "gain_m", "grade_pct"}
    c = climbs[0]
    assert c["gain_m"] > 500 and 4.0 < c["grade_pct"] < 5.5 and c["end_m"] == pytest.approx(
        13600, abs=300)
    assert main(["route", "info", "mt-tam-climb", "--climb-gain-m", "0"]) == 2
