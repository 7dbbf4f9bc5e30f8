"""Result sets, checks before the work, and quiet runs (issue 11)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ebike_ocp.cli import main
from ebike_ocp.errors import InputError
from ebike_ocp.io.atomic import (
    MANIFEST_NAME,
    TEMP_PREFIX,
    check_output_dir,
    check_output_file,
    manifest_name,
    result_set,
    write_text_atomic,
)
from ebike_ocp.params.toml_file import read_toml

FLAT = "distance_m,elevation_m\n0,0\n500,2\n1000,0\n"


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _temp_entries(folder: Path) -> list[Path]:
    return [p for p in folder.rglob("*") if TEMP_PREFIX in p.name]


# ---------------------------------------------------------------------------- result sets
def test_a_new_folder_appears_whole_with_the_umask(tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        with result_set(tmp_path / "a" / "out") as rs:
            write_text_atomic(rs.dir / "x.txt", "x")
            write_text_atomic(rs.dir / "figs" / "y.txt", "y")
            assert not (tmp_path / "a" / "out").exists()  # nothing before the commit
    finally:
        os.umask(old)
    out = tmp_path / "a" / "out"
    assert (out / "x.txt").read_text() == "x" and (out / "figs" / "y.txt").read_text() == "y"
    assert (out / "x.txt").stat().st_mode & 0o777 == 0o640
    assert out.stat().st_mode & 0o777 == 0o750
    assert json.loads((out / MANIFEST_NAME).read_text())["files"] == ["figs/y.txt", "x.txt"]
    assert not _temp_entries(tmp_path)


def test_a_new_set_replaces_the_old_one_and_keeps_other_files(tmp_path: Path) -> None:
    out = tmp_path / "out"
    with result_set(out) as rs:
        write_text_atomic(rs.dir / "plan.csv", "1")
        write_text_atomic(rs.dir / "replans.csv", "1")
    (out / "mine.txt").write_text("user")
    (out / "validation").mkdir()
    (out / "validation" / "report.md").write_text("other set")
    with result_set(out) as rs:
        write_text_atomic(rs.dir / "plan.csv", "2")
    assert (out / "plan.csv").read_text() == "2"
    assert not (out / "replans.csv").exists()  # of the previous set, not of this one
    assert (out / "mine.txt").read_text() == "user"
    assert (out / "validation" / "report.md").read_text() == "other set"
    assert not _temp_entries(tmp_path)


def test_named_sets_side_by_side_each_replace_only_their_own_files(tmp_path: Path) -> None:
    # validate --name: reports in one folder (docs/validation*.md), each its own result set
    docs = tmp_path / "docs"
    for name in ("validation-climb", "validation-century"):
        with result_set(docs, manifest=manifest_name(name)) as rs:
            write_text_atomic(rs.dir / f"{name}.md", "1")
            write_text_atomic(rs.dir / name / "convergence.png", "1")
    with result_set(docs, manifest=manifest_name("validation-climb")) as rs:
        write_text_atomic(rs.dir / "validation-climb.md", "2")  # its figure not written again
    assert (docs / "validation-climb.md").read_text() == "2"
    assert not (docs / "validation-climb" / "convergence.png").exists()  # its own old file
    assert (docs / "validation-century.md").read_text() == "1"  # the other set is left alone
    assert (docs / "validation-century" / "convergence.png").read_text() == "1"
    assert manifest_name() == MANIFEST_NAME
    assert sorted(p.name for p in docs.glob(".ebike-ocp-set*")) == [
        ".ebike-ocp-set-validation-century.json", ".ebike-ocp-set-validation-climb.json"]
    assert not _temp_entries(tmp_path)


def test_an_error_in_the_block_writes_nothing(tmp_path: Path) -> None:
    out = tmp_path / "deep" / "out"
    with pytest.raises(RuntimeError), result_set(out) as rs:
        write_text_atomic(rs.dir / "plan.csv", "new")
        raise RuntimeError("the work failed")
    assert not (tmp_path / "deep").exists()  # not even the parent folders
    assert not _temp_entries(tmp_path)


def test_a_failure_during_the_commit_puts_everything_back(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    with result_set(out) as rs:
        for name in ("a.csv", "b.csv", "c.csv"):
            write_text_atomic(rs.dir / name, "old")
    before = {p.name: p.read_text() for p in out.iterdir()}
    real_rename = os.rename
    calls = {"n": 0}

    def failing_rename(src, dst):
        calls["n"] += 1
        if calls["n"] == 6:  # half-way through moving the new files in
            raise OSError(28, "No space left on device")
        return real_rename(src, dst)

    monkeypatch.setattr(os, "rename", failing_rename)
    with pytest.raises(InputError, match="No space left on device; nothing changed"), \
            result_set(out) as rs:
        for name in ("a.csv", "b.csv", "c.csv"):
            write_text_atomic(rs.dir / name, "new")
    monkeypatch.setattr(os, "rename", real_rename)
    assert {p.name: p.read_text() for p in out.iterdir()} == before
    assert not _temp_entries(tmp_path)


def test_extra_files_are_committed_with_the_set(tmp_path: Path) -> None:
    table = tmp_path / "tables" / "v.npz"
    with result_set(tmp_path / "out", extras={"table": table}) as rs:
        rs.extra("table").write_bytes(b"npz")
        write_text_atomic(rs.dir / "plan.csv", "p")
        assert not table.exists()
    assert table.read_bytes() == b"npz" and (tmp_path / "out" / "plan.csv").is_file()
    assert not _temp_entries(tmp_path)


def test_output_checks_name_the_problem(tmp_path: Path) -> None:
    a_file = tmp_path / "f"
    a_file.write_text("x")
    with pytest.raises(InputError, match="exists and is not a folder"):
        check_output_dir(a_file)
    with pytest.raises(InputError, match="is not a folder"):
        check_output_dir(a_file / "sub" / "out")
    with pytest.raises(InputError, match="cannot be created in /proc"):
        check_output_dir("/proc/ebike-ocp-out")
    with pytest.raises(InputError, match="is a folder, not a file"):
        check_output_file(tmp_path, "--save-table")
    assert check_output_dir(tmp_path / "new" / "out") == tmp_path / "new" / "out"
    assert not (tmp_path / "new").exists()  # a check creates nothing
    assert not _temp_entries(tmp_path)


def test_toml_reader_accepts_a_bom_and_names_bad_files(tmp_path: Path) -> None:
    f = tmp_path / "s.toml"
    f.write_bytes(b"\xef\xbb\xbf[rider]\nmvc_factor = 0.9\n")
    assert read_toml(f, "scenario file") == {"rider": {"mvc_factor": 0.9}}
    f.write_bytes(b"\xff\xfe[rider]")
    with pytest.raises(InputError, match=r"scenario file .* is not UTF-8"):
        read_toml(f, "scenario file")
    with pytest.raises(InputError, match="is a folder"):
        read_toml(tmp_path, "parameter file")


def test_scenario_file_with_a_bom_is_read_like_a_parameter_file(tmp_path: Path) -> None:
    from ebike_ocp.mpc import load_scenario

    f = tmp_path / "weak.toml"
    f.write_bytes(b"\xef\xbb\xbfname = \"weak\"\n[rider]\nmvc_factor = 0.9\n")
    assert load_scenario(f).name == "weak"


# ---------------------------------------------------------------------------- before the work
@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["optimize", "", "--out", "{tmp}/o"], "route argument is empty"),
        (["optimize", "{route}", "--out", "{tmp}/afile"], "exists and is not a folder"),
        (["optimize", "{route}", "--out", "{tmp}/afile/sub"], "is not a folder"),
        (["optimize", "{route}", "--out", "/proc/ebike-ocp"], "cannot be created in /proc"),
        (["dp", "{route}", "--save-table", "/proc/t.npz", "--out", "{tmp}/o"],
         "--save-table /proc/t.npz"),
        (["dp", "{route}", "--save-table", "{tmp}", "--out", "{tmp}/o"], "is a folder"),
        (["mpc", "{route}", "--replan-every", "5000", "--out", "{tmp}/o"],
         "--replan-every 5000 m is not shorter than the route"),
        (["optimize", "{route}", "--dx", "1", "--max-memory-mb", "100", "--out", "{tmp}/o"],
         "NLP too large: 1,000 intervals"),
        (["validate", "{route}", "--fig-dir", "../up", "--out", "{tmp}/o"], "--fig-dir"),
        (["simulate", "{route}", "--strategy", "plan", "--plan", "{tmp}/afile",
          "--out", "{tmp}/o"], "plan"),
    ],
)
def test_bad_options_are_refused_before_any_solve(
    argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import ebike_ocp.ocp.solve as ocp_solve

    def no_solve(*args, **kwargs):
        raise AssertionError("a solve started")

    monkeypatch.setattr(ocp_solve, "solve_mesh", no_solve)
    route = tmp_path / "flat.csv"
    route.write_text(FLAT)
    (tmp_path / "afile").write_text("not a folder")
    argv = [a.format(tmp=tmp_path, route=route) for a in argv]
    code, _, err = run(argv, capsys)
    assert code == 2, err
    assert message in err and err.count("\n") == 1, err
    assert not (tmp_path / "o").exists()


def test_the_nlp_estimate_names_the_option_to_raise(tmp_path: Path, capsys) -> None:
    code, _, err = run(["optimize", "mt-tam-century", "--dx", "1", "--out", str(tmp_path / "o")],
                       capsys)
    assert code == 2
    assert "151,7" in err and "MB" in err and "--max-memory-mb" in err and "--dx" in err


def test_plan_reader_refuses_text_cells_and_a_list_summary(tmp_path: Path, capsys) -> None:
    route = tmp_path / "flat.csv"
    route.write_text(FLAT)
    code, _, err = run(["optimize", str(route), "--dx", "100", "--out", str(tmp_path / "p")],
                       capsys)
    assert code == 0, err
    plan = tmp_path / "p" / "plan.csv"
    lines = plan.read_text().splitlines()
    original = lines[3]
    lines[3] = "abc" + lines[3][lines[3].index(","):]
    plan.write_text("\n".join(lines) + "\n")
    args = ["simulate", str(route), "--strategy", "plan", "--plan", str(tmp_path / "p"),
            "--out", str(tmp_path / "s")]
    code, _, err = run(args, capsys)
    assert code == 2 and "line 4: distance_m is not a finite number: 'abc'" in err, err
    lines[3] = original
    plan.write_text("\n".join(lines) + "\n")
    (tmp_path / "p" / "summary.json").write_text("[1, 2]")
    code, _, err = run(args, capsys)
    assert code == 2 and "must hold a JSON object" in err, err
    assert not (tmp_path / "s").exists()


# ---------------------------------------------------------------------------- quiet success
def test_a_successful_run_prints_nothing_on_stderr(tmp_path: Path) -> None:
    route = tmp_path / "flat.csv"
    route.write_text(FLAT)
    proc = subprocess.run(
        [sys.executable, "-m", "ebike_ocp.cli", "optimize", str(route), "--dx", "100",
         "--out", str(tmp_path / "o")],
        capture_output=True, text=True, check=False,
        env={**os.environ, "PYTHONWARNINGS": "default"},
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""


def test_fit_decoder_warnings_become_route_notes(tmp_path: Path) -> None:
    from ebike_ocp.routes import load_route

    src = Path(__file__).resolve().parents[2].parent / "shared" / "routes" / \
        "p_edge810_vector_power_78min.fit"
    if not src.is_file():
        pytest.skip("shared FIT file not found")
    data = bytearray(src.read_bytes())
    data[-1] ^= 0xFF  # a wrong file CRC: fitdecode warns
    bad = tmp_path / "crc.fit"
    bad.write_bytes(bytes(data))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a warning escaping the reader fails the test
        route = load_route(bad)
    assert any(n.startswith("FIT decoder:") and "CRC" in n for n in route.notes)


def test_a_symlinked_output_folder_receives_the_set(tmp_path: Path) -> None:
    real = tmp_path / "elsewhere" / "results"
    real.mkdir(parents=True)
    link = tmp_path / "out"
    link.symlink_to(real, target_is_directory=True)
    with result_set(link) as rs:
        write_text_atomic(rs.dir / "plan.csv", "p")
    assert link.is_symlink() and (real / "plan.csv").read_text() == "p"
    assert not _temp_entries(tmp_path)
