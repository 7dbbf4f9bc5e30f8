"""Progress (issue 20, item 5): long commands show their steps and an ETA on stderr, the
passes of a solve as the solver reports them (ebike_ocp.support.progress); --quiet stays quiet."""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest

from ebike_ocp.cli import compare_cmd, feedback, main
from ebike_ocp.studies.comparison import NamedRun
from ebike_ocp.support import progress

FLAT = "distance_m,elevation_m\n0,0\n500,2\n1000,0\n"
_ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


@pytest.fixture(autouse=True)
def _not_quiet():
    feedback.set_quiet(False)
    yield
    feedback.set_quiet(False)


@pytest.fixture
def terminal(monkeypatch: pytest.MonkeyPatch) -> None:
    """stderr taken for a terminal by rich (the live displays draw)."""
    monkeypatch.setenv("FORCE_COLOR", "1")
    monkeypatch.setenv("COLUMNS", "120")


def test_a_report_reaches_the_listeners_of_its_block_only() -> None:
    outer: list[progress.Step] = []
    inner: list[progress.Step] = []
    progress.report("mesh pass", 0, 5)  # nobody listens: nothing happens
    with progress.listening(outer.append):
        progress.report("mesh pass", 0, 5, "1214 intervals")
        with progress.listening(inner.append):
            progress.report("mesh pass", 1, 5, "1214 intervals, 242 iterations")
        progress.report("mesh pass", 2, 5)
    progress.report("mesh pass", 3, 5)
    assert [s.done for s in outer] == [0, 1, 2]
    assert [s.done for s in inner] == [1]
    assert inner[0] == progress.Step("mesh pass", 1, 5, "1214 intervals, 242 iterations")


def test_a_solve_shows_its_passes_and_an_eta_on_a_terminal(terminal: None, capsys) -> None:
    with feedback.working("solving the NLP over flat (IPOPT)"):
        time.sleep(0.15)
        progress.report("mesh pass", 1, 5, "1214 intervals, 242 iterations")
        progress.report("mesh pass", 2, 5, "4244 intervals, 96 iterations")
    err = _ANSI.sub("", capsys.readouterr().err)
    assert "solving the NLP over flat (IPOPT)" in err
    assert "mesh pass 1/5: 1214 intervals, 242 iterations" in err
    assert "mesh pass 2/5: 4244 intervals, 96 iterations" in err
    assert "ETA" in err


def test_quiet_draws_nothing_even_on_a_terminal(terminal: None, capsys) -> None:
    feedback.set_quiet(True)
    with feedback.working("solving"):
        progress.report("mesh pass", 1, 5, "1214 intervals")
    runs = [NamedRun(n, n.upper(), lambda done, n=n: n) for n in "ab"]
    with compare_cmd.run_progress(runs) as done:
        for r in runs:
            done(r)
    feedback.notice("compiling")
    assert capsys.readouterr().err == ""


def test_the_bars_have_an_eta(capsys) -> None:
    runs = [NamedRun(n, n.upper(), lambda done, n=n: n) for n in "abc"]
    with compare_cmd.run_progress(runs) as done:
        for r in runs:
            done(r)
    err = capsys.readouterr().err
    assert "3/3" in err and "ETA" in err


def test_optimize_quiet_prints_nothing_on_stderr_on_a_terminal(terminal: None, tmp_path: Path,
                                                                capsys) -> None:
    route = tmp_path / "flat.csv"
    route.write_text(FLAT)
    args = ["optimize", str(route), "--dx", "100"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    out_loud, err_loud = capsys.readouterr()
    assert "solving the NLP over flat" in _ANSI.sub("", err_loud)  # the spinner drew
    assert main([*args, "--out", str(tmp_path / "b"), "--quiet"]) == 0
    out_quiet, err_quiet = capsys.readouterr()
    assert err_quiet == ""
    assert "travel time" in out_quiet  # the results are still printed
    assert len(out_quiet.splitlines()) == len(out_loud.splitlines())


def test_dp_quiet_prints_no_bar(tmp_path: Path, capsys) -> None:
    route = tmp_path / "flat.csv"
    route.write_text(FLAT)
    args = ["dp", str(route), "--dx", "250", "--dsoc", "0.05"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    assert "backward pass" in capsys.readouterr().err  # the final state of the bars, logged
    assert main([*args, "--out", str(tmp_path / "b"), "-q"]) == 0
    assert capsys.readouterr().err == ""
