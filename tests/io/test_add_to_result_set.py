"""Files added to a committed result set (``export PLAN_DIR``) arrive together or not at all,
with the manifest last, and the manifest records what they were made with."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from ebike_ocp.errors import InputError
from ebike_ocp.io import atomic
from ebike_ocp.io.atomic import MANIFEST_NAME, TEMP_PREFIX, add_to_result_set, read_manifest


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    """A committed set of a.txt and b.txt."""
    with atomic.result_set(tmp_path / "set", command="optimize") as rs:
        (rs.dir / "a.txt").write_text("a0")
        (rs.dir / "b.txt").write_text("b0")
        rs.record["export"] = {"start": None}
    return tmp_path / "set"


def state(folder: Path) -> dict[str, str]:
    return {p.name: p.read_text() for p in folder.iterdir()}


def test_the_files_join_the_set_with_the_record(folder: Path) -> None:
    assert read_manifest(folder) == {"command": "optimize", "files": ["a.txt", "b.txt"],
                                     "export": {"start": None}}
    add_to_result_set(folder, {"a.txt": b"a1", "c.txt": b"c1"},
                      {"export": {"start": "x"}, "command": "no", "files": []})
    assert read_manifest(folder) == {"command": "optimize", "files": ["a.txt", "b.txt", "c.txt"],
                                     "export": {"start": "x"}}
    assert state(folder)["a.txt"] == "a1" and state(folder)["c.txt"] == "c1"
    assert not [p for p in folder.iterdir() if p.name.startswith(TEMP_PREFIX)]


def test_a_failure_midway_leaves_the_old_files(folder: Path,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    before = state(folder)
    real = os.rename
    calls = []

    def failing(src, dst):
        calls.append(dst)
        if len(calls) == 4:  # a.txt aside, a.txt in, c.txt in: the manifest fails
            raise OSError(28, "No space left on device")
        return real(src, dst)

    monkeypatch.setattr(atomic.os, "rename", failing)
    with pytest.raises(InputError, match="No space left on device; nothing changed"):
        add_to_result_set(folder, {"a.txt": b"a1", "c.txt": b"c1"}, {"export": {}})
    monkeypatch.undo()
    assert state(folder) == before


def test_another_result_committed_meanwhile_is_not_joined(folder: Path) -> None:
    seen = read_manifest(folder)
    with atomic.result_set(folder, command="optimize") as rs:
        (rs.dir / "a.txt").write_text("new plan")
    before = state(folder)
    with pytest.raises(InputError, match="another result was written"):
        add_to_result_set(folder, {"c.txt": b"c1"}, since=seen)
    assert state(folder) == before


def test_a_folder_without_a_manifest_just_receives_the_files(tmp_path: Path) -> None:
    add_to_result_set(tmp_path, {"c.txt": b"c1"}, {"export": {}})
    assert state(tmp_path) == {"c.txt": "c1"} and read_manifest(tmp_path) is None
    (tmp_path / MANIFEST_NAME).write_text(json.dumps(["not", "a", "manifest"]))
    assert read_manifest(tmp_path) is None
