"""``ebike-ocp dp``: the reference plan by grid dynamic programming over (v, SOF, SOC)."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from ebike_ocp.cli import app
from ebike_ocp.cli.common import echo_inputs, steps_line
from ebike_ocp.cli.feedback import is_quiet, notice, progress_bar, set_quiet
from ebike_ocp.cli.groups import option_group, option_groups
from ebike_ocp.cli.options import OutOption, QuietOption, RideInputs, SocFinalOption
from ebike_ocp.cli.plan_run import PlanRunOptions
from ebike_ocp.dp.settings import DPSettings
from ebike_ocp.io.atomic import result_set

if TYPE_CHECKING:
    from ebike_ocp.params import Params
    from ebike_ocp.routes import Route

STAGE_LABELS = {
    "prepare": "transition tables",
    "backward": "backward pass (value function)",
    "forward": "forward pass (feedback ride)",
}


def kernel_compile_notice(settings: DPSettings | None = None) -> str | None:
    """A line to print when numba will compile a DP kernel now (no cache yet), else None: the
    kernels a backward pass with ``settings`` runs (``dp.backward_pass.kernels_for``: on a
    machine of 2 cores the one-thread kernel alone, whose cache the parallel one's does not
    stand for).

    The first DP run on a machine compiles for about 10-20 s before the first bar moves;
    numba caches the result beside the module (or under NUMBA_CACHE_DIR).
    """
    import numba

    from ebike_ocp.dp import kernel
    from ebike_ocp.dp.backward_pass import kernels_for

    cache_dir = numba.config.CACHE_DIR
    folder = Path(cache_dir) if cache_dir else Path(kernel.__file__).parent / "__pycache__"

    def ready(compiled: Any) -> bool:
        if compiled.signatures:
            return True  # already compiled in this process
        pattern = f"kernel.{compiled.py_func.__qualname__}-*.nbi"
        return folder.is_dir() and any(folder.rglob(pattern))

    if all(ready(k) for k in kernels_for(settings or DPSettings())):
        return None
    return ("compiling the DP kernels with numba (first run only, about 10-20 s; cached "
            "afterwards)")


def announce_kernel_compilation(settings: DPSettings | None = None) -> None:
    """Print :func:`kernel_compile_notice` on stderr when there is one (not with --quiet)."""
    if is_quiet():
        return
    text = kernel_compile_notice(settings)
    if text:
        notice(text)


@contextlib.contextmanager
def stage_progress(prefix: str = "") -> Iterator:
    """A rich progress bar per DP stage on stderr, with its ETA (none with --quiet); yields
    the DP's progress callback."""
    from rich.progress import TaskProgressColumn

    bar = progress_bar(TaskProgressColumn())
    tasks: dict[str, int] = {}

    def update(stage: str, done: int, total: int) -> None:
        if stage not in tasks:
            label = STAGE_LABELS.get(stage, stage)
            tasks[stage] = bar.add_task(f"{prefix}{label}", total=max(total, 1))
        bar.update(tasks[stage], completed=done, total=max(total, 1))

    with bar:
        yield update

@option_group
@dataclass(frozen=True)
class GridOptions:
    """The DP's grid and the drivetrain it rides (:class:`ebike_ocp.dp.settings.DPSettings`)."""

    dx: Annotated[float, typer.Option(
        "--dx", help="Stage length, metres (the DP's own; finer than the NLP's 125 m mesh)."
    )] = DPSettings().dx_m
    dv: Annotated[float, typer.Option(
        "--dv", help="Speed grid spacing, m/s (at most).")] = DPSettings().dv_mps
    dsof: Annotated[float, typer.Option(
        "--dsof", help="SOF grid spacing (at most).")] = DPSettings().dsof
    dsoc: Annotated[float, typer.Option(
        "--dsoc", help="SOC grid spacing (at most).")] = DPSettings().dsoc
    dp_rider: Annotated[float, typer.Option(
        "--dp-rider", help="Rider-power grid spacing, W (plus the powers around the sustainable "
                           "one and the fatigue limit).")] = DPSettings().dp_rider_w
    drivetrain: Annotated[str, typer.Option(
        "--drivetrain", help="Cadence model: smooth (as the NLP) or gears.")] = "smooth"

    def settings(self, *, soc_final: float | None, max_memory_mb: float | None,
                 threads: int | None = None) -> DPSettings:
        """The DP's settings: this grid, the lower bound on the final SOC, the memory cap and
        the kernel's threads (None: by the machine)."""
        return DPSettings(
            dx_m=self.dx, dv_mps=self.dv, dsof=self.dsof, dsoc=self.dsoc,
            dp_rider_w=self.dp_rider, drivetrain=self.drivetrain, soc_final_min=soc_final,
            max_memory_mb=max_memory_mb, threads=threads,
        )


# The DP's own options beside the grid (the table, the memory cap)
_SaveTable = Annotated[Path, typer.Option(
    "--save-table", help="Also write the value function (npz) for feedback use.")]
_Threads = Annotated[int, typer.Option(
    "--threads", help="Threads of the backward pass's kernel (default: one on a machine of "
                      "2 cores or fewer, where the other prepares the next stage; else "
                      "measured as it runs). On an idle 2-core machine whose vector units are "
                      "narrow (AVX2) 2 is about 30 % faster; on a loaded one it is slower.")]
