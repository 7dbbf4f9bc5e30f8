"""Option groups: options that travel together, declared once as a dataclass.

Typer maps a command's parameters one to one to its options and has no groups. A command
decorated with :func:`option_groups` may declare a parameter whose type is an
:func:`option_group` dataclass::

    @app.command()
    @option_groups
    def dp(*, inputs: RideInputs, dx: DxOption = 50.0, quiet: QuietOption = False) -> None:
        params, rider = inputs.params_and_rider()

Typer then sees the group's fields (each with its ``Annotated`` option and its default) in
the group's place, in the fields' order; the command is called with the group built from
them. The options' names, help, defaults and order in ``--help`` are the fields'.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
from collections.abc import Callable
from typing import Any, TypeVar, cast, get_type_hints

T = TypeVar("T")
F = TypeVar("F", bound=Callable[..., Any])

_GROUP = "__option_group__"


def option_group(cls: type[T]) -> type[T]:
    """Mark the dataclass ``cls`` as a group of options (every field with a default)."""
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f"{cls.__name__}: an option group is a dataclass")
    missing = [f.name for f in dataclasses.fields(cls) if f.default is dataclasses.MISSING]
    if missing:
        raise TypeError(f"{cls.__name__}: option group fields without a default: {missing}")
    setattr(cls, _GROUP, True)
    return cls


def option_groups(command: F) -> F:
    """``command`` with each parameter typed by an :func:`option_group` replaced, for typer,
    by the group's fields; the call builds the group from them."""
    hints = get_type_hints(command, include_extras=True)
    groups: dict[str, tuple[type, list[str]]] = {}
    params: list[inspect.Parameter] = []
    for p in inspect.signature(command).parameters.values():
        kind = hints.get(p.name)
        if not (isinstance(kind, type) and getattr(kind, _GROUP, False)):
            params.append(p.replace(annotation=hints.get(p.name, p.annotation),
                                    kind=inspect.Parameter.KEYWORD_ONLY))
            continue
        fields = dataclasses.fields(kind)
        field_hints = get_type_hints(kind, include_extras=True)
        groups[p.name] = (kind, [f.name for f in fields])
        params += [inspect.Parameter(f.name, inspect.Parameter.KEYWORD_ONLY, default=f.default,
                                     annotation=field_hints[f.name]) for f in fields]
    names = [p.name for p in params]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise TypeError(f"{command.__name__}: options declared twice: {twice}")

    @functools.wraps(command)
    def run(**options: Any) -> Any:
        for name, (kind, fields) in groups.items():
            options[name] = kind(**{f: options.pop(f) for f in fields})
        return command(**options)

    run.__signature__ = inspect.Signature(params)  # what typer reads
    run.__annotations__ = {p.name: p.annotation for p in params}
    return cast(F, run)
