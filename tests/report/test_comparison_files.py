"""The comparison's files: a strategy's figure drawn elsewhere (on a cluster's worker) is
written as it was drawn, and is the figure the command would have drawn itself."""

from __future__ import annotations

from pathlib import Path

import pytest

from ebike_ocp.report.comparison import strategy_figure_png, write_comparison
from ebike_ocp.sim import simulate_strategy
from ebike_ocp.studies.comparison import comparison_table


@pytest.fixture(scope="module")
def plans(short_climb, paper_params):
    return {name: simulate_strategy(short_climb, paper_params, name).plan
            for name in ("conservative", "aggressive")}


def test_a_figure_drawn_elsewhere_is_the_one_drawn_here(plans, paper_params,
                                                        tmp_path: Path) -> None:
    labels = {"conservative": "conservative rule-based", "aggressive": "aggressive rule-based"}
    table = comparison_table(plans, labels, paper_params)
    here = write_comparison(table, plans, labels, tmp_path / "here")
    png = strategy_figure_png(plans["aggressive"], labels["aggressive"])
    given = write_comparison(table, plans, labels, tmp_path / "given",
                             pngs={"aggressive": png, "conservative": b"not drawn here"})
    assert set(here) == set(given)
    assert given["aggressive"].read_bytes() == png == here["aggressive"].read_bytes()
    assert given["conservative"].read_bytes() == b"not drawn here"  # written as given
    assert (given["overlay"].read_bytes()[:8] == here["overlay"].read_bytes()[:8]
            == b"\x89PNG\r\n\x1a\n")