_MaxMemory = Annotated[float, typer.Option(
    "--max-memory-mb", help="Refuse a grid whose memory estimate exceeds this, MB (default: "
                            "80 % of the memory available).")]


#: The plan's files (report.plan_files): --save-table may not take one of their names in
#: --out (the commit also refuses any other file of the set, such as an export's).
_PLAN_FILES = ("plan.csv", "summary.json", "track.csv", "plan.png")


@app.command()
@option_groups
def dp(
    *,
    inputs: RideInputs,
    grid: GridOptions,
    soc_final: SocFinalOption = None,
    out: OutOption = Path("out"),
    save_table: _SaveTable = None,
    max_memory_mb: _MaxMemory = None,
    threads: _Threads = None,
    plan_run: PlanRunOptions,
    quiet: QuietOption = False,
) -> None:
    """Solve by dynamic programming; write plan.csv, summary.json and plan.png into OUT."""
    set_quiet(quiet)
    from ebike_ocp.plan.goal import RideGoal

    plan_run.check(out, "dp")
    settings = grid.settings(soc_final=soc_final, max_memory_mb=max_memory_mb,
                             threads=threads)
    extras = {"table": save_table} if save_table is not None else {}
    with result_set(out, extras=extras, extra_options={"table": "--save-table"},
                    command="dp", result_files=_PLAN_FILES) as rs:
        params, rider_spec = inputs.params_and_rider()
        day = plan_run.read(inputs.load_route(), params)
        _check_memory(day.route, params, settings)
        # the inputs are accepted: what is planned, on stdout (a refusal above prints nothing)
        echo_inputs(params, RideGoal(soc_final=soc_final), rider_spec)
        from ebike_ocp.dp import STAGES, solve_route_dp  # numba: once the inputs are checked

        assert set(STAGE_LABELS) == set(STAGES)
        announce_kernel_compilation(settings)
        with stage_progress() as progress:
            result, windy = day.ride(
                params, lambda r: solve_route_dp(r, params, settings, progress=progress),
                lambda res: res.plan, times="the DP plan's own")
        files = day.write(result.plan, windy, rs, rider_spec, params)
        if save_table is not None:
            files.paths["table"] = result.table.save(rs.extra("table"))
    _report(files.summary)
    files.echo(rs.final)


def _check_memory(route: Route, params: Params, settings: DPSettings) -> None:
    """Refuse (exit 2) before any output a grid too large for the memory limit, on the mesh
    the DP will solve on (the solve checks it again: :func:`ebike_ocp.dp.grid.check_memory`)."""
    from ebike_ocp.dp.grid import StateGrid, check_memory

    n_segments = len(route.resample(settings.dx_m).distance_m) - 1
    check_memory(StateGrid.build(settings, params), n_segments, settings)


def _report(s: dict) -> None:
    """The lines of the DP plan's summary ``s`` on stdout."""
    from ebike_ocp.plan.status import status_label
    from ebike_ocp.support.durations import format_duration

    g = s["grid"]
    typer.echo(
        f"{s['route']}: {s['distance_m'] / 1000:.1f} km, {s['climbing_m']:.0f} m climbing, "
        f"dx {s['dx_m']:.1f} m ({s['n_intervals']} segments)"
    )
    typer.echo(
        f"grid v {g['n_v']} x SOF {g['n_sof']} x SOC {g['n_soc']} (dv {g['dv_mps']:.3f} m/s, "
        f"dSOF {g['dsof']:.4f}, dSOC {g['dsoc']:.4f}), rider powers {g['n_p_rider']} + "
        f"fatigue limit, drivetrain {s['drivetrain_model']}"
    )
    typer.echo(f"status {status_label(s['status'])} (a global search over the grid above; "
               "within its grid error of the continuous problem)")
    typer.echo(
        f"travel time {format_duration(s['travel_time_s'])}  "
        f"final SOC {100 * s['final_soc']:.1f} %  max SOF {100 * s['max_sof']:.1f} %  "
        f"(value function at the start: "
        f"{format_duration(s['dp_value_s'])})"
    )
    typer.echo(
        f"solve {s['solve_time_s']:.2f} s (backward {s['backward_time_s']:.2f} s, forward "
        f"{s['forward_time_s']:.2f} s)  peak memory {s['peak_memory_mb']:.0f} MB"
    )
    steps = steps_line(s, how=True)  # the same line as optimize's, with the DP's "how"
    if steps is not None:
        typer.echo(steps)
    heat = s.get("motor_heat")
    if heat is not None and not heat.get("modelled", False):
        # the DP's grid is (v, SOF, SOC): the motor's temperature is not a state of it
        typer.echo(
            f"motor heat: not modelled by the DP (no temperature state in its grid); "
            f"evaluated on the plan: {s['motor_temp_max_c']:.0f} degC at most"
            + (f", above the drive's derate onset ({s['motor_temp_limit_c']:.0f} degC) for "
               f"{heat['time_above_derate_s'] / 60:.0f} min: the drive would derate it"
               if heat.get("exceeds_derate") else ""))
