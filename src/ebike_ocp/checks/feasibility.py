"""A certain cause of infeasibility, found before any solve: the speed floor on a climb.

Every method keeps the speed at or above ``limits.v_min_mps`` (the spatial-domain formulation
needs v > 0). Over any stretch of road [a, b] of length L, at speeds v >= v_min:

* the resistance at every point is at least its value at v_min (drag grows with speed, the
  road force does not depend on it), so the work against it is at least
  W = sum of ``model.resistance_force_n(v_min, grade, headwind)`` x dx;
* the time spent is at most T = L / v_min;
* the kinetic energy can supply at most m (v_max^2 - v_min^2) / 2.

Two bounds on what rider and motor give over the stretch follow, each checked on its own:

1. **Peak power** (:func:`peak_power_shortfall`): at most P x T, with P =
   ``bike.drivetrain_efficiency`` x ``rider.p_max_w`` + ``motor.p_motoring_max_w`` (the box
   bounds on their power at the wheel). It is found for every stretch at once by a running
   minimum.
2. **Sustained power** (:func:`sustained_power_shortfall`): the rider gives at most the
   rider model's bound on the work of any T seconds (``RiderModel.window_work_bound_j``: the
   power-duration curve, CP T + W' (1 - e^(-kT)) for a critical-power rider; P_max T for a
   model that states none, the paper's force-fatigue rider), the motor at most
   ``p_motoring_max_w`` x T and at most the battery's energy (``energy_capacity_j``: the cells
   give V_oc I >= the motor's power at the wheel, and take back no more than it regenerates).
   A climb of 20 minutes at walking pace asks for the rider's 20-minute power, not the sprint
   power of the first bound. Checked on the stretches of every length up to 200 m, then of
   lengths 10 % apart up to the whole route (the hardest stretch of each length), and refused
   only beyond a margin of :data:`SUSTAINED_MARGIN` (the methods discretise the rider's W'
   balance and the road: their rides may beat the continuous bound by their discretisation
   error; the NLP rides a 2 km climb that asks for 0.93 of the bound).

If W exceeds the energy available on some stretch, no ride holds the floor: the problem is
infeasible whatever the solver. :func:`speed_floor_shortfall` gives the first bound's worst
stretch, else the second's. A refusal is certain; a pass is not a promise: fatigue over the
whole ride, the battery's charge at the start and the final-SOC bound make problems
infeasible that it passes.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ebike_ocp.mesh.road import segment_headwinds_mps
from ebike_ocp.model import (
    drive_force_n,
    drive_power_w,
    kinetic_energy_change_j,
    motor_model,
    resistance_force_n,
    rider_model,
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


#: The sustained-power bound refuses a ride only when the work needed beyond the kinetic
#: energy exceeds what rider and motor give by more than this fraction of the latter.
SUSTAINED_MARGIN = 0.05


@dataclasses.dataclass(frozen=True)
class SustainedPowerShortfall(SpeedFloorShortfall):
    """A stretch of road too long at the speed floor for what rider and motor can sustain.

    The stretch, its grade and need_w as :class:`SpeedFloorShortfall`'s; available_w: what
    rider and motor can average over it at the wheel together; duration_s: the longest the
    floor allows on it (its length over v_min); rider_w: the most crank power the rider can
    average over duration_s (the rider model's bound, else rider.p_max_w), with rider_curve
    True for the former; motor_w: the most the motor can average (its peak, or the battery's
    energy, battery_wh, over duration_s: battery_bound True).
    """

    duration_s: float = 0.0
    rider_w: float = 0.0
    rider_curve: bool = False
    motor_w: float = 0.0
    battery_bound: bool = False
    battery_wh: float = 0.0

    def describe(self, params: Params) -> str:
        """One line for a rider."""
        lim = params.limits
        minutes = self.duration_s / 60.0
        rider = (f"the rider can average at most {self.rider_w:.0f} W over {minutes:.0f} min, "
                 f"even fresh (the rider model's power-duration curve; rider.p_max_w "
                 f"{params.rider.p_max_w:g} W lasts seconds)" if self.rider_curve else
                 f"the rider gives at most {self.rider_w:.0f} W (rider.p_max_w)")
        held = (f" at its starting charge, initial.soc {params.initial.soc:g}, with no "
                f"regeneration to fill it" if only_its_starting_charge(params) else "")
        motor = (f"the motor at most {self.motor_w:.0f} W on average (the battery's "
                 f"{self.battery_wh:.0f} Wh{held} over {minutes:.0f} min)"
                 if self.battery_bound else
                 f"the motor at most {self.motor_w:g} W (motor.p_motoring_max_w)")
        return (
            f"infeasible: from km {self.start_km:.2f} to km {self.end_km:.2f} "
            f"({self.end_km - self.start_km:.2f} km at a mean grade of "
            f"{100 * self.grade:.1f} %) holding the minimum speed of {lim.v_min_mps:g} m/s "
            f"(limits.v_min_mps) takes up to {minutes:.0f} min and needs {self.need_w:.0f} W "
            f"at the wheel on average for it, even arriving at {lim.v_max_mps:g} m/s; "
            f"{rider}, and {motor}: {self.available_w:.0f} W at the wheel together"
        )


def _floor_work(route: Route, params: Params, dx_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The route's nodes at about ``dx_m`` (uniform) and the resistance at v_min on each
    interval between them, N."""
    nodes = route.resample(min(dx_m, route.total_distance_m)).distance_m
    grade = route.segment_grades(nodes)
    wind = segment_headwinds_mps(route, nodes, params)
    force = resistance_force_n(params.limits.v_min_mps, grade, wind, params)
    return nodes, np.asarray(force, dtype=float)


def _mean_grade(route: Route, a_m: float, b_m: float) -> float:
    return float(route.elevation_at(b_m) - route.elevation_at(a_m)) / (b_m - a_m)


def speed_floor_shortfall(route: Route, params: Params, dx_m: float = 10.0
                          ) -> SpeedFloorShortfall | SustainedPowerShortfall | None:
    """The worst stretch of ``route`` on which no ride holds the speed floor: the peak-power
    bound's (:func:`peak_power_shortfall`), else the sustained-power bound's
    (:func:`sustained_power_shortfall`), else None."""
    peak = peak_power_shortfall(route, params, dx_m)
    return peak if peak is not None else sustained_power_shortfall(route, params, dx_m)


def peak_power_shortfall(route: Route, params: Params, dx_m: float = 10.0
                         ) -> SpeedFloorShortfall | None:
    """The worst stretch of ``route`` (resampled at about ``dx_m``) on which the speed floor
    cannot be held at full power (see the module docstring), or None."""
    lim = params.limits
    v = lim.v_min_mps
    nodes, force = _floor_work(route, params, dx_m)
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
    need = available + (excess[j] - kinetic) * v / length
    return SpeedFloorShortfall(start_km=float(nodes[i]) / 1000.0, end_km=float(nodes[j]) / 1000.0,
                               grade=_mean_grade(route, float(nodes[i]), float(nodes[j])),
                               need_w=float(need), available_w=float(available))


#: The stretches the sustained-power bound looks at: every length up to this many intervals
#: of the check's grid, then lengths growing by :data:`WINDOW_GROWTH` to the whole route.
WINDOW_ALL_UP_TO = 20
WINDOW_GROWTH = 1.1


def window_lengths(n: int) -> np.ndarray:
    """Stretch lengths in intervals (1 .. ``n``) that :func:`sustained_power_shortfall` tries."""
    small = np.arange(1, min(n, WINDOW_ALL_UP_TO) + 1)
    if n <= WINDOW_ALL_UP_TO:
        return small
    steps = int(np.ceil(np.log(n / WINDOW_ALL_UP_TO) / np.log(WINDOW_GROWTH)))
    grown = np.round(WINDOW_ALL_UP_TO * WINDOW_GROWTH ** np.arange(1, steps + 1)).astype(int)
    return np.unique(np.concatenate([small, np.minimum(grown, n), [n]]))


def _window_supply_j(params: Params, durations_s: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, bool, np.ndarray, np.ndarray]:
    """What rider and motor can give at the wheel over windows of ``durations_s``, J; the
    rider's part (crank work, J), whether it is the rider model's bound (else P_max x T), the
    motor's part (J) and where the battery bounds it. The motor's net work at the wheel is at
    most its peak x T and at most the battery's energy E: the cells give V_oc I, at least the
    motor's net power at the wheel (motoring through its losses, taking back less than it
    regenerates), so over any window the net work is at most E (SOC_start - SOC_end), and
    that at most the charge it can hold at the window's start (:func:`battery_available_j`)."""
    rider_j = rider_model(params).window_work_bound_j(durations_s)
    curve = rider_j is not None
    rider = (np.asarray(rider_j, dtype=float) if curve
             else params.rider.p_max_w * durations_s)
    motor = motor_model(params)
    peak_j = motor.p_motoring_max_w * durations_s
    available_j = battery_available_j(params)
    battery = peak_j > available_j
    motor_j = np.minimum(peak_j, available_j)
    supply = np.asarray(drive_power_w(rider, motor_j, params), dtype=float)
    return supply, rider, curve, motor_j, battery


def only_its_starting_charge(params: Params) -> bool:
    """True where no stretch of the ride can start with more charge than the ride does: a
    drive that cannot regenerate, started below full."""
    return motor_model(params).p_regen_max_w <= 0.0 and params.initial.soc < 1.0


def battery_available_j(params: Params) -> float:
    """The most charge the battery can hold at the start of any stretch of the ride, J: its
    energy at the starting SOC (``initial.soc``) where the motor cannot regenerate, all of it
    where it can (a descent before the stretch may fill it)."""
    full_j = motor_model(params).energy_capacity_j()
    return full_j * float(params.initial.soc) if only_its_starting_charge(params) else full_j


def sustained_power_shortfall(route: Route, params: Params, dx_m: float = 10.0
                              ) -> SustainedPowerShortfall | None:
    """The stretch of ``route`` (resampled at about ``dx_m``) with the largest shortfall of
    energy beyond :data:`SUSTAINED_MARGIN` when rider and motor give no more than their bounds
    on a window's work (see the module docstring), or None."""
    lim = params.limits
    v = lim.v_min_mps
    nodes, force = _floor_work(route, params, dx_m)
    m_all = window_lengths(force.size)
    h = float(nodes[-1] - nodes[0]) / force.size  # the grid is uniform
    durations = m_all * h / v
    supply, rider_j, curve, motor_j, battery = _window_supply_j(params, durations)
    kinetic = float(kinetic_energy_change_j(v, lim.v_max_mps, params))
    work = np.concatenate(([0.0], np.cumsum(force * np.diff(nodes))))
    best: tuple[float, int, int] | None = None  # (shortfall J, first node, length's index)
    for k, m in enumerate(m_all):
        need = work[m:] - work[:-m]
        i = int(np.argmax(need))
        short = float(need[i]) - kinetic - (1.0 + SUSTAINED_MARGIN) * float(supply[k])
        if short > 0.0 and (best is None or short > best[0]):
            best = (short, i, k)
    if best is None:
        return None
    _, i, k = best
    m, t = int(m_all[k]), float(durations[k])
    a, b = float(nodes[i]), float(nodes[i + m])
    return SustainedPowerShortfall(
        start_km=a / 1000.0, end_km=b / 1000.0, grade=_mean_grade(route, a, b), duration_s=t,
        need_w=(float(work[i + m] - work[i]) - kinetic) / t, rider_w=float(rider_j[k]) / t,
        rider_curve=curve, motor_w=float(motor_j[k]) / t, battery_bound=bool(battery[k]),
        battery_wh=battery_available_j(params) / 3600.0,
        available_w=float(supply[k]) / t)
