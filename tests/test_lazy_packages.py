"""A lazy package (``support.lazy``) names each export twice: the imports under
``TYPE_CHECKING`` (for the type checker and import-linter, each ``import name as name``, the
explicit re-export a strict type checker asks for) and the module map ``_EXPORTS`` (for the run
time), from which ``__all__`` is derived. They must agree: the same names, each from the same
module, the map's modules in the order of the imports (so that the two read side by side), and
each name resolves to the object its module holds."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "ebike_ocp"
LAZY = sorted(p for p in PACKAGE.rglob("__init__.py")
              if "lazy_exports(__name__" in p.read_text(encoding="utf-8"))


def _type_checking_imports(path: Path) -> dict[str, str]:
    """``{name: module}`` of the ``from module import name`` under ``if TYPE_CHECKING:``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    block = next(n for n in tree.body if isinstance(n, ast.If)
                 and isinstance(n.test, ast.Name) and n.test.id == "TYPE_CHECKING")
    imports = [(alias, node.module) for node in block.body if isinstance(node, ast.ImportFrom)
               for alias in node.names if node.module]
    assert all(alias.asname == alias.name for alias, _ in imports), "import name as name"
    return {alias.name: module for alias, module in imports}


def _package(path: Path) -> str:
    return ".".join(("ebike_ocp", *path.parent.relative_to(PACKAGE).parts))


def test_the_lazy_packages_are_found() -> None:
    assert {"ebike_ocp.ocp", "ebike_ocp.dp", "ebike_ocp.sim"} <= {_package(p) for p in LAZY}


@pytest.mark.parametrize("path", LAZY, ids=_package)
def test_imports_map_and_all_agree(path: Path) -> None:
    imported = _type_checking_imports(path)
    pkg = importlib.import_module(_package(path))
    exports: dict[str, str] = pkg._EXPORTS
    assert exports == imported  # the same names, each from the same module
    assert list(dict.fromkeys(exports.values())) == list(dict.fromkeys(imported.values()))
    assert sorted(pkg.__all__) == sorted(exports)
    for name in pkg.__all__:
        assert getattr(pkg, name) is getattr(importlib.import_module(exports[name]), name)
