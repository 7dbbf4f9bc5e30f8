"""The README's layout section, generated from the tree: each package of src/ebike_ocp with the
first sentence of its docstring, then the top-level modules.

Run ``python scripts/readme_layout.py`` to print it, ``--write`` to put it in README.md (between
the ``## Layout`` heading and the next one); tests/test_readme.py checks that README.md holds
what this prints.
"""

from __future__ import annotations

import ast
import re
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "ebike_ocp"
README = ROOT / "README.md"
WIDTH = 100
INDENT = 14  # where a package's description starts


def _plain(text: str) -> str:
    """A docstring's reStructuredText made plain: ``x`` -> x, :mod:`~a.b` -> b, :mod:`a` -> a."""
    text = re.sub(r":\w+:`~[\w.]*?\.(\w+)`", r"\1", text)
    text = re.sub(r":\w+:`([^`]+)`", r"\1", text)
    return text.replace("``", "")


def _first_sentence(docstring: str) -> str:
    """The docstring's first sentence (up to the first '. ' or ': ' that ends a clause, or its
    first paragraph), on one line."""
    para = " ".join(docstring.split("\n\n")[0].split())
    match = re.search(r"(?<=[a-z)])\.(\s|$)", para)
    return _plain(para[: match.start() + 1] if match else para)


def _docstring(path: Path) -> str:
    return ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""


def layout() -> str:
    """The layout block, in a fenced code block."""
    lines = ["src/ebike_ocp/"]
    for folder in sorted(p for p in PACKAGE.iterdir() if (p / "__init__.py").exists()):
        head = f"  {folder.name}/".ljust(INDENT)
        body = textwrap.wrap(_first_sentence(_docstring(folder / "__init__.py")),
                             WIDTH - INDENT)
        lines += [(head if i == 0 else " " * INDENT) + part for i, part in enumerate(body)]
    top = " ".join(p.name for p in sorted(PACKAGE.glob("*.py")))
    lines.append(f"  {top}")
    lines.append("benchmarks/  scripts that print the performance figures")
    lines.append("routes/      bundled route files (installed as package data)")
    lines.append("scripts/     tools for developers (this layout, the plan page's screenshot)")
    return "```\n" + "\n".join(lines) + "\n```\n"


def readme_with_layout(readme: str) -> str:
    """README.md's text with its layout section replaced by :func:`layout`."""
    start = readme.index("## Layout\n")
    end = readme.index("\n## ", start + 1)
    return readme[:start] + "## Layout\n\n" + layout() + readme[end:]


if __name__ == "__main__":
    if "--write" in sys.argv[1:]:
        README.write_text(readme_with_layout(README.read_text(encoding="utf-8")),
                          encoding="utf-8")
    else:
        print(layout(), end="")
