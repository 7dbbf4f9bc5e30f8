"""Ctrl-C (SIGINT) and SIGTERM during the work of every long command: exit 130 / 143, one
line, the output folder unchanged, no temporary file left. And two runs into one folder at once
leave one complete result set.

Each command runs in a child process on a short route (the first 5 km of the bundled climb);
the child touches a flag file once the route is loaded (tests/cli/interrupt_child.py), and the
signal follows a moment later, inside the solve.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from ebike_ocp.io.atomic import MANIFEST_NAME, TEMP_PREFIX

CHILD = Path(__file__).with_name("interrupt_child.py")
REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def short_route(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The first 5 km of the bundled climb, as a CSV."""
    src = (REPO / "routes" / "mt_tam_climb.csv").read_text(encoding="utf-8").splitlines()
    rows = [r for r in src if not r.startswith("#")]
    keep = [rows[0]] + [r for r in rows[1:] if float(r.split(",")[0]) <= 5000.0]
    path = tmp_path_factory.mktemp("route") / "climb5k.csv"
    path.write_text("\n".join(keep) + "\n", encoding="utf-8")
    return path


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


def _old_set(out: Path) -> dict[str, bytes]:
    """An earlier result set in ``out`` that the interrupted run must leave alone."""
    out.mkdir(parents=True)
    (out / "plan.csv").write_text("old plan\n")
    (out / "summary.json").write_text('{"old": true}\n')
    (out / "user-notes.txt").write_text("not ours\n")
    return _snapshot(out)


@dataclass(frozen=True)
class Interrupted:
    """How the signalled child ended; ``survivors``: its process group's processes still
    running after it (``ps`` lines; signalled as a group only)."""

    returncode: int
    stdout: str
    stderr: str
    survivors: list[str]


