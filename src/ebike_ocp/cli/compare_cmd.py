"""``ebike-ocp compare``: the optimal plan against even pacing and the paper's baselines."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from ebike_ocp.cli import app
from ebike_ocp.cli.common import attach_rider
from ebike_ocp.cli.feedback import progress_bar, set_quiet
from ebike_ocp.cli.groups import option_groups
from ebike_ocp.cli.options import DtOption, OutOption, QuietOption, RideInputs
from ebike_ocp.errors import InputError
from ebike_ocp.io.atomic import result_set
from ebike_ocp.ocp.budget import check_nlp_budget
from ebike_ocp.params import ebike_summary

if TYPE_CHECKING:
    from ebike_ocp.studies.comparison import NamedRun


@contextlib.contextmanager
def run_progress(runs: list[NamedRun]) -> Iterator[list[NamedRun]]:
    """The runs, each wrapped to advance a progress bar on stderr (one step per strategy,
    with the ETA; none with --quiet)."""
    from ebike_ocp.studies.comparison import NamedRun

    bar = progress_bar()
    task = bar.add_task("comparison", total=len(runs))

    def wrap(r: NamedRun) -> NamedRun:
        def run(done):
            bar.update(task, description=f"comparison: {r.label}")
            plan = r.run(done)
            bar.advance(task)
            return plan

        return NamedRun(r.name, r.label, run)

    with bar:
        yield [wrap(r) for r in runs]
        bar.update(task, description="comparison: done")


@app.command()
@option_groups
def compare(
    *,
    inputs: RideInputs,
    dx: float = typer.Option(125.0, "--dx", help="Mesh step of the NLP, metres."),
    dt: DtOption = 0.5,
    out: OutOption = Path("out/comparison"),
    quiet: QuietOption = False,
) -> None:
    """Run every strategy; write comparison.csv, comparison.md and the figures into OUT."""
    set_quiet(quiet)
    from ebike_ocp.plan.goal import RideGoal

    if not 1.0 <= dx <= 5000.0:
        raise InputError(f"--dx must lie between 1 and 5000 m, got {dx:g}")
    with result_set(out, command="compare") as rs:
        params, rider_spec, rte = inputs.fastest_ride()
        check_nlp_budget(rte.total_distance_m, dx, 2, raise_hint="a shorter route")
        # the methods and the report (CasADi, numba, matplotlib) once the inputs are checked
        from ebike_ocp.report import write_comparison
        from ebike_ocp.sim import SimSettings
        from ebike_ocp.studies.comparison import comparison_table, default_runs, run_comparison

        runs = default_runs(rte, params, dx_m=dx, settings=SimSettings(dt_s=dt))
        with run_progress(runs) as tracked:
            comp = run_comparison(rte, params, tracked)
        for plan in comp.plans.values():
            attach_rider(plan.summary, rider_spec, params, plan.summary["travel_time_s"])
        table = comparison_table(comp.plans, comp.labels, params)
        paths = write_comparison(table, comp.plans, comp.labels, rs.dir,
                                 title=f"{rte.name}: {rte.total_distance_m / 1000:.1f} km, "
                                       f"{rte.climbing_m:.0f} m climbing; "
                                       f"bike {ebike_summary(params)['name']}; "
                                       f"{RideGoal().describe()}")
        md = paths["md"].read_text(encoding="utf-8")
    typer.echo(md)
    typer.echo(f"wrote {out}/comparison.csv, comparison.md and {len(paths) - 2} figures")
