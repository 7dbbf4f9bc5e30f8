"""Library errors name fields and values; the command line says them with its flags."""

from __future__ import annotations

import ast
from pathlib import Path

import click
import typer

from ebike_ocp.cli import app
from ebike_ocp.cli.flags import FLAGS, for_the_user
from ebike_ocp.errors import InputError
from ebike_ocp.plan.goal import RideGoal

SRC = Path(__file__).resolve().parents[2] / "src" / "ebike_ocp"
# The NLP's settings and budget are the lead's to move (issue 21: left as they are for now).
NOT_YET = {"ocp/settings.py", "ocp/budget.py"}


def test_a_bad_value_names_its_field_and_the_cli_its_flag() -> None:
    try:
        RideGoal("effort", effort=2.0)
    except InputError as exc:
        assert str(exc) == "goal.effort = 2.0: must lie in (0, 1]"
        assert for_the_user(exc) == "--effort must lie in (0, 1], got 2.0"
    else:
        raise AssertionError("effort 2 was accepted")


def test_a_message_about_fields_reads_with_flags() -> None:
    exc = InputError("give goal.target_time_s or goal.effort, not both")
    assert for_the_user(exc) == "give --target-time or --effort, not both"
    assert for_the_user(InputError("goal.intensity.easy_start_share applies only with "
                                   "goal.intensity.easy_start_s")) == (
        "--easy-start-share applies only with --easy-start")


def _options(cmd: click.Command) -> set[str]:
    """Every option of ``cmd`` and of its subcommands."""
    found = {opt for param in cmd.params for opt in getattr(param, "opts", [])}
    if hasattr(cmd, "list_commands"):
        ctx = click.Context(cmd)
        for name in cmd.list_commands(ctx):
            sub = cmd.get_command(ctx, name)
            if sub is not None:
                found |= _options(sub)
    return found


def test_every_flag_of_the_map_is_an_option_of_a_command() -> None:
    options = _options(typer.main.get_command(app))
    assert set(FLAGS.values()) <= options, set(FLAGS.values()) - options


def test_library_errors_name_no_flag() -> None:
    offenders = []
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).as_posix()
        if rel.startswith("cli/") or rel in NOT_YET:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Raise) and node.exc is not None:
                for const in ast.walk(node.exc):
                    if (isinstance(const, ast.Constant) and isinstance(const.value, str)
                            and any(w.startswith("--") and len(w) > 2 and w[2].isalpha()
                                    for w in const.value.split())):
                        offenders.append(f"{rel}:{node.lineno}: {const.value!r}")
    assert not offenders, "\n".join(offenders)
