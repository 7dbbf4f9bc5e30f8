"""plan.png drawn in a process of its own (ebike_ocp.report.figure_process): the same figure
as drawn in-process, the command's own process free of matplotlib, and every failure of that
process answered by drawing the figure in-process."""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ebike_ocp.report import figure_process
from ebike_ocp.report.figure_process import ENV_SWITCH, PLAN_DPI, FigureProcess
from ebike_ocp.report.plan_files import write_plan_outputs
from ebike_ocp.sim import simulate_strategy


@pytest.fixture(scope="module")
def plan(short_climb, paper_params):
    return simulate_strategy(short_climb, paper_params, "conservative").plan


@pytest.fixture
def switched_on(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(ENV_SWITCH, "on")


def _png_in_process(plan) -> bytes:
    from ebike_ocp.report.figures import plot_plan, plt

    fig = plot_plan(plan)
    buf = io.BytesIO()
    fig.savefig(buf, dpi=PLAN_DPI, format="png")
    plt.close(fig)
    return buf.getvalue()


def test_the_process_draws_the_figure_drawn_in_process(plan, switched_on) -> None:
    fp = FigureProcess.start()
    assert fp is not None
    assert fp.draw(plan)
    png = fp.png()
    assert png is not None and png.startswith(b"\x89PNG")
    assert png == _png_in_process(plan)  # byte for byte: the same figure either way


def test_switched_off_there_is_no_process(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(ENV_SWITCH, "off")
    assert FigureProcess.start() is None


def test_a_busy_machine_gets_no_process(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(ENV_SWITCH, raising=False)
    monkeypatch.setattr(os, "getloadavg", lambda: (64.0, 64.0, 64.0))
    assert not figure_process._spare_core()
    assert FigureProcess.start() is None
    monkeypatch.setattr(os, "getloadavg", lambda: (0.0, 0.0, 0.0))
    assert figure_process._spare_core() is (len(os.sched_getaffinity(0)) >= 2)


def test_a_dead_process_is_answered_by_drawing_in_process(plan, switched_on, tmp_path: Path
                                                          ) -> None:
    fp = FigureProcess.start()
    assert fp is not None
    fp._proc.kill()
    fp._proc.wait()
    paths = write_plan_outputs(plan, tmp_path, figures=fp)
    assert paths["figure"].read_bytes() == _png_in_process(plan)


def test_a_process_that_answers_with_an_error_is_answered_too(plan, switched_on, tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch
                                                              ) -> None:
    # the process cannot import the figure's module: it answers ("error", ...)
    bad = tmp_path / "bad"
    (bad / "matplotlib").mkdir(parents=True)
    (bad / "matplotlib" / "__init__.py").write_text("raise ImportError('no matplotlib here')\n")
    monkeypatch.setattr(sys, "path", [str(bad), *sys.path])
    fp = FigureProcess.start()
    assert fp is not None
    assert fp.draw(plan)
    assert fp.png() is None
    monkeypatch.setattr(sys, "path", sys.path[1:])
    out = tmp_path / "out"
    fp = FigureProcess.start()
    fp._proc.kill()  # (and once more through the writer: a figure in the folder regardless)
    paths = write_plan_outputs(plan, out, figures=fp)
    assert paths["figure"].read_bytes()[:4] == b"\x89PNG"


def test_a_process_never_handed_a_plan_ends_with_its_owner(switched_on) -> None:
    fp = FigureProcess.start()
    assert fp is not None
    proc = fp._proc
    del fp  # the command ended before its plan (an error, Ctrl-C): it ends at once
    assert proc.poll() is not None  # at end of input once warmed up, else killed


def test_optimize_draws_in_the_process_and_imports_no_matplotlib(short_climb_csv: Path,
                                                                 tmp_path: Path) -> None:
    env = {**os.environ, ENV_SWITCH: "on"}
    out = tmp_path / "plan"
    run = subprocess.run([sys.executable, "-X", "importtime", "-m", "ebike_ocp", "optimize",
                          str(short_climb_csv), "--dx", "500", "--out", str(out)],
                         capture_output=True, text=True, env=env, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    imported = [line.rsplit("|", 1)[-1].strip() for line in run.stderr.splitlines()
                if line.startswith("import time:")]
    assert "ebike_ocp.report.figure_process" in imported
    assert not [m for m in imported if m.split(".")[0] == "matplotlib"]
    assert (out / "plan.png").read_bytes()[:4] == b"\x89PNG"
