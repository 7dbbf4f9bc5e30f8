"""Start-up (issue 20, item 4): commands are registered lazily, so ``--help`` and a refused
argument import no solver, no plotting and no table library; a Ctrl-C at any moment of the
imports ends the run with exit 130 and one line, never a traceback.

Speed is not asserted by the wall clock (a loaded machine would make that flaky): what makes
start-up slow is the heavy imports, and which modules a run imported is exact. Each check runs
in a fresh interpreter (``sys.modules`` of this one holds everything already).
"""

from __future__ import annotations

import inspect
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from ebike_ocp.cli import COMMANDS, SUB_APPS, load_command

#: What start-up must not import: the solvers, the DP's compiler, plotting, tables, exports.
HEAVY = ("casadi", "scipy", "matplotlib", "pandas", "pyarrow", "numba", "garmin_fit_sdk",
         "dask")

#: Run each argv in turn through ebike_ocp.cli.main in one interpreter and print, per run,
#: its exit code and the heavy modules imported so far (a module imported by one run stays
#: in sys.modules, so an empty list after the last run clears every run).
_PROBE = textwrap.dedent("""
    import contextlib, io, json, sys
    heavy = json.loads(sys.argv[1])
    runs = json.loads(sys.argv[2])
    import ebike_ocp.console  # the console script's first import
    report = [{"argv": ["import ebike_ocp.console"], "code": None,
               "heavy": sorted(m for m in heavy if m in sys.modules)}]
    from ebike_ocp.cli import main
    for argv in runs:
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            code = main(argv)
        report.append({"argv": argv, "code": code, "stderr": err.getvalue(),
                       "heavy": sorted(m for m in heavy if m in sys.modules)})
    print(json.dumps(report))
""")


def _probe(runs: list[list[str]], heavy: tuple[str, ...] = HEAVY) -> list[dict]:
    proc = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(heavy), json.dumps(runs)],
                          capture_output=True, text=True, check=False, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def _first_heavy(report: list[dict]) -> str:
    """The first run that imported a heavy module, and what (for the failure message)."""
    for r in report:
        if r["heavy"]:
            return f"{' '.join(r['argv'])} imported {', '.join(r['heavy'])}"
    return ""


def test_the_console_script_and_every_help_import_nothing_heavy() -> None:
    runs = [["--help"], ["-h"]]
    runs += [[name, "--help"] for name in COMMANDS]
    runs += [[name, sub, "--help"] for name, group in SUB_APPS.items()
             for sub in (c.name for c in group.registered_commands) if sub]
    report = _probe(runs, (*HEAVY, "numpy"))
    assert [r["code"] for r in report[1:]] == [0] * len(runs)
    assert not _first_heavy(report), _first_heavy(report)


def test_a_missing_or_malformed_input_is_refused_before_the_heavy_imports(
    tmp_path: Path,
) -> None:
    bad_csv = tmp_path / "bad.csv"
    bad_csv.write_text("distance_m,elevation_m\n0,10\n100,abc\n", encoding="utf-8")
    bad_gpx = tmp_path / "bad.gpx"
    bad_gpx.write_text("<gpx><trk><trkseg><trkpt lat='x'", encoding="utf-8")
    missing = str(tmp_path / "missing.gpx")
    out = ["--out", str(tmp_path / "out")]
    runs = [[cmd, route, *out]
            for route in (missing, str(bad_csv), str(bad_gpx))
            for cmd in ("optimize", "dp", "compare", "simulate", "validate", "mpc")]
    runs += [["sweep", str(tmp_path / "missing.toml"), *out],
             ["export", str(tmp_path / "no-plan")],
             ["optimize", "--dx", "abc"],
             ["optimize", "mt-tam-climb", "--rider", "no-such-rider", *out]]
    report = _probe(runs)
    for r in report[1:]:
        assert r["code"] == 2, r
        assert r["stderr"].startswith("error: ") and r["stderr"].count("\n") == 1, r
    assert not _first_heavy(report), _first_heavy(report)
    assert not (tmp_path / "out").exists()


