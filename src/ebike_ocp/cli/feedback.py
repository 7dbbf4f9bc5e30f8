"""What a person sees on stderr while a long command works: rich progress bars with the
elapsed time and an ETA, the passes of a solve as the solver reports them
(:mod:`ebike_ocp.support.progress`), and a notice before a long first step. ``--quiet`` turns all of
it off; the results a command prints on stdout and its errors stay.

The live displays are transient: they leave nothing behind on a terminal. A bar that has a
count (the DP's stages, the compared strategies) prints its final state once when stderr is
not a terminal (a log of the run); the spinner of a solve prints nothing then.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

_STATE = {"quiet": False}


def set_quiet(quiet: bool) -> None:
    """``--quiet``: no progress and no notices on stderr for the rest of the command."""
    _STATE["quiet"] = bool(quiet)


def is_quiet() -> bool:
    return _STATE["quiet"]


def notice(message: str) -> None:
    """One line on stderr (a first-run compile, ...), unless quiet."""
    if not is_quiet():
        import typer

        typer.echo(message, err=True)


def progress_bar(*count_columns: Any, transient: bool = False) -> Any:
    """A rich ``Progress`` on stderr: description, bar, ``count_columns`` (default: done/total),
    elapsed and ETA; disabled when quiet."""
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(TextColumn("{task.description}"), BarColumn(),
                    *(count_columns or (MofNCompleteColumn(),)), TimeElapsedColumn(),
                    TextColumn("ETA"), TimeRemainingColumn(), console=Console(stderr=True),
                    transient=transient, disable=is_quiet())


@contextlib.contextmanager
def working(message: str) -> Iterator[None]:
    """Show ``message`` on stderr for the duration of the block with a spinner, the elapsed
    time and an ETA; as soon as the solver reports its passes
    (:func:`ebike_ocp.support.progress.report`), the passes done (of at most how many) and what the
    last one was, in place of the message (printed on stdout before)."""
    from rich.console import Console
    from rich.progress import (
        Progress,
        SpinnerColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from ebike_ocp.support.progress import Step, listening

    console = Console(stderr=True)
    if is_quiet() or not console.is_terminal:
        yield
        return
    with Progress(SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
                  TextColumn("ETA"), TimeRemainingColumn(), console=console,
                  transient=True) as bar:
        task = bar.add_task(message, total=None)

        def on_step(step: Step) -> None:
            bar.update(task, description=describe_step(step), completed=step.done,
                       total=step.total)
            bar.refresh()  # a pass is seconds long: show it now, not at the next tick

        with listening(on_step):
            yield


def describe_step(step: Any) -> str:
    """The step the solver is at and what it said of it, e.g. 'mesh pass 1/5: 1214
    intervals, 242 iterations' (1 pass done of at most 5)."""
    of = f"{step.done}/{step.total}" if step.total is not None else f"{step.done}"
    return f"{step.task} {of}" + (f": {step.detail}" if step.detail else "")
