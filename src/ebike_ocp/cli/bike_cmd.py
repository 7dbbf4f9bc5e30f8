"""``ebike-ocp bike fit``: CdA and Crr from rides with power (Chung's virtual elevation)."""

from __future__ import annotations

from pathlib import Path

import typer

from ebike_ocp.cli import CONTEXT, app
from ebike_ocp.cli.options import ParamsOption
from ebike_ocp.errors import InputError
from ebike_ocp.io.json_text import json_text

bike_app = typer.Typer(help="The bike: fit its drag and rolling resistance to rides.",
                       no_args_is_help=True, context_settings=CONTEXT)
app.add_typer(bike_app, name="bike")


def drag_toml(fit, p, source: str) -> str:
    """A parameter file with the fitted drag: the frontal area kept, C_d = CdA / A."""
    area = p.bike.frontal_area_m2
    return "\n".join([
        "# ebike-ocp: CdA and Crr fitted by `ebike-ocp bike fit` (Chung's virtual elevation)",
        f"# from {source}; mass {fit.mass_kg:g} kg (rider and bike);",
        f"# CdA {fit.cda.value:.4f} m2 (95 % {fit.cda.interval(4)}),"
        f" Crr {fit.crr.value:.5f} (95 % {fit.crr.interval(5)}).",
        "# The model has C_d and A apart: A is kept and C_d = CdA / A.",
        "# Load with: ebike-ocp optimize --params THIS_FILE",
        "", "[bike]",
        f"frontal_area_m2 = {area!r}  # kept from the parameters the fit used",
        f"drag_coefficient = {fit.cda.value / area!r}  # CdA / A",
        f"rolling_resistance = {fit.crr.value!r}", ""])


@bike_app.command("fit")
def fit_command(
    ride_files: list[Path] = typer.Argument(..., help="FIT or GPX rides with power, speed "
                                            "or positions, and elevation."),
    mass_kg: float = typer.Option(..., "--mass", help="Rider and bike together, kg."),
    out: Path = typer.Option(None, "--out", help="Write a parameter file (TOML) with the "
                             "fitted drag here, and the figure beside it."),
    figure: Path = typer.Option(None, "--figure", help="The virtual-elevation figure (PNG; "
                                "default beside --out)."),
    params_file: ParamsOption = None,
    as_json: bool = typer.Option(False, "--json", help="Print the fit as JSON."),
) -> None:
    """Fit CdA and Crr by least squares of the virtual elevation against the recorded one,
    over laps and segments, leaving out stops, braking and wind-struck segments."""
    from ebike_ocp.cli.common import checked_text_and_figure, resolve_params, write_text_and_figure
    from ebike_ocp.report.after_ride import plot_virtual_elevation
    from ebike_ocp.ride.fit_drag import fit_drag
    from ebike_ocp.ride.recording import read_recording

    if not 30.0 <= mass_kg <= 300.0:
        raise InputError(f"--mass must lie in [30, 300] kg (rider and bike), got {mass_kg:g}")
    fig_path = checked_text_and_figure(out, figure)  # before any work
    p = resolve_params(params_file)
    fit = fit_drag([read_recording(f) for f in ride_files], mass_kg, p)
    text = drag_toml(fit, p, ", ".join(f.name for f in ride_files))
    write_text_and_figure(out, text, fig_path, plot_virtual_elevation(fit))
    if as_json:
        typer.echo(json_text(fit.as_dict()))
        return
    ex = ", ".join(f"{k.replace('_', ' ')} {v:.0f} s" for k, v in fit.excluded_s.items() if v)
    lines = [
        f"CdA  {fit.cda.value:.4f} m²  +- {fit.cda.se:.4f}  (95 %: {fit.cda.interval(4)}; "
        f"C_d {fit.cda.value / p.bike.frontal_area_m2:.3f} at A {p.bike.frontal_area_m2:g} m²)",
        f"Crr  {fit.crr.value:.5f}  +- {fit.crr.se:.5f}  (95 %: {fit.crr.interval(5)})",
        f"{fit.n_segments} segments, {fit.used_s / 60:.0f} of {fit.total_s / 60:.0f} min used"
        + (f" (left out: {ex})" if ex else "") + f"; virtual elevation rms {fit.rms_m:.2f} m",
        f"drivetrain efficiency {p.bike.drivetrain_efficiency:g}, air density "
        f"{p.environment.air_density_kgpm3:g} kg/m³, mass {mass_kg:g} kg",
        *(f"note: {n}" for n in fit.notes),
    ]
    written = [str(x) for x in (out, fig_path) if x is not None]
    if written:
        lines.append(f"wrote {', '.join(written)}")
    typer.echo("\n".join(lines))
