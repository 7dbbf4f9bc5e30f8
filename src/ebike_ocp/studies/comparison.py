"""The comparison study: several strategies on one route, a list of named runs, each producing
a :class:`Plan`, and the table of their figures (travel time, energies, checks).

Every strategy is ridden the same way: in the simulator, on the route at its full resolution,
with the real gears, and with the same information. The optimal plan is ridden by the plan
follower ("nlp-follow"), and the savings are of that ride; the plan's own estimate ("nlp") is
a row of its own. The rule-based baselines see what a rider's bike computer shows (the SOF
estimated from the power meter by the MPC's estimator, no wind:
:class:`ebike_ocp.mpc.bike_computer.BikeComputer`), not the plant's true SOF, F_max or wind.

A run is a function of the plans already made (so a plan follower can ride the optimiser's
plan); adding the DP is one more :class:`NamedRun` in the list. The files are written by
:mod:`ebike_ocp.report.comparison`.

The runs are independent but for the plans they ride, so :func:`run_comparison` can give them
to a Dask cluster (``client``): each run is one task, a run that names the plans it needs
(``NamedRun.needs``) waits for those only, and the costliest start first. On the century, in
one slow hour, the six runs took 38-41 s one after another and 30-34 s on two local workers
(docs/performance.md); the plans are the same either way (every run is deterministic and sees
the same inputs).
"""

from __future__ import annotations

import importlib.util
import pickle
import sys
import time
import uuid
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ebike_ocp.checks.reintegration import constraint_report
from ebike_ocp.mpc.bike_computer import BikeComputer
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.results import hmm
from ebike_ocp.plan.stats import SimStats
from ebike_ocp.plan.status import Status
from ebike_ocp.routes import Route
from ebike_ocp.sim.energy import energy_account
from ebike_ocp.sim.simulator import SimSettings, simulate
from ebike_ocp.sim.strategies import (
    AggressiveConfig,
    AggressiveStrategy,
    ConservativeConfig,
    ConservativeStrategy,
    EvenConfig,
    PlanFollower,
    calibrate_even_assist,
)

RunFn = Callable[[dict[str, Plan]], Plan]


@dataclass(frozen=True)
class NamedRun:
    """One entry of a comparison: ``name`` (CSV key), ``label`` (for tables and figures) and
    ``run`` (given the plans of the earlier entries, by name, returns this entry's plan).

    ``needs``: the earlier entries whose plans ``run`` reads (on a cluster it is given those
    and waits for them only); None: it may read any earlier entry's, so on a cluster it waits
    for all of them. ``cost``: its work, roughly, in rides of the route (a cluster starts
    the costliest first; it changes no result). On a cluster ``run`` is pickled (cloudpickle:
    a lambda or a local function by value, a module's function by name, which the workers
    must then be able to import)."""

    name: str
    label: str
    run: RunFn
    needs: tuple[str, ...] | None = None
    cost: float = 1.0


@dataclass
class Comparison:
    """The plans of a comparison, in run order, with their labels and run times."""

    route: Route
    params: Params
    plans: dict[str, Plan] = field(default_factory=dict)
    labels: dict[str, str] = field(default_factory=dict)
    run_time_s: dict[str, float] = field(default_factory=dict)


def nlp_run(route: Route, params: Params, dx_m: float = 125.0) -> NamedRun:
    """The minimum-time plan of the collocation NLP."""
    return NamedRun("nlp", "optimal (NLP)",
                    lambda done: solve_route(route, params, OcpSettings(dx_m=dx_m)).plan,
                    needs=(), cost=3.0)


def follower_run(route: Route, params: Params, of: str, settings: SimSettings,
                 label: str | None = None) -> NamedRun:
    """The simulator riding the plan of the earlier entry ``of``."""

    def run(done: dict[str, Plan]) -> Plan:
        return simulate(route, params, PlanFollower(done[of], name=f"follow:{of}"),
                        settings).plan

    return NamedRun(f"{of}-follow", label or f"{of.upper()} plan ridden in the simulator", run,
                    needs=(of,), cost=2.0)


#: The entry whose ride the savings are of (the optimal plan, ridden like every other).
REFERENCE = "nlp-follow"


def strategy_runs(route: Route, params: Params, settings: SimSettings, *,
                  true_information: bool = False) -> list[NamedRun]:
    """Even pacing (both variants) and the paper's two rule-based strategies, on a bike
    computer's information (``true_information``: on the plant's true SOF, F_max and wind,
    as the comparison did before it rode every strategy the same way)."""

    def view(strategy: Any) -> Any:
        return strategy if true_information else BikeComputer(strategy, params)

    def even(regen: bool) -> RunFn:
        return lambda done: calibrate_even_assist(
            route, params, EvenConfig(regen_at_limit=regen), settings, wrap=view
        )[1].plan

    # costs: the even calibration rides the route 4-5 times (sim.strategies.even)
    return [
        NamedRun("even", "even pacing", even(True), needs=(), cost=5.0),
        NamedRun("even-no-regen", "even pacing, no regeneration at v_max", even(False),
                 needs=(), cost=4.5),
        NamedRun("aggressive", "aggressive rule-based",
                 lambda done: simulate(route, params, view(AggressiveStrategy(
                     AggressiveConfig())), settings).plan, needs=()),
        NamedRun("conservative", "conservative rule-based",
                 lambda done: simulate(route, params, view(ConservativeStrategy(
                     ConservativeConfig())), settings).plan, needs=()),
    ]


