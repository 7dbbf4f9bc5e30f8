"""Run a sweep: the cases the store lacks go to a Dask cluster, each row is stored as it lands.

The engine is Dask distributed: a :class:`distributed.LocalCluster` of single-threaded worker
processes by default, or any running cluster by its scheduler's address (so a cluster started
by dask-jobqueue on Slurm or PBS, by dask-kubernetes or by a hosted service works unchanged).
Each case is one task keyed by its content key; Dask runs a dead worker's cases on the others
(a case that kills three workers in turn is recorded as ``worker_lost``). Rows are stored by
this process as they arrive, so a worker that dies loses nothing that had finished, and an
interrupted sweep resumes where it stopped. ``n_workers=0`` runs the cases one after another
in this process, without Dask (the serial baseline of the benchmark).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from ebike_ocp.studies.cluster import dask_client
from ebike_ocp.studies.sweep.cases import Case, RouteSource, expand_cases, read_route_source
from ebike_ocp.studies.sweep.spec import SweepSpec
from ebike_ocp.studies.sweep.store import ResultStore
from ebike_ocp.studies.sweep.worker import (
    OK_STATUSES,
    STATUS_BAD_INPUT,
    STATUS_WORKER_LOST,
    TRANSIENT_STATUSES,
    CaseTask,
    route_source,
    run_case,
)

Progress = Callable[[int, int, Case, dict[str, Any]], None]
"""progress(done, total, case, row): called as each case finishes (or is found stored)."""

STORE_FOLDER = "cases"

@dataclass
class SweepRun:
    """A finished sweep: its cases, one row each (spec order), and what this run did."""

    spec: SweepSpec
    cases: list[Case]
    table: pd.DataFrame
    n_stored: int  # rows found in the store (no work done)
    n_computed: int  # cases run by this call
    out_dir: Path
    workers: list[str] = field(default_factory=list)
    paths: dict[str, Path] = field(default_factory=dict)

    @property
    def n_failed(self) -> int:
        return int((~self.table["ok"]).sum()) if len(self.table) else 0

    @property
    def n_unreadable(self) -> int:
        """Cases whose route file cannot be read: neither run nor stored (failed rows)."""
        return sum(1 for c in self.cases if not c.key)


def _task(spec: SweepSpec, case: Case, src: RouteSource) -> CaseTask:
    return CaseTask(
        key=case.key, index=case.index, route=src, route_step_m=spec.route_step_m,
        route_smoothing_m=spec.route_smoothing_m, params=case.params, method=case.method,
        time_limit_s=spec.time_limit_s, warm_start=spec.warm_start,
    )


class _Interrupt:
    """Ctrl-C stops the sweep after the case in hand (a second one at once). The solvers never
    see the first: CasADi would turn it into a failed solve, which would then be stored.

    SIGTERM (a batch scheduler's "stop now") goes on to the caller's handler at once, as before,
    but is remembered first: a case that returns after it may have been cut short inside a
    solver, which reports that as a failure of its own, so its row is shown and never stored.
    """

    def __init__(self) -> None:
        self.requested = False
        self.terminated = False
        self._old: Any = signal.default_int_handler
        self._old_term: Any = signal.SIG_DFL

    def _handler(self, signum: int, frame: Any) -> None:
        self.requested = True
        signal.signal(signal.SIGINT, self._old)  # a second Ctrl-C: the caller's handling

    def _term_handler(self, signum: int, frame: Any) -> None:
        old = self._old_term
        if old == signal.SIG_IGN:
            return
        self.terminated = True
        if callable(old):
            old(signum, frame)  # the CLI's handler raises; any other may let the case finish
            return
        signal.signal(signal.SIGTERM, signal.SIG_DFL)  # the default: the process ends now
        os.kill(os.getpid(), signal.SIGTERM)

    @contextlib.contextmanager
    def installed(self) -> Iterator[_Interrupt]:
        if threading.current_thread() is not threading.main_thread():
            yield self
            return
        self._old = signal.signal(signal.SIGINT, self._handler)
        self._old_term = signal.signal(signal.SIGTERM, self._term_handler)
        try:
            yield self
        finally:
            signal.signal(signal.SIGINT, self._old)
            signal.signal(signal.SIGTERM, self._old_term)

    def check(self) -> None:
        if self.requested or self.terminated:
            raise KeyboardInterrupt


def affinity_group(case: Case) -> str:
    """Cases that share a worker's caches: for the NLP, those on one built NLP (same route,
    same built-in parameters, same settings); otherwise those on one route."""
    if case.method.name != "nlp":
        return f"{case.route.name}|{case.method.name}"
    from ebike_ocp.ocp.reuse import built_in_fields

    return json.dumps([case.route.name, built_in_fields(case.params), case.method.settings],
                      sort_keys=True, default=str)


def _assign(groups: list[str], workers: list[str]) -> dict[str, str]:
    """Each group to the worker with the fewest cases so far (groups in case order)."""
    load = dict.fromkeys(workers, 0)
    out: dict[str, str] = {}
    for g in groups:
        if g not in out:
            out[g] = min(load, key=load.__getitem__)
        load[out[g]] += 1
    return out


#: How often the loop over the cluster's results looks for a Ctrl-C, s.
STOP_POLL_S = 0.2


def _run_dask(client: Any, tasks: list[CaseTask], groups: list[str],
              on_row: Callable[[dict[str, Any]], None],
              stop: Callable[[], bool] = lambda: False) -> None:
    """Run the tasks on ``client``; ``stop()`` is asked every :data:`STOP_POLL_S` while the
    cases run: when it says so, the cases not yet finished are cancelled (a worker in the
    middle of one drops it) and KeyboardInterrupt is raised; the finished ones are stored."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    workers = sorted(client.scheduler_info()["workers"])
    where = _assign(groups, workers) if workers else {}
    # Each route file goes to the cluster once, as a task of its own that returns it: a
    # worker fetches it with its first case of that route and keeps it, and the case tasks
    # carry only its hash, not its bytes (the century's GPX is 1.2 MB: 300 cases would push
    # 350 MB through the scheduler). A task, not scattered data: if every worker holding it
    # dies, Dask runs it again from the bytes the scheduler holds.
    routes: dict[str, Any] = {}
    for t in tasks:
        if t.route.sha256 and t.route.sha256 not in routes:
            routes[t.route.sha256] = client.submit(
                route_source, t.route, key=f"ebike-route-{t.route.sha256}",
                pure=False, priority=len(tasks) + 1)
    futures = {}
    for t, g in zip(tasks, groups, strict=True):
        # A group's cases go to one worker, in case order (neighbours in turn: it builds their
        # NLP once and warm-starts each from the last); only a preference, so a dead or busy
        # worker's cases run elsewhere. Earlier cases first.
        route = routes.get(t.route.sha256)
        light = dataclasses.replace(t, route=t.route.without_data()) if route else t
        f = client.submit(run_case, light, route, key=f"ebike-sweep-{t.key}", pure=False,
                          priority=len(tasks) - t.index,
                          workers=[where[g]] if g in where else None,
                          allow_other_workers=True)
        futures[f.key] = (f, t)
    done = as_completed([f for f, _ in futures.values()])
    while not done.is_empty():
        batch = done.next_batch(block=False)
        if not batch:
            if stop():
                client.cancel([f for f, _ in futures.values()] + list(routes.values()),
                              force=True)
                raise KeyboardInterrupt
            time.sleep(STOP_POLL_S)
            continue
        for fut in batch:
            task = futures[fut.key][1]
            try:
                row = fut.result()
            except KilledWorker as exc:
                row = {"key": task.key, "index": task.index, "status": STATUS_WORKER_LOST,
                       "reason": f"the case killed every worker it ran on: {exc}",
                       "worker": ""}
            fut.release()
            on_row(row)


