"""What a worker does with one case: load the route (cached), run the method, make a row.

Runs in a Dask worker process (or in the caller's process for a serial sweep). Nothing a case
does raises out of :func:`run_case`: a bad route, an infeasible problem, a solver failure, a
time limit or a bug each become a row whose ``status`` and ``reason`` say what happened.

The time limit: the NLP stops itself (IPOPT's ``max_wall_time``), the DP checks the clock
between its stages, and a watchdog raises :class:`CaseTimeLimit` in the case's thread at the
next Python instruction past the limit (plus a grace period), which stops a simulator ride or
anything else written in Python.
"""

from __future__ import annotations

import ctypes
import dataclasses
import os
import tempfile
import threading
import time
import traceback
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ebike_ocp.errors import InfeasibleError, InputError
from ebike_ocp.model import energy_capacity_j
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.plan.status import Status
from ebike_ocp.routes import Route, load_route
from ebike_ocp.studies.sweep.cases import RouteSource
from ebike_ocp.studies.sweep.methods import NlpCache, run_dp, run_nlp, run_strategy
from ebike_ocp.studies.sweep.spec import MethodSpec

#: The watchdog fires this long after the limit for the NLP, which stops itself at the limit
#: (IPOPT's max_wall_time) and then reports where it stopped.
WATCHDOG_GRACE_S = 2.0
ROUTE_CACHE_SIZE = 16

# Row status values besides the methods' own ("optimal", "acceptable", "finished", ...).
STATUS_TIME_LIMIT = "time_limit"
STATUS_BAD_INPUT = "bad_input"
STATUS_INFEASIBLE = "infeasible"
STATUS_ERROR = "error"
STATUS_WORKER_LOST = "worker_lost"
STATUS_INTERRUPTED = "interrupted"
#: Statuses that say nothing about the case itself: such rows are shown, never stored.
TRANSIENT_STATUSES = (STATUS_INTERRUPTED,)
#: Statuses of a case whose result may be used (the methods' successes).
OK_STATUSES = tuple(s.value for s in Status if s.success)


class CaseTimeLimit(BaseException):
    """Raised in a case's thread when it runs past its time limit (a BaseException, so no
    ``except Exception`` in the methods swallows it)."""


@dataclass(frozen=True)
class CaseTask:
    """Everything a worker needs for one case (picklable, no paths to shared files)."""

    key: str
    index: int
    route: RouteSource
    route_step_m: float
    route_smoothing_m: float
    params: Params
    method: MethodSpec
    time_limit_s: float
    warm_start: bool


class _WorkerState:
    """Per-process caches: loaded routes and built NLPs."""

    def __init__(self) -> None:
        self.routes: OrderedDict[tuple[str, float, float], Route] = OrderedDict()
        self.nlps = NlpCache()

    def route(self, task: CaseTask) -> Route:
        src = task.route
        k = (src.sha256, task.route_step_m, task.route_smoothing_m)
        if k not in self.routes:
            # load_route reads files, so the bytes go to a private temporary file first
            with tempfile.TemporaryDirectory(prefix="ebike-sweep-") as d:
                path = Path(d) / f"{src.ref.name}{src.suffix}"
                path.write_bytes(src.data)
                try:
                    route = load_route(path, step_m=task.route_step_m,
                                       smoothing_window_m=task.route_smoothing_m)
                except InputError as exc:  # said of the user's file, not of this copy
                    raise InputError(str(exc).replace(str(path), src.ref.source)) from None
            self.routes[k] = route
            while len(self.routes) > ROUTE_CACHE_SIZE:
                self.routes.popitem(last=False)
        return self.routes[k]


_STATE = _WorkerState()


def worker_name() -> str:
    """The Dask worker's address, or ``local:<pid>`` outside a worker."""
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return f"local:{os.getpid()}"


class _Watchdog:
    """Raise CaseTimeLimit in the calling thread after ``limit_s`` unless stopped first."""

    def __init__(self, limit_s: float) -> None:
        self._thread_id = threading.get_ident()
        self._lock = threading.Lock()
        self._done = False
        self.fired = False
        self._timer = threading.Timer(limit_s, self._fire)
        self._timer.daemon = True

    def _fire(self) -> None:
        with self._lock:
            if self._done:
                return
            self.fired = True
            ctypes.pythonapi.PyThreadState_SetAsyncExc(
                ctypes.c_ulong(self._thread_id), ctypes.py_object(CaseTimeLimit))

    def __enter__(self) -> _Watchdog:
        self._timer.start()
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        with self._lock:
            self._done = True
            if self.fired and exc_type is None:
                # fired as the case finished: drop the exception not raised yet
                ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(self._thread_id),
                                                           None)
        self._timer.cancel()


