"""Tiny routes and spec files for the sweep tests (coarse meshes: each case solves in ~0.1 s)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest


def write_hill(path: Path, length_m: float = 2000.0, climb: float = 0.03) -> Path:
    """A rolling climb: ``length_m`` long, ``climb`` mean grade, a 20 m wave on top."""
    rows = ["distance_m,elevation_m"]
    n = int(length_m // 50)
    for i in range(n + 1):
        d = i * length_m / n
        rows.append(f"{d:.1f},{20.0 * math.sin(d / 300.0) + climb * d:.3f}")
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return path


@pytest.fixture
def routes_dir(tmp_path: Path) -> Path:
    d = tmp_path / "routes"
    d.mkdir()
    write_hill(d / "hill.csv")
    write_hill(d / "steep.csv", length_m=1500.0, climb=0.06)
    return d


def _write_spec(folder: Path, body: str, name: str = "spec.toml") -> Path:
    path = folder / name
    path.write_text(body, encoding="utf-8")
    return path


@pytest.fixture
def write_spec():
    """write_spec(folder, body, name="spec.toml") -> the spec file's path."""
    return _write_spec


@pytest.fixture
def nlp_grid_spec() -> str:
    """Two tiny routes x 2 batteries x 3 motor powers, NLP only: 12 cases. On the uniform
    mesh (``refine_rounds = 0``): what these tests check is the sweep's bookkeeping, not the
    plans' refinement (tests/ocp), and refining made each case 0.8 s instead of about 0.3 s."""
    return NLP_GRID_SPEC


NLP_GRID_SPEC = """
name = "tiny"
[routes]
folders = ["routes"]
[grid]
battery.capacity_ah = [0.3, 1.0]
motor.p_motoring_max_w = [250.0, 400.0, 600.0]
[methods.nlp]
dx_m = 100.0
refine_rounds = 0
[run]
time_limit_s = 60
"""


@pytest.fixture(autouse=True)
def fresh_worker_caches(monkeypatch):
    """Each test starts with empty per-process caches (serial sweeps run in this process)."""
    from ebike_ocp.studies.sweep import worker

    monkeypatch.setattr(worker, "_STATE", worker._WorkerState())
