"""Shared fixtures of the route tests: the shared real route files, loaded once."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from ebike_ocp.routes import Route, load_route

#: The read-only folder of real route files next to the repository.
SHARED_ROUTES = Path(__file__).resolve().parents[2].parent / "shared" / "routes"


@pytest.fixture(scope="session")
def shared_routes() -> Path:
    """Folder of the shared route files; skips the test when it is absent."""
    if not SHARED_ROUTES.is_dir():
        pytest.skip(f"shared route files not found at {SHARED_ROUTES}")
    return SHARED_ROUTES


_CACHE: dict[str, Route] = {}


@pytest.fixture(scope="session")
def load_shared(shared_routes: Path) -> Callable[[str], Route]:
    """Load a shared route file by name with the default settings, once per session."""

    def _load(name: str) -> Route:
        if name not in _CACHE:
            path = shared_routes / name
            if not path.is_file():
                pytest.skip(f"{path} not found")
            _CACHE[name] = load_route(path)
        return _CACHE[name]

    return _load
