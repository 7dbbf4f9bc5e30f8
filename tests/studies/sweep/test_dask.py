"""The sweep on real Dask clusters: a local cluster losing a worker mid-sweep, and a scheduler
and a worker started separately (as a cluster manager would), all on 127.0.0.1."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ebike_ocp.cli import main
from ebike_ocp.studies.cluster import local_cluster
from ebike_ocp.studies.sweep import load_spec, run_sweep

distributed = pytest.importorskip("distributed")

MANY_CASES = """
[routes]
folders = ["routes"]
[grid]
battery.capacity_ah = [0.3, 0.6, 1.0]
motor.p_motoring_max_w = [250.0, 350.0, 450.0, 550.0, 650.0]
[methods.nlp]
dx_m = 50.0
refine_rounds = 0
[run]
time_limit_s = 60
warm_start = false
"""


@pytest.mark.slow  # a cluster, a killed worker and a restart: about 6 s
def test_killing_a_worker_mid_sweep_loses_nothing_and_duplicates_nothing(
        tmp_path: Path, routes_dir: Path, write_spec) -> None:
    spec = load_spec(write_spec(tmp_path, MANY_CASES))
    assert spec.n_cases == 30
    cluster = local_cluster(2)
    client = distributed.Client(cluster)
    killed: list[int] = []

    def kill_one(done: int, total: int, case, row) -> None:
        # after the first few results: kill the worker process that just delivered one
        # (it has its next case in hand); its nanny starts a new one
        if done == 3 and not killed:
            pid = int(row["pid"])
            assert pid != os.getpid()
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    try:
        client.wait_for_workers(2, timeout=60)
        run = run_sweep(spec, tmp_path / "out", client=client, progress=kill_one)
    finally:
        client.close()
        cluster.close()
    t = run.table
    assert killed and run.n_computed == 30
    assert len(t) == 30 and t["key"].is_unique and t["case"].is_unique
    assert t["ok"].all(), t.loc[~t["ok"], ["status", "reason"]]
    assert len(list((tmp_path / "out" / "cases").iterdir())) == 30
    # the dead worker delivered at most the three rows before its death; the rest came from
    # the other worker and the one started in its place
    assert (t["pid"] == killed[0]).sum() <= 3
    assert len(set(t["pid"]) - {killed[0]}) >= 1


def _start(args: list[str], log: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", *args], stdout=log.open("wb"),
                            stderr=subprocess.STDOUT, start_new_session=True)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=15)


@pytest.mark.slow  # starts a scheduler and a worker process: about 7 s
def test_the_same_spec_runs_on_a_separately_started_scheduler_and_worker(
        tmp_path: Path, routes_dir: Path, write_spec, nlp_grid_spec, capsys) -> None:
    spec = write_spec(tmp_path, nlp_grid_spec)
    sched_file = tmp_path / "scheduler.json"
    procs = [_start(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
                     "--no-dashboard", "--scheduler-file", str(sched_file)],
                    tmp_path / "scheduler.log")]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.is_file():
            assert time.monotonic() < deadline, (tmp_path / "scheduler.log").read_text()
            assert procs[0].poll() is None, (tmp_path / "scheduler.log").read_text()
            time.sleep(0.2)
        procs.append(_start(["distributed.cli.dask_worker", "--scheduler-file", str(sched_file),
                             "--nthreads", "1", "--nworkers", "1", "--host", "127.0.0.1",
                             "--no-dashboard"], tmp_path / "worker.log"))
        import json

        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        with distributed.Client(address, timeout="30s") as c:
            c.wait_for_workers(1, timeout=60)
        out = tmp_path / "out"
        assert main(["sweep", str(spec), "--out", str(out), "--scheduler", address,
                     "--quiet"]) == 0
        assert "12 cases: 12 run, 0 from the store; 0 failed" in capsys.readouterr().out
        import pandas as pd

        t = pd.read_parquet(out / "results.parquet")
        assert len(t) == 12 and t["ok"].all()
        assert set(t["worker"]) == {t["worker"].iloc[0]}  # the one separate worker
        assert t["worker"].iloc[0].startswith("tcp://127.0.0.1:")
        # the same cases run serially in this process give the same plans
        serial = run_sweep(load_spec(spec), tmp_path / "serial", n_workers=0).table
        assert list(serial["key"]) == list(t["key"])
        assert (serial["travel_time_s"] - t["travel_time_s"]).abs().max() < 1e-3
    finally:
        for p in reversed(procs):
            _stop(p)


def _slow_case(task, route=None):
    """A stand-in for run_case: the first case at once, the others after 8 s."""
    if task.index:
        time.sleep(8.0)
    return {"key": task.key, "index": task.index, "status": "ok"}


@pytest.mark.slow  # a sweep in a subprocess on a cluster: about 8 s
def test_ctrl_c_cancels_the_cases_in_hand_at_once(monkeypatch: pytest.MonkeyPatch) -> None:
    """A stop request while two long cases run: the loop over the results raises within a
    second or so, without waiting for them, and the finished case was delivered."""
    from types import SimpleNamespace

    from ebike_ocp.studies.sweep import engine

    monkeypatch.setattr(engine, "run_case", _slow_case)
    tasks = [SimpleNamespace(key=f"k{i}", index=i, route=SimpleNamespace(sha256=""))
             for i in range(3)]
    rows: list[dict] = []
    t0 = time.monotonic()
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=3,
                            dashboard_address=None) as client:
        with pytest.raises(KeyboardInterrupt):
            # (the ignore below: rows.append takes any row; _run_dask's callback type is narrower)
            engine._run_dask(client, tasks, ["a", "b", "c"], rows.append,  # type: ignore[arg-type]
                             stop=lambda: bool(rows) and time.monotonic() - t0 > 1.0)
        elapsed = time.monotonic() - t0
    assert [r["index"] for r in rows] == [0]
    assert elapsed < 1.0 + 3 * engine.STOP_POLL_S + 1.0
