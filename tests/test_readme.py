"""The README's examples run as written (on the first 5 km of the bundled climb, to stay fast)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)


def test_quick_start_is_two_commands_install_and_test() -> None:
    quick = _blocks("bash")[0].strip().splitlines()
    assert len(quick) == 2
    assert "pip install" in quick[0] and "ebike-ocp optimize" in quick[0]
    assert "pytest" in quick[1]


def test_python_api_example_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                 short_climb_csv: Path) -> None:
    (tmp_path / "my_bike.toml").write_text(_blocks("toml")[0], encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    # the example as written, on a 5 km climb instead of the century (its plan.csv is the same
    # kind of file; the century's optimize is CI's first command)
    code = _blocks("python")[0].replace('"mt-tam-century"', repr(str(short_climb_csv)))
    assert code != _blocks("python")[0]
    namespace: dict[str, object] = {}
    exec(compile(code, "README.md", "exec"), namespace)
    from ebike_ocp.plan.plan import Plan

    plan = namespace["plan"]
    assert isinstance(plan, Plan)  # the README's plan is a Plan (and so typed from here)
    assert plan.summary["status"] == "locally_optimal"
    assert plan.summary["final_soc"] >= 0.2 - 1e-6


def test_layout_section_is_the_tree() -> None:
    """README's layout section is what scripts/readme_layout.py generates from src/ebike_ocp
    (run it with --write after adding or renaming a package)."""
    import importlib.util

    script = README.parent / "scripts" / "readme_layout.py"
    spec = importlib.util.spec_from_file_location("readme_layout", script)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    text = README.read_text(encoding="utf-8")
    assert module.readme_with_layout(text) == text
