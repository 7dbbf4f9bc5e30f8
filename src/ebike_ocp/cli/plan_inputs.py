"""The bike and rider a command rides a given plan on (``simulate --strategy plan --plan``).

A plan is ridden on the parameters it was made with, as its summary.json records them
(:mod:`ebike_ocp.plan.made_with`), not on the command's defaults: a plan of the US class-2
bike ridden on the paper's was 43 % slower than planned, with nothing said. The plan's
parameters stand where the paper set stands without a plan, and each option given applies
to them as it would to the paper set: ``--ebike`` replaces the bike (the motor and the
battery), ``--params`` overrides what its file names, ``--rider`` replaces the rider (the
rider of ``--params`` if the file sets one). The first lines say whose bike and rider ride;
a bike or rider, or other parameters, that differ from the plan's (a deliberate what-if) are
said in one line on stderr. A plan whose summary records no parameters is ridden as before.

Light at import: the plan's summary is read by :func:`plan_ride` when the command runs.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from ebike_ocp.cli.common import resolve_params, resolve_rider_params, sets_the_rider
from ebike_ocp.cli.feedback import notice
from ebike_ocp.errors import InputError

if TYPE_CHECKING:
    from ebike_ocp.cli.options import RideInputs
    from ebike_ocp.params import Params
    from ebike_ocp.params.riders import RiderSpec
    from ebike_ocp.plan.plan import Plan


@dataclass(frozen=True)
class PlanRide:
    """The parameters and rider a plan is ridden with, the header line that says whose they
    are (None: a plan without records, ridden as before) and the line for stderr (a what-if,
    or a plan whose records cannot be read; None: nothing to say)."""

    params: Params
    rider: RiderSpec
    header: str | None = None
    note: str | None = None

    def echo(self) -> None:
        """The header line (after the bike, goal and rider lines) and the note on stderr:
        once the inputs are accepted."""
        if self.header is not None:
            typer.echo(self.header)
        if self.note is not None:
            notice(self.note)


def plan_ride(inputs: RideInputs, plan: Plan, where: Path) -> PlanRide:
    """The bike and rider ``plan`` (read from ``where``) is ridden with (module docstring)."""
    from ebike_ocp.plan.made_with import recorded_params

    try:
        made = recorded_params(plan.summary)
    except InputError as exc:
        params, rider = inputs.params_and_rider()
        return PlanRide(params, rider, note=f"note: the plan in {where}: {exc}; ridden on the "
                                            "bike and rider of the command line")
    if made is None:  # a plan written before summary.json recorded its parameters
        return PlanRide(*inputs.params_and_rider())
    params, rider, given = _on_the_plan(inputs, plan, made)
    if inputs.followable:
        from ebike_ocp.params import with_followable_limits

        params = with_followable_limits(params)
    return PlanRide(params, rider, header=_header(given),
                    note=_what_if(made, plan, params, rider, where))


def _on_the_plan(inputs: RideInputs, plan: Plan,
                 made: Params) -> tuple[Params, RiderSpec, dict[str, str]]:
    """The plan's parameters ``made`` with the options given applied; the parts the options
    gave, each with the option that gave it ("bike": "--ebike", ...)."""
    from ebike_ocp.params import get_parameter_set
    from ebike_ocp.plan.made_with import recorded_rider

    given = {part: option for part, option, value in (
        ("bike", "--ebike", inputs.ebike), ("other", "--params", inputs.params_file),
        ("rider", "--rider", inputs.rider)) if value is not None}
    if inputs.rider is not None:
        # the rider replaced: from the paper's, as without a plan (--rider paper: the paper's)
        paper = get_parameter_set("paper")
        params, rider = resolve_rider_params(inputs.params_file, inputs.rider, ebike=inputs.ebike,
                                             base=dataclasses.replace(made, rider=paper.rider))
        return params, rider, given
    params = resolve_params(inputs.params_file, base=made, ebike=inputs.ebike)
    if sets_the_rider(inputs.params_file, params, made):
        given["rider"] = "--params"
        params, rider = resolve_rider_params(inputs.params_file, None, ebike=inputs.ebike,
                                             base=made)
        return params, rider, given
    return params, recorded_rider(plan.summary, params), given


def _header(given: dict[str, str]) -> str:
    """The header line: which parts are the plan's, which the options'."""
    words = {"bike": "bike", "rider": "rider", "other": "other parameters"}
    own = [words[p] for p in ("bike", "rider", "other") if p not in given]
    text = "ridden on " + (f"the plan's {_and(own)} (its summary.json)" if own else "")
    theirs = [f"the {words[p]} of {option}" if p != "other" else f"the overrides of {option}"
              for p, option in given.items()]
    if theirs:
        text += ("; " if own else "") + _and(theirs)
    return text


def _what_if(made: Params, plan: Plan, params: Params, rider: RiderSpec,
             where: Path) -> str | None:
    """One line: the plan was made for another bike, rider or parameters than it is ridden
    with (None: the same)."""
    from ebike_ocp.plan.made_with import changed, recorded_rider

    diff = changed(made, params)
    made_for, ridden = [], []
    if diff["bike"]:
        made_for.append(f"bike {made.ebike}")
        ridden.append(f"on bike {params.ebike}" + (f" ({_fields(diff['bike'])} changed)"
                                                   if made.ebike == params.ebike else ""))
    if diff["rider"]:
        name = recorded_rider(plan.summary, made).name
        made_for.append(f"rider {name}")
        who = rider.name if rider.name.startswith("rider ") else f"rider {rider.name}"
        ridden.append(f"by {who}" + (f" ({_fields(diff['rider'])} changed)"
                                                  if rider.name == name else ""))
    if diff["other"]:
        made_for.append("other parameters")
        ridden.append(f"with {_fields(diff['other'])} changed")
    if not made_for:
        return None
    what = ("made for " + _and(made_for) if made_for[0] != "other parameters"
            else "made with other parameters")
    return (f"note: the plan in {where} was {what}; riding it "
            f"{_and(ridden)}, as asked (a what-if)")


def _fields(keys: list[str], most: int = 3) -> str:
    """At most ``most`` of ``keys``, and how many more."""
    shown = ", ".join(keys[:most])
    return shown + (f" and {len(keys) - most} more" if len(keys) > most else "")


def _and(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]
