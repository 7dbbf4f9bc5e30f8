"""``ebike-ocp compare``: the optimal plan against even pacing and the paper's baselines."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from ebike_ocp.cli import app
from ebike_ocp.cli.common import attach_rider
from ebike_ocp.cli.feedback import notice, progress_bar, set_quiet
from ebike_ocp.cli.groups import option_groups
from ebike_ocp.cli.options import DtOption, OutOption, QuietOption, RideInputs
from ebike_ocp.errors import InputError
from ebike_ocp.io.atomic import result_set
from ebike_ocp.ocp.budget import check_nlp_budget
from ebike_ocp.params import ebike_summary
from ebike_ocp.support.machine import usable_cores

if TYPE_CHECKING:
    from ebike_ocp.plan.plan import Plan
    from ebike_ocp.studies.comparison import NamedRun


@contextlib.contextmanager
def run_progress(runs: list[NamedRun]) -> Iterator[Callable[[NamedRun], None]]:
    """A progress bar on stderr for the runs (one step per strategy as its plan arrives, with
    the ETA; none with --quiet), and the callback that advances it."""
    bar = progress_bar()
    task = bar.add_task("comparison", total=len(runs))

    def done(r: NamedRun) -> None:
        bar.update(task, description=f"comparison: {r.label} done")
        bar.advance(task)

    with bar:
        yield done
        bar.update(task, description="comparison: done")


def default_workers(n_runs: int) -> int:
    """Worker processes for ``n_runs`` strategies: one per usable core, at most one per
    strategy; 0 (in this process) on one core."""
    cores = usable_cores()
    return min(cores, n_runs) if cores >= 2 else 0


@contextlib.contextmanager
def cluster_client(workers: int) -> Iterator[Any]:
    """A client of a local Dask cluster of ``workers`` processes, or None for ``workers`` 0
    or where no cluster starts (then the strategies run in this process, as said on
    stderr)."""
    if workers == 0:
        yield None
        return
    from ebike_ocp.studies.cluster import dask_client

    with contextlib.ExitStack() as stack:
        try:
            client = stack.enter_context(dask_client(None, workers))
        except (OSError, RuntimeError, TimeoutError) as exc:
            notice(f"no local Dask cluster ({exc}): the strategies run one after another")
            client = None
        yield client


class FiguresOnCluster:
    """Each strategy's figure drawn on the cluster's workers as its plan arrives, while the
    other strategies ride (after them in priority); none without a cluster. A figure whose
    task fails is drawn by the command, as without a cluster: the same figure either way."""

    #: How long the command waits for a figure before it draws it itself, s.
    WAIT_S = 120.0

    def __init__(self, client: Any) -> None:
        self.client = client
        self.futures: dict[str, Any] = {}

    def draw(self, run: NamedRun, plan: Plan) -> None:
        if self.client is not None:
            from ebike_ocp.report.comparison import strategy_figure_png

            self.futures[run.name] = self.client.submit(strategy_figure_png, plan, run.label,
                                                        pure=False, priority=-1.0)

    def pngs(self) -> dict[str, bytes]:
        """The figures drawn, by strategy (waiting for them)."""
        out: dict[str, bytes] = {}
        for name, fut in self.futures.items():
            try:
                png = fut.result(timeout=self.WAIT_S)
            except Exception:  # drawn by the command instead
                continue
            if isinstance(png, bytes):
                out[name] = png
        return out


@app.command()
@option_groups
def compare(
    *,
    inputs: RideInputs,
    dx: float = typer.Option(125.0, "--dx", help="Mesh step of the NLP, metres."),
    dt: DtOption = 0.5,
    out: OutOption = Path("out/comparison"),
    workers: int = typer.Option(None, "--workers", help="Worker processes of the local Dask "
                                "cluster the strategies run on (default: one per core, at "
                                "most one per strategy; 0: one after another in this "
                                "process). The results are the same."),
    quiet: QuietOption = False,
) -> None:
    """Run every strategy; write comparison.csv, comparison.md and the figures into OUT."""
    set_quiet(quiet)
    from ebike_ocp.plan.goal import RideGoal

    if not 1.0 <= dx <= 5000.0:
        raise InputError(f"--dx must lie between 1 and 5000 m, got {dx:g}")
    if workers is not None and not 0 <= workers <= 64:
        raise InputError(f"--workers must lie between 0 and 64, got {workers}")
    with result_set(out, command="compare") as rs:
        params, rider_spec, rte = inputs.fastest_ride()
        check_nlp_budget(rte.total_distance_m, dx, 2, raise_hint="a shorter route")
        inputs.echo_fastest_ride(params, rider_spec)  # accepted: a refusal prints nothing
        # the methods and the report (CasADi, numba, matplotlib) once the inputs are checked
        from ebike_ocp.report import write_comparison
        from ebike_ocp.sim import SimSettings
        from ebike_ocp.studies.comparison import comparison_table, default_runs, run_comparison

        runs = default_runs(rte, params, dx_m=dx, settings=SimSettings(dt_s=dt))
        n_workers = default_workers(len(runs)) if workers is None else workers
        with run_progress(runs) as done, cluster_client(n_workers) as client:
            drawing = FiguresOnCluster(client)

            def arrived(r: NamedRun, plan: Plan) -> None:
                done(r)
                drawing.draw(r, plan)

            comp = run_comparison(rte, params, runs, client=client, on_done=arrived)
            pngs = drawing.pngs()
        for plan in comp.plans.values():
            attach_rider(plan.summary, rider_spec, params, plan.summary["travel_time_s"])
        table = comparison_table(comp.plans, comp.labels, params)
        paths = write_comparison(table, comp.plans, comp.labels, rs.dir, pngs=pngs,
                                 title=f"{rte.name}: {rte.total_distance_m / 1000:.1f} km, "
                                       f"{rte.climbing_m:.0f} m climbing; "
                                       f"bike {ebike_summary(params)['name']}; "
                                       f"{RideGoal().describe()}")
        md = paths["md"].read_text(encoding="utf-8")
    typer.echo(md)
    typer.echo(f"wrote {out}/comparison.csv, comparison.md and {len(paths) - 2} figures")
