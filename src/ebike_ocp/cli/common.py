"""Argument helpers shared by the commands.

Light at import (the parameter sets and the rider presets only): the route loader, the goals
and the feasibility check (NumPy, the model) are imported when a command calls them, so that
``--help`` and a refused argument cost no solver import.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from ebike_ocp.errors import InfeasibleError, InputError
from ebike_ocp.params import (
    Params,
    describe_ebike,
    get_parameter_set,
    load_params,
    with_ebike,
)
from ebike_ocp.params.riders import DEFAULT_RIDER, RIDER_PRESETS, RiderSpec, load_rider

if TYPE_CHECKING:
    from ebike_ocp.plan.goal import RideGoal
    from ebike_ocp.routes import Route


def resolve_route(route: str | None) -> Route:
    """The route named on the command line (a file or a bundled name); default the century.

    An empty argument is an error, not the default: ``ebike-ocp optimize "$ROUTE"`` with an
    unset variable must not silently solve the century.
    """
    from ebike_ocp.routes.bundled import DEFAULT_ROUTE, resolve_route_path

    if route is None:
        route = DEFAULT_ROUTE
    if not route.strip():
        raise InputError("the route argument is empty; give a route file or a bundled name")
    resolve_route_path(route)  # a missing route: refused before the readers (NumPy) load
    from ebike_ocp.routes.loader import load_route

    return load_route(route)


def resolve_params(params_file: Path | None, base: str | Params = "paper",
                   ebike: str | None = None) -> Params:
    """The named set ``base`` (or the parameters ``base``: a plan's own), with the e-bike
    class ``ebike`` (a name or a TOML file), then the overrides of ``params_file`` (None: the
    set as is)."""
    if params_file is not None and str(params_file) in ("", "."):
        raise InputError("--params: empty path; give a TOML file")
    if ebike is not None and not str(ebike).strip():
        raise InputError("--ebike: empty; give an e-bike class or a TOML file")
    start = get_parameter_set(base) if isinstance(base, str) else base
    return load_params(params_file, base=with_ebike(start, ebike))


def echo_written(paths: list[Path] | tuple[Path, ...]) -> str:
    """The 'wrote ...' line of a command."""
    return f"wrote {', '.join(str(p) for p in paths)}"


def check_speed_floor(route: Route, params: Params) -> None:
    """InfeasibleError (exit 3) before any solve if no ride can hold the minimum speed on some
    stretch of the route (:mod:`ebike_ocp.checks.feasibility`)."""
    from ebike_ocp.checks.feasibility import speed_floor_shortfall

    short = speed_floor_shortfall(route, params)
    if short is not None:
        raise InfeasibleError(short.describe(params))


EBIKE_HELP = (
    "E-bike class (paper, eu-pedelec, us-class-1, us-class-2, us-class-3, s-pedelec) or a "
    "TOML file of motor and battery tables; default: the paper's bike."
)


def echo_inputs(params: Params, goal: RideGoal | str | None, rider: RiderSpec) -> None:
    """The first lines of a riding command's output: which bike, which goal (a
    :class:`~ebike_ocp.plan.goal.RideGoal` or its line; None: no line) and which rider."""
    typer.echo(describe_ebike(params))
    if goal is not None:
        typer.echo(goal if isinstance(goal, str) else goal.describe())
    typer.echo(rider.headline())


RIDER_HELP = (
    f"The rider: a preset ({', '.join(RIDER_PRESETS)}) or a rider TOML file (see 'ebike-ocp "
    f"rider show'); default {DEFAULT_RIDER} (paper: the paper's rider, as in the paper)."
)


def resolve_rider_params(
    params_file: Path | None, rider: str | None, base: str | Params = "paper",
    ebike: str | None = None,
) -> tuple[Params, RiderSpec]:
    """The parameters with the e-bike class of ``--ebike`` and the rider of ``--rider``.
    Without ``--rider`` the default preset rides, unless the parameter file sets the rider
    itself (its [rider] table then stands)."""
    params = resolve_params(params_file, base=base, ebike=ebike)
    if rider is None and sets_the_rider(params_file, params, base):
        spec = RiderSpec.of(params.rider, f"rider of {params_file}",
                            {"all": f"the [rider] table of {params_file}"})
        return params, spec
    spec = load_rider(rider)
    return spec.apply(params), spec


def sets_the_rider(params_file: Path | None, params: Params, base: str | Params) -> bool:
    """The parameter file has a [rider] table (even one that only names the model, whose
    values are then the base set's: ``[rider] model = "force-fatigue"`` is the paper's
    rider), or its rider differs from the base set's."""
    if params_file is None:
        return False
    from ebike_ocp.params.toml_file import read_toml

    start = get_parameter_set(base) if isinstance(base, str) else base
    return "rider" in read_toml(params_file, "parameter file") or params.rider != start.rider