def default_runs(
    route: Route, params: Params, *, dx_m: float = 125.0, settings: SimSettings | None = None
) -> list[NamedRun]:
    """NLP plan (its own estimate), the NLP plan ridden in the simulator (the reference of
    the savings), even pacing, aggressive, conservative (on a bike computer's information)."""
    s = settings or SimSettings()
    return [
        nlp_run(route, params, dx_m),
        follower_run(route, params, "nlp", s, label="optimal plan, ridden in the simulator"),
        *strategy_runs(route, params, s),
    ]


OnDone = Callable[[NamedRun, Plan], None]
"""on_done(run, plan): called in this process as each entry's plan arrives."""


def run_comparison(route: Route, params: Params, runs: Sequence[NamedRun], *,
                   client: Any = None, on_done: OnDone | None = None) -> Comparison:
    """Run the entries: in order in this process, each seeing the plans of those before it;
    or, given a Dask ``client``, as tasks of its cluster, each seeing the plans it needs
    (``NamedRun.needs``). The comparison lists them in the order given either way."""
    names = [r.name for r in runs]
    if len(set(names)) != len(names):
        raise ValueError(f"comparison entries must have distinct names, got {names}")
    for r in runs:
        missing = set(r.needs or ()) - set(names[:names.index(r.name)])
        if missing:
            raise ValueError(f"comparison entry {r.name!r} needs {sorted(missing)}, which do "
                             "not come before it")
    results = _on_cluster(client, runs) if client is not None else _in_turn(runs)
    arrived: dict[str, tuple[Plan, float]] = {}
    for name, plan, seconds in results:
        arrived[name] = (plan, seconds)
        if on_done is not None:
            on_done(runs[names.index(name)], plan)
    comp = Comparison(route=route, params=params)
    for r in runs:
        comp.plans[r.name], comp.run_time_s[r.name] = arrived[r.name]
        comp.labels[r.name] = r.label
    return comp


def _timed(run: RunFn, done: dict[str, Plan]) -> tuple[Plan, float]:
    """``run(done)`` and the seconds it took (a cluster task: module level, so it pickles by
    name)."""
    t0 = time.perf_counter()
    plan = run(done)
    return plan, time.perf_counter() - t0


def _task(run: RunFn | bytes, needed: dict[str, tuple[Plan, float]]) -> tuple[Plan, float]:
    """A cluster task: :func:`_timed` on the plans of the tasks it needs (each a
    ``(plan, seconds)``); ``run`` may come pickled by value (:func:`_sent`)."""
    if isinstance(run, bytes):
        run = pickle.loads(run)
    return _timed(run, {name: plan for name, (plan, _) in needed.items()})


def _in_turn(runs: Sequence[NamedRun]) -> Iterator[tuple[str, Plan, float]]:
    """The entries run in order in this process: (name, plan, seconds) as each ends."""
    done: dict[str, Plan] = {}
    for r in runs:
        done[r.name], seconds = _timed(r.run, dict(done))
        yield r.name, done[r.name], seconds


#: How often the wait for a cluster's results lets a Ctrl-C through, s.
POLL_S = 0.1


def _on_cluster(client: Any, runs: Sequence[NamedRun]) -> Iterator[tuple[str, Plan, float]]:
    """The entries as tasks of ``client``'s cluster, the costliest first: (name, plan,
    seconds) as each ends. On any exception (a run's own, raised here as it was raised
    there, or a Ctrl-C) the tasks not yet finished are cancelled."""
    from distributed import as_completed

    sent = _sent(client, runs)
    token = uuid.uuid4().hex[:12]  # this comparison's keys (a client may run several)
    futures: dict[str, Any] = {}
    for i, r in enumerate(runs):
        needs = r.needs if r.needs is not None else tuple(x.name for x in runs[:i])
        futures[r.name] = client.submit(
            _task, sent[r.name], {n: futures[n] for n in needs}, key=f"ebike-compare-{token}-{i}",
            pure=False, priority=r.cost)
    name_of = {f.key: n for n, f in futures.items()}
    pending = as_completed(list(futures.values()))
    try:
        while not pending.is_empty():
            batch = pending.next_batch(block=False)
            if not batch:
                time.sleep(POLL_S)  # a wait Ctrl-C can interrupt
                continue
            for fut in batch:
                plan, seconds = fut.result()
                yield name_of[fut.key], plan, seconds
    finally:
        client.cancel(list(futures.values()), force=True)


