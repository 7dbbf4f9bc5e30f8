"""Running a sweep: one row per case, failures as rows with reasons, time limits, resuming."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd
import pytest

from ebike_ocp.cli import main
from ebike_ocp.studies.sweep import engine, load_spec, run_sweep
from ebike_ocp.studies.sweep.worker import CaseTimeLimit, _Watchdog


def test_serial_sweep_writes_one_row_per_case_and_more_battery_is_never_slower(
        tmp_path: Path, routes_dir: Path, write_spec, nlp_grid_spec) -> None:
    spec = load_spec(write_spec(tmp_path, nlp_grid_spec))
    run = run_sweep(spec, tmp_path / "out", n_workers=0)
    t = run.table
    assert len(t) == 12 and t["ok"].all() and t["key"].is_unique
    assert run.n_computed == 12 and run.n_stored == 0
    assert set(t["status"]) <= {"locally_optimal", "optimal_on_grid", "acceptable"}
    for (route, pm), g in t.groupby(["route", "motor.p_motoring_max_w"]):
        g = g.sort_values("battery.capacity_ah")
        assert g["travel_time_s"].is_monotonic_decreasing, (route, pm)
        # a binding battery is emptied; its energy used is at most what it holds
        assert (g["battery_energy_wh"] <= g["battery_capacity_wh"] * (1 + 1e-6)).all()
    # the NLP was built once per route and battery, reused across motor powers
    assert t["nlp_reused"].sum() == 8 and t["warm_started"].sum() >= 6
    # the files hold the same table
    pq = pd.read_parquet(tmp_path / "out" / "results.parquet")
    csv = pd.read_csv(tmp_path / "out" / "results.csv")
    assert list(pq["key"]) == list(t["key"]) == list(csv["key"])
    assert (tmp_path / "out" / "tradeoff_battery_capacity_ah.png").stat().st_size > 1000
    assert "0 of 12 cases failed" in (tmp_path / "out" / "failures.md").read_text()


def test_energy_figures_agree_with_the_charge_each_method_drew(
        tmp_path: Path, routes_dir: Path, write_spec) -> None:
    spec = load_spec(write_spec(tmp_path, """
[routes]
files = ["routes/steep.csv"]
[grid]
battery.capacity_ah = [0.3, 2.0]
[methods.nlp]
dx_m = 100.0
[methods.simulate]
strategies = ["aggressive", "even"]
dt_s = 1.0
"""))
    t = run_sweep(spec, tmp_path / "out", n_workers=0).table
    assert t["ok"].all() and len(t) == 6
    # Eq. 6: the energy drawn (terminal energy plus resistive loss) is V_oc times the charge,
    # i.e. the pack's energy times the SOC spent (initial SOC 1)
    drawn = t["battery_capacity_wh"] * (1.0 - t["final_soc"])
    assert (t["battery_energy_wh"] - drawn).abs().max() < 0.02 * t["battery_capacity_wh"].max()
    assert (t["battery_loss_wh"] >= 0).all() and (t["rider_work_wh"] > 0).all()


def test_rerunning_a_finished_sweep_does_no_solver_work(
        tmp_path: Path, routes_dir: Path, write_spec, nlp_grid_spec, monkeypatch) -> None:
    spec = load_spec(write_spec(tmp_path, nlp_grid_spec))
    first = run_sweep(spec, tmp_path / "out", n_workers=0)
    store = tmp_path / "out" / "cases"
    stamps = {p.name: p.stat().st_mtime_ns for p in store.iterdir()}
    assert len(stamps) == 12

    def no_work(task):  # any case reaching a worker would be solver work
        raise AssertionError(f"case {task.index} was run again")

    monkeypatch.setattr(engine, "run_case", no_work)
    again = run_sweep(spec, tmp_path / "out", n_workers=2)  # would start a cluster if needed
    assert again.n_computed == 0 and again.n_stored == 12 and again.workers == []
    assert {p.name: p.stat().st_mtime_ns for p in store.iterdir()} == stamps
    pd.testing.assert_series_equal(again.table["travel_time_s"], first.table["travel_time_s"])
    assert again.table["from_store"].all()


def test_an_interrupted_sweep_runs_only_the_cases_it_lacks(
        tmp_path: Path, routes_dir: Path, write_spec, nlp_grid_spec) -> None:
    spec = load_spec(write_spec(tmp_path, nlp_grid_spec))
    run_sweep(spec, tmp_path / "out", n_workers=0)
    store = tmp_path / "out" / "cases"
    lost = sorted(store.iterdir())[:3]
    for p in lost:
        p.unlink()
    (store / sorted(store.iterdir())[0].name).write_text("{half a fi")  # a damaged file
    run = run_sweep(spec, tmp_path / "out", n_workers=0)
    assert run.n_computed == 4 and run.n_stored == 8 and len(run.table) == 12
    assert run.table["ok"].all()


def _broken_route(routes_dir: Path) -> Path:
    """A route file the loader refuses (one data row)."""
    path = routes_dir / "broken.csv"
    path.write_text("distance_m,elevation_m\n0,1\n", encoding="utf-8")
    return path


@pytest.mark.slow  # a sweep of solves that fail: about 6 s
def test_failing_cases_are_rows_with_their_reasons(
        tmp_path: Path, routes_dir: Path, write_spec) -> None:
    _broken_route(routes_dir)
    spec = load_spec(write_spec(tmp_path, """
