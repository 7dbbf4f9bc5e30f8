"""Progress of long work, told by the library to whoever listens (the command line draws it).

The library reports and never draws: a solver calls :func:`report` at each step it knows (a
mesh pass of the NLP: its intervals and IPOPT iterations), which costs nothing when nobody
listens. The command line listens for the length of a command (:func:`listening`) and shows
the steps with an ETA. Listeners are held in a context variable: a report from another
thread (a sweep's workers) reaches no listener of the main thread.

>>> from ebike_ocp.support import progress
>>> seen = []
>>> with progress.listening(seen.append):
...     progress.report("mesh pass", 1, 5, "1214 intervals, 34 iterations")
>>> seen[0].done, seen[0].detail
(1, '1214 intervals, 34 iterations')
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from contextvars import ContextVar
from dataclasses import dataclass


@dataclass(frozen=True)
class Step:
    """Where a long piece of work stands: ``done`` of at most ``total`` steps of ``task``
    (None: not known in advance), and what the last step was (``detail``)."""

    task: str
    done: int
    total: int | None = None
    detail: str = ""


Listener = Callable[[Step], None]
_LISTENERS: ContextVar[tuple[Listener, ...]] = ContextVar("ebike_ocp_progress", default=())


def report(task: str, done: int, total: int | None = None, detail: str = "") -> None:
    """Tell every listener that ``done`` steps of ``task`` are finished (0: it begins)."""
    listeners = _LISTENERS.get()
    if listeners:
        step = Step(task, int(done), None if total is None else int(total), detail)
        for listener in listeners:
            listener(step)


@contextlib.contextmanager
def listening(listener: Listener) -> Iterator[None]:
    """Call ``listener`` with each :class:`Step` reported in the block."""
    token = _LISTENERS.set((*_LISTENERS.get(), listener))
    try:
        yield
    finally:
        _LISTENERS.reset(token)