def _interrupt(args: list[str], flag: Path, signum: int, delay_s: float,
               target: str = "ebike_ocp.cli.common:resolve_route", *,
               group: bool = False) -> Interrupted:
    """Run the CLI in a child, signal it ``delay_s`` after its work began (``group``: the
    child's whole process group, as a Ctrl-C at a terminal does, worker processes included)."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, str(CHILD), str(flag), target, *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=group)
    try:
        deadline = time.monotonic() + 120.0
        while not flag.exists():
            if proc.poll() is not None or time.monotonic() > deadline:
                out, err = proc.communicate(timeout=5)
                pytest.fail(f"child ended or hung before its work began: {proc.returncode}\n{err}")
            time.sleep(0.02)
        time.sleep(delay_s)
        if group:
            os.killpg(proc.pid, signum)
        else:
            proc.send_signal(signum)
        out, err = proc.communicate(timeout=60)
        survivors = _in_session(proc.pid) if group else []
        deadline = time.monotonic() + 5.0
        while survivors and time.monotonic() < deadline:  # a worker may take a moment to go
            time.sleep(0.1)
            survivors = _in_session(proc.pid)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return Interrupted(proc.returncode, out, err, survivors)


COMMANDS = {
    # command: extra arguments, delay after the route is loaded (inside the solve)
    "optimize": (["--dx", "2", "--accurate"], 1.0),
    "dp": (["--dsoc", "0.012"], 0.3),
    "compare": (["--dx", "10"], 0.3),
    "validate": ([], 0.3),
    "mpc": (["--replan-every", "500", "--dx", "50"], 0.5),
}


@pytest.mark.parametrize("command", list(COMMANDS))
def test_sigint_during_the_work_exits_130_and_changes_nothing(
    command: str, short_route: Path, tmp_path: Path
) -> None:
    extra, delay = COMMANDS[command]
    out = tmp_path / "results" / "out"
    before = _old_set(out)
    res = _interrupt([command, str(short_route), *extra, "--out", str(out)],
                     tmp_path / "flag", signal.SIGINT, delay)
    assert res.returncode == 130, res.stderr
    assert "Traceback" not in res.stderr and "CasADi" not in res.stderr
    last = res.stderr.strip().splitlines()[-1]
    assert last == "interrupted (SIGINT); nothing written", res.stderr
    assert not any(line.startswith("error") for line in res.stderr.splitlines())
    assert _snapshot(out) == before
    leftovers = [p for p in (tmp_path / "results").rglob("*") if TEMP_PREFIX in p.name]
    assert not leftovers


@pytest.mark.parametrize("delay_s", [0.0, 0.6, 1.2])
def test_a_terminals_ctrl_c_stops_compare_and_its_workers(
    delay_s: float, short_route: Path, tmp_path: Path
) -> None:
    # compare's strategies run on a local Dask cluster (two cores): a Ctrl-C at the terminal
    # reaches its worker processes too, while they start or while they ride; the command
    # alone answers it, at once, and no worker prints anything or outlives it
    out = tmp_path / "out"
    t0 = time.monotonic()
    res = _interrupt(["compare", str(short_route), "--dx", "10", "--workers", "2",
                      "--out", str(out)], tmp_path / "flag", signal.SIGINT, delay_s, group=True)
    assert res.returncode == 130, res.stderr
    lines = [line for line in res.stderr.splitlines()
             if line.strip() and not line.startswith("comparison")]
    assert lines == ["interrupted (SIGINT); nothing written"], res.stderr
    assert time.monotonic() - t0 < delay_s + 20.0  # not Dask's 10 s wait for a lost cluster
    assert not out.exists()
    assert res.survivors == []


def _in_session(sid: int) -> list[str]:
    """The processes of session ``sid`` still running (``ps`` lines)."""
    ps = subprocess.run(["ps", "-eo", "sid=,pid=,args="], capture_output=True, text=True).stdout
    return [line for line in ps.splitlines() if line.split()[0] == str(sid)]


def test_sigint_inside_ipopt_is_not_reported_as_a_failed_solve(
    short_route: Path, tmp_path: Path
) -> None:
    # The flag is touched when the transcription is built: the signal lands in IPOPT, which
    # CasADi turns into a failed solve ("NonIpopt_Exception_Thrown"); that must stay 130.
    out = tmp_path / "out"
    res = _interrupt(["optimize", str(short_route), "--dx", "2", "--accurate", "--out", str(out)],
                     tmp_path / "flag", signal.SIGINT, 0.5,
                     target="ebike_ocp.ocp.solve:build_transcription")
    assert res.returncode == 130, res.stderr
    assert "did not converge" not in res.stderr and "CasADi" not in res.stderr
    assert not out.exists()


def test_sigterm_exits_143_and_leaves_no_temporary_file(short_route: Path,
                                                        tmp_path: Path) -> None:
    out = tmp_path / "out"
    res = _interrupt(["dp", str(short_route), "--dsoc", "0.012", "--out", str(out)],
                     tmp_path / "flag", signal.SIGTERM, 0.3)
    assert res.returncode == 143, res.stderr
    assert res.stderr.strip().splitlines()[-1] == "interrupted (SIGTERM); nothing written"
    assert not out.exists()
    assert not [p for p in tmp_path.rglob("*") if TEMP_PREFIX in p.name]


def test_concurrent_runs_into_one_folder_leave_one_whole_set(
    short_route: Path, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    runs = [
        subprocess.Popen([sys.executable, "-m", "ebike_ocp.cli", "optimize", str(short_route),
                          "--dx", "50", *extra, "--out", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for extra in ([], ["--soc-final", "0.5"])
    ]
    results = [(p.wait(timeout=300), p.communicate()) for p in runs]
    assert [code for code, _ in results] == [0, 0], results
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert sorted(manifest["files"]) == ["plan.csv", "plan.png", "summary.json", "track.csv"]
    assert sorted(p.name for p in out.iterdir()) == sorted([*manifest["files"], MANIFEST_NAME])
    summary = json.loads((out / "summary.json").read_text())
    last_row = (out / "plan.csv").read_text().strip().splitlines()[-1].split(",")
    header = (out / "plan.csv").read_text().splitlines()[0].split(",")
    # plan.csv and summary.json come from the same run
    assert float(last_row[header.index("time_s")]) == pytest.approx(summary["travel_time_s"],
                                                                    rel=1e-5)
    assert not [p for p in tmp_path.rglob("*") if TEMP_PREFIX in p.name]


def test_sigint_while_the_program_is_still_importing(tmp_path: Path) -> None:
    # The console script handles signals before it imports the command line (typer, NumPy,
    # CasADi take a moment): a Ctrl-C then is the same one line and exit 130, no traceback.
    script = Path(sys.executable).with_name("ebike-ocp")
    if not script.is_file():
        pytest.skip("console script not installed next to the interpreter")
    maps = Path("/proc/self/maps")
    if not maps.exists():
        pytest.skip("needs /proc to see the imports happen")
    proc = subprocess.Popen([str(script), "optimize", "mt-tam-climb", "--out",
                             str(tmp_path / "out")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # Not a fixed delay (on a loaded machine 0.3 s can still be the interpreter's own start,
    # which no code of the project can handle: tests/cli/test_startup.py): the signal goes
    # once NumPy's compiled core is mapped into the process, in the middle of the imports.
    deadline = time.monotonic() + 60.0
    while proc.poll() is None and time.monotonic() < deadline:
        try:
            if "_multiarray_umath" in Path(f"/proc/{proc.pid}/maps").read_text():
                break
        except OSError:
            pass
        time.sleep(0.001)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert err == "interrupted (SIGINT); nothing written\n"
    assert not (tmp_path / "out").exists()
