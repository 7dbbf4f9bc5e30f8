"""``ebike-ocp validate``: the NLP and the DP on one route, side by side, with convergence
tables and the independent re-integration of both plans (report.md, figures, report.html)."""

from __future__ import annotations

from pathlib import Path

import typer

from ebike_ocp.cli import app
from ebike_ocp.cli.common import echo_written
from ebike_ocp.cli.dp_cmd import announce_kernel_compilation, stage_progress
from ebike_ocp.cli.feedback import set_quiet
from ebike_ocp.cli.groups import option_groups
from ebike_ocp.cli.options import OutOption, QuietOption, RideInputs
from ebike_ocp.errors import InputError
from ebike_ocp.io.atomic import manifest_name, result_set


@app.command()
@option_groups
def validate(
    *,
    inputs: RideInputs,
    out: OutOption = Path("out/validation"),
    fig_dir: str = typer.Option("", "--fig-dir", help="Sub-folder of OUT for the figures."),
    name: str = typer.Option("report", "--name", help=(
        "Base name of the .md and .html; a named report replaces only its own files in OUT.")),
    quiet: QuietOption = False,
) -> None:
    """Validate the NLP against the DP; write report.md, report.html and figures into OUT."""
    set_quiet(quiet)
    from ebike_ocp.support.durations import format_duration

    if Path(fig_dir).is_absolute() or ".." in Path(fig_dir).parts:
        raise InputError(f"--fig-dir must be a sub-folder of --out, got {fig_dir!r}")
    if not name.strip() or "/" in name or name.startswith("."):
        raise InputError(f"--name must be a plain file name, got {name!r}")
    # a named report is a result set of its own: reports side by side in one folder (the
    # docs/validation*.md pages) each replace only their own files
    with result_set(out, command="validate",
                    manifest=manifest_name("" if name == "report" else name)) as rs:
        params, rider_spec, rte = inputs.fastest_ride()
        inputs.echo_fastest_ride(params, rider_spec)  # accepted: a refusal prints nothing
        # both methods and the report (CasADi, numba, matplotlib) once the inputs are checked
        from ebike_ocp.report.validation import summary_rows, write_validation
        from ebike_ocp.studies.validation import run_validation

        cmd = "ebike-ocp validate" + (f" {inputs.route}" if inputs.route else "") + f" --out {out}"
        if inputs.rider:
            cmd += f" --rider {inputs.rider}"
        if fig_dir:
            cmd += f" --fig-dir {fig_dir}"
        if name != "report":
            cmd += f" --name {name}"
        announce_kernel_compilation()
        with stage_progress() as progress:
            steps: list[str] = []

            def log(msg: str) -> None:
                # a logged step ends when the next begins: its bar is then filled, not at 0 %
                if steps:
                    progress(steps[-1], 1, 1)
                steps.append(msg)
                progress(msg, 0, 1)

            val = run_validation(
                rte, params,
                log=log,
                dp_progress=lambda label: (
                    lambda stage, done, total: progress(f"DP {label}: {stage}", done, total)
                ),
                command=cmd,
            )
            if steps:
                progress(steps[-1], 1, 1)
        paths = write_validation(val, rs.dir, fig_dir=fig_dir, name=name)
    typer.echo(
        f"{val.route}: NLP {format_duration(val.nlp.travel_time_s)}, "
        f"DP {format_duration(val.dp.travel_time_s)}, gap {100 * val.gap:+.3f} %"
    )
    for row in summary_rows(val):
        typer.echo("  DP " + "  ".join(row))
    for note in val.notes:
        typer.echo(f"note: {note}")
    typer.echo(echo_written([rs.final(p) for p in paths.values()]))
