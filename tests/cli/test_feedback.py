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


def _fake_kernel(name: str) -> SimpleNamespace:
    return SimpleNamespace(signatures=[], py_func=SimpleNamespace(__qualname__=name))


def test_kernel_notice_only_without_a_cache(monkeypatch: pytest.MonkeyPatch,
                                            tmp_path: Path) -> None:
    import numba

    from ebike_ocp.dp import backward_pass

    fake = _fake_kernel("backward_stage")
    monkeypatch.setattr(backward_pass, "kernels_for", lambda settings: (fake,))
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    assert "compiling the DP kernels" in dp_cmd.kernel_compile_notice()
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "kernel.backward_stage-65.py311.nbi").write_bytes(b"")
    assert dp_cmd.kernel_compile_notice() is None  # cached: nothing to say
    fake.signatures = ["compiled"]
    (tmp_path / "x" / "kernel.backward_stage-65.py311.nbi").unlink()
    assert dp_cmd.kernel_compile_notice() is None  # compiled in this process


def test_kernel_notice_asks_for_the_kernel_that_will_run(monkeypatch: pytest.MonkeyPatch,
                                                         tmp_path: Path) -> None:
    # on 2 cores the one-thread kernel runs: the parallel one's cache does not stand for it
    # (the notice was printed at every run of a 2-core machine that had never compiled the
    # parallel kernel)
    import numba

    from ebike_ocp.dp import backward_pass
    from ebike_ocp.dp.settings import DPSettings

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    (tmp_path / "kernel.backward_stage-151.py311.nbi").write_bytes(b"")
    serial, parallel = backward_pass.backward_stage_one_thread, backward_pass.backward_stage
    assert backward_pass.kernels_for(DPSettings(threads=1)) == (serial,)
    assert backward_pass.kernels_for(DPSettings(threads=2)) == (parallel,)
    monkeypatch.setattr(backward_pass, "usable_cores", lambda: 2)
    assert backward_pass.kernels_for(DPSettings()) == (serial,)
    monkeypatch.setattr(backward_pass, "usable_cores", lambda: 8)
    assert backward_pass.kernels_for(DPSettings()) == (serial, parallel)  # measured
    fakes = (_fake_kernel("backward_stage_one_thread"), _fake_kernel("backward_stage"))
    monkeypatch.setattr(backward_pass, "kernels_for",
                        lambda settings: fakes[:1] if settings.threads == 1 else fakes[1:])
    assert dp_cmd.kernel_compile_notice(DPSettings(threads=2)) is None
    assert "compiling" in dp_cmd.kernel_compile_notice(DPSettings(threads=1))
    (tmp_path / "kernel.backward_stage_one_thread-151.py311.nbi").write_bytes(b"")
    assert dp_cmd.kernel_compile_notice(DPSettings(threads=1)) is None