def run_sweep(
    spec: SweepSpec,
    out_dir: str | Path,
    *,
    scheduler: str | None = None,
    n_workers: int | None = None,
    client: Any = None,
    progress: Progress | None = None,
    retry_failed: bool = False,
    write: bool = True,
) -> SweepRun:
    """Run every case of ``spec`` that ``out_dir``'s store lacks; write the table and report.

    ``scheduler``: address of a running Dask scheduler (``tcp://host:8786``); otherwise a local
    cluster of ``n_workers`` processes; ``n_workers=0``: serially in this process; ``client``:
    an existing Dask client (tests). ``retry_failed``: run again the stored cases that failed.
    """
    out = Path(out_dir)
    store = ResultStore(out / STORE_FOLDER)
    sources = {r.name: read_route_source(r) for r in spec.routes}
    cases = expand_cases(spec, sources)
    total = len(cases)
    rows: dict[int, dict[str, Any]] = {}
    stored: set[int] = set()
    done = 0

    def report(case: Case, row: dict[str, Any]) -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total, case, row)

    pending: dict[str, list[Case]] = {}
    for c in cases:
        if not c.key:  # the route cannot be read: a row with the reason, never stored
            rows[c.index] = {"key": "", "index": c.index, "status": STATUS_BAD_INPUT,
                             "reason": sources[c.route.name].error, "worker": ""}
            report(c, rows[c.index])
            continue
        row = store.get(c.key)
        if row is not None and not (retry_failed and row.get("status") not in OK_STATUSES):
            rows[c.index] = row
            stored.add(c.index)
            report(c, row)
            continue
        pending.setdefault(c.key, []).append(c)  # equal keys (equal inputs): solved once

    interrupt = _Interrupt()

    def on_row(row: dict[str, Any]) -> None:
        if row.get("status") not in TRANSIENT_STATUSES and not interrupt.terminated:
            store.put(row)
        for c in pending[row["key"]]:
            rows[c.index] = row
            report(c, row)
        interrupt.check()

    tasks = [_task(spec, group[0], sources[group[0].route.name]) for group in pending.values()]
    groups = [affinity_group(group[0]) for group in pending.values()]
    workers: list[str] = []
    if tasks:
        with interrupt.installed():
            _run(tasks, groups, on_row, n_workers, client, scheduler, workers,
                 stop=lambda: interrupt.requested or interrupt.terminated)
        interrupt.check()

    from ebike_ocp.studies.sweep.outputs import sweep_table, write_results

    table = sweep_table(spec, cases, rows, stored)
    run = SweepRun(spec, cases, table, len(stored), len(tasks), out, workers)
    if write:
        run.paths = write_results(run)
    return run


def _run(tasks: list[CaseTask], groups: list[str], on_row: Callable[[dict[str, Any]], None],
         n_workers: int | None, client: Any, scheduler: str | None, workers: list[str],
         stop: Callable[[], bool] = lambda: False) -> None:
    """Run the tasks serially, on ``client``, or on a cluster of our own; ``workers`` gets the
    cluster's worker addresses."""
    if n_workers == 0 and client is None and scheduler is None:
        for t in tasks:
            on_row(run_case(t))
    elif client is not None:
        workers.extend(sorted(client.scheduler_info()["workers"]))
        _run_dask(client, tasks, groups, on_row, stop)
    else:
        with dask_client(scheduler, n_workers) as c:
            workers.extend(sorted(c.scheduler_info()["workers"]))
            _run_dask(c, tasks, groups, on_row, stop)
