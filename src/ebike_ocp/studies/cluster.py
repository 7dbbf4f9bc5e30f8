"""Dask clusters for the studies: a local cluster of single-threaded worker processes tuned for
short single-threaded solves and rides, or a client of a running cluster by its address.

Used by the sweep (:mod:`ebike_ocp.studies.sweep`) and the comparison
(:mod:`ebike_ocp.studies.comparison`). Dask is imported by these functions only: a study run in
one process never loads it.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import threading
from collections.abc import Iterator
from typing import Any

from ebike_ocp.errors import InputError
from ebike_ocp.support.machine import usable_cores

#: Dask settings of the local cluster. Each task is a single-threaded solve or ride, so the
#: worker's statistical profiler (which samples the task's stack every 10 ms, taking the GIL)
#: and GIL monitor only slow it, and the event loops' housekeeping (a 20 ms tick, system and
#: memory monitors) is spread out; glibc keeps its dynamic trim threshold (Dask sets a small
#: fixed one that hands IPOPT's per-solve allocations back to the OS every time). Measured
#: with 2 workers: the cluster's CPU time over the serial run's fell from 1.34 to 1.24.
LOCAL_CLUSTER_CONFIG: dict[str, Any] = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "5s",
    "distributed.nanny.pre-spawn-environ": {
        "OMP_NUM_THREADS": 1, "MKL_NUM_THREADS": 1, "OPENBLAS_NUM_THREADS": 1,
    },
}


#: Dask's own log while a local cluster runs: its critical messages only. Whatever goes
#: wrong in a task reaches the caller through its future (the task's exception, or
#: ``KilledWorker``), and the rest is the cluster's housekeeping, which a Ctrl-C or a
#: killed worker would print on the terminal ("Couldn't gather keys", "Batched Comm Closed").
LOG_LEVEL = logging.CRITICAL


def local_cluster(n_workers: int) -> Any:
    """A local Dask cluster of ``n_workers`` single-threaded worker processes. A Ctrl-C while
    it starts is held until it has started (:func:`_sigint_held`), then raised here, the
    cluster closed."""
    import dask
    from distributed import LocalCluster

    cluster = None
    try:
        with dask.config.set(LOCAL_CLUSTER_CONFIG), _sigint_held():
            # no dashboard, and the scheduler's HTTP endpoints on a free port of the loopback
            # (not 8787, which another cluster on the machine may hold)
            cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=LOG_LEVEL,
                                   scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    except BaseException:
        if cluster is not None:
            with _sigint_held(), _quiet_logs():
                kill_workers(cluster)
                cluster.close()
        raise
    return cluster


@contextlib.contextmanager
def _sigint_held() -> Iterator[None]:
    """SIGINT held back while the cluster's processes start, so that a Ctrl-C at the terminal,
    which reaches the whole process group, stops only this process, which cancels the tasks
    and closes the workers (no traceback from each worker, no task cut short inside a solver
    and reported as failed), and is not lost here; and while the cluster closes (one whose
    close is cut short is closed by Dask's exit handler, which waits 10 s for it).

    The signal is blocked in this thread, so that the threads the cluster starts, and the
    worker processes they start, inherit the block (a process keeps its signal mask through
    exec) and never see it; multiprocessing's resource tracker is started first, since its
    start unblocks the signals it blocks for itself. A signal delivered here meanwhile (to
    a thread started before, which does not block it) is only noted; it is raised, as the
    signal it was, once the cluster has started. Where signals cannot be blocked (no
    ``pthread_sigmask``), SIGINT is ignored instead, and a Ctrl-C in those moments is lost."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if not hasattr(signal, "pthread_sigmask"):
        old = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            yield
        finally:
            signal.signal(signal.SIGINT, old)
        return
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    noted: list[int] = []
    old = signal.signal(signal.SIGINT, lambda signum, frame: noted.append(signum))
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})  # a pending one: raised
    if noted:
        if callable(old):
            old(signal.SIGINT, None)
        elif old != signal.SIG_IGN:
            raise KeyboardInterrupt


@contextlib.contextmanager
def _quiet_logs(level: int = LOG_LEVEL) -> Iterator[None]:
    """Dask's log (the ``distributed`` logger) at ``level`` or above only, meanwhile."""
    logger = logging.getLogger("distributed")
    old = logger.level
    logger.setLevel(max(level, old))
    try:
        yield
    finally:
        logger.setLevel(old)


@contextlib.contextmanager
def dask_client(scheduler: str | None, n_workers: int | None) -> Iterator[Any]:
    """A client of the cluster at ``scheduler``, or of a new local cluster of ``n_workers``
    single-threaded processes (default: one per usable core), closed on exit."""
    from distributed import Client

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as exc:
            raise InputError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
        try:
            yield client
        finally:
            client.close()
        return
    cluster = local_cluster(n_workers or usable_cores())
    client = None
    try:
        client = Client(cluster)
        yield client
    except BaseException as exc:
        # cut short (a Ctrl-C, an error): what the workers are doing is not wanted, and a
        # worker inside a solver would keep the graceful close waiting seconds for it
        kill_workers(cluster)
        if isinstance(exc, KeyboardInterrupt):
            # the process is on its way out: the futures of the connections cut are
            # collected later, and asyncio would log each ("exception never retrieved")
            logging.getLogger("asyncio").setLevel(logging.CRITICAL)
        raise
    finally:
        # a close cut short would leave it to the exit's, 10 s later; the scheduler in this
        # process logs its connections' ends once the cluster has put its log level back
        with _sigint_held(), _quiet_logs():
            if client is not None:
                client.close()
            cluster.close()


def kill_workers(cluster: Any) -> None:
    """End the worker processes of a local ``cluster`` at once, their nannies told first not
    to start new ones (``close_gracefully``: they close as their worker ends). All are
    stopped (SIGSTOP) before any is killed (SIGKILL): a worker that saw another's end would
    log it, with a traceback, on the terminal."""
    nannies = list(getattr(cluster, "workers", {}).values())
    for nanny in nannies:
        with contextlib.suppress(AttributeError):
            nanny.close_gracefully(reason="ebike-ocp: the run was cut short")
    pids = [pid for pid in (getattr(n, "pid", None) for n in nannies) if pid]
    for signum in (signal.SIGSTOP, signal.SIGKILL):
        for pid in pids:
            with contextlib.suppress(OSError):
                os.kill(pid, signum)
