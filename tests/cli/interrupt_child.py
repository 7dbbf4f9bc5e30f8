"""Run the CLI with a flag file that says when the work has begun (for tests/cli/test_interrupt).

Usage: python interrupt_child.py FLAG MODULE:FUNCTION [CLI ARGS...]

FUNCTION of MODULE is wrapped so that it touches FLAG when called (patched before the command
modules import it); the test then sends a signal, knowing that the command is past its argument
parsing and inside its work.
"""

from __future__ import annotations

import functools
import importlib
import sys
from pathlib import Path


def main() -> int:
    flag, target, *argv = sys.argv[1:]
    module_name, name = target.split(":")
    module = importlib.import_module(module_name)
    original = getattr(module, name)

    @functools.wraps(original)
    def wrapped(*args, **kwargs):
        result = original(*args, **kwargs)
        Path(flag).touch()
        return result

    setattr(module, name, wrapped)
    from ebike_ocp.cli import main as cli_main

    return cli_main(argv)


if __name__ == "__main__":
    sys.exit(main())