def _energy(plan: Plan, params: Params) -> dict[str, float]:
    """Energies, Wh: a simulated ride's own step-by-step account (its table is sampled, too
    coarsely to integrate), else the account of the plan's table (controls held per row)."""
    from ebike_ocp.sim import energy_account

    sim = plan.summary.get("energy_wh")
    if isinstance(sim, dict) and "battery_chemical_wh" in sim:
        return {"rider_work_wh": sim["rider_work_wh"], "motor_work_wh": sim["motor_work_wh"],
                "battery_energy_wh": sim["battery_chemical_wh"],
                "battery_loss_wh": sim["battery_loss_wh"]}
    try:
        acc = energy_account(plan, params)
    except (KeyError, ValueError):
        return {}
    return {"rider_work_wh": acc.rider_work_wh, "motor_work_wh": acc.motor_work_wh,
            "battery_energy_wh": acc.battery_terminal_wh + acc.battery_loss_wh,
            "battery_loss_wh": acc.battery_loss_wh}


def _row_from_plan(plan: Plan, params: Params) -> dict[str, Any]:
    s = plan.summary
    status = str(s.get("status", "unknown"))
    row: dict[str, Any] = {
        "status": status,
        "reason": "" if status in OK_STATUSES else _reason(s),
        "travel_time_s": float(s.get("travel_time_s", plan.travel_time_s)),
        "final_soc": s.get("final_soc"),
        "max_sof": s.get("max_sof"),
        "distance_m": s.get("distance_m"),
        "climbing_m": s.get("climbing_m"),
        "solver_status": s.get("solver_status", ""),
        "iterations": s.get("iterations"),
        "constraint_violation": s.get("constraint_violation"),
        "build_time_s": s.get("build_time_s", 0.0),
        "solve_time_s": s.get("solve_time_s"),
        "battery_capacity_wh": energy_capacity_j(params) / 3600.0,
    }
    row.update(_energy(plan, params))
    return row


def _reason(summary: dict[str, Any]) -> str:
    if summary.get("method") == "nlp":
        from ebike_ocp.ocp.diagnostics import describe_failure
        from ebike_ocp.ocp.settings import OcpSettings

        return describe_failure(summary, OcpSettings(soc_final_min=summary.get("soc_final_min")))
    return str(summary.get("reason") or summary.get("status", ""))


def _run_method(task: CaseTask, route: Route, deadline: float) -> tuple[Plan, dict[str, Any]]:
    def check_time() -> None:
        if time.perf_counter() > deadline:
            raise CaseTimeLimit

    m = task.method
    if m.name == "nlp":
        return run_nlp(route, task.params, m.settings, cache=_STATE.nlps,
                       warm_start=task.warm_start, time_limit_s=task.time_limit_s)
    if m.name == "dp":
        return run_dp(route, task.params, m.settings, check_time)
    return run_strategy(route, task.params, m.name.removeprefix("sim:"), m.settings)


def route_source(route: RouteSource) -> RouteSource:
    """A route source as a task's result (how a Dask sweep hands a route file to its cases)."""
    return route


def run_case(task: CaseTask, route: RouteSource | None = None) -> dict[str, Any]:
    """Run one case; always returns its row (the solver's figures, or the failure's reason).
    ``route``: the case's route source, if the task carries only its hash (a Dask sweep sends
    each route file to the cluster once)."""
    if route is not None:
        task = dataclasses.replace(task, route=route)
    t0 = time.perf_counter()
    cpu0 = time.thread_time()
    row: dict[str, Any] = {"key": task.key, "index": task.index, "worker": worker_name(),
                           "pid": os.getpid()}
    try:
        grace = WATCHDOG_GRACE_S if task.method.name == "nlp" else 0.0
        with _Watchdog(task.time_limit_s + grace):
            try:
                if task.route.error:
                    raise InputError(task.route.error)
                route = _STATE.route(task)
                plan, extra = _run_method(task, route, t0 + task.time_limit_s)
                row.update(_row_from_plan(plan, task.params))
                row.update(extra)
                if row["solver_status"] == "Maximum_WallTime_Exceeded":
                    row["status"] = STATUS_TIME_LIMIT
                    row["reason"] = f"stopped at the time limit of {task.time_limit_s:g} s"
                elif row["solver_status"] == "NonIpopt_Exception_Thrown":
                    # CasADi turns a Ctrl-C during IPOPT into this status
                    row["status"] = STATUS_INTERRUPTED
                    row["reason"] = "the solver was interrupted (a signal reached the worker)"
            except InputError as exc:
                row.update(status=STATUS_BAD_INPUT, reason=str(exc))
            except InfeasibleError as exc:
                row.update(status=STATUS_INFEASIBLE, reason=str(exc))
            except Exception as exc:  # a bug in one case must not stop the sweep
                last = traceback.extract_tb(exc.__traceback__)[-1]
                row.update(status=STATUS_ERROR,
                           reason=f"{type(exc).__name__}: {exc} ({Path(last.filename).name}:"
                                  f"{last.lineno})")
    except CaseTimeLimit:
        row.update(status=STATUS_TIME_LIMIT,
                   reason=f"stopped at the time limit of {task.time_limit_s:g} s")
    row["case_time_s"] = time.perf_counter() - t0
    # CPU time of the case's thread: unlike wall time, not inflated by other load
    row["cpu_time_s"] = time.thread_time() - cpu0
    return row

