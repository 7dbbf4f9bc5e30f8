"""Every name that the benchmarks and scripts import from the package exists: they are not
run by the suite (they take minutes), so a moved function would break them unseen (12-24:
two benchmarks imported ``format_duration`` from a package that no longer exported it)."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted([*ROOT.glob("benchmarks/*.py"), *ROOT.glob("scripts/*.py")])


def _package_imports(path: Path) -> list[tuple[str, str | None]]:
    """(module, name) of each ``from ebike_ocp... import name`` and ``import ebike_ocp...``
    (name None) in ``path``, at any depth of the file."""
    found: list[tuple[str, str | None]] = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("ebike_ocp"):
            found += [(str(node.module), a.name) for a in node.names]
        elif isinstance(node, ast.Import):
            found += [(a.name, None) for a in node.names if a.name.startswith("ebike_ocp")]
    return found


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_what_a_script_imports_from_the_package_exists(path: Path) -> None:
    missing = []
    for module_name, name in _package_imports(path):
        module = importlib.import_module(module_name)
        if name is not None and not hasattr(module, name):
            try:  # a submodule imported by name
                importlib.import_module(f"{module_name}.{name}")
            except ModuleNotFoundError:
                missing.append(f"{module_name}.{name}")
    assert not missing, f"{path.name} imports what does not exist: {missing}"


def test_the_check_sees_a_missing_name(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("from ebike_ocp.plan import no_such_function\n")
    assert _package_imports(bad) == [("ebike_ocp.plan", "no_such_function")]
    with pytest.raises(AssertionError, match="no_such_function"):
        test_what_a_script_imports_from_the_package_exists(bad)
