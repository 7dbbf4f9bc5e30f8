"""``ebike-ocp rider``: fit a critical-power rider to activity files; list the presets."""

from __future__ import annotations

from pathlib import Path

import typer

from ebike_ocp.cli import rider_app
from ebike_ocp.cli.common import checked_text_and_figure, write_text_and_figure
from ebike_ocp.errors import InputError
from ebike_ocp.io.json_text import json_text
from ebike_ocp.params.riders import RIDER_PRESETS, rider_to_toml


@rider_app.command("fit")
def fit_command(
    ride_files: list[Path] = typer.Argument(..., help="FIT or TCX activity files with power."),
    out: Path = typer.Option(None, "--out", help="Write the rider file here (TOML)."),
    figure: Path = typer.Option(
        None, "--figure", help="Write the curve-against-data figure here (default: beside --out)."
    ),
    mass_kg: float = typer.Option(
        None, "--mass", help="Rider mass, kg (default: the FIT profile's weight, else 75)."),
    name: str = typer.Option("me", "--name", help="The rider's name in the file."),
    force: bool = typer.Option(
        False, "--force", help="Write a fit that is refused (exit 3), with the warnings kept "
        "in the file."),
) -> None:
    """Fit CP, W' and P_max to the files' mean-maximal power (5 s-30 min; the long-ride term
    assumed); print each figure as fitted, lower bound, not determined or assumed with the
    reason, beside the files' own FTP and weight; write the rider file and figure. A fit on a
    bound, with an rms over 5 %, or from files that disagree is refused (exit 3) unless
    --force."""
    from ebike_ocp.errors import InfeasibleError
    from ebike_ocp.report.rider_fit import plot_rider_fit
    from ebike_ocp.riders.activity import read_activity
    from ebike_ocp.riders.fit import ASSUMED, fit_rider

    if mass_kg is not None and not 20.0 <= mass_kg <= 250.0:
        raise InputError(f"--mass must lie in [20, 250] kg, got {mass_kg:g}")
    fig_path = checked_text_and_figure(out, figure)  # before any work: nothing half written
    activities = [read_activity(p) for p in ride_files]
    mass, mass_label = _mass_of(activities, mass_kg)
    fit = fit_rider(activities, mass_kg=mass)
    fit.labels["mass_kg"] = mass_label
    lines = _activity_lines(activities) + _fit_lines(fit)
    if fit.refusals and not force:
        typer.echo("\n".join(lines))
        raise InfeasibleError("rider fit refused (nothing written; --force writes it with "
                              "the warning): " + "; ".join(fit.refusals))
    lines += [f"WARNING (--force): {r}" for r in fit.refusals]
    spec = fit.spec(name, forced=bool(fit.refusals))
    text = rider_to_toml(spec, comments={"mass_kg": f"{mass_label[0]}: {mass_label[1]}"}
                         if mass_label[0] == ASSUMED else None)
    fig = plot_rider_fit(fit)
    lines += [f"wrote {p}" for p in write_text_and_figure(out, text, fig_path, fig)]
    typer.echo("\n".join(lines))


def _mass_of(activities: list, mass_kg: float | None) -> tuple[float, tuple[str, str]]:
    """The rider's mass, kg, and its label: --mass, else the FIT profile's weight, else 75."""
    if mass_kg is not None:
        return mass_kg, ("given", "--mass")
    for a in activities:
        if 20.0 <= a.profile.get("mass_kg", 0.0) <= 250.0:
            return a.profile["mass_kg"], ("given", f"{a.path.name}: the FIT user profile's "
                                                   "weight")
    return 75.0, ("assumed", "not in the activity files: set your own (--mass)")


def _activity_lines(activities: list) -> list[str]:
    from ebike_ocp.support.durations import format_duration

    lines = []
    for a in activities:
        lines.append(
            f"{a.path.name}: {format_duration(a.duration_s)} elapsed, "
            f"{format_duration(a.moving_s)} moving, {a.n_samples} power samples, mean "
            f"{a.mean_moving_power_w:.0f} W over moving time, max {a.power_w.max():.0f} W")
        lines.append(f"  moving: {a.moving_rule}")
        lines += [f"  {n}" for n in a.notes]
        prof = a.profile
        if prof:
            src = prof.get("profile_sources", {})
            bits = [f"FTP {prof['ftp_w']:.0f} W ({src.get('ftp_w')})" if "ftp_w" in prof
                    else "", f"weight {prof['mass_kg']:.1f} kg" if "mass_kg" in prof else "",
                    "power zones (upper limits) " + ", ".join(f"{z:.0f}" for z in
                                                              prof["power_zones_w"]) + " W"
                    if prof.get("power_zones_w") else ""]
            lines.append("  the file's own profile: " + "; ".join(b for b in bits if b))
    return lines