[routes]
folders = ["routes"]
files = ["routes/nowhere.gpx"]
[grid]
initial.soc = [0.2, 1.0]
[methods.nlp]
dx_m = 100.0
soc_final_min = 0.5
[run]
time_limit_s = 30
"""))
    run = run_sweep(spec, tmp_path / "out", n_workers=0)
    t = run.table.set_index(["route", "initial.soc"])
    assert len(run.table) == 8
    assert t.loc[("hill", 1.0), "ok"] and t.loc[("steep", 1.0), "ok"]
    # SOC 0.2 at the start cannot reach 0.5 at the finish: infeasible, not a crash
    assert t.loc[("hill", 0.2), "status"] == "infeasible"
    assert "did not converge" in t.loc[("hill", 0.2), "reason"]
    assert t.loc[("broken", 0.2), "status"] == "bad_input"
    assert "broken.csv" in t.loc[("broken", 0.2), "reason"]
    assert "no such file" in t.loc[("nowhere", 1.0), "reason"]
    failures = (tmp_path / "out" / "failures.md").read_text()
    assert "6 of 8 cases failed" in failures and "no such file" in failures
    # stored failures are kept unless asked; the missing file's cases are never stored
    assert run_sweep(spec, tmp_path / "out", n_workers=0).n_computed == 0
    again = run_sweep(spec, tmp_path / "out", n_workers=0, retry_failed=True)
    assert again.n_computed == 4 and again.n_stored == 2


def test_a_case_past_its_time_limit_is_stopped_and_recorded(
        tmp_path: Path, routes_dir: Path, write_spec) -> None:
    spec = load_spec(write_spec(tmp_path, """
[routes]
files = ["routes/hill.csv"]
[methods.nlp]
dx_m = 20.0
degree = 5
[methods.simulate]
strategies = ["even"]
dt_s = 0.01
[run]
time_limit_s = 0.05
"""))
    run = run_sweep(spec, tmp_path / "out", n_workers=0)
    t = run.table.set_index("method")
    assert list(t["status"]) == ["time_limit", "time_limit"]
    assert "time limit of 0.05 s" in t.loc["sim:even", "reason"]
    # the simulator was stopped by the watchdog, soon after the limit
    assert t.loc["sim:even", "case_time_s"] < 1.0


def test_the_watchdog_stops_python_code_and_leaves_finished_code_alone() -> None:
    with pytest.raises(CaseTimeLimit), _Watchdog(0.05):
        while True:
            pass
    with _Watchdog(0.05):
        x = sum(range(10))
    import time

    time.sleep(0.1)  # a stopped watchdog never fires later
    assert x == 45


def test_cli_sweep_writes_the_table_and_a_bad_spec_exits_2(
        tmp_path: Path, routes_dir: Path, write_spec, nlp_grid_spec, capsys) -> None:
    spec = write_spec(tmp_path, nlp_grid_spec)
    out = tmp_path / "cli"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "0", "--quiet"]) == 0
    quiet = capsys.readouterr()
    assert "12 cases: 12 run, 0 from the store; 0 failed" in quiet.out
    assert quiet.err == ""  # --quiet: stderr holds errors only
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "0"]) == 0
    captured = capsys.readouterr()
    assert "12 cases: 0 run, 12 from the store" in captured.out
    assert "[12/12]" in captured.err and "12 cases (" in captured.err
    bad = write_spec(tmp_path, "[routes]\nbundled = ['x']\n", "bad.toml")
    assert main(["sweep", str(bad), "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: sweep spec") and "\n" not in err
    assert not (tmp_path / "bad").exists()
    assert main(["sweep", str(spec), "--workers", "-1"]) == 2
    (tmp_path / "a-file").write_text("")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "a-file"), "--workers", "0"]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err
    assert os.path.isfile(out / "results.parquet")


def test_the_nlp_and_the_dp_of_a_sweep_agree(tmp_path: Path, routes_dir: Path,
                                              write_spec) -> None:
    spec = load_spec(write_spec(tmp_path, """