def _module_of(fn: Any) -> str | None:
    """The name of the module a run's function (or a partial's, or a callable's class) is
    defined in."""
    fn = getattr(fn, "func", fn)  # functools.partial
    return getattr(fn, "__module__", None) or getattr(type(fn), "__module__", None)


def _importable(names: list[str]) -> dict[str, bool]:
    """Which of the modules ``names`` this process can import (run on each worker)."""
    return {n: _findable(n) for n in names}


def _findable(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except ImportError:  # a dotted name whose package is missing
        return False


def _sent(client: Any, runs: Sequence[NamedRun]) -> dict[str, RunFn | bytes]:
    """Each run's function as it is sent to the cluster: by reference (its module's name),
    or, where the workers cannot import its module (a script's or a test's module, on this
    process's path only), pickled by value beforehand (cloudpickle's bytes, which
    :func:`_task` loads). Dask does not fail a task that its worker cannot unpickle: the
    comparison waited for it forever. The project's own modules and ``__main__`` (pickled by
    value anyway) are not asked about, so the command's own runs cost no round trip."""
    sent: dict[str, RunFn | bytes] = {r.name: r.run for r in runs}
    module_of = {r.name: _module_of(r.run) for r in runs}
    names = sorted({m for m in module_of.values() if m is not None and m != "__main__"
                    and m.split(".")[0] != "ebike_ocp" and m in sys.modules})
    if not names:
        return sent
    found = client.run(_importable, names)  # {worker address: {module: importable}}
    hidden = {n for n in names if not all(w.get(n, False) for w in found.values())}
    for r in runs:
        module = module_of[r.name]
        if module in hidden:
            sent[r.name] = _pickled_by_value(r.run, sys.modules[module])
    return sent


def _pickled_by_value(fn: RunFn, module: Any) -> bytes:
    """``fn`` pickled with its module's code (not its module's name)."""
    import cloudpickle

    cloudpickle.register_pickle_by_value(module)
    try:
        return cloudpickle.dumps(fn)
    finally:
        cloudpickle.unregister_pickle_by_value(module)


# --------------------------------------------------------------------------------------------
# The table

FINISHED_STATUSES = tuple(s.value for s in Status if s.success)


def _metrics(name: str, label: str, plan: Plan, params: Params) -> dict[str, Any]:
    s = plan.summary
    acct = energy_account(plan, params)
    ride = SimStats.from_summary(s)  # None for a plan that was not ridden (the NLP's estimate)
    t = plan.travel_time_s
    dist = float(s.get("distance_m", plan.table["distance_m"].iloc[-1]))
    violations = constraint_report(plan, params)
    return {
        "strategy": name,
        "label": label,
        "method": s.get("method", ""),
        "status": s.get("status", ""),
        "finished": s.get("status") in FINISHED_STATUSES,
        "travel_time_s": t,
        "travel_time_hmm": hmm(t),
        "avg_speed_kmh": 3.6 * dist / t if t > 0 else float("nan"),
        "battery_energy_wh": ride.battery_energy_wh if ride else acct.battery_terminal_wh,
        "battery_discharged_wh": (ride.energy_wh["battery_discharged_wh"] if ride
                                  else float("nan")),
        "rider_work_wh": ride.rider_work_wh if ride else acct.rider_work_wh,
        "stops": ride.stops if ride else 0,
        "rest_time_s": ride.rest_time_s if ride else 0.0,
        "final_soc": float(s.get("final_soc", plan.table["soc"].iloc[-1])),
        "max_sof": float(s.get("max_sof", plan.table["sof"].max())),
        "clipped_steps": ride.clipped_steps if ride else 0,
        "drivetrain": ride.drivetrain_model if ride else s.get("drivetrain_model", ""),
        "worst_constraint_violation": max(violations.values()),
        # the simulator's exact step account if there is one, else the plan table's
        "energy_residual_rel": ride.energy_residual_rel if ride else acct.battery_residual_rel,
    }


def comparison_table(
    plans: Mapping[str, Plan], labels: Mapping[str, str], params: Params
) -> pd.DataFrame:
    """One row per entry; ``saved_vs_<other>_pct`` = how much less time this entry took than
    <other>, in percent of <other>'s time (negative: it took longer)."""
    rows = [_metrics(n, labels.get(n, n), p, params) for n, p in plans.items()]
    df = pd.DataFrame(rows)
    times = dict(zip(df["strategy"], df["travel_time_s"], strict=True))
    for other, t_other in times.items():
        df[f"saved_vs_{other}_pct"] = 100.0 * (t_other - df["travel_time_s"]) / t_other
    return df


def savings_summary(df: pd.DataFrame, reference: str = REFERENCE) -> dict[str, float]:
    """Percent less time of ``reference`` against every other entry."""
    t = dict(zip(df["strategy"], df["travel_time_s"], strict=True))
    ref = t[reference]
    return {k: float(100.0 * (v - ref) / v) for k, v in t.items() if k != reference
            and np.isfinite(v)}
