"""The library's field names as the command line's flags, for its error messages.

The library names what is wrong in its terms (``goal.effort = 2: must lie in (0, 1]``,
:class:`ebike_ocp.errors.InputError`); a user of the command line reads the flag they typed
(``--effort must lie in (0, 1], got 2``). :data:`FLAGS` maps each field a command sets from a
flag to that flag; :func:`for_the_user` says an error with them.
"""

from __future__ import annotations

from ebike_ocp.errors import EbikeOcpError

#: Library field (or named input) -> the flag that sets it.
FLAGS: dict[str, str] = {
    "goal.target_time_s": "--target-time",
    "goal.effort": "--effort",
    "goal.soc_final": "--soc-final",
    "goal.intensity.if_max": "--target-if",
    "goal.intensity.tss_max": "--target-tss",
    "goal.intensity.easy_start_s": "--easy-start",
    "goal.intensity.easy_start_share": "--easy-start-share",
    "mpc.replan_every_m": "--replan-every",
    "mpc.dx_m": "--dx",
    "ocp.dx_m": "--dx",
    "ocp.soc_final_min": "--soc-final",
    "ocp.sof_max": "--effort",
    "ocp.max_memory_mb": "--max-memory-mb",
    "mpc.max_iter": "--budget",
    "export.ftp_w": "--ftp",
    "simulate.strategy": "--strategy",
    "simulate.plan": "--plan",
    "dp.dx_m": "--dx",
    "dp.dv_mps": "--dv",
    "dp.dsof": "--dsof",
    "dp.dsoc": "--dsoc",
    "dp.dp_rider_w": "--dp-rider",
    "dp.max_memory_mb": "--max-memory-mb",
    "dp.threads": "--threads",
    "ride_day.start": "--start",
    "ride_day.wind": "--wind",
    "params.ebike": "--ebike",
    "dp.soc_final_min": "--soc-final",
    "replan.soc": "--soc",
    "fit_drag.mass_kg": "--mass",
}


def for_the_user(exc: EbikeOcpError) -> str:
    """``exc``'s message with the command line's flags for the library's fields: a value
    that breaks a rule as ``--flag rule, got value``; any other message with each field it
    names replaced by its flag."""
    field, rule, shown = (getattr(exc, a, None) for a in ("field", "rule", "shown"))
    if field in FLAGS and rule is not None:
        return f"{FLAGS[field]} {rule}, got {shown}"
    text = str(exc)
    for name in sorted(FLAGS, key=len, reverse=True):  # goal.intensity.x before goal.x
        text = text.replace(name, FLAGS[name])
    return text
