"""``ebike-ocp sweep``: many cases (routes x parameter overrides x methods) on Dask."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import typer

from ebike_ocp.cli import app
from ebike_ocp.cli.feedback import notice, set_quiet
from ebike_ocp.errors import EbikeOcpError, InputError
from ebike_ocp.io.atomic import check_output_dir


class SweepInterruptedError(EbikeOcpError):
    """Ctrl-C: the sweep stopped after the cases in hand (exit code 130)."""

    exit_code = 130


def _progress_line(done: int, total: int, case: Any, row: dict[str, Any],
                   elapsed_s: float | None = None) -> str:
    from ebike_ocp.support.durations import format_duration

    shown = " ".join(f"{k}={v}" for k, v in case.override.items())
    t = row.get("travel_time_s")
    figure = (format_duration(t) if isinstance(t, int | float) and math.isfinite(t)
              else str(row.get("reason", ""))[:70])
    return (f"[{done:>{len(str(total))}}/{total}] {case.route.name} {case.method.name} {shown}: "
            f"{row.get('status')} {figure}" + _eta(done, total, elapsed_s))


def _eta(done: int, total: int, elapsed_s: float | None) -> str:
    """'  (0:04:10 elapsed, ETA 0:12:30)': the rest at the pace of the cases run so far."""
    if elapsed_s is None or done <= 0:
        return ""
    from ebike_ocp.support.durations import format_duration

    left = elapsed_s / done * max(total - done, 0)
    return f"  ({format_duration(elapsed_s)} elapsed, ETA {format_duration(left)})"


@app.command()
def sweep(
    spec_file: Path = typer.Argument(..., help="Sweep spec (TOML): routes, grid, methods."),
    out: Path = typer.Option(Path("out/sweep"), "--out", help="Output folder (also the store "
                             "of finished cases: re-running resumes)."),
    scheduler: str = typer.Option(None, "--scheduler", help="Address of a running Dask "
                                  "scheduler, e.g. tcp://10.0.0.5:8786 (default: a local "
                                  "cluster)."),
    workers: int = typer.Option(None, "--workers", help="Workers of the local cluster "
                                "(default: one per core; 0: run serially without Dask)."),
    retry_failed: bool = typer.Option(False, "--retry-failed",
                                      help="Run the stored cases that failed again."),
    quiet: bool = typer.Option(False, "--quiet", "-q",
                               help="No line per finished case, no notices on stderr."),
) -> None:
    """Run every case of SPEC_FILE not yet in OUT; write results.parquet, results.csv,
    failures.md and the trade-off figures into OUT."""
    from ebike_ocp.studies.sweep.spec import load_spec

    set_quiet(quiet)
    if workers is not None and workers < 0:
        raise InputError(f"--workers must be 0 or more, got {workers}")
    if scheduler is not None and workers is not None:
        raise InputError("--workers sets up a local cluster; it cannot go with --scheduler")
    spec = load_spec(spec_file)
    check_output_dir(out)  # before any work: a folder that cannot be written is refused now
    notice(f"sweep {spec.name}: {spec.n_cases} cases ({len(spec.routes)} routes x "
           f"{len(spec.overrides)} parameter sets x {len(spec.methods)} methods)")

    from ebike_ocp.studies.sweep.engine import run_sweep  # Dask, the solvers: once checked

    started = time.perf_counter()

    def progress(done: int, total: int, case: Any, row: dict[str, Any]) -> None:
        if not quiet:
            typer.echo(_progress_line(done, total, case, row, time.perf_counter() - started),
                       err=True)

    try:
        run = run_sweep(spec, out, scheduler=scheduler, n_workers=workers, progress=progress,
                        retry_failed=retry_failed)
    except KeyboardInterrupt:
        raise SweepInterruptedError(f"interrupted: the finished cases are stored in {out}/cases; "
                               "run the same command again to resume") from None
    unread = (f", {run.n_unreadable} with a route that cannot be read" if run.n_unreadable
              else "")
    typer.echo(f"{len(run.table)} cases: {run.n_computed} run, {run.n_stored} from the store"
               f"{unread}; {run.n_failed} failed (see {out}/failures.md)")
    typer.echo(f"wrote {out}/results.parquet, results.csv, failures.md and "
               f"{sum(1 for k in run.paths if k.startswith(('tradeoff', 'time_vs')))} figures")
