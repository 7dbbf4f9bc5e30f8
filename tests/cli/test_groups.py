"""Option groups (cli.groups): a group's fields are the command's options in its place, and
the command is called with the group built from them."""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Annotated

import pytest
import typer
from typer.testing import CliRunner

from ebike_ocp.cli.groups import option_group, option_groups


@option_group
@dataclass(frozen=True)
class _Pair:
    a: Annotated[int, typer.Option("--a", help="A.")] = 1
    b: Annotated[str, typer.Option("--b", help="B.")] = "x"


def _app(command):
    app = typer.Typer(add_completion=False)
    app.command()(command)
    app.command("other")(lambda: None)  # two commands: typer keeps the command's name
    return app


def test_fields_stand_in_the_groups_place_and_build_it():
    seen = []

    @option_groups
    def cmd(*, first: Annotated[int, typer.Option("--first")] = 0, pair: _Pair,
            last: Annotated[bool, typer.Option("--last")] = False) -> None:
        seen.append((first, pair, last))

    assert list(inspect.signature(cmd).parameters) == ["first", "a", "b", "last"]
    result = CliRunner().invoke(_app(cmd), ["cmd", "--b", "y", "--first", "3"])
    assert result.exit_code == 0, result.output
    assert seen == [(3, _Pair(1, "y"), False)]
    help_text = CliRunner().invoke(_app(cmd), ["cmd", "--help"]).output
    assert help_text.index("--first") < help_text.index("--a") < help_text.index("--b") \
        < help_text.index("--last")


def test_a_group_field_needs_a_default():
    @dataclass(frozen=True)
    class NoDefault:
        a: int

    with pytest.raises(TypeError, match="without a default"):
        option_group(NoDefault)


def test_an_option_declared_twice_is_refused():
    def cmd(*, a: Annotated[int, typer.Option("--a")] = 0, pair: _Pair) -> None: ...

    with pytest.raises(TypeError, match="declared twice"):
        option_groups(cmd)
