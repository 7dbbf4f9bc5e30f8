"""``ebike-ocp optimize``: the minimum-time plan over a route (collocation NLP + IPOPT)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from ebike_ocp.cli import app
from ebike_ocp.cli.common import echo_inputs, intensity_line, steps_line
from ebike_ocp.cli.feedback import set_quiet, working
from ebike_ocp.cli.groups import option_group, option_groups
from ebike_ocp.cli.options import OutOption, QuietOption, RideInputs, SocFinalOption
from ebike_ocp.cli.plan_run import PlanRunOptions
from ebike_ocp.errors import InputError
from ebike_ocp.io.atomic import result_set
from ebike_ocp.ocp.budget import DEFAULT_MAX_MEMORY_MB, check_nlp_budget
from ebike_ocp.ocp.settings import OcpSettings

if TYPE_CHECKING:
    from ebike_ocp.plan.goal import RideGoal



@option_group
@dataclass(frozen=True)
class GoalOptions:
    """The ride goal's options: the goal (the fastest ride, ``--target-time`` or ``--effort``)
    and its intensity bounds (:meth:`ebike_ocp.plan.goal.RideGoal.from_options`)."""

    target_time: Annotated[str, typer.Option(
        "--target-time", help="Goal: the least rider effort (work) finishing within H:MM:SS (exit "
                              "3 with the fastest time if it cannot be made).")] = None
    effort: Annotated[float, typer.Option(
        "--effort", help="Goal: the fastest ride using at most this fraction (0-1] of the rider's "
                         "capacity (W' use <= X and mean power <= X of his power for the ride's "
                         "duration; docs/goals.md).")] = None
    target_if: Annotated[float, typer.Option(
        "--target-if", help="Bound: intensity factor NP / FTP at most X (with the fastest ride or "
                            "--target-time).")] = None
    target_tss: Annotated[float, typer.Option(
        "--target-tss", help="Bound: training stress score at most N (100 x hours x IF^2).")] = None
    easy_start: Annotated[str, typer.Option(
        "--easy-start", help="Bound: the first H:MM of the ride at most --easy-start-share x "
                             "FTP.")] = None
    easy_start_share: Annotated[float, typer.Option(
        "--easy-start-share", help="The easy start's share of FTP (default 0.75, the top of the "
                                   "endurance zone).")] = None

    def goal(self, soc_final: float | None) -> RideGoal:
        """The goal, with the lower bound ``soc_final`` on the final SOC (None: none)."""
        from ebike_ocp.plan.goal import RideGoal

        return RideGoal.from_options(
            self.target_time, self.effort, soc_final, target_if=self.target_if,
            target_tss=self.target_tss, easy_start=self.easy_start,
            easy_start_share=self.easy_start_share)


# optimize's own options
_AssistMode = Annotated[str, typer.Option(
    "--assist-mode", help="For a bike with assist modes: a mode name for the whole ride, or "
                          "auto (a mode per section).")]
_Dx = Annotated[float, typer.Option(
    "--dx", help="Mesh step, metres.")]
_Degree = Annotated[int, typer.Option(
    "--degree", help="Collocation points per interval.")]
_Scheme = Annotated[str, typer.Option(
    "--scheme", help="radau or legendre.")]
_MaxMemoryMb = Annotated[float, typer.Option(
    "--max-memory-mb", help="Refuse an NLP whose memory estimate exceeds this, MB.")]
_Accurate = Annotated[bool, typer.Option(
    "--accurate", help="Refine the mesh wherever a held control's ride ends off the plan's speed, "
                       "from a uniform first mesh, every refined mesh solved whole (not in "
                       "windows), and measure what the secondary criterion costs (the last "
                       "0.2 % of travel time, at many times the cost).")]
_FromRide = Annotated[Path, typer.Option(
    "--from-ride", help="A partial ride (GPX or FIT with positions) of this route: plan the rest "
                        "from where it ends, the rider's fatigue from its power (fresh without), "
                        "the plan's distances the route's.")]
_Soc = Annotated[float, typer.Option(
    "--soc", help="The battery's state of charge (0-1) at the start: with --from-ride, where the "
                  "ride ends (default the file's).")]


@app.command()
@option_groups
def optimize(
    *,
    inputs: RideInputs,
    goal_options: GoalOptions,
    assist_mode: _AssistMode = None,
    dx: _Dx = 125.0,
    soc_final: SocFinalOption = None,
    degree: _Degree = 2,
    scheme: _Scheme = "radau",
    out: OutOption = Path("out"),
    max_memory_mb: _MaxMemoryMb = DEFAULT_MAX_MEMORY_MB,
    plan_run: PlanRunOptions,
    accurate: _Accurate = False,
    from_ride: _FromRide = None,
    soc: _Soc = None,
    quiet: QuietOption = False,
) -> None:
    """Solve for the ride goal (default the fastest ride); write plan.csv, summary.json and
    plan.png into OUT."""
    set_quiet(quiet)
    if soc is not None and not 0.0 <= soc <= 1.0:  # an option: refused before any output
        raise InputError(f"--soc must lie in [0, 1], got {soc:g}")
    plan_run.check(out, "nlp")
    chosen = {"dx_m": dx, "degree": degree, "scheme": scheme, "soc_final_min": soc_final,
              "max_memory_mb": max_memory_mb}
    settings = OcpSettings.accurate(**chosen) if accurate else OcpSettings(**chosen)
    goal = goal_options.goal(soc_final)
    with result_set(out, command="optimize") as rs:
        params, rider_spec = inputs.params_and_rider()
        if assist_mode is not None:
            params = params.replace(motor={"assist_mode": assist_mode})
        header = (params, goal, rider_spec)  # the rider as given, before a refit
        goal = _with_riders_ftp(goal, params, from_ride)  # before a refit of the rider
        rte, params, ride, whole, ride_lines = _start_from(inputs.load_route(), params,
                                                           from_ride, soc)
        day = plan_run.read(rte, params)
        check_nlp_budget(rte.total_distance_m, settings.dx_m, settings.degree,
                         max_memory_mb=max_memory_mb)
        # the inputs are accepted: what is planned, on stdout (a refusal above prints nothing)
        echo_inputs(*header)
        for line in ride_lines:
            typer.echo(line)
        from ebike_ocp.ocp.goals import solve_goal  # the solver: once the inputs are checked

        with working(f"solving the NLP over {rte.name} (IPOPT)"):
            # InfeasibleError in words if the goal cannot be met
            result, windy = day.ride(params, lambda r: solve_goal(r, params, settings, goal),
                                     lambda res: res.plan)
        plan = result.plan
        if ride is not None:
            plan, rte = ride.continue_plan(plan, whole), whole
        files = day.write(plan, windy, rs, rider_spec, params, route=rte)
    _report(files.summary, ride)
    files.echo(rs.final)


def _with_riders_ftp(goal: Any, params: Any, from_ride: Path | None) -> Any:
    """``goal`` with its intensity bounds divided by the rider's FTP (of ``params``, before
    --from-ride refits the rider to continue his long-ride decline: a lower CP at the rest's
    start, the same rider and FTP); unchanged without --from-ride or intensity bounds."""
    caps = goal.intensity
    if from_ride is None or caps is None or not caps.active:
        return goal
    from ebike_ocp.plan.goal import intensity_ftp_w

    return dataclasses.replace(goal, intensity=dataclasses.replace(
        caps, ftp_w=intensity_ftp_w(params)))


def _start_from(rte: Any, params: Any, from_ride: Path | None, soc: float | None
                ) -> tuple[Any, Any, Any, Any, list[str]]:
    """What to plan: (the route, the parameters, the partial ride, the whole route, the
    ride's lines to print). With --from-ride the rest of the route from where the ride ends,
    its rider's fatigue and SOC; else the route, with --soc (checked in [0, 1]) the battery's
    state of charge at the start."""
    if from_ride is not None:
        from ebike_ocp.cli.from_ride import rest_from_ride

        return rest_from_ride(rte, params, from_ride, soc)
    if soc is not None:
        params = params.replace(initial={"soc": soc})
    return rte, params, None, rte, []


def _pass_notes(s: dict) -> list[str]:
    """What the passes' summary says a reader should know: a refinement stopped by its
    budget, a terrain first mesh that failed and was solved again on the uniform one."""
    notes = [s["mesh_refinement_stopped"]] if "mesh_refinement_stopped" in s else []
    fb = s.get("first_mesh_fallback")
    if fb is not None:
        notes.append(f"the terrain first mesh did not converge (IPOPT {fb['return_status']}, "
                     f"{fb['iterations']} iterations, {fb['solve_time_s']:.0f} s): solved "
                     "again on the uniform mesh from the initial guess")
    return notes


def _report(s: dict, ride: Any = None) -> None:
    """The lines of the plan's summary ``s`` on stdout (``ride``: the partial ride of
    --from-ride, whose finish is told)."""
    from ebike_ocp.plan.status import status_label
    from ebike_ocp.support.durations import format_duration

    refined = s.get("mesh_refinement", [])
    mesh = (f"dx {s['distance_m'] / s['n_intervals']:.1f} m ({s['n_intervals']} intervals)"
            if len(refined) <= 1 else
            f"dx {s['distance_m'] / refined[0]['n_intervals']:.1f} m refined to "
            f"{s['n_intervals']} intervals (down to {s['min_dx_m']:.1f} m) where the ride "
            "showed a defect")
    typer.echo(
        f"{s['route']}: {s['distance_m'] / 1000:.1f} km, {s['climbing_m']:.0f} m climbing, {mesh}"
    )
    typer.echo(
        f"status {s.get('optimality') or status_label(s['status'])} (IPOPT {s['solver_status']}, "
        f"{s.get('iterations_total', s['iterations'])} iterations, "
        f"constraint violation {s['constraint_violation']:.1e})"
    )
    for note in _pass_notes(s):
        typer.echo(f"note: {note}")
    sec = s.get("secondary_criterion", {})
    if "time_cost_s" in sec:
        typer.echo(
            f"least battery energy, then rider work, where the time is indifferent: costs "
            f"{sec['time_cost_s']:.2f} s; {s['assist_while_braking_intervals']} intervals "
            f"assist while braking, {s['brake_energy_wh']:.1f} Wh braked"
        )
    typer.echo(
        f"travel time {format_duration(s['travel_time_s'])}  "
        f"final SOC {100 * s['final_soc']:.1f} %  max SOF {100 * s['max_sof']:.1f} %"
    )
    typer.echo(
        f"rider work {s['rider_work_wh']:.0f} Wh  battery used {s['battery_used_wh']:.0f} Wh"
        + (f"  (the fastest ride: {format_duration(s['fastest_time_s'])}, rider work "
           f"{s['fastest_rider_work_wh']:.0f} Wh)" if "fastest_rider_work_wh" in s else "")
    )
    if ride is not None:
        from ebike_ocp.cli.from_ride import echo_finish

        echo_finish(ride, s["travel_time_s"])
    if "np_w" in s:  # a coach's figures (ebike_ocp.metrics.intensity), and whether it is all-out
        typer.echo(intensity_line(s))
    steps = steps_line(s)  # can a rider follow it (ebike_ocp.metrics.followable)
    if steps is not None:
        typer.echo(steps)
    ig = s.get("intensity_goal")
    if ig is not None:  # --target-if / --target-tss / --easy-start: kept, computed on 1 s
        typer.echo(
            f"intensity goal ({s['goal']['description'][len('goal '):]}): NP {ig['np_w']:.1f} W "
            f"(the NLP's bound {ig['np_bound_w']:.1f} W), IF {ig['intensity_factor']:.3f}, "
            f"TSS {ig['tss']:.1f}"
            + (f", easy start max {ig['easy_start_max_power_w']:.0f} W <= "
               f"{ig['easy_start_cap_w']:.0f} W" if "easy_start_cap_w" in ig else "")
            + f"; {'kept' if ig['ok'] else 'NOT kept'}"
            + ("" if ig["binding"] else " (the plan without the bounds already keeps them)"))
    eb = s.get("effort_bound")
    if eb is not None:  # --effort: what the bound means for this rider, and that it holds
        pd = eb.get("power_for_duration_w")
        typer.echo(
            f"effort {eb['effort']:.0%} ({eb['meaning']}): max SOF {eb['max_sof']:.3f} "
            f"(<= {eb['sof_max']:.3f})"
            + (f", mean rider power {eb['mean_rider_power_w']:.0f} W = "
               f"{eb['mean_power_over_power_for_duration']:.3f} x {pd:.0f} W, his power for "
               f"{format_duration(s['travel_time_s'])}" if pd is not None else "")
            + f"; bound {'kept' if eb['ok'] else 'NOT kept'}"
        )
    passes = len(s.get("mesh_refinement", [])) or 1
    typer.echo(  # every pass of the mesh refinement, not only the last one's
        f"build {s.get('build_time_total_s', s['build_time_s']):.2f} s  solve "
        f"{s.get('solve_time_total_s', s['solve_time_s']):.2f} s"
        + (f" ({passes} mesh passes)" if passes > 1 else "")
    )