def test_a_missing_route_is_refused_before_numpy(tmp_path: Path) -> None:
    out = ["--out", str(tmp_path / "out")]
    runs = [[cmd, str(tmp_path / "missing.gpx"), *out]
            for cmd in ("optimize", "dp", "compare", "simulate", "validate", "mpc")]
    runs += [["route", "info", "no-such-route"], ["optimize", "", *out]]
    report = _probe(runs, (*HEAVY, "numpy"))
    for r in report[1:]:
        assert r["code"] == 2 and r["stderr"].startswith("error: "), r
    assert not _first_heavy(report), _first_heavy(report)


def test_the_root_help_lists_each_commands_own_help_line() -> None:
    # COMMANDS holds the help line that `ebike-ocp --help` prints without importing the
    # command: it must be the command's own (its docstring's first paragraph).
    for name, (_, line) in COMMANDS.items():
        command = load_command(name)
        own = inspect.cleandoc(command.help or "").split("\n\n")[0]
        assert " ".join(line.split()) == " ".join(own.split()), name
        assert "\n" not in line, name  # rich would break the listing's line there
    from ebike_ocp.cli import app

    registered = {*SUB_APPS, *(g.name for g in app.registered_groups),
                  *(c.name or c.callback.__name__.replace("_", "-")
                    for c in app.registered_commands)}
    assert sorted(COMMANDS) == sorted(registered)  # every command module is listed


# --- Ctrl-C during the imports ------------------------------------------------------------

#: The console script's own code (pip's wrapper: `from ebike_ocp.console import main`),
#: preceded by an import hook that sends SIGINT to the process when MODULE starts importing:
#: a signal that lands inside that import, every time.
_SIGINT_AT_IMPORT = textwrap.dedent("""
    import os, signal, sys
    target = sys.argv.pop(1)

    class SigintOnImport:
        def find_spec(self, name, path=None, target_module=None):
            if name == target:
                sys.meta_path.remove(self)
                os.kill(os.getpid(), signal.SIGINT)
            return None

    sys.meta_path.insert(0, SigintOnImport())
    sys.argv[0] = "ebike-ocp"
    from ebike_ocp.console import main
    sys.exit(main())
""")


@pytest.mark.parametrize("module", [
    "ebike_ocp.cli", "typer", "rich", "ebike_ocp.cli.runtime", "ebike_ocp.cli.optimize_cmd",
    "ebike_ocp.routes", "numpy", "casadi", "ebike_ocp.ocp.solve",
])
def test_sigint_inside_any_import_exits_130_without_a_traceback(module: str,
                                                                 tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-c", _SIGINT_AT_IMPORT, module, "optimize", "mt-tam-climb",
         "--dx", "200", "--out", str(out)],
        capture_output=True, text=True, check=False, timeout=300)
    assert proc.returncode == 130, proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr == "interrupted (SIGINT); nothing written\n", proc.stderr
    assert not out.exists()


def _console_script() -> list[str]:
    """The installed ``ebike-ocp`` beside this interpreter, else ``python -m ebike_ocp``."""
    script = Path(sys.executable).with_name("ebike-ocp")
    return [str(script)] if script.exists() else [sys.executable, "-m", "ebike_ocp"]


#: The console script's signal-handling module, and the environment variable naming the file
#: it creates once the signals are the project's (ebike_ocp/console.py).
_CONSOLE_PY = Path(__file__).resolve().parents[2] / "src" / "ebike_ocp" / "console.py"
STARTED_FILE_ENV = "EBIKE_OCP_STARTED_FILE"

#: Delays after the start at which the console script is signalled, ms.
DELAYS_MS = (0, 5, 10, 20, 30, 40, 50, 100, 200, 500, 1000)


def _started_line() -> int:
    """The line of ebike_ocp/console.py that creates the started file: the signals are the
    project's from here. Before it the module is still setting them up, and a signal sent
    just before the mask (tripped, then raised by Python's default handler at its next check
    of the eval loop) may surface in any of its lines."""
    lines = _CONSOLE_PY.read_text(encoding="utf-8").splitlines()
    return next(i for i, line in enumerate(lines, 1)
                if "open(os.environ[STARTED_FILE_ENV]" in line)


def _reached_project_code(stderr: str) -> bool:
    """A traceback with a frame in the project past the point where the signals became its
    own (the console script's own file, ``bin/ebike-ocp``, and the editable install's path
    finder in site are not the project)."""
    started = _started_line()
    frames = [line.strip() for line in stderr.splitlines()
              if line.lstrip().startswith("File ")]
    for f in frames:
        if "ebike_ocp" not in f or "__editable__" in f:
            continue
        if "ebike_ocp/console.py" in f:
            line = int(f.split(", line ")[1].split(",")[0])
            if line <= started:
                continue
        return True
    return False


