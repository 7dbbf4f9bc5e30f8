"""How a command run ends: signals, exit codes, and a quiet stderr.

* SIGINT (Ctrl-C) and SIGTERM raise :class:`Interrupted` in the main thread; the command unwinds
  (result sets are never committed half-way, temporary files are removed) and the process exits
  with 130 / 143 and one line. A solver that swallows the interrupt (CasADi turns it into a
  failed IPOPT status) cannot turn it into exit 3: the signal is remembered and re-delivered
  until the command has unwound.
* Library chatter on a successful run (Python warnings, CasADi's ``CasADi - ... WARNING``
  lines) is kept off stderr: warnings are recorded, not printed.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import warnings
from collections.abc import Iterator
from typing import Any, TextIO

#: Exit code of a run ended by each signal (the shell's 128 + signal number).
EXIT_CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}
#: Seconds between re-deliveries of a signal a library swallowed.
REDELIVER_S = 0.2
#: Signals the console script received before the command line's handlers were installed
#: (:mod:`ebike_ocp.console` hands its list over): the run ends as soon as they are.
EARLY_SIGNALS: list[int] = []


class Interrupted(KeyboardInterrupt):
    """The run was ended by a signal (a KeyboardInterrupt, so ``except Exception`` passes it)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum

    @property
    def exit_code(self) -> int:
        return EXIT_CODES.get(self.signum, 128 + self.signum)


class SignalState:
    """Which signal ended the run, if any, and the thread that re-delivers it."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self.done = threading.Event()
        self._thread: threading.Thread | None = None

    def handler(self, signum: int, frame: Any) -> None:
        if self.signum is None:
            self.signum = signum
            self._start_redelivery()
        raise Interrupted(self.signum)

    def _start_redelivery(self) -> None:
        pid = os.getpid()
        signum = self.signum

        def redeliver() -> None:
            while not self.done.wait(REDELIVER_S):
                with contextlib.suppress(OSError):
                    # (the ignore below: signum is a Signals or the int it was given; os.kill's stub
                    # wants an int)
                    os.kill(pid, signum)  # type: ignore[arg-type]

        self._thread = threading.Thread(target=redeliver, name="ebike-ocp-interrupt",
                                        daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """The run has unwound: stop re-delivering."""
        self.done.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)

    @property
    def exit_code(self) -> int | None:
        return None if self.signum is None else EXIT_CODES.get(self.signum, 128 + self.signum)


@contextlib.contextmanager
def handle_signals() -> Iterator[SignalState]:
    """Install the SIGINT/SIGTERM handlers for the block (main thread only), then restore."""
    state = SignalState()
    if threading.current_thread() is not threading.main_thread():
        yield state
        return
    old = {s: signal.getsignal(s) for s in EXIT_CODES}
    old_hook = sys.unraisablehook

    def unraisable(info: Any) -> None:
        # The interrupt raised inside a C callback (numba's compiler, a ctypes hook) cannot
        # propagate there; Python would print "Exception ignored in ...". It is re-delivered.
        if isinstance(info.exc_value, KeyboardInterrupt):
            return
        old_hook(info)

    sys.unraisablehook = unraisable
    for s in EXIT_CODES:
        signal.signal(s, state.handler)
    try:
        yield state
    finally:
        sys.unraisablehook = old_hook
        # Ignore further signals while the old handlers come back: a re-delivered signal
        # must not escape as a bare KeyboardInterrupt.
        for s in EXIT_CODES:
            signal.signal(s, signal.SIG_IGN)
        state.stop()
        for s, h in old.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)


class _QuietStderr:
    """A stderr that drops CasADi's log lines (``CasADi - <date> WARNING(...)``) and passes the
    rest; CasADi writes them through Python's ``sys.stderr``."""

    PREFIX = "CasADi - "

    def __init__(self, stream: TextIO) -> None:
        self._stream = stream
        self._buf = ""
        self.dropped: list[str] = []

    def write(self, text: str) -> int:
        if not self._buf and not text.startswith(self.PREFIX[: len(text)]):
            return self._stream.write(text)
        self._buf += text
        while "\n" in self._buf:
            line, self._buf = self._buf.split("\n", 1)
            if line.startswith(self.PREFIX):
                self.dropped.append(line)
            else:
                self._stream.write(line + "\n")
        if self._buf and not self._buf.startswith(self.PREFIX[: len(self._buf)]):
            self._stream.write(self._buf)
            self._buf = ""
        return len(text)

    def flush(self) -> None:
        self._stream.flush()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


@contextlib.contextmanager
def quiet_libraries() -> Iterator[list[str]]:
    """Record Python warnings and CasADi log lines instead of printing them; yields the list."""
    recorded: list[str] = []
    quiet = _QuietStderr(sys.stderr)
    old = sys.stderr
    sys.stderr = quiet
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            yield recorded
    finally:
        sys.stderr = old
        recorded.extend(str(w.message) for w in caught)
        recorded.extend(quiet.dropped)
