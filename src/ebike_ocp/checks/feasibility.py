"""A certain cause of infeasibility, found before any solve: the speed floor on a climb.

Every method keeps the speed at or above ``limits.v_min_mps`` (the spatial-domain formulation
needs v > 0). Over any stretch of road [a, b] of length L, at speeds v >= v_min:

* the resistance at every point is at least its value at v_min (drag grows with speed, the
  road force does not depend on it), so the work against it is at least
  W = sum of ``model.resistance_force_n(v_min, grade, headwind)`` x dx;
* the time spent is at most L / v_min, so rider and motor give at most
  P x L / v_min, with P = ``bike.drivetrain_efficiency`` x ``rider.p_max_w`` +
  ``motor.p_motoring_max_w`` (the box bounds on their power at the wheel);
* the kinetic energy can supply at most m (v_max^2 - v_min^2) / 2.

If W exceeds the sum of the last two on some stretch, no ride holds the floor: the problem is
infeasible whatever the solver. :func:`speed_floor_shortfall` finds the worst such stretch in
one pass (a running minimum). It is a sufficient condition, not a necessary one: fatigue and
an empty battery make problems infeasible that it passes.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ebike_ocp.mesh.road import segment_headwinds_mps
from ebike_ocp.model import (
    drive_force_n,
    drive_power_w,
    kinetic_energy_change_j,
    resistance_force_n,
)
from ebike_ocp.params import Params
from ebike_ocp.routes import Route


@dataclasses.dataclass(frozen=True)
class SpeedFloorShortfall:
    """The stretch of road where the speed floor cannot be held.

    start_km, end_km: the stretch; grade: its mean grade; need_w: the mean power at the wheel
    that holding v_min there needs beyond what the kinetic energy gives; available_w: rider
    and motor at full power.
    """

    start_km: float
    end_km: float
    grade: float
    need_w: float
    available_w: float

    def describe(self, params: Params) -> str:
        """One line for a rider."""
        lim = params.limits
        return (
            f"infeasible: from km {self.start_km:.2f} to km {self.end_km:.2f} (mean grade "
            f"{100 * self.grade:.1f} %) holding the minimum speed of {lim.v_min_mps:g} m/s "
            f"(limits.v_min_mps) needs {self.need_w:.0f} W at the wheel on average, even "
            f"arriving at {lim.v_max_mps:g} m/s, more than the rider (rider.p_max_w "
            f"{params.rider.p_max_w:g} W) and the motor (motor.p_motoring_max_w "
            f"{params.motor.p_motoring_max_w:g} W) give together ({self.available_w:.0f} W)"
        )


def speed_floor_shortfall(route: Route, params: Params, dx_m: float = 10.0
                          ) -> SpeedFloorShortfall | None:
    """The worst stretch of ``route`` (resampled at about ``dx_m``) on which the speed floor
    cannot be held at full power (see the module docstring), or None."""
    lim = params.limits
    v = lim.v_min_mps
    nodes = route.resample(min(dx_m, route.total_distance_m)).distance_m
    grade = route.segment_grades(nodes)
    wind = segment_headwinds_mps(route, nodes, params)
    force = np.asarray(resistance_force_n(v, grade, wind, params), dtype=float)
    available = drive_power_w(params.rider.p_max_w, params.motor.p_motoring_max_w, params)
    kinetic = float(kinetic_energy_change_j(v, lim.v_max_mps, params))
    # g(k): work needed minus energy available up to node k; a stretch [i, j] is impossible
    # when g(j) - g(i) exceeds the kinetic energy.
    push = drive_force_n(v, params.rider.p_max_w, params.motor.p_motoring_max_w, params)
    g = np.concatenate(([0.0], np.cumsum((force - push) * np.diff(nodes))))
    run_min = np.minimum.accumulate(g)
    arg_min = np.zeros(g.size, dtype=int)
    for k in range(1, g.size):  # index of the running minimum (vectorised below if needed)
        arg_min[k] = k if g[k] <= g[arg_min[k - 1]] else arg_min[k - 1]
    excess = g - run_min
    j = int(np.argmax(excess))
    if excess[j] <= kinetic:
        return None
    i = int(arg_min[j])
    length = float(nodes[j] - nodes[i])
    rise = float(route.elevation_at(nodes[j]) - route.elevation_at(nodes[i]))
    need = available + (excess[j] - kinetic) * v / length
    return SpeedFloorShortfall(start_km=float(nodes[i]) / 1000.0, end_km=float(nodes[j]) / 1000.0,
                               grade=rise / length, need_w=float(need),
                               available_w=float(available))
