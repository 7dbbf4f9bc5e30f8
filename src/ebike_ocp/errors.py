"""The exceptions a user can cause.

Everything a user can get wrong (a missing file, a malformed route, a bad parameter) raises an
:class:`InputError`; a problem that is well-formed but has no solution, or a solver that fails,
raises an :class:`InfeasibleError`. The CLI maps them to exit codes 2 and 3. Any other exception
is a bug.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TypeVar

T = TypeVar("T")


class EbikeOcpError(Exception):
    """Base class of the errors a user can cause; its message is one line meant for them."""

    exit_code: int = 1


class InputError(EbikeOcpError, ValueError):
    """Bad input: a file that cannot be read, a route that cannot be used, an invalid parameter.

    The library says what is wrong in its own terms, never in a command line's: a value that
    breaks a rule names its field and the value (:meth:`bad_value`: ``goal.effort = 2: must lie
    in (0, 1]``), and a message about several fields names them (``goal.target_time_s``). The
    command line says it with its flags instead (``ebike_ocp.cli.flags``).
    """

    exit_code = 2

    def __init__(self, message: str, *, field: str | None = None, shown: str | None = None,
                 rule: str | None = None) -> None:
        super().__init__(message)
        self.field = field  # the field whose value breaks ``rule`` (None: a message)
        self.shown = shown  # that value as the message shows it
        self.rule = rule

    @classmethod
    def bad_value(cls, field: str, value: object, rule: str, *,
                  shown: str | None = None) -> InputError:
        """``field = value: rule`` (``shown``: the value as written, default its repr)."""
        text = repr(value) if shown is None else shown
        return cls(f"{field} = {text}: {rule}", field=field, shown=text, rule=rule)


class InfeasibleError(EbikeOcpError, RuntimeError):
    """A problem with no feasible solution, or a solver that did not converge."""

    exit_code = 3


def named(table: Mapping[str, T], name: str, unknown: str, *,
          error: type[Exception] = InputError) -> T:
    """``table[name]``; for a name the table does not hold, ``error(unknown)`` with
    ``unknown`` formatted with ``name`` and ``known`` (the table's names, comma-separated):
    ``named(SETS, "x", "unknown set {name!r} (known: {known})")``."""
    try:
        return table[name]
    except KeyError:
        raise error(unknown.format(name=name, known=", ".join(table))) from None
