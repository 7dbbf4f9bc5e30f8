"""The comparison on a Dask cluster: the same plans as one run after another, each run given
the plans it needs, a run's own error raised as it was raised, and a bad order refused."""

from __future__ import annotations

import sys
import threading
from typing import Any

import numpy as np
import pytest

from ebike_ocp.errors import InfeasibleError
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.routes import Route
from ebike_ocp.sim import SimSettings
from ebike_ocp.studies.cluster import dask_client
from ebike_ocp.studies.comparison import NamedRun, default_runs, run_comparison

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def route() -> Route:
    x = np.linspace(0.0, 3000.0, 301)
    return Route.from_profile(x, 20.0 * np.sin(x / 500.0) + 0.02 * x, name="rolling-3km")


@pytest.fixture(scope="module")
def client():
    with dask_client(None, 2) as c:
        yield c


def test_on_a_cluster_the_plans_are_the_ones_made_in_turn(route: Route, client) -> None:
    p = Params()
    runs = default_runs(route, p, settings=SimSettings(dt_s=1.0))
    arrived: list[str] = []
    here = run_comparison(route, p, runs)
    there = run_comparison(route, p, runs, client=client,
                           on_done=lambda r, plan: arrived.append(r.name))
    assert list(there.plans) == [r.name for r in runs] == list(here.plans)
    assert sorted(arrived) == sorted(there.plans)  # each told once, as it arrived
    assert arrived.index("nlp") < arrived.index("nlp-follow")
    for name, plan in here.plans.items():
        other = there.plans[name]
        assert other.travel_time_s == plan.travel_time_s, name
        assert other.table.equals(plan.table), name
        assert there.run_time_s[name] > 0.0


def test_a_run_is_given_the_plans_it_needs(route: Route, client) -> None:
    runs = [
        NamedRun("a", "A", lambda done: "plan a", needs=()),
        NamedRun("b", "B", lambda done: "plan b", needs=()),
        NamedRun("c", "C", lambda done: ",".join(sorted(done)), needs=("a",)),
        NamedRun("d", "D", lambda done: ",".join(sorted(done))),  # may read every earlier one
    ]
    comp = run_comparison(route, Params(), runs, client=client)
    assert comp.plans == {"a": "plan a", "b": "plan b", "c": "a", "d": "a,b,c"}


def test_a_runs_error_is_raised_as_it_was(route: Route, client) -> None:
    def _infeasible(done: dict[str, Plan]) -> Plan:  # local: pickled by value, not by name
        raise InfeasibleError("no ride: the hill is too steep")

    runs = [NamedRun("a", "A", lambda done: "plan a", needs=()),
            NamedRun("bad", "Bad", _infeasible, needs=())]
    with pytest.raises(InfeasibleError, match="too steep"):
        run_comparison(route, Params(), runs, client=client)
    with pytest.raises(InfeasibleError, match="too steep"):
        run_comparison(route, Params(), runs)


def test_a_run_needing_a_later_one_is_refused(route: Route) -> None:
    runs = [NamedRun("a", "A", lambda done: done["b"], needs=("b",)),
            NamedRun("b", "B", lambda done: "plan b", needs=())]
    with pytest.raises(ValueError, match="'a' needs \\['b'\\]"):
        run_comparison(route, Params(), runs)


@pytest.mark.slow  # a Dask cluster draws the strategies' figures, about 4 s
def test_compares_figures_are_drawn_on_the_cluster_as_plans_arrive(route: Route,
                                                                      client) -> None:
    from ebike_ocp.cli.compare_cmd import FiguresOnCluster
    from ebike_ocp.report.comparison import strategy_figure_png

    p = Params()
    runs = [r for r in default_runs(route, p, settings=SimSettings(dt_s=1.0))
            if r.name in ("aggressive", "conservative")]
    drawing = FiguresOnCluster(client)
    comp = run_comparison(route, p, runs, client=client, on_done=drawing.draw)
    pngs = drawing.pngs()
    assert set(pngs) == {"aggressive", "conservative"}
    for r in runs:
        assert pngs[r.name] == strategy_figure_png(comp.plans[r.name], r.label)
    assert FiguresOnCluster(None).pngs() == {}  # no cluster: the command draws them


def test_a_run_from_a_module_the_workers_cannot_import_is_sent_by_value(
        route: Route, client, tmp_path, monkeypatch, request) -> None:
    # the module is on this process's path only, put there after the workers started: sent
    # by name, a worker could not unpickle the task, and Dask would wait for it forever
    (tmp_path / "runs_only_here.py").write_text(
        "def run(done):\n    return 'plan from ' + __name__\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    import importlib

    module = importlib.import_module("runs_only_here")
    request.addfinalizer(lambda: sys.modules.pop("runs_only_here", None))
    found = client.run(lambda: importlib.util.find_spec("runs_only_here") is not None)
    assert not any(found.values())  # the premise: the workers cannot import it
    # in a thread, so that the old defect (a wait forever) fails the test instead of hanging it
    done: list[Any] = []
    worker = threading.Thread(daemon=True, target=lambda: done.append(run_comparison(
        route, Params(), [NamedRun("a", "A", module.run)], client=client)))
    worker.start()
    worker.join(timeout=60.0)
    assert done, "the comparison still waits for a task its workers cannot unpickle"
    assert done[0].plans == {"a": "plan from runs_only_here"}
