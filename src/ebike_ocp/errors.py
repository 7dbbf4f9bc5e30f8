"""The exceptions a user can cause.

Everything a user can get wrong (a missing file, a malformed route, a bad parameter) raises an
:class:`InputError`; a problem that is well-formed but has no solution, or a solver that fails,
raises an :class:`InfeasibleError`. The CLI maps them to exit codes 2 and 3. Any other exception
is a bug.
"""

from __future__ import annotations


class EbikeOcpError(Exception):
    """Base class of the errors a user can cause; its message is one line meant for them."""

    exit_code: int = 1


class InputError(EbikeOcpError, ValueError):
    """Bad input: a file that cannot be read, a route that cannot be used, an invalid parameter."""

    exit_code = 2


class InfeasibleError(EbikeOcpError, RuntimeError):
    """A problem with no feasible solution, or a solver that did not converge."""

    exit_code = 3
