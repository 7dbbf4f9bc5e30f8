"""Issue 21's house rules, held by the suite: no function in src over 80 lines, and at most 20
``type: ignore`` comments in src and tests together (each with its reason beside or above)."""

from __future__ import annotations

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MAX_FUNCTION_LINES = 80
MAX_TYPE_IGNORES = 20


def test_no_function_in_src_is_over_80_lines() -> None:
    long = []
    for path in sorted((REPO / "src" / "ebike_ocp").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = node.end_lineno - node.lineno + 1 if node.end_lineno else 0
                if lines > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(REPO)}:{node.lineno} {node.name} ({lines})")
    assert not long, long


def test_at_most_20_type_ignores_each_with_a_reason() -> None:
    found = []
    for root in ("src", "tests"):
        for path in sorted((REPO / root).rglob("*.py")):
            lines = path.read_text(encoding="utf-8").splitlines()
            for i, line in enumerate(lines):
                if "# type: ignore" in line and "\"# type: ignore\"" not in line:
                    tail = line.split("# type: ignore", 1)[1]
                    above = [x.strip() for x in lines[max(i - 3, 0):i]]
                    reason = "#" in tail or any(x.startswith("#") for x in above)
                    found.append((f"{path.relative_to(REPO)}:{i + 1}", reason))
    assert len(found) <= MAX_TYPE_IGNORES, [f for f, _ in found]
    assert [f for f, ok in found if not ok] == [], "type: ignore without a reason"


def test_ipopt_is_built_run_and_read_only_in_the_solver_seam() -> None:
    """Issue 20's solver seam: ``casadi.nlpsol`` is called, and a solver's ``stats()`` read,
    in ``ocp/ipopt.py`` alone (its ``build`` and ``run``), so that every NLP gets the same
    option handling (an option IPOPT refuses is bad input), the same memory setting for
    MUMPS and one reading of IPOPT's answer."""
    seam = REPO / "src" / "ebike_ocp" / "ocp" / "ipopt.py"
    outside = []
    for path in sorted((REPO / "src" / "ebike_ocp").rglob("*.py")):
        if path == seam:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr in ("nlpsol", "stats")):
                outside.append(f"{path.relative_to(REPO)}:{node.lineno} .{node.func.attr}()")
    assert outside == [], outside
