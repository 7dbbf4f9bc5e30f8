"""The on-disk store of finished cases: one JSON file per content key, written atomically.

A row is stored the moment its case finishes (by the process that drives the sweep, so the
workers need no access to the output folder), and a sweep reads the store before it submits
anything: re-running a finished sweep reads every row and solves nothing; an interrupted one
resumes with the cases it lacks.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ebike_ocp.io.atomic import write_json_atomic


class ResultStore:
    """Finished rows under ``folder/<key>.json``."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)

    def path(self, key: str) -> Path:
        return self.folder / f"{key}.json"

    def has(self, key: str) -> bool:
        return self.path(key).is_file()

    def get(self, key: str) -> dict[str, Any] | None:
        """The stored row, or None if absent or unreadable (a damaged file is re-run)."""
        try:
            row = json.loads(self.path(key).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        return row if isinstance(row, dict) and row.get("key") == key else None

    def put(self, row: dict[str, Any]) -> None:
        write_json_atomic(self.path(row["key"]), row)  # non-finite numbers as null

    def keys(self) -> set[str]:
        return {p.stem for p in self.folder.glob("*.json")} if self.folder.is_dir() else set()