[routes]
files = ["routes/hill.csv"]
[grid]
battery.capacity_ah = [0.3, 1.0]
[methods.nlp]
dx_m = 200.0
[methods.dp]
dx_m = 200.0
dv_mps = 0.5
dsof = 0.05
dsoc = 0.05
"""))
    t = run_sweep(spec, tmp_path / "out", n_workers=0).table
    assert t["ok"].all()
    times = t.pivot(index="battery.capacity_ah", columns="method", values="travel_time_s")
    # one problem, two methods: the DP's grid costs it at most a few percent
    assert ((times["dp"] - times["nlp"]).abs() / times["nlp"]).max() < 0.03
    assert (times.diff().dropna() < 0).all().all()  # both faster with the bigger battery


@pytest.mark.parametrize(("signame", "code"), [
    ("SIGINT", 130),
    pytest.param("SIGTERM", 143, marks=pytest.mark.slow),  # the same path as SIGINT's: 9 s
])
def test_a_signal_stops_the_sweep_and_the_rerun_finishes_it(
        tmp_path: Path, routes_dir: Path, write_spec, signame: str, code: int) -> None:
    import signal
    import subprocess
    import sys
    import time

    spec = write_spec(tmp_path, """
[routes]
files = ["routes/hill.csv"]
[grid]
battery.capacity_ah = [0.2, 0.4, 0.6, 0.8]
motor.p_motoring_max_w = [250.0, 400.0, 600.0]
[methods.nlp]
dx_m = 20.0
""")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "ebike_ocp", "sweep", str(spec), "--out",
                             str(out), "--workers", "0", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while len(list((out / "cases").glob("*.json"))) < 2:  # two cases stored whole
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.02)
        proc.send_signal(getattr(signal, signame))
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, err.decode()
    assert "interrupted" in err.decode().strip().splitlines()[-1]  # one line, no traceback
    assert "Traceback" not in err.decode()
    assert not (out / "results.csv").exists()  # no half table
    entries = sorted(p.name for p in (out / "cases").iterdir())
    assert not [n for n in entries if not n.endswith(".json")], entries  # no temporary left
    stored = len(entries)
    assert 2 <= stored < 12  # the signal came mid-sweep (a case takes about 0.3 s)
    run = run_sweep(load_spec(spec), out, n_workers=0)
    assert run.n_stored == stored and run.n_computed == 12 - stored
    assert run.table["ok"].all()  # the interrupted case was not stored as a failure


def test_a_bad_route_files_reason_names_the_users_file_not_the_workers_copy(
        tmp_path: Path, routes_dir: Path, write_spec) -> None:
    _broken_route(routes_dir)
    spec = load_spec(write_spec(tmp_path, """
[routes]
files = ["routes/broken.csv"]
[methods.nlp]
dx_m = 100.0
"""))
    run = run_sweep(spec, tmp_path / "out", n_workers=0)
    reason = str(run.table["reason"].iloc[0])
    assert run.table["status"].iloc[0] == "bad_input"
    assert "ebike-sweep-" not in reason and "broken.csv" in reason, reason
    failures = (tmp_path / "out" / "failures.md").read_text()
    assert "ebike-sweep-" not in failures
    assert run.n_unreadable == 0  # read, then refused by the loader: a failed case


def test_the_sweeps_count_says_where_a_missing_files_cases_went(
        tmp_path: Path, routes_dir: Path, write_spec, capsys) -> None:
    from ebike_ocp.cli import main

    spec = write_spec(tmp_path, """
[routes]
files = ["routes/hill.csv", "routes/nowhere.gpx"]
[methods.nlp]
dx_m = 250.0
""")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--workers", "0",
                 "-q"]) == 0
    out = capsys.readouterr().out
    assert "2 cases: 1 run, 0 from the store, 1 with a route that cannot be read; 1 failed" \
        in out, out
