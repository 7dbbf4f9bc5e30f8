"""The rider as summary.json reports it: model, parameters, sources, power-duration curve."""

from __future__ import annotations

from typing import Any

import numpy as np

from ebike_ocp.model import rider_model
from ebike_ocp.params import Params
from ebike_ocp.params.cp_rider import CpRider
from ebike_ocp.params.riders import FTP_TO_CP, FTP_TO_CP_SOURCE, RiderSpec
from ebike_ocp.riders.mmp import duration_grid_s


def power_duration_pairs(p: Params, ride_s: float, per_decade: int = 8) -> list[list[float]]:
    """The rider's power-duration curve as [duration_s, power_w] pairs from 5 s to ``ride_s``:
    the highest mean power held from fresh for that long (the CP model's curve; for the
    paper's force-fatigue rider, the constant power that lasts that long at the preferred
    cadence, capped by P_max)."""
    durations = duration_grid_s(max(ride_s, 5.0), 5.0, per_decade)
    if durations.size == 0 or durations[-1] < np.floor(ride_s):
        durations = np.append(durations, np.floor(max(ride_s, 5.0)))
    model = rider_model(p)  # each model states its own curve (RiderModel interface)
    try:
        return [[float(d), round(model.fresh_power_for_duration_w(float(d)), 2)]
                for d in durations]
    except NotImplementedError:  # a model that states no curve: summary.json has none
        return []


def rider_summary(spec: RiderSpec, p: Params, ride_s: float) -> dict[str, Any]:
    """summary.json's ``rider``: ``model``, ``name``, ``parameters``, ``sources`` and
    ``power_duration`` ([duration_s, power_w] from 5 s to the ride's length)."""
    out = spec.to_dict()
    out["model"] = type(p.rider).model
    out["parameters"] = {k: (list(v) if isinstance(v, tuple) else v)
                         for k, v in p.to_dict()["rider"].items() if k != "model"}
    out["power_duration"] = power_duration_pairs(p, ride_s)
    # the rider's FTP: the spec's rider, the same as ``p``'s but for the rest of a ride,
    # whose rider is refitted to continue the long-ride decline (ebike_ocp.ride.replan)
    ftp = rider_ftp_w(spec.apply(p))
    if ftp is not None:
        out["ftp_w"], out["ftp_source"] = ftp
    return out


def rider_ftp_w(p: Params) -> tuple[float, str] | None:
    """The FTP the intensity figures (IF, TSS) divide by, W, and where it comes from: a
    critical-power rider's CP / FTP_TO_CP (the project's CP = 1.00 x FTP); another model's
    power for one hour from fresh (FTP is the best ~1-h power, Allen & Coggan 2010)."""
    if isinstance(p.rider, CpRider):
        return float(p.rider.cp_w / FTP_TO_CP), f"CP / {FTP_TO_CP:g} ({FTP_TO_CP_SOURCE})"
    try:
        return (float(rider_model(p).fresh_power_for_duration_w(3600.0)),
                "the rider model's power for 1 h from fresh (FTP: best ~1-h power)")
    except NotImplementedError:
        return None
