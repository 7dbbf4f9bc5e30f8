"""plan.png drawn in a process of its own, on the machine's other core, while the plan is made.

A plan-writing command spends about half a second on its figure: importing matplotlib (0.2 s)
and drawing and encoding the PNG (0.3 s on the century), all on the critical path of a run
whose solver uses one core. :meth:`FigureProcess.start` starts a Python process that imports
matplotlib and draws a first figure to warm its font cache while the solver runs;
:meth:`FigureProcess.draw` hands it the finished plan and :meth:`FigureProcess.png` returns the
PNG's bytes, which the command writes into its result set itself (the process writes no file).

Whatever goes wrong on that side (the process cannot start, dies, or answers with an error) the
caller is told ``None`` and draws the figure in its own process, as it did before: the same
figure either way. It is started only where a core is free (:func:`_spare_core`); the
environment's ``EBIKE_OCP_FIGURE_PROCESS`` set to ``off`` draws in-process always, ``on``
always starts the process. The process ends when its input closes: after its one figure, or
when the command ends however it ends (an error, Ctrl-C). Its standard error is discarded (a
Ctrl-C during its imports prints nothing).

The protocol, one exchange: the command writes a pickled ``(plan, dpi)``; the process answers
with a pickled ``("png", bytes)`` or ``("error", message)``.
"""

from __future__ import annotations

import io
import os
import pickle
import subprocess
import sys
import weakref
from typing import IO, TYPE_CHECKING, Any

from ebike_ocp.support.machine import usable_cores

if TYPE_CHECKING:
    from ebike_ocp.plan.plan import Plan

#: Environment switch: ``off`` draws every figure in the command's own process.
ENV_SWITCH = "EBIKE_OCP_FIGURE_PROCESS"
#: The resolution plan.png is drawn at, dots per inch, in this process and in the command's
#: own when it draws the figure itself (``report.plan_files``).
PLAN_DPI = 110
#: How long the command waits for the figure before it draws it itself, s (the century's
#: takes 0.3 s; a loaded machine may take several times that).
ANSWER_TIMEOUT_S = 60.0
#: How long a figure process no longer wanted may take to end by itself, s.
STOP_WAIT_S = 0.2


def _spare_core() -> bool:
    """True if a core is free for the figure besides the one the command runs on (the
    one-minute load average below the usable cores less a half, at least two cores): on a
    busy machine the process would only take turns with the solver."""
    try:
        load = os.getloadavg()[0]
    except (AttributeError, OSError):  # no load average here: no way to tell
        return False
    cores = usable_cores()
    return cores >= 2 and load < cores - 0.5


def _stop(proc: subprocess.Popen[bytes]) -> None:
    """End the figure process: close its input (it exits on end of file once warmed up), and
    kill it if it is still busy a moment later (its figure is not wanted any more)."""
    try:
        if proc.stdin is not None:
            proc.stdin.close()
        proc.wait(timeout=STOP_WAIT_S)
    except (OSError, subprocess.TimeoutExpired):
        proc.kill()
        proc.wait()


class FigureProcess:
    """A running figure process (see the module's docstring); ``None`` from :meth:`start`
    where there is none."""

    def __init__(self, proc: subprocess.Popen[bytes]) -> None:
        self._proc = proc
        self._sent = False
        self._stop = weakref.finalize(self, _stop, proc)  # ends it with its owner, or at exit

    @classmethod
    def start(cls) -> FigureProcess | None:
        """Start the process (importing matplotlib there), or None if switched off or it
        cannot start. It runs this process's Python on this process's ``sys.path``."""
        switch = os.environ.get(ENV_SWITCH, "").strip().lower()
        if switch == "off" or (switch != "on" and not _spare_core()):
            return None
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
        try:
            proc = subprocess.Popen([sys.executable, "-m", __name__], stdin=subprocess.PIPE,
                                    stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env)
        except OSError:
            return None
        return cls(proc)

    def draw(self, plan: Plan, dpi: int = PLAN_DPI) -> bool:
        """Hand ``plan`` over to be drawn; False if the process is gone (draw it yourself)."""
        if self._sent or self._proc.stdin is None:
            return False
        self._sent = True
        try:
            pickle.dump((plan, dpi), self._proc.stdin, protocol=pickle.HIGHEST_PROTOCOL)
            self._proc.stdin.close()
            self._proc.stdin = None  # closed: communicate() then only reads the answer
        except (OSError, pickle.PicklingError):
            self.close()
            return False
        return True

    def png(self, timeout_s: float = ANSWER_TIMEOUT_S) -> bytes | None:
        """The PNG of the plan handed over, or None (no answer in ``timeout_s``, an error)."""
        if not self._sent or self._proc.stdout is None:
            return None
        try:
            out, _ = self._proc.communicate(timeout=timeout_s)
            kind, payload = pickle.loads(out)
        except (OSError, ValueError, EOFError, pickle.UnpicklingError,
                subprocess.TimeoutExpired):
            return None
        finally:
            self.close()
        return payload if kind == "png" and isinstance(payload, bytes) else None

    def close(self) -> None:
        """End the process now (idempotent)."""
        self._stop()


def _warm_up() -> None:
    """Import the figure's modules and draw a plan of three rows, as plan.png is drawn: its
    first drawing's costs (fonts, the layout's machinery: 0.15 s) are then paid here."""
    import matplotlib

    matplotlib.use("Agg")
    import pandas as pd

    from ebike_ocp.plan.plan import PLAN_COLUMNS, Plan
    from ebike_ocp.report.figures import plot_plan, plt

    rows = pd.DataFrame({c: [0.0, 1.0, 2.0] for c in PLAN_COLUMNS})
    fig = plot_plan(Plan(rows, {"method": "warm-up"}))
    fig.savefig(io.BytesIO(), dpi=PLAN_DPI, format="png")
    plt.close(fig)


def _answer(stdin: IO[bytes]) -> tuple[str, Any]:
    """Read the plan from ``stdin`` and draw it: ``("png", bytes)`` or ``("error", why)``."""
    try:
        plan, dpi = pickle.load(stdin)
    except EOFError:
        return "error", "no plan"
    from ebike_ocp.report.figures import figure_png, plot_plan

    return "png", figure_png(plot_plan(plan), dpi=dpi)


def serve() -> None:
    """The figure process: warm up, then answer the one plan its input brings."""
    try:
        _warm_up()
        answer = _answer(sys.stdin.buffer)
    except Exception as exc:  # told to the command, which then draws the figure itself
        answer = ("error", f"{type(exc).__name__}: {exc}")
    try:
        pickle.dump(answer, sys.stdout.buffer, protocol=pickle.HIGHEST_PROTOCOL)
        sys.stdout.buffer.flush()
    except OSError:  # the command is gone
        pass


if __name__ == "__main__":
    serve()
    # The answer is out and this process holds nothing else: end now, without the
    # interpreter's tear-down of matplotlib and pandas (0.1 s the command would wait for, as
    # it reads the answer to the end of the pipe).
    os._exit(0)
