"""``ebike-ocp params``: print a parameter set as a TOML template."""

from __future__ import annotations

from pathlib import Path

import typer

from ebike_ocp.cli import app
from ebike_ocp.cli.common import (
    resolve_rider_params,
)
from ebike_ocp.cli.options import (
    EbikeOption,
    RiderOption,
)
from ebike_ocp.io.atomic import check_output_file, write_text_atomic
from ebike_ocp.params import PARAMETER_SETS, params_to_toml


@app.command("params")
def params_command(
    base: str = typer.Option(
        "paper", "--set", help=f"Named parameter set: {', '.join(PARAMETER_SETS)}."
    ),
    params_file: Path = typer.Option(None, "--params", help="TOML overrides to apply first."),
    ebike: EbikeOption = None,
    rider: RiderOption = None,
    out: Path = typer.Option(None, "--out", help="Write to this file instead of printing."),
) -> None:
    """Print (or write) every parameter with its value and source, as a TOML file to edit:
    the parameters a command given the same --set, --params, --ebike and --rider rides with
    (the rider of --rider, else the commands' default rider, else that of --params)."""
    if out is not None:
        check_output_file(out, "--out")
    params, spec = resolve_rider_params(params_file, rider, base=base, ebike=ebike)
    text = params_to_toml(params, rider_sources=spec.sources)
    if out is None:
        typer.echo(text, nl=False)
    else:
        write_text_atomic(out, text)
        typer.echo(f"wrote {out}")