def _fit_lines(fit) -> list[str]:
    r, se, lab = fit.rider, fit.std_errors, fit.labels
    lines = [
        f"CP      {r.cp_w:7.0f} W   +- {se['cp_w']:.0f}   {lab['cp_w'][0]}: {lab['cp_w'][1]}",
        f"W'      {r.w_prime_j / 1000:7.1f} kJ  +- {se['w_prime_j'] / 1000:.1f}   "
        f"{lab['w_prime_j'][0]}: {lab['w_prime_j'][1]}",
        f"P_max   {r.p_max_w:7.0f} W   +- {se['p_max_w']:.0f}   "
        f"{lab['p_max_w'][0]}: {lab['p_max_w'][1]}",
        f"A       {r.decline_w:7.1f} W   {lab['decline_w'][0]}: {lab['decline_w'][1]}",
        f"B       {r.late_decline_w:7.1f} W   {lab['late_decline_w'][0]}: "
        f"{lab['late_decline_w'][1]}",
        f"mass    {r.mass_kg:7.1f} kg  {lab['mass_kg'][0]}: {lab['mass_kg'][1]}",
    ]
    if fit.per_file_cp_w:
        lines.append("each file alone: " + ", ".join(f"{k} CP {v:.0f} W"
                                                     for k, v in fit.per_file_cp_w.items()))
    lines.append(f"residuals (data - model) at {fit.durations_s.size} durations of the fit "
                 f"window (5 s-30 min): rms {fit.rms_residual_pct:.1f} %")
    n = fit.durations_s.size
    rows = sorted({*range(0, n, max(1, n // 12)), n - 1})
    for i in rows:
        d, m, res = fit.durations_s[i], fit.mmp_w[i], fit.residuals_w[i]
        lines.append(f"  {d:6.0f} s  data {m:6.0f} W  model {m - res:6.0f} W  "
                     f"{100 * res / (m - res):+5.1f} %")
    return lines + [f"note: {s}" for s in fit.statements]


@rider_app.command("list")
def list_command() -> None:
    """The rider presets with their figures and sources."""
    for spec in RIDER_PRESETS.values():
        typer.echo(spec.headline())
        for key, src in spec.sources.items():
            typer.echo(f"  {key}: {src}")


@rider_app.command("show")
def show_command(
    rider: str = typer.Argument(..., help="A preset name or a rider TOML file."),
    as_json: bool = typer.Option(
        False, "--json", help="Print the rider as JSON: its parameters, cp_w, and its curve "
        "as power_duration, [seconds, watts] pairs from 1 s to 24 h."),
) -> None:
    """Check a rider (preset or file) and print its figures, sources and power-duration curve."""
    from ebike_ocp.model import rider_model
    from ebike_ocp.params import Params
    from ebike_ocp.params.riders import load_rider

    spec = load_rider(rider)
    # every rider model states its curve (RiderModel.fresh_power_for_duration_w); the
    # paper's rider's is at the preferred cadence, capped by P_max
    p = spec.apply(Params())
    model = rider_model(p)
    try:
        curve = [(t, model.fresh_power_for_duration_w(t)) for t in SHOW_DURATIONS_S]
    except NotImplementedError:  # a model that states no curve
        curve = []
    if as_json:
        out = spec.to_dict()
        out["cp_w"] = (spec.cp.cp_w if spec.cp is not None else float(
            model.sustainable_power_w(p.drivetrain.preferred_cadence_radps)))
        out["power_duration"] = [[float(t), round(float(w), 2)] for t, w in curve]
        typer.echo(json_text(out, indent=1))
        return
    typer.echo(spec.headline())
    for key, src in spec.sources.items():
        typer.echo(f"  {key}: {src}")
    for note in spec.notes:
        typer.echo(f"  note: {note}")
    if not curve:
        return
    at = dict(curve)
    points = ((5, "5 s"), (60, "1 min"), (300, "5 min"), (1200, "20 min"), (3600, "1 h"),
              (14400, "4 h"), (28800, "8 h"), (86400, "24 h"))
    typer.echo("  power-duration: " + ", ".join(f"{label} {at[t]:.0f} W" for t, label in points))


# rider show's curve, s: 1 s to 24 h, about three points a decade and the durations coaches quote
SHOW_DURATIONS_S = (1, 2, 5, 10, 20, 30, 60, 120, 180, 300, 600, 720, 1200, 1800, 3600, 5400,
                    7200, 10800, 14400, 18000, 21600, 28800, 36000, 43200, 57600, 72000, 86400)
