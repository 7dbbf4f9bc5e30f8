"""The ``ebike-ocp`` console script: signals are handled from the first instant.

Importing the command line (typer, then NumPy, CasADi, ...) takes a moment; a Ctrl-C or a
SIGTERM in that moment must end the run like one during the work (exit 130 / 143, one line),
not with a traceback of the import. This module installs that handling when it is imported
(the console script's first line, ``from ebike_ocp.console import main``), before importing
anything else, then hands over to :func:`ebike_ocp.cli.main` (which installs its own) and
ignores the signals again once the run has ended, so that none lands in the exit. A signal
before :func:`main` runs is kept and ends the run as soon as it does.

What no code of the project can cover is the interpreter's own start (before the console
script's first line, some 20-40 ms on an idle machine): a signal then ends Python as it ends
any program, or, where Python's own handler raises inside a callback it cannot propagate
from (an import lock's weak reference, in the wrapper's ``import re``), Python prints
"Exception ignored ... KeyboardInterrupt" and goes on with the signal lost, as it does
where the signal lands in site's reading of the editable install's ``.pth`` ("Error
processing line 1 ... Remainder of file ignored").
"""

from __future__ import annotations

# First of all: SIGINT and SIGTERM are blocked (held by the system, not lost) while the
# handlers are defined, and let through once they are installed. CPython's C module, because
# `signal` itself takes a moment to import (it builds the Signals enum).
try:
    import _signal as _fast

    _fast.pthread_sigmask(_fast.SIG_BLOCK, (_fast.SIGINT, _fast.SIGTERM))  # HANDLED FROM HERE
except (ImportError, AttributeError):  # no C module or no signal masks: the public module
    import signal as _fast

_CODES = {int(_fast.SIGINT): 130, int(_fast.SIGTERM): 143}


class _EarlySignal(KeyboardInterrupt):
    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


#: Every signal that came before the command line took over. Before :func:`main` runs (this
#: module and the script's first line still running: an exception there would escape as a
#: traceback) it is only kept; in main it is also raised, to cut the imports short. Raised in
#: a callback Python cannot propagate from (a weak reference's, the garbage collector's), it
#: would be lost: the list is looked at again after the imports, and by the command line
#: once its own handlers are in place (``ebike_ocp.cli.runtime.EARLY_SIGNALS``).
_PENDING: list[int] = []
_RAISE = [False]


def _early(signum: int, frame: object) -> None:
    _PENDING.append(signum)
    if _RAISE[0]:
        raise _EarlySignal(signum)


def _install() -> None:
    for s in _CODES:
        _fast.signal(s, _early)


def _ignore() -> None:
    for s in _CODES:
        _fast.signal(s, _fast.SIG_IGN)


_install()  # at import: the console script imports this module before anything else
if hasattr(_fast, "pthread_sigmask"):
    _fast.pthread_sigmask(_fast.SIG_UNBLOCK, tuple(_CODES))  # one held meanwhile comes now

import os  # noqa: E402  (after the handlers: see above; loaded by the interpreter's start)
import signal  # noqa: E402
import sys  # noqa: E402

#: Environment: a file this module creates once the signals are the project's (for a test
#: that signals the console script: a signal sent after the file exists must exit 130).
STARTED_FILE_ENV = "EBIKE_OCP_STARTED_FILE"
if os.environ.get(STARTED_FILE_ENV):
    open(os.environ[STARTED_FILE_ENV], "w").close()  # created empty: only its existence counts


def main() -> int:
    """Entry point of the console script."""
    try:
        try:
            _install()  # again: a caller may have imported this module long before
            _RAISE[0] = True
            if _PENDING:  # signalled before main ran: end now, as if it had come now
                raise _EarlySignal(_PENDING[0])
            from ebike_ocp.cli import main as cli_main
            from ebike_ocp.cli import runtime

            if _PENDING:  # one that a callback swallowed during the imports
                raise _EarlySignal(_PENDING[0])
            runtime.EARLY_SIGNALS = _PENDING  # and one that comes before its handlers
            code = cli_main()
        finally:
            _ignore()  # the run has ended: no signal may escape on the way out
    except _EarlySignal as exc:  # before the command line took over: nothing ran yet
        _ignore()
        name = signal.Signals(exc.signum).name
        sys.stderr.write(f"interrupted ({name}); nothing written\n")
        return _CODES.get(exc.signum, 128 + exc.signum)
    return code


if __name__ == "__main__":
    sys.exit(main())
