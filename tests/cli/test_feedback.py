"""Feedback a person expects: a bar per compared strategy, the DP kernel compilation notice."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest

from ebike_ocp.cli import compare_cmd, dp_cmd
from ebike_ocp.studies.comparison import NamedRun


def test_compare_progress_counts_every_run_as_it_arrives(capsys) -> None:
    from ebike_ocp.cli.feedback import set_quiet

    set_quiet(False)  # as main() does before a command (a test before may have run --quiet)
    runs = [NamedRun(n, n.upper(), lambda done, n=n: n) for n in "abc"]
    with compare_cmd.run_progress(runs) as done:
        for r in runs:
            done(r)
    err = capsys.readouterr().err
    assert "3/3" in err and "comparison" in err


def test_kernel_notice_only_without_a_cache(monkeypatch: pytest.MonkeyPatch,
                                            tmp_path: Path) -> None:
    import numba

    from ebike_ocp.dp import kernel

    fake = SimpleNamespace(signatures=[])
    monkeypatch.setattr(kernel, "backward_stage", fake)
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    assert "compiling the DP kernels" in dp_cmd.kernel_compile_notice()
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "kernel.backward_stage-65.py311.nbi").write_bytes(b"")
    assert dp_cmd.kernel_compile_notice() is None  # cached: nothing to say
    fake.signatures = ["compiled"]
    (tmp_path / "x" / "kernel.backward_stage-65.py311.nbi").unlink()
    assert dp_cmd.kernel_compile_notice() is None  # compiled in this process
