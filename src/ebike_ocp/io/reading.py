"""Reading an input file whole, its failures said as the one-line :class:`InputError`."""

from __future__ import annotations

from pathlib import Path

from ebike_ocp.errors import InputError


def read_input_bytes(path: Path, what: str) -> bytes:
    """The bytes of ``path``, a ``what`` (``"ride file"``, ``"activity file"``): a missing or
    unreadable file is an InputError naming it."""
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{what} {path} does not exist") from None
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror}") from None
