"""The study layer: reports render the study results and load no solver, simulator or
controller; the closed-loop study is where a plant and a controller meet (checked in a fresh
interpreter, so that nothing imported by another test hides an import)."""

from __future__ import annotations

import subprocess
import sys

LOADED_METHODS = (
    "import sys;"
    "bad = [m for m in sys.modules if m.split('.')[:2] in (['ebike_ocp', 'ocp'],"
    " ['ebike_ocp', 'dp'], ['ebike_ocp', 'sim'], ['ebike_ocp', 'mpc'], ['ebike_ocp', 'cli'])"
    " or m in ('casadi', 'ebike_ocp.studies.closed_loop', 'ebike_ocp.studies.validation')];"
)


def _run(imports: str) -> subprocess.CompletedProcess[str]:
    code = f"import {imports};" + LOADED_METHODS + "print(bad); sys.exit(1 if bad else 0)"
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)


def test_reports_and_result_types_load_no_method() -> None:
    done = _run("ebike_ocp.report, ebike_ocp.report.mpc, ebike_ocp.plan.results")
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_check_can_fail() -> None:
    """The same check flags the closed-loop study, which does load the MPC and the NLP."""
    done = _run("ebike_ocp.studies.closed_loop")
    assert done.returncode == 1
    assert "ebike_ocp.mpc" in done.stdout and "casadi" in done.stdout