def test_the_early_signal_judge_sees_a_frame_of_the_project() -> None:
    """The judge of the test below, on tracebacks made up for it: a frame of the command
    line counts, one of the editable finder or of the console module's set-up does not."""
    src = "/x/src/ebike_ocp"
    tail = "  File \"<frozen os>\", line 680, in __getitem__\nKeyboardInterrupt\n"
    cli = f'Traceback (most recent call last):\n  File "{src}/cli/app.py", line 9, in <m>\n'
    setup = (f'Traceback (most recent call last):\n  File "{src}/console.py", '
             f"line {_started_line() - 1}, in <module>\n")
    after = f'Traceback:\n  File "{src}/console.py", line {_started_line() + 1}, in main\n'
    finder = ('Traceback:\n  File "/v/site-packages/__editable___ebike_ocp_0_1_0_finder.py",'
              " line 5, in <module>\n")
    assert _reached_project_code(cli + tail) and _reached_project_code(after + tail)
    assert not _reached_project_code(setup + tail) and not _reached_project_code(finder + tail)


def test_sigint_within_the_first_moments_exits_130(tmp_path: Path) -> None:
    # The real console script, signalled `delay` after it was started. A signal that lands
    # before its first line (the interpreter's start, some 20-40 ms idle, more when loaded)
    # ends Python as it ends any program; from the first line on, imports included: exit 130
    # and one line, nothing written. A late signal must find the project's handling.
    # (not imported: importing ebike_ocp.console installs its handlers in this process)
    assert f'STARTED_FILE_ENV = "{STARTED_FILE_ENV}"' in Path(_CONSOLE_PY).read_text("utf-8")
    base_env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    for delay_ms in DELAYS_MS:
        out = tmp_path / f"out{delay_ms}"
        started = tmp_path / f"started{delay_ms}"  # created by the console script's first line
        env = {**base_env, STARTED_FILE_ENV: str(started)}
        proc = subprocess.Popen([*_console_script(), "optimize", "mt-tam-climb", "--dx", "200",
                                 "--out", str(out)], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, env=env)
        time.sleep(delay_ms / 1000.0)
        ours = started.exists()  # the signals were the project's when this one was sent
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=300)
        handled = proc.returncode == 130 and err == "interrupted (SIGINT); nothing written\n"
        if ours:
            assert handled, (delay_ms, proc.returncode, err)
            continue
        # Sent before the console script's first line: Python's to handle, not the project's.
        # Seen: killed by SIGINT with nothing printed; a KeyboardInterrupt traceback from site
        # or from the import system; "Exception ignored" in an import lock's callback and the
        # run goes on; site's .pth processing swallowing it ("Error processing line 1 of
        # __editable__...pth ... Remainder of file ignored") and the run goes on; no trace at
        # all and the run goes on. What the project owns: no frame of its code in what is
        # printed, and an output written only by a run that completed.
        assert not _reached_project_code(err), (delay_ms, proc.returncode, err)
        assert proc.returncode == 0 or not out.exists(), (delay_ms, proc.returncode, err)
    # ... and one that lands once the command has printed its first line (on a loaded machine
    # 1 s may still be the interpreter's start): the project's handling, always.
    out = tmp_path / "out-after-first-line"
    proc = subprocess.Popen([*_console_script(), "optimize", "mt-tam-climb", "--dx", "200",
                             "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=base_env)
    assert proc.stdout is not None and proc.stdout.readline()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    assert (proc.returncode, err) == (130, "interrupted (SIGINT); nothing written\n")
    assert not out.exists()


@pytest.mark.parametrize("group", [[], ["rider"], ["route"], ["bike"]])
def test_a_bare_group_prints_its_help_once(group: list[str],
                                           capsys: pytest.CaptureFixture[str]) -> None:
    """``ebike-ocp`` and ``ebike-ocp rider`` (no command) print their help, once, exit 0
    (typer prints it before raising; the entry point printed it again)."""
    from ebike_ocp.cli import main

    assert main(group) == 0
    out = capsys.readouterr().out
    assert out.count("Usage") == 1
