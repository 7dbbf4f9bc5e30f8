"""A few fuzz cases through the real command line (subprocesses with a time and memory cap):
exit 0 or 2, never a traceback, one line on stderr for a refusal, nothing written."""

from __future__ import annotations

import resource
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

from ebike_ocp.io.atomic import TEMP_PREFIX

MEMORY_CAP_BYTES = 3 * 2**30  # address space: the interpreter, NumPy and CasADi map ~1.5 GB


def _capped() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP_BYTES, MEMORY_CAP_BYTES))


def _cli(args: list[str]) -> subprocess.CompletedProcess:
    try:
        return subprocess.run([sys.executable, "-m", "ebike_ocp.cli", *args],
                              capture_output=True, text=True, timeout=180, check=False,
                              preexec_fn=_capped)
    except subprocess.TimeoutExpired:
        pytest.fail(f"hang: ebike-ocp {' '.join(args)}")


def _picked(corpus: ModuleType, suffix: str, category: str, k: int) -> bytes:
    cases = [c for c in corpus.cases(4, seed=29) if c.suffix == suffix and c.category == category]
    if not cases:  # the FIT seeds are cut from ../shared/routes
        pytest.skip(f"no {suffix} seed: shared route files not found at {corpus.SHARED}")
    return cases[k % len(cases)].data


@pytest.mark.parametrize(("suffix", "category"), [(".fit", "byte flip"),
                                                  (".tcx", "extreme numbers")])
def test_route_info_on_a_mutant(corpus: ModuleType, tmp_path: Path, suffix: str,
                                category: str) -> None:
    path = tmp_path / f"mutant{suffix}"
    path.write_bytes(_picked(corpus, suffix, category, 1))
    res = _cli(["route", "info", str(path)])
    assert res.returncode in (0, 2), res.stderr
    assert "Traceback" not in res.stderr
    if res.returncode == 2:
        assert res.stderr.count("\n") == 1 and res.stderr.startswith("error: ")


def test_optimize_refuses_an_elevation_beyond_the_earths(corpus: ModuleType,
                                                        tmp_path: Path) -> None:
    data, _ = corpus.seeds()["climb-head.csv"]
    lines = data.decode().splitlines()
    cells = lines[40].split(",")
    lines[40] = ",".join([*cells[:3], "2.5e34"])  # one flipped byte in a float
    path = tmp_path / "m.csv"
    path.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    res = _cli(["optimize", str(path), "--out", str(out)])
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr and res.stderr.count("\n") == 1
    assert "outside the Earth's range" in res.stderr
    assert not out.exists()
    assert not [p for p in tmp_path.rglob("*") if TEMP_PREFIX in p.name]
