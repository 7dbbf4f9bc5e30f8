"""The ``ebike-ocp`` command line: thin typer commands over the library.

Each command parses its arguments, calls the library once, prints and writes. Errors the user
can cause (:class:`ebike_ocp.errors.EbikeOcpError`) become one line on stderr and exit code 2
(bad input) or 3 (infeasible / solver failure), never a traceback.
"""

from __future__ import annotations

import importlib
import sys
from typing import Any

import typer
from typer.core import TyperCommand, TyperGroup

from ebike_ocp.cli.flags import for_the_user
from ebike_ocp.errors import EbikeOcpError

#: -h as well as --help on every command.
CONTEXT = {"help_option_names": ["-h", "--help"]}

#: Every command: the module that defines it (imported only when the command runs or shows
#: its own help) and the one-line help ``ebike-ocp --help`` lists without importing it
#: (tests/cli/test_startup.py checks each line against the command's docstring).
COMMANDS: dict[str, tuple[str, str]] = {
    "compare": ("compare_cmd", "Run every strategy; write comparison.csv, comparison.md and "
                               "the figures into OUT."),
    "export": ("export_cmd", "Write the cue sheet (cues.csv, .md, .html) and exports of the "
                             "plan in PLAN_DIR."),
    "dp": ("dp_cmd", "Solve by dynamic programming; write plan.csv, summary.json and plan.png "
                     "into OUT."),
    "mpc": ("mpc_cmd", "Closed-loop MPC ride; write plan.csv (trace), summary.json, "
                       "replans.csv and figures."),
    "optimize": ("optimize_cmd", "Solve for the ride goal (default the fastest ride); write "
                                 "plan.csv, summary.json and plan.png into OUT."),
    "params": ("params_cmd", "Print (or write) every parameter with its value and source, as "
                             "a TOML file to edit: the parameters a command given the same "
                             "--set, --params, --ebike and --rider rides with (the rider of "
                             "--rider, else the commands' default rider, else that of "
                             "--params)."),
    "review": ("review_cmd", "Align the ride to the plan by position along the route; per "
                             "cue-sheet section the planned and actual time, speed, power and "
                             "NP, the time won or lost and its cause."),
    "simulate": ("simulate_cmd", "Simulate one strategy; write plan.csv, summary.json and "
                                 "plan.png into OUT."),
    "sweep": ("sweep_cmd", "Run every case of SPEC_FILE not yet in OUT; write "
                           "results.parquet, results.csv, failures.md and the trade-off "
                           "figures into OUT."),
    "validate": ("validate_cmd", "Validate the NLP against the DP; write report.md, "
                                 "report.html and figures into OUT."),
    "route": ("route_cmd", "Inspect route files."),
    "rider": ("rider_cmd", "Riders: fit one to activity files, list the presets."),
    "bike": ("bike_cmd", "The bike: fit its drag and rolling resistance to rides."),
}


class LazyGroup(TyperGroup):
    """The root command group: a command's module is imported when that command is looked
    up to run (or to show its own help), not before; the root's ``--help`` lists the names
    and one-line helps of :data:`COMMANDS` without importing any command."""

    _listing = False

    def list_commands(self, ctx: Any) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: Any, cmd_name: str) -> Any:
        if cmd_name not in COMMANDS:
            return None
        if self._listing:  # the root's help: the static line, nothing imported
            return TyperCommand(cmd_name, help=COMMANDS[cmd_name][1])
        return load_command(cmd_name)

    def format_help(self, ctx: Any, formatter: Any) -> None:
        self._listing = True
        try:
            super().format_help(ctx, formatter)
        finally:
            self._listing = False


app = typer.Typer(
    name="ebike-ocp",
    help="Minimum-time pacing and power management of an e-bike over a known route.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings=CONTEXT,
    cls=LazyGroup,
)
route_app = typer.Typer(help="Inspect route files.", no_args_is_help=True,
                        context_settings=CONTEXT)
rider_app = typer.Typer(help="Riders: fit one to activity files, list the presets.",
                        no_args_is_help=True)
#: The sub-apps among :data:`COMMANDS` (groups of commands).
SUB_APPS = {"route": route_app, "rider": rider_app}
_LOADED: dict[str, Any] = {}


def load_command(name: str) -> Any:
    """The click command (or group) ``name``, importing its module (which registers it on
    :data:`app` or its sub-app) the first time."""
    if name not in _LOADED:
        importlib.import_module(f"ebike_ocp.cli.{COMMANDS[name][0]}")
        groups = {g.name: g.typer_instance for g in app.registered_groups}
        if name in SUB_APPS or name in groups:  # a group: here, or added by its module
            command: Any = typer.main.get_group(SUB_APPS.get(name) or groups[name])
            command.name = name
        else:
            info = next(c for c in app.registered_commands
                        if (c.name or c.callback.__name__.replace("_", "-")) == name)
            command = typer.main.get_command_from_info(
                info, pretty_exceptions_short=app.pretty_exceptions_short,
                rich_markup_mode=app.rich_markup_mode)
        _LOADED[name] = command
    return _LOADED[name]


