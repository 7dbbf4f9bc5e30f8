"""What reproduces a result: package, CasADi and IPOPT versions, the route file's hash and the
command line. Recorded in every ``summary.json`` the command line writes."""

from __future__ import annotations

import functools
import os
import re
import shlex
import sys
from pathlib import Path
from typing import Any

#: The command line being run, as the CLI entry point saw it (None: use sys.argv).
_command_line: list[str] | None = None


def set_command_line(args: list[str]) -> None:
    """Record the command line (the CLI's entry point calls this with its arguments)."""
    global _command_line
    _command_line = list(args)


def package_version() -> str:
    """Installed version of ebike-ocp ('unknown' when run from a source tree uninstalled)."""
    import importlib.metadata  # here (as ctypes, hashlib, platform below): the command line
    # records its arguments (set_command_line) at start-up, when --help needs none of them

    try:
        return importlib.metadata.version("ebike-ocp")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


@functools.cache
def ipopt_version() -> str:
    """Version of the IPOPT library CasADi loads ('unknown' if it cannot be asked).

    Asked from the library itself (IPOPT's C interface ``GetIpoptVersion``); the version in
    the file name (``libipopt.so.3.14.19``) is the fallback.
    """
    import ctypes

    import casadi

    folder = Path(casadi.__file__).parent
    candidates = sorted(folder.glob("libipopt*"))
    for lib in candidates:
        try:
            handle = ctypes.CDLL(str(lib))
            parts = [ctypes.c_int() for _ in range(3)]
            handle.GetIpoptVersion(*(ctypes.byref(p) for p in parts))
            return ".".join(str(p.value) for p in parts)
        except (OSError, AttributeError):
            continue
    for lib in candidates:
        m = re.search(r"(\d+\.\d+\.\d+)", lib.name)
        if m:
            return m.group(1)
    return "unknown"


def file_sha256(path: str | os.PathLike[str]) -> str | None:
    """SHA-256 of a file's bytes, hex; None when it is not a readable file."""
    p = Path(path)
    if not p.is_file():
        return None
    import hashlib

    h = hashlib.sha256()
    with p.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def provenance(route_source: str | None = None, argv: list[str] | None = None) -> dict[str, Any]:
    """The ``reproduce`` block of a summary.

    Args:
        route_source: the route file the result was computed on (hashed when it is a file).
        argv: the command line (default: the one the CLI recorded, else this process's).
    """
    import platform

    import casadi

    args = list(argv if argv is not None else _command_line or sys.argv)
    if args:
        args[0] = Path(args[0]).name
    return {
        "ebike_ocp_version": package_version(),
        "casadi_version": casadi.__version__,
        "ipopt_version": ipopt_version(),
        "python_version": platform.python_version(),
        "route_file": route_source,
        "route_sha256": file_sha256(route_source) if route_source else None,
        "command": shlex.join(args),
    }
