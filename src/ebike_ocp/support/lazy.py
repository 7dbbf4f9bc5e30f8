"""Package attributes imported on first use (PEP 562), so that importing a light submodule
(``ebike_ocp.ocp.budget``, ``ebike_ocp.dp.settings``) does not import the package's solvers.

A package lists ``name -> module`` and gets the ``__getattr__`` and ``__dir__`` to install;
``from ebike_ocp.ocp import solve_route`` then imports ``ebike_ocp.ocp.solve`` at that moment,
as the eager import did before. The package keeps its imports under ``TYPE_CHECKING`` for the
type checker and import-linter (whose graph so stays the same).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from typing import Any


def lazy_exports(package: str, exports: dict[str, str]) -> tuple[Callable[[str], Any],
                                                                 Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` of ``package``, whose name ``n`` lives in ``exports[n]``."""

    def getattr_(name: str) -> Any:
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        setattr(sys.modules[package], name, value)  # the next look-up is a plain attribute
        return value

    def dir_() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(exports))

    return getattr_, dir_


def exports_of(modules: dict[str, list[str]]) -> dict[str, str]:
    """``{module: [names]}`` turned into ``{name: module}``."""
    return {name: module for module, names in modules.items() for name in names}