def _version(value: bool) -> None:
    if value:
        import casadi

        from ebike_ocp.io.provenance import ipopt_version, package_version

        typer.echo(f"ebike-ocp {package_version()} (CasADi {casadi.__version__}, "
                   f"IPOPT {ipopt_version()})")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", "-V", callback=_version, is_eager=True,
        help="Print the version (and CasADi's and IPOPT's) and exit."),
) -> None:
    """Minimum-time pacing and power management of an e-bike over a known route."""


def main(argv: list[str] | None = None) -> int:
    """Console entry point: run the app and map its end to an exit code and at most one line.

    0 success; 2 bad input (:class:`InputError`, a usage error); 3 infeasible or a failed solve;
    130 / 143 SIGINT / SIGTERM (whatever the solver made of it).
    """
    from ebike_ocp.cli import runtime
    from ebike_ocp.cli.feedback import set_quiet
    from ebike_ocp.cli.runtime import Interrupted, handle_signals, quiet_libraries
    from ebike_ocp.io.provenance import set_command_line

    set_command_line(["ebike-ocp", *(sys.argv[1:] if argv is None else argv)])
    set_quiet(False)  # until a command's --quiet says otherwise

    committed_before = len(_committed())
    with handle_signals() as sig:
        try:
            if runtime.EARLY_SIGNALS:  # the console script was signalled before these handlers
                raise Interrupted(runtime.EARLY_SIGNALS[0])
            with quiet_libraries():
                code = _run(argv)
        except Interrupted as exc:
            code = exc.exit_code
        except KeyboardInterrupt:
            code = 130
        except EbikeOcpError as exc:
            if sig.exit_code is None:
                typer.echo(f"error: {for_the_user(exc)}", err=True)
                return exc.exit_code
            if exc.exit_code in (130, 143):
                # The command handled the interrupt and says what it kept (a sweep's store).
                typer.echo(f"error: {for_the_user(exc)}", err=True)
                return sig.exit_code
            # A solver that was interrupted reports a failure: the signal is the real cause.
            code = sig.exit_code
        except Exception:
            # A signal inside a C extension's initialisation comes back as its ImportError
            # ("initialization failed", matplotlib's _image under Ctrl-C): the signal is the
            # cause, not a bug to show with a traceback.
            if sig.exit_code is None:
                raise
            code = sig.exit_code
        if sig.exit_code is not None or code in (130, 143):
            code = sig.exit_code or code
            written = _committed()[committed_before:]
            name = {130: "SIGINT", 143: "SIGTERM"}.get(code, "signal")
            if written:
                kept = ", ".join(str(p) for p in written)
                typer.echo(f"interrupted ({name}); complete results were already written to "
                           f"{kept}", err=True)
            else:
                typer.echo(f"interrupted ({name}); nothing written", err=True)
            return code
    return code


def _committed() -> list[Any]:
    """The result sets committed in this process (:data:`ebike_ocp.io.atomic.COMMITTED`); none
    while ``ebike_ocp.io.atomic`` is not imported (``--help`` does not import it)."""
    io = sys.modules.get("ebike_ocp.io.atomic")
    return list(io.COMMITTED) if io is not None else []


def _run(argv: list[str] | None) -> int:
    """Run the typer app once; user errors propagate, usage errors become exit codes."""
    try:
        rv = app(args=argv, standalone_mode=False)
    except typer.Exit as exc:
        return int(exc.exit_code or 0)
    except typer.Abort:
        raise KeyboardInterrupt from None
    except EbikeOcpError:
        raise
    except Exception as exc:
        # Usage errors (a bad option value, an unknown option) are click exceptions; typer
        # vendors click in recent versions, so recognise them by their interface.
        if hasattr(exc, "format_message") and hasattr(exc, "exit_code"):
            ctx = getattr(exc, "ctx", None)
            if type(exc).__name__ == "NoArgsIsHelpError":  # typer has printed the help
                return 0
            command = f"{ctx.command_path}: " if ctx is not None else ""
            typer.echo(f"error: {command}{exc.format_message()}", err=True)
            return int(exc.exit_code)
        raise
    # Without standalone mode, click returns the code of a typer.Exit instead of raising it.
    return rv if isinstance(rv, int) and not isinstance(rv, bool) else 0


if __name__ == "__main__":
    sys.exit(main())
