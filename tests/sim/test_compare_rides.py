"""The comparison rides every strategy the same way: the optimal plan ridden in the
simulator is the reference of the savings, its own estimate a separate column, and the
baselines ride on a bike computer's information."""

from __future__ import annotations

import numpy as np
import pytest

from ebike_ocp.params import Params
from ebike_ocp.report.comparison import comparison_markdown
from ebike_ocp.routes import Route
from ebike_ocp.sim import SimSettings
from ebike_ocp.studies.comparison import (
    REFERENCE,
    comparison_table,
    default_runs,
    run_comparison,
    savings_summary,
    strategy_runs,
)


@pytest.fixture(scope="module")
def route() -> Route:
    x = np.linspace(0.0, 6000.0, 601)
    return Route.from_profile(x, 30.0 * np.sin(x / 700.0) + 0.02 * x, name="rolling-6km")


@pytest.fixture(scope="module")
def comparison(route: Route):
    p = Params()
    comp = run_comparison(route, p, default_runs(route, p, settings=SimSettings(dt_s=1.0)))
    return comp, comparison_table(comp.plans, comp.labels, p)


def test_savings_are_of_the_ride_and_the_estimate_is_its_own_column(comparison) -> None:
    comp, df = comparison
    assert REFERENCE == "nlp-follow" and comp.plans[REFERENCE].summary["method"] != "nlp"
    t = dict(zip(df["strategy"], df["travel_time_s"], strict=True))
    saved = savings_summary(df)
    for k in ("even", "aggressive", "conservative"):
        assert saved[k] == pytest.approx(100.0 * (t[k] - t[REFERENCE]) / t[k])
    md = comparison_markdown(df)
    assert "optimal, ridden, saves" in md and "plan's own estimate saves" in md
    row = next(line for line in md.splitlines() if line.startswith("| even pacing |"))
    cells = [c.strip() for c in row.split("|")]
    assert cells[3] == f"{100.0 * (t['even'] - t[REFERENCE]) / t['even']:.1f} %"
    assert cells[4] == f"{100.0 * (t['even'] - t['nlp']) / t['even']:.1f} %"


def test_baselines_ride_on_a_bike_computer() -> None:
    """With a wind only the plant knows, even pacing on a bike computer's information (no
    wind) holds v_max on a descent with the wrong power, and rides differently from even
    pacing told the true wind."""
    x = np.linspace(0.0, 4000.0, 401)
    route = Route.from_profile(x, 300.0 - 0.05 * x, name="descent-4km")
    p = Params().replace(environment={"wind_speed_mps": 5.0, "wind_from_deg": 0.0})
    s = SimSettings(dt_s=1.0)

    def even_time(true_information: bool) -> float:
        run = next(r for r in strategy_runs(route, p, s, true_information=true_information)
                   if r.name == "even")
        return run.run({}).travel_time_s

    assert even_time(False) != pytest.approx(even_time(True), rel=1e-6)
