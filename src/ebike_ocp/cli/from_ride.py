"""``optimize --from-ride``: the rest of the route planned from where a partial ride ends."""

from __future__ import annotations

from pathlib import Path

import typer

from ebike_ocp.params import Params
from ebike_ocp.ride.replan import RideState
from ebike_ocp.routes import Route
from ebike_ocp.support.durations import format_duration


def rest_from_ride(route: Route, params: Params, ride_file: Path, soc: float | None
                   ) -> tuple[Route, Params, RideState, Route, list[str]]:
    """The rest of ``route``, its parameters, the ride's state, the whole route and the
    state's lines to print (:func:`ride_lines`; printed by the caller once all the inputs are
    accepted, so that a refusal prints nothing on stdout)."""
    from ebike_ocp.ride.recording import read_recording
    from ebike_ocp.ride.replan import replan_inputs

    rec = read_recording(ride_file)
    rest, p_rest, state = replan_inputs(route, params, rec, soc)
    return rest, p_rest, state, route, ride_lines(route, rest, state, ride_file)


def ride_lines(route: Route, rest: Route, state: RideState, ride_file: Path) -> list[str]:
    """The partial ride's lines: where it was, the state the rest starts in, the long-ride
    decline continued, the notes."""
    sof_how = ("assumed fresh: no power recorded" if state.mean_power_w is None else
               "from its power, capped at 1: see the note" if state.sof_capped else
               "from its power")
    lines = [
        f"from the ride {ride_file.name}: km {state.ridden_from_m / 1000:.1f}-"
        f"{state.ridden_to_m / 1000:.1f} of {route.name} (median {state.median_offset_m:.0f} m "
        f"from it), elapsed {format_duration(state.elapsed_s)}, moving "
        f"{format_duration(state.moving_s)}"
        + (f", mean power {state.mean_power_w:.0f} W" if state.mean_power_w is not None else ""),
        f"the rest from km {state.ridden_to_m / 1000:.1f}: {rest.total_distance_m / 1000:.1f} km; "
        f"start at {state.v_mps * 3.6:.1f} km/h, SOF {state.sof:.3f} ({sof_how}), SOC "
        f"{100 * state.soc:.1f} % ({state.soc_source})"]
    d = state.decline
    if d:
        lines.append(
            f"long-ride decline continued from {format_duration(d['elapsed_s'])}: CP "
            f"{d['cp_at_ride_end_w']:.0f} W now, {d['cp_at_horizon_w']:.0f} W "
            f"{format_duration(d['horizon_s'])} later (refitted rider CP {d['fitted_cp_w']:.1f} W,"
            f" A {d['fitted_decline_w']:.2f} W, onset {d['fitted_decline_onset_s']:.0f} s; "
            f"within {d['max_cp_error_w']:.1f} W)")
    return lines + [f"note: {note}" for note in state.notes]


def echo_finish(state: RideState, travel_time_s: float) -> None:
    """The predicted finish: the ride's elapsed time and the plan's; the decline's error."""
    from ebike_ocp.ride.replan import decline_error_w

    if state.decline:
        typer.echo(f"the refitted decline over the plan's {format_duration(travel_time_s)}: "
                   f"within {decline_error_w(state.decline, travel_time_s):.1f} W of CP(t)")
    typer.echo(f"finish at {format_duration(state.elapsed_s + travel_time_s)} elapsed (ridden "
               f"{format_duration(state.elapsed_s)} + the rest {format_duration(travel_time_s)})"
               "; the plan's distances are the route's")