def attach_rider(summary: dict, spec: RiderSpec, params: Params, ride_s: float) -> None:
    """Add summary.json's ``rider`` (model, parameters, power-duration curve)."""
    from ebike_ocp.riders.summary import rider_summary

    summary["rider"] = rider_summary(spec, params, ride_s)


def steps_line(s: dict, *, how: bool = False) -> str | None:
    """One line of a plan's rider-power steps (``metrics.followable``), or None without;
    ``how``: where the plan is limited, how the method applied the limits (the DP chooses
    among its candidates, the NLP enforces them)."""
    r = s.get("rider_power_steps")
    if r is None:
        return None
    fig = (f"rider power: {r['jumps_over_step']} jumps over {r['step_w']:.0f} W between rows "
           f"of steady grade, {r['zero_rows_on_climbs']} rows coasting on climbs")
    if not r["limited"]:
        return fig + " (not limited: --followable for a plan a rider can follow)"
    return fig + (f" ({r['how']})" if how else "")


def heat_line(s: dict[str, Any]) -> str | None:
    """A ridden plan's motor heat (``metrics.motor_heat``'s figures of the simulator's
    windings: ``simulate``, ``mpc``) where it reached the drive's derate onset or the drive
    derated the assist; else None."""
    heat = s.get("motor_heat")
    derated = s.get("counters", {}).get("motor_derated_steps", 0)
    if heat is None or not (heat["exceeds_derate"] or derated):
        return None
    return (f"motor heat: {s['motor_temp_max_c']:.1f} degC at most, above the drive's derate "
            f"onset ({s['motor_temp_limit_c']:.0f} degC) for "
            f"{heat['time_above_derate_s'] / 60:.1f} min (down to "
            f"{heat['least_derate_factor']:.0%} of peak); the drive derated the assist on "
            f"{derated} steps ({derated * s['dt_s'] / 60:.1f} min)")


def intensity_line(s: dict) -> str:
    """One line of a plan's intensity: NP, IF, TSS, VI, work, and the effort statement."""
    fig = (f"intensity: NP {s['np_w']:.0f} W"
           + (f", IF {s['intensity_factor']:.2f}, TSS {s['tss']:.0f}"
              if "intensity_factor" in s else "")
           + f", VI {s['variability_index']:.2f}, work {s['rider_work_kj']:.0f} kJ")
    block = s.get("intensity", {})
    note, statement = block.get("note"), block.get("statement")
    return fig + (f" ({note})" if note else "") + (f"; {statement}" if statement else "")


def checked_text_and_figure(out: Path | None, figure: Path | None) -> Path | None:
    """``--out`` (a file) and ``--figure`` (default: beside ``--out``, .png) checked before
    any work (InputError: a folder, a parent that is a file, a folder that cannot be
    written); the figure's path (None: no figure)."""
    from ebike_ocp.io.atomic import check_output_file

    fig_path = figure if figure is not None else (out.with_suffix(".png") if out else None)
    for path, option in ((out, "--out"), (fig_path, "--figure")):
        if path is not None:
            check_output_file(path, option)
    return fig_path


def write_text_and_figure(out: Path | None, text: str, fig_path: Path | None,
                          fig: Any) -> list[Path]:
    """Write the text file and the matplotlib figure (PNG), each atomically, the text only
    once the figure is drawn into its temporary file (a failing figure leaves neither); the
    paths written."""
    from ebike_ocp.io.atomic import atomic_path, write_text_atomic

    written = []
    if fig_path is None:
        if out is not None:
            write_text_atomic(out, text)
            written.append(out)
        return written
    with atomic_path(fig_path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
        if out is not None:
            write_text_atomic(out, text)
            written.append(out)
    return [*written, fig_path]
