"""Argument helpers shared by the commands."""

from __future__ import annotations

from pathlib import Path

from ebike_ocp.params import Params, load_params
from ebike_ocp.routes import DEFAULT_ROUTE, Route, load_route


def resolve_route(route: str | None) -> Route:
    """The route named on the command line (a file or a bundled name); default the century."""
    return load_route(route or DEFAULT_ROUTE)


def resolve_params(params_file: Path | None, base: str = "paper") -> Params:
    return load_params(params_file, base=base)
