"""Direct collocation of the spatial-domain minimum-time problem, built once per mesh.

Independent variable: distance x. States (v, SOF, SOC) with

    dv/dx = (dv/dt) / v,   dSOF/dx = (dSOF/dt) / v,   dSOC/dx = (dSOC/dt) / v,   dt/dx = 1 / v,

controls (P_rider, P_EM, F_b) piecewise constant on each mesh interval, grade and headwind
given at each collocation point and, optionally, the rider's fatigue parameters (k, R, MVC as
factors of the nominal ones): NLP parameters, so one build serves any route with the same
number of intervals, and any rider (the MPC re-plans for the rider it identifies on the road).
The physics comes from :mod:`ebike_ocp.model`, evaluated on CasADi symbols with the smooth
drivetrain.

Decision variables are scaled to order one and stored interval by interval
([x_i, u_i, x_i^1 .. x_i^d] for each interval i, then x_N) so the KKT matrix is banded.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ebike_ocp.mesh.collocation import CollocationScheme, collocation_scheme
from ebike_ocp.mesh.road import MeshInputs
from ebike_ocp.model import (
    dt_dx_s_per_m,
    energy_capacity_j,
    motor_model,
    per_metre,
    ratio_bound,
    rider_model,
    smooth_cadence_radps,
    time_rates,
)
from ebike_ocp.model.assist import motor_section
from ebike_ocp.model.motor_thermal import (
    derate_margin_w,
    dtemp_dt_k_per_s,
    heat_can_bind,
    rated_power_w,
    thermal_of,
)
from ebike_ocp.ocp import ipopt
from ebike_ocp.ocp.derivatives import contiguous_columns, window_derivatives, windowed_nlp
from ebike_ocp.params import RIDER_FATIGUE_FIELDS, Params, Rider, RiderParameters

N_STATES = 3  # v, SOF, SOC: the states of every NLP
# ... and the motor's winding temperature T_m (degC), a fourth state only for a motor whose heat
# can bind (model.motor_thermal.heat_can_bind: its peak above its continuous rating): elsewhere
# the NLP, and the plan, are exactly as without it.
TEMP_ROW = 3
TEMP_SCALE_C = 100.0
# Where the plan's rider power may change by at most ``limits.rider_step_max_w`` between
# neighbouring intervals of steady grade (issue 23, item 5), each interval's window of the
# decision vector starts with the interval before's rider power (the first interval's: an NLP
# parameter, the power before the start), so the step limit stays within one window
# (ocp.derivatives) with no state of its own.
STEP_GRADE_CHANGE = 0.01  # a grade change of 1 point or more frees the step (the road asks)
CLIMB_GRADE = 0.02  # a climb, for limits.climb_min_power_w
FREE_STEP_W = 1e4  # the step limit where it does not apply
STEP_TOL_W = 0.05
OBJECTIVE_UNIT_S = 10.0  # travel time in units of 10 s keeps IPOPT's multipliers near one
# P_rider, P_motoring, P_generating, F_brake (P_EM = P_mot - P_gen), and the rider's lifted
# excess power e >= max(P_rider - P_c, 0) (a rider model with a kink in its fatigue rate,
# RiderModel.lifts_excess_power; fixed at 0 for the others)
N_CONTROLS = 5
EXCESS_ROW = 4
# Objective units (10 s) per interval of full motor power: 1 ms, under 0.01 % of a ride's time.
# (A product penalty P_mot P_gen instead made the Hessian indefinite and IPOPT slow.)
MOTOR_USE_PENALTY = 1e-4
# The lifted excess power above max(P - P_c, 0) only adds fatigue, which never helps, so at
# the optimum it sits on its bound; where fatigue costs nothing (after the last point where
# SOF binds) this price, 1 ms per interval at P_max, settles it there too.
EXCESS_POWER_PENALTY = 1e-4
# The secondary criterion, where the travel time is indifferent (a battery to spare, the speed
# at v_max): least battery energy, then least rider effort. Both are prices small against what
# time is worth: where the battery's final SOC bound is active its multiplier (seconds per unit
# SOC, about 1 s/Wh on the century) exceeds the price and the plan does not change at all; where
# it is not, the plan spends no battery energy it cannot turn into time. A ride can lose at most
# price * energy to them (0.01 s/Wh * 250 Wh = 2.5 s; 0.003 s/kJ of rider work * ~4 MJ = 12 s),
# and measured it loses far less (docs/model.md; summary.json reports the cost of each solve).
# A watt-hour of rider work (0.0108 s) is priced above a watt-hour of charge (0.01 s): the
# chain, the motor and the battery lose some of the rider's energy on its way into the
# battery, so pedalling into the regenerator at the speed cap never pays by the prices alone;
# it pays only where the battery binds later, at its multiplier (the rider storing energy
# for a climb). At 0.002 s/kJ (0.0072 s/Wh) it paid: Sa Calobra's descents at 50 km/h had
# the rider at 140 W into the regenerator, 9.4 Wh after the last climb, finishing at 19 % SOC.
BATTERY_ENERGY_PRICE_S_PER_WH = 0.01
RIDER_WORK_PRICE_S_PER_KJ = 0.003
# The brake's work (force x distance, exact for a force held over an interval) is priced too:
# assisting against the brake then pays twice, and where regeneration could take the energy
# braking it away pays as well as losing it from the battery.
BRAKE_WORK_PRICE_S_PER_WH = 0.01
STATE_NAMES = ("speed", "SOF", "SOC", "motor temperature")


def has_step_limit(p: Params) -> bool:
    """True if the plan's rider power changes by at most ``limits.rider_step_max_w``."""
    return bool(np.isfinite(p.limits.rider_step_max_w))


def window_lead(p: Params) -> int:
    """The entries ahead of an interval's start state in its window: the interval before's
    rider power where the steps are limited (1), none elsewhere (0)."""
    return 1 if has_step_limit(p) else 0


def state_rows(p: Params) -> dict[str, int]:
    """The row of each optional state: ``temp`` (T_m, where the motor's heat can bind);
    absent: not carried."""
    rows: dict[str, int] = {}
    if heat_can_bind(p.motor):
        rows["temp"] = N_STATES
    return rows


def n_states(p: Params) -> int:
    """The NLP's states for ``p``: (v, SOF, SOC), and T_m where the motor's heat can bind."""
    return N_STATES + len(state_rows(p))


def state_names(p: Params) -> tuple[str, ...]:
    """The NLP's states' names, in their order."""
    extra = {"temp": "motor temperature"}
    return STATE_NAMES[:N_STATES] + tuple(extra[k] for k in state_rows(p))


def full_initial_state(p: Params, x_initial: np.ndarray) -> np.ndarray:
    """``x_initial`` (v, SOF, SOC) with the windings at ambient appended where the NLP has
    T_m; a state that already has every entry is kept as it is."""
    x = np.asarray(x_initial, dtype=float).ravel()
    if x.size == N_STATES and "temp" in state_rows(p):
        x = np.append(x, thermal_of(p.motor).ambient_c)
    return x


def step_and_floor_w(p: Params, grades: np.ndarray, weights: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each interval's rider-power step limit from the interval before, W, its grade change
    from it where that is STEP_GRADE_CHANGE or more (0 elsewhere), and its least rider + motor
    power, W (on a climb, grade over CLIMB_GRADE). The NLP allows a step of the limit plus
    m g v |grade change| (what the road's change asks of the power at speed v): the limit
    alone where the grade changes by less than a point. Without a limit the step is
    FREE_STEP_W. An interval's grade is the quadrature of its collocation points' grades
    (``weights``: the scheme's B; None: their mean), which is the rise over its length, the
    plan's row grade, to the quadrature's order."""
    gp = np.asarray(grades, dtype=float)
    w = np.full(gp.shape[1], 1.0 / gp.shape[1]) if weights is None else np.asarray(weights)
    g = gp @ (w / w.sum())
    dg = np.abs(np.diff(g, prepend=g[:1]))
    # the limit less IPOPT's tolerance, so that the plan's steps are within it, not at it
    step_max = (p.limits.rider_step_max_w - STEP_TOL_W) if has_step_limit(p) else FREE_STEP_W
    step = np.full(g.size, step_max)
    grade_step = np.where(dg < STEP_GRADE_CHANGE, 0.0, dg)
    floor = np.where(g > CLIMB_GRADE, p.limits.climb_min_power_w, 0.0)
    return step, floor, grade_step
# The paper rider's fatigue parameters that are NLP parameters, as factors of the nominal
# values (another rider model has its own ``identified_fields``: see n_rider_parameters).
RIDER_PARAMETERS = RIDER_FATIGUE_FIELDS


def n_rider_parameters(p: Params) -> int:
    """The NLP's rider parameters: the rider model's identified fields (as factors of the
    nominal values) and the usable fraction of its available power."""
    return len(type(p.rider).identified_fields) + 1


N_RIDER_PARAMETERS = n_rider_parameters(Params())  # the paper's rider: k, R, MVC, usable
# Per-interval parameters: grade and headwind at each collocation point (2 d), then the
# interval's length, its assist ratio (an assist mode can differ from section to section;
# model.assist) and the reference elapsed time since the start (a critical-power rider's
# long-ride decline; ocp.solve.interval_ref_times_s). The rows after the 2 d road points:
LENGTH_ROW, RATIO_ROW, ELAPSED_ROW = 0, 1, 2
# ... and the largest rider-power step from the interval before and the least rider + motor
# power (a plan a rider can follow: step_and_floor_w)
STEP_ROW, FLOOR_ROW, GRADE_STEP_ROW = 3, 4, 5
ROAD_EXTRA = 6


def default_assist_ratio(p: Params, n_intervals: int) -> np.ndarray:
    """The assist ratio of every interval when no per-section modes are given: the motor's
    :func:`~ebike_ocp.model.ratio_bound` (0 where it is inf: then the ratio is not used)."""
    m = motor_section(p)
    r = ratio_bound(m) if m.assist_mode != "auto" else m.assist_ratio_max
    return np.full(n_intervals, r if np.isfinite(r) else 0.0)


def rider_inputs(par: np.ndarray, n_rider: int) -> np.ndarray:
    """The rider's ``n_rider`` entries (identified-field factors and the usable fraction of
    the available power: :func:`n_rider_parameters`) of a parameter vector made by
    :meth:`Transcription.parameter_vector` (the secondary criterion's weight comes last)."""
    return np.asarray(par)[-(n_rider + 1) : -1]


def rider_factors(rider: RiderParameters | None, nominal: RiderParameters) -> np.ndarray:
    """The NLP's rider parameters: ``rider``'s k, R and MVC over ``nominal``'s (None: ones)."""
    fields = type(nominal).identified_fields
    if rider is None:
        return np.ones(len(fields))
    return np.array([getattr(rider, f) / getattr(nominal, f) for f in fields])


@dataclass(frozen=True)
class Scaling:
    """Physical = scale * scaled, for states (v, SOF, SOC) and controls
    (P_rider, P_motoring, P_generating, F_b, P_excess)."""

    state: np.ndarray
    control: np.ndarray

    @classmethod
    def for_params(cls, p: Params) -> Scaling:
        p_em_ref = max(p.motor.p_motoring_max_w, p.motor.p_regen_max_w, 1.0)
        extra = {"temp": TEMP_SCALE_C}
        return cls(
            state=np.array([10.0, 1.0, 1.0, *(extra[k] for k in state_rows(p))]),
            control=np.array([p.rider.p_max_w, p_em_ref, p_em_ref, 100.0, p.rider.p_max_w]),
        )


@dataclass
class Transcription:
    """A built NLP: the IPOPT solver, the variable layout and what is needed to read it.

    Layout of the scaled decision vector: the start state x_0, then for each interval i the
    block [u_i, x_i^1 .. x_i^d] and, for Legendre points only, the end state x_{i+1}. With
    Radau points the last collocation point is the interval's end, so it is the next node and
    no continuity constraint is needed.
    """

    n_intervals: int
    dx_m: float
    scheme: CollocationScheme
    scaling: Scaling
    solver: ca.Function
    n_w: int  # variables per interval block
    n_g: int  # constraints per interval
    g_groups: tuple[tuple[str, slice | np.ndarray], ...]  # name, rows in a block
    build_time_s: float
    params: Params
    nlp: dict[str, ca.MX]
    rider_parameters: bool = False  # the rider's k, R, MVC are NLP parameters
    #: nlpsol's jac_g and hess_lag, assembled from one interval's (ocp.derivatives)
    derivatives: dict[str, Any] = field(default_factory=dict)
    n_states: int = N_STATES  # 4 with the motor's temperature (:func:`n_states`)
    #: Upper bounds on each interval's controls over the model's own, (n_intervals,
    #: N_CONTROLS), unscaled (W, N); inf where the model's bound holds (None: none at all).
    #: Set by the pass that keeps assist and brake apart (``ocp.solve.assist_and_brake_apart``).
    control_caps: np.ndarray | None = None

    def make_solver(self, ipopt_options: dict[str, Any]) -> ca.Function:
        """Another IPOPT instance on the same NLP (e.g. with warm-start options); no rebuild
        of the expressions, only of the solver's derivative functions."""
        return _nlpsol(self.nlp, ipopt_options, self.derivatives)

    def parameter_vector(self, grades: np.ndarray, winds: np.ndarray,
                         rider: Rider | None = None, force_limit_factor: float = 1.0,
                         h_m: np.ndarray | None = None, secondary: float = 1.0,
                         assist_ratio: np.ndarray | None = None,
                         elapsed_s: np.ndarray | None = None,
                         step_from: tuple[float, np.ndarray] | None = None) -> np.ndarray:
        """The NLP's parameter vector: grade and headwind at each collocation point (N x d
        each), each interval's length (``h_m``, N; None: ``dx_m`` each, a uniform mesh),
        the rider's k, R, MVC (``rider``; None: the nominal rider ``params.rider``) and
        the fraction of F_max the plan may use (``force_limit_factor``: the MPC asks for at
        most a margin below the limit, and a rider who delivers less than asked gets no more
        than that margin at the limit) and the weight of the secondary criterion
        (``secondary``: 1 on, 0 for the travel time alone); each interval's assist ratio
        (``assist_ratio``; None: :func:`default_assist_ratio`). ``elapsed_s``: the reference time
        since the start of each interval (N; None: zeros; ``solve.interval_ref_times_s``), for a
        rider model whose sustainable power declines over a long ride (``uses_elapsed_time``);
        the others ignore it. Per interval the layout is grades, headwinds, length, assist
        ratio, elapsed time (``RATIO_ROW``, ``ELAPSED_ROW``), step limits and floor.
        ``step_from``: the rider's power (W) and the grade at the collocation points (d) of
        the interval before the first, from which the first interval's power may step by the
        limit (an MPC's re-plan on a tail, from the plan it replaces); None: the first
        interval's power is free."""
        fixed = (rider is not None and rider != self.params.rider) or force_limit_factor != 1.0
        if fixed and not self.rider_parameters:
            raise ValueError("this NLP was built with its rider fixed (rider_parameters=False)")
        if not 0.0 < force_limit_factor <= 1.0:
            raise ValueError(f"force_limit_factor must lie in (0, 1], got {force_limit_factor}")
        n = np.shape(grades)[0]
        h = np.full(n, self.dx_m) if h_m is None else np.asarray(h_m, dtype=float)
        ratio = default_assist_ratio(self.params, n) if assist_ratio is None else assist_ratio
        ratio = np.asarray(ratio, dtype=float).reshape(n, 1)
        elapsed = np.zeros(n) if elapsed_s is None else np.asarray(elapsed_s, float).reshape(n)
        if step_from is None:
            step, floor, grade_step = step_and_floor_w(self.params, grades, self.scheme.B[1:])
            step[0], before = FREE_STEP_W, 0.0
        else:
            before = float(step_from[0])
            with_before = np.vstack([np.reshape(step_from[1], (1, -1)), grades])
            step, floor, grade_step = (a[1:] for a in step_and_floor_w(
                self.params, with_before, self.scheme.B[1:]))
        route = np.hstack([grades, winds, h[:, None], ratio, elapsed[:, None], step[:, None],
                           floor[:, None], grade_step[:, None]]).ravel()
        return np.concatenate([route, [before], rider_factors(rider, self.params.rider),
                               [force_limit_factor, secondary]])

    def parameters_on(self, mesh: MeshInputs, **options: Any) -> np.ndarray:
        """:meth:`parameter_vector` for ``mesh``: its grades and headwinds at the collocation
        points and its interval lengths; ``options`` as there."""
        grades, winds = mesh.point_inputs(self.scheme.degree)
        return self.parameter_vector(grades, winds, h_m=mesh.h_m, **options)

    def block_slice(self, interval: int) -> slice:
        """The scaled decision variables of one interval's block."""
        start = self.n_states + self.n_w * interval
        return slice(start, start + self.n_w)

    def node_state_slice(self, node: int) -> slice:
        """The scaled variables holding the state at ``node`` (0 .. N)."""
        ns = self.n_states
        if node == 0:
            return slice(0, ns)
        d = self.scheme.degree
        offset = N_CONTROLS + ns * (d - 1) if self.radau else N_CONTROLS + ns * d
        start = ns + self.n_w * (node - 1) + offset
        return slice(start, start + ns)

    def span(self, w: np.ndarray, first: int, end: int | None = None) -> np.ndarray:
        """The variables (or their multipliers) of intervals [first, end) (default: to the
        finish) in the layout of an NLP of those intervals alone: the state at node
        ``first``, then their blocks (an MPC re-plan's tail, a refinement's window)."""
        w = np.asarray(w, dtype=float)
        end = self.n_intervals if end is None else end
        blocks = w[self.n_states + self.n_w * first: self.n_states + self.n_w * end]
        return np.concatenate([w[self.node_state_slice(first)], blocks])

    def with_span(self, w: np.ndarray, first: int, sub: np.ndarray,
                  start_too: bool | None = None) -> np.ndarray:
        """``w`` with the intervals a span NLP from node ``first`` covers replaced by its
        answer ``sub`` (:meth:`span`'s layout); the state at node ``first`` too where
        ``start_too`` (default: if it is the route's start; a later node's state is the
        interval before's)."""
        out = np.array(w, dtype=float)
        sub = np.asarray(sub, dtype=float)
        start = self.n_states + self.n_w * first
        out[start:start + sub.size - self.n_states] = sub[self.n_states:]
        if first == 0 if start_too is None else start_too:
            out[self.node_state_slice(first)] = sub[:self.n_states]
        return out

    def rider_power_w(self, w: np.ndarray, interval: int) -> float:
        """The rider power of ``interval`` in the scaled variables ``w``, W."""
        return float(w[self.block_slice(interval).start]) * float(self.scaling.control[0])

    @property
    def n_variables(self) -> int:
        return self.n_states + self.n_w * self.n_intervals

    @property
    def radau(self) -> bool:
        return self.scheme.scheme == "radau"

    def _pad_guess(self, nodes: np.ndarray, coll: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """A guess's optional state: the windings at ambient throughout."""
        amb = thermal_of(self.params.motor).ambient_c
        return (np.vstack([nodes, np.full((1, nodes.shape[1]), amb)]),
                np.concatenate([coll, np.full((1, *coll.shape[1:]), amb)], axis=0))

    def _blocks(self, w: np.ndarray) -> np.ndarray:
        return (np.asarray(w, dtype=float).ravel()[self.n_states:]
                .reshape(self.n_intervals, self.n_w).T)

    def unpack(self, w: np.ndarray) -> dict[str, np.ndarray]:
        """Physical states at nodes (n_states x N+1: v, SOF, SOC and T_m if carried), at
        collocation points (n_states x d x N), and the controls (5 x N: P_rider,
        P_motoring, P_generating, F_b, the lifted excess power)."""
        N, d, ns = self.n_intervals, self.scheme.degree, self.n_states
        w = np.asarray(w, dtype=float).ravel()
        W = self._blocks(w)
        xs = self.scaling.state
        controls = W[0:N_CONTROLS, :] * self.scaling.control[:, None]
        coll = W[N_CONTROLS : N_CONTROLS + ns * d, :].reshape(d, ns, N)
        coll = coll.transpose(1, 0, 2) * xs[:, None, None]
        ends = (coll[:, -1, :] if self.radau else
                W[N_CONTROLS + ns * d : N_CONTROLS + ns * (d + 1), :] * xs[:, None])
        nodes = np.hstack([w[:ns, None] * xs[:, None], ends])
        return {"nodes": nodes, "controls": controls, "collocation": coll}

    def pack(self, nodes: np.ndarray, controls: np.ndarray, coll: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`unpack` (physical values in, scaled vector out). ``controls`` may
        also be 3 x N (P_rider, P_EM, F_b), split here into motoring and generating, or 4 x N
        without the excess power, which then starts at max(P_rider - P_c, 0) (at the start's
        P_c: a guess)."""
        if controls.shape[0] == 3:
            p_em = controls[1]
            controls = np.vstack(
                [controls[0], np.maximum(p_em, 0.0), np.maximum(-p_em, 0.0), controls[2]]
            )
        if controls.shape[0] == 4:
            controls = np.vstack([controls, initial_excess_w(self.params, controls[0])])
        N, d, ns = self.n_intervals, self.scheme.degree, self.n_states
        if nodes.shape[0] < ns:  # a guess of (v, SOF, SOC) only
            nodes, coll = self._pad_guess(nodes, coll)
        xs, us = self.scaling.state, self.scaling.control
        W = np.empty((self.n_w, N))
        W[0:N_CONTROLS] = controls / us[:, None]
        W[N_CONTROLS : N_CONTROLS + ns * d] = (
            (coll / xs[:, None, None]).transpose(1, 0, 2).reshape(d * ns, N)
        )
        if not self.radau:
            W[N_CONTROLS + ns * d :] = nodes[:, 1:] / xs[:, None]
        return np.concatenate([nodes[:, 0] / xs, W.T.ravel()])


def motor_heat_columns(tr: Transcription, parts: dict[str, np.ndarray]) -> dict[str, Any]:
    """plan.csv's ``motor_temp_c`` (at the nodes) and how the NLP modelled it, for an NLP that
    carries T_m (``tr.unpack``'s ``parts``); {} for one that does not (``motor_heat`` then
    evaluates the heat on the plan afterwards and says so)."""
    if "temp" not in state_rows(tr.params):
        return {}
    return {
        "motor_temp_c": parts["nodes"][state_rows(tr.params)["temp"]],
        "motor_heat_how": (
            "a state of the NLP: T_m with dT/dt = (T_amb + dT_r (P_assist / P_rated)^2 - T_m) "
            "/ tau at every collocation point, and the drive's linear derate P_assist <= "
            "P_peak (T_cut - T_m) / (T_cut - T_derate) a path constraint (model.motor_thermal)"),
    }


def initial_excess_w(p: Params, p_rider_w: np.ndarray) -> np.ndarray:
    """A starting value of the lifted excess power for rider powers ``p_rider_w``, W:
    max(P - P_c, 0) at the start of the ride (0 for a model without the lift)."""
    rider = rider_model(p)
    if not rider.lifts_excess_power:
        return np.zeros_like(np.asarray(p_rider_w, dtype=float))
    return np.maximum(np.asarray(rider.excess_power_w(np.asarray(p_rider_w, float)), float), 0.0)


def _interval_symbols(p: Params, ns: int, d: int) -> tuple[Any, ...]:
    """One interval's inputs (SX): start state, controls, collocation states, the road's
    parameters (grade at each collocation point, headwind, length, assist ratio, the
    reference elapsed time, ...) and the rider's (k, R, MVC over the nominal ones, and the
    usable fraction of F_max), and the interval before's rider power (scaled; used only with
    a step limit)."""
    return (ca.SX.sym("x0", ns), ca.SX.sym("u", N_CONTROLS), ca.SX.sym("xc", ns * d),
            ca.SX.sym("par", 2 * d + ROAD_EXTRA), ca.SX.sym("rider", n_rider_parameters(p)),
            ca.SX.sym("before"))


def _point_margins(p: Params, temp: Any, p_rider: Any, p_assist: Any, floor: Any,
                   us: Any) -> list[Any]:
    """A collocation point's scaled margins beyond the rider's and the motor's limits: the
    drive's derate P_assist <= P_peak (T_cut - T) / (T_cut - T_derate) if the motor's
    temperature ``temp`` is a state, and (``floor`` given, at the interval's start) no
    coasting on a climb: P_rider + P_assist >= the floor."""
    out = []
    if temp is not None:
        out.append(derate_margin_w(temp, p_assist, p.motor.p_motoring_max_w,
                                   thermal_of(p.motor)) / us[1])
    if floor is not None and p.limits.climb_min_power_w > 0.0:
        out.append((p_rider + p_assist - floor) / us[0])
    return out


def _rates_per_metre(p: Params, x: Any, road: tuple[Any, Any], controls: tuple[Any, ...],
                     cadence: Any, rider: Any, elapsed: Any, temp_row: int | None) -> Any:
    """d/dx of the physical states at one collocation point: speed, SOF, SOC (the model's
    time rates over v) and the motor's temperature if ``temp_row``. ``road``: grade, headwind;
    ``controls``: rider power, delivered assist, regeneration, brake, excess power."""
    p_rider, p_assist, p_gen, brake, excess = controls
    v, sof, soc = x[0], x[1], x[2]
    motor = motor_model(p)
    rates = time_rates(
        v, sof, soc, p_rider, p_assist - p_gen, brake, cadence, road[0], road[1], p,
        p_batt_w=motor.battery_power_split_w(p_assist, p_gen), rider=rider, elapsed_s=elapsed,
        excess_w=excess,
    )
    rates_x: list[Any] = list(per_metre(rates, v))
    if temp_row is not None:  # the windings heat with the delivered assist (>= 0: no smoothing)
        rates_x.append(dtemp_dt_k_per_s(x[temp_row], p_assist, rated_power_w(p.motor),
                                        thermal_of(p.motor)) / v)
    return ca.vertcat(*rates_x)


def step_allowance_w(p: Params, step_w: Any, grade_step: Any, v0_mps: Any) -> Any:
    """The rider-power step an interval may take from the one before, W (numpy or CasADi):
    the limit ``step_w`` plus the weight times the start speed times the grade change
    ``grade_step`` (what a change of grade asks of the power: :func:`step_and_floor_w`)."""
    return step_w + p.total_mass_kg * p.environment.gravity_mps2 * v0_mps * grade_step


def _step_margins(p: Params, extra: Any, v0_mps: Any, p_rider: Any, before_w: Any,
                  scale_w: Any) -> list[Any]:
    """|P_rider - the interval before's ``before_w``| <= the step limit, as two scaled
    margins; the limit (``extra``: the interval's extra parameters) as
    :func:`step_allowance_w`."""
    step = step_allowance_w(p, extra[STEP_ROW], extra[GRADE_STEP_ROW], v0_mps)
    change = p_rider - before_w
    return [(step - change) / scale_w, (step + change) / scale_w]


def _interval_function(
    p: Params, scheme: CollocationScheme, scaling: Scaling, rider_parameters: bool
) -> ca.Function:
    """The residuals, end state, time and path constraints of one interval (SX); the
    interval's length (m) is the last entry of ``par``, so a mesh need not be uniform. With
    ``rider_parameters`` False the ``rider`` input is ignored and ``p.rider`` is built in (its
    constants fold, which makes the derivatives about 20 % cheaper)."""
    d = scheme.degree
    ns = n_states(p)
    rows = state_rows(p)
    heat = "temp" in rows  # the motor's temperature is a state (model.motor_thermal)
    temp_row = rows.get("temp", TEMP_ROW)
    xs = ca.DM(scaling.state)
    us = ca.DM(scaling.control)
    x0, u, xc, par, rf, before = _interval_symbols(p, ns, d)
    elapsed = par[2 * d + ELAPSED_ROW]
    nominal = rider_model(p)
    rider = nominal.scaled(rf) if rider_parameters else nominal
    h = par[2 * d]
    usable = rf[-1] if rider_parameters else 1.0
    up = u * us
    p_rider, p_mot, p_gen, brake = up[0], up[1], up[2], up[3]
    lift = nominal.lifts_excess_power
    excess = up[EXCESS_ROW] if lift else None
    motor = motor_model(p)

    points = [x0] + [xc[ns * j : ns * (j + 1)] for j in range(d)]
    phys = [pt * xs for pt in points]

    coll_res = []
    force_margin = []
    motor_margin = []  # only for a motor whose limits depend on speed or rider power
    heat_margin = []  # only with T_m: the drive's derate P_assist <= P_peak (T_cut - T) / 10 K
    for j in range(d + 1):
        v, sof = phys[j][0], phys[j][1]
        cadence = smooth_cadence_radps(v, p)
        # P_rider <= the rider's available power (the paper's: l_c omega F_max), written
        # without division so it holds for P_rider = 0.
        margin = usable * rider.max_crank_power_w(sof, cadence, elapsed) - p_rider
        force_margin.append(margin / us[0])
        if motor.limits_depend_on_state:
            motor_margin.append((motor.motoring_limit_w(v, p_rider) - p_mot) / us[1])
            motor_margin.append((motor.regen_limit_w(v) - p_gen) / us[2])
        # the motoring control is a command the drive may fade with speed (an assist cut-off)
        p_assist = p_mot * motor.command_fade(v)
        heat_margin += _point_margins(p, phys[j][temp_row] if heat else None, p_rider, p_assist,
                                      par[2 * d + FLOOR_ROW] if j == 0 else None, us)
        if j == 0:
            continue
        f_x = _rates_per_metre(p, phys[j], (par[j - 1], par[d + j - 1]),
                               (p_rider, p_assist, p_gen, brake, excess), cadence, rider,
                               elapsed, temp_row if heat else None)
        xp = sum(scheme.C[r, j] * points[r] for r in range(d + 1))  # scaled derivative * h
        coll_res.append(h * f_x / xs - xp)
    x_end: Any = sum(scheme.D[r] * points[r] for r in range(d + 1))
    step_margin = ([] if not has_step_limit(p) else
                   _step_margins(p, par[2 * d:], phys[0][0], p_rider, before * us[0], us[0]))
    # the command's limits that depend on the rider's power (an assist ratio), once per interval
    ratio = par[2 * d + RATIO_ROW]
    motor_margin += [g / us[1] for g in motor.command_margins_w(p_mot, p_rider, ratio)]
    # the lift's epigraph: e >= P - P_c (e >= 0 is its bound)
    lift_margin = [(excess - rider.excess_power_w(p_rider, elapsed)) / us[0]] if lift else []
    # The model's functions recompute the rider's derived constants (F_th_iso, ...) at every
    # use; with k, R, MVC symbolic that would be done at every point and in every derivative,
    # so common subexpressions are merged once here.
    outputs = ca.cse([ca.vertcat(*coll_res), x_end,
                      ca.vertcat(*force_margin, *motor_margin, *lift_margin, *heat_margin,
                                 *step_margin)])
    return ca.Function("interval", [x0, u, xc, par, rf, before], outputs,
                       ["x0", "u", "xc", "par", "rider", "before"],
                       ["coll", "x_end", "force_margin"])


def _window_function(p: Params, scheme: CollocationScheme, scaling: Scaling,
                     interval: ca.Function, n_w: int, n_rider: int) -> ca.Function:
    """One interval's constraints and share of the objective on its window of the decision
    vector, ``z = [(P_before,) x_0, u, x^1 .. x^d (, x_end for Legendre points)]`` (scaled:
    the interval before's rider power where the steps are limited, the start state, then the
    interval's block), in SX: ``window(z, par, rider, secondary) -> (g, f)``.
    ``g``: collocation residuals, path margins (and continuity), in the rows of
    ``Transcription.g_groups``; ``f``: the travel time, the motor-use and excess-power prices
    and the secondary criterion's rider and brake work (its battery term is the NLP's)."""
    d = scheme.degree
    ns = n_states(p)
    lead = window_lead(p)
    z_all = ca.SX.sym("z", lead + ns + n_w)
    before = z_all[0] if lead else ca.SX(0.0)
    z = z_all[lead:]
    par = ca.SX.sym("par", 2 * d + ROAD_EXTRA)
    rf = ca.SX.sym("rider", n_rider)
    secondary = ca.SX.sym("secondary")
    n_xc = ns * d
    x0, u = z[:ns], z[ns : ns + N_CONTROLS]
    xc = z[ns + N_CONTROLS : ns + N_CONTROLS + n_xc]
    coll, x_end, margin = interval(x0, u, xc, par, rf, before)
    g = [coll, margin]
    if scheme.scheme != "radau":
        g.append(z[ns + N_CONTROLS + n_xc :] - x_end)
    h = par[2 * d + LENGTH_ROW]
    v_scale, us = scaling.state[0], scaling.control
    dt = travel_time_s(x0[0] * v_scale, xc[0:n_xc:ns] * v_scale, scheme, h)
    # Motoring and generating at once only burns battery energy, but where that costs nothing
    # (a full battery on a descent, where the brake would do as well) the tie is left open.
    # A tiny price on motor use settles it, so P_EM = P_mot - P_gen has one side zero.
    f = (dt / OBJECTIVE_UNIT_S + MOTOR_USE_PENALTY * (u[1] + u[2])
         + EXCESS_POWER_PENALTY * u[EXCESS_ROW]
         + secondary * secondary_objective(p, 0.0, u[0] * us[0] * dt, u[3] * us[3] * h))
    return ca.Function("window", [z_all, par, rf, secondary], [ca.vertcat(*g), f],
                       ["z", "par", "rider", "secondary"], ["g", "f"])


@functools.lru_cache(maxsize=8)
def _window_parts(p: Params, degree: int, scheme: str, rider_parameters: bool
                  ) -> tuple[ca.Function, dict[str, ca.Function]]:
    """One interval's window function and its derivatives' (:func:`window_derivatives`),
    which depend on the parameters and the scheme but not on the mesh: built once for every
    NLP of a route's solve (the coarse start, the meshes, the refinement's windows), 20 of
    the 37 ms of a 100-interval NLP's build."""
    sch = collocation_scheme(degree, scheme)
    scaling = Scaling.for_params(p)
    interval = _interval_function(p, sch, scaling, rider_parameters)
    n_w = N_CONTROLS + n_states(p) * degree + (0 if sch.scheme == "radau" else n_states(p))
    window = _window_function(p, sch, scaling, interval, n_w, n_rider_parameters(p))
    return window, window_derivatives(window)


def _nlpsol(nlp: dict[str, ca.MX], ipopt_options: dict[str, Any],
            derivatives: dict[str, Any]) -> ca.Function:
    """IPOPT on ``nlp`` with the windows' derivatives (:mod:`ebike_ocp.ocp.derivatives`)."""
    return ipopt.build(nlp, ipopt_options, **derivatives)


def travel_time_s(x0_v_mps: Any, coll_v_mps: Any, scheme: CollocationScheme, h_m: Any) -> Any:
    """Travel time of each interval, s: the quadrature of 1/v over the interval.

    ``coll_v_mps`` holds the speed at the collocation points (d rows, one column per
    interval), ``x0_v_mps`` at the interval starts (1 row), ``h_m`` the interval lengths (a
    number or one per interval); numpy or CasADi alike.
    """
    d = scheme.degree
    t = sum(scheme.B[j + 1] * h_m * dt_dx_s_per_m(coll_v_mps[j, :]) for j in range(d))
    if scheme.B[0] != 0.0:  # only for degree 1: Radau and Legendre give tau = 0 no weight
        t = t + scheme.B[0] * h_m * dt_dx_s_per_m(x0_v_mps)
    return t


def secondary_objective(p: Params, soc_final: Any, rider_work_j: Any, brake_work_j: Any) -> Any:
    """The secondary criterion in objective units: the battery energy left unused at the
    finish is worth BATTERY_ENERGY_PRICE_S_PER_WH, the rider's work costs
    RIDER_WORK_PRICE_S_PER_KJ, the brake's BRAKE_WORK_PRICE_S_PER_WH. Least battery energy:
    the final SOC, which falls with every joule drawn and rises with every joule regenerated
    (so braking what regeneration could keep costs, and assisting against the brake costs
    twice)."""
    e_wh = energy_capacity_j(p) / 3600.0
    return (RIDER_WORK_PRICE_S_PER_KJ * rider_work_j / 1000.0
            + BRAKE_WORK_PRICE_S_PER_WH * brake_work_j / 3600.0
            - BATTERY_ENERGY_PRICE_S_PER_WH * e_wh * soc_final) / OBJECTIVE_UNIT_S


def _constraint_groups(p: Params, d: int, radau: bool
                       ) -> tuple[tuple[tuple[str, slice | np.ndarray], ...], int]:
    """The named groups of an interval's constraint rows (slices or indices of its block) and
    the block's row count, for ``d`` collocation points (Radau: no continuity rows)."""
    ns = n_states(p)
    n_coll, n_force = ns * d, d + 1
    n_motor = 2 * (d + 1) if motor_model(p).limits_depend_on_state else 0
    n_ratio = len(motor_model(p).command_margins_w(0.0, 0.0, 0.0))
    n_lift = 1 if rider_model(p).lifts_excess_power else 0
    rows = state_rows(p)
    n_heat = d + 1 if "temp" in rows else 0
    n_floor = 1 if p.limits.climb_min_power_w > 0.0 else 0
    n_step = 2 if has_step_limit(p) else 0
    n_margin = n_force + n_motor + n_ratio + n_lift + n_heat + n_floor + n_step
    n_cont = 0 if radau else ns
    groups: tuple[tuple[str, slice | np.ndarray], ...] = (
        ("collocation", slice(0, n_coll)),
        ("rider force limit F_rider <= F_max", slice(n_coll, n_coll + n_force)),
        ("continuity", slice(n_coll + n_margin, n_coll + n_margin + n_cont)),
    ) + ((("motor limits (speed, rider power)", slice(n_coll + n_force, n_coll + n_force
                                                          + n_motor)),) if n_motor else ()) + (
        (("motor assist ratio P_mot <= r eta_g P_rider",
          slice(n_coll + n_force + n_motor, n_coll + n_force + n_motor + n_ratio)),)
        if n_ratio else ()) + (
        (("rider excess power e >= P_rider - P_c",
          slice(n_coll + n_force + n_motor + n_ratio,
                n_coll + n_force + n_motor + n_ratio + n_lift)),)
        if n_lift else ())
    # the rows after the lift's: the derate at each point (j = 0 first), the climb's floor
    # after the first point's derate, the step limit last
    at = n_coll + n_force + n_motor + n_ratio + n_lift
    heat_rows = [at + k + (1 if (k > 0 and n_floor) else 0) for k in range(n_heat)]
    floor_rows = [at + (1 if n_heat else 0)] if n_floor else []
    if heat_rows:
        groups += (("motor thermal derate P_assist <= P_peak (T_cut - T_m) / (T_cut - T_derate)",
                    np.array(heat_rows)),)
    if floor_rows:
        groups += (("climb floor P_rider + P_assist >= limits.climb_min_power_w",
                    np.array(floor_rows)),)
    if n_step:
        groups += (("rider power step |P_rider - P_rider before| <= limits.rider_step_max_w",
                    slice(n_coll + n_margin - n_step, n_coll + n_margin)),)
    n_g = n_coll + n_margin + n_cont
    return groups, n_g


def build_transcription(
    p: Params,
    n_intervals: int,
    dx_m: float,
    *,
    degree: int = 3,
    scheme: str = "radau",
    ipopt_options: dict[str, Any] | None = None,
    rider_parameters: bool = False,
) -> Transcription:
    """Build the collocation NLP for ``n_intervals`` intervals of ``dx_m`` metres.

    ``rider_parameters``: the rider's k, R and MVC are NLP parameters (set per solve through
    :meth:`Transcription.parameter_vector`); otherwise ``p.rider``'s values are built in."""
    import time

    t0 = time.perf_counter()
    sch = collocation_scheme(degree, scheme)
    scaling = Scaling.for_params(p)
    N, d = n_intervals, degree
    radau = sch.scheme == "radau"
    ns = n_states(p)
    n_w = N_CONTROLS + ns * d + (0 if radau else ns)

    w = ca.MX.sym("w", ns + n_w * N)
    n_rider = n_rider_parameters(p)
    n_road = (2 * d + ROAD_EXTRA) * N  # per interval: grades, headwinds, length, ratio, time
    # ... then the rider power before the start (W), the rider's and the secondary criterion's
    # weight (rider_inputs reads them from the end)
    par = ca.MX.sym("par", n_road + 1 + n_rider + 1)
    x_start = w[:ns]
    W = ca.reshape(w[ns:], n_w, N)
    XC = W[N_CONTROLS : N_CONTROLS + ns * d, :]
    ends = XC[ns * (d - 1) :, :] if radau else W[N_CONTROLS + ns * d :, :]
    X0 = ca.horzcat(x_start, ends[:, : N - 1])
    PAR = ca.reshape(par[:n_road], 2 * d + ROAD_EXTRA, N)
    RIDER = ca.repmat(par[n_road + 1 : n_road + 1 + n_rider], 1, N)

    groups, n_g = _constraint_groups(p, d, radau)
    # weighted by an NLP parameter (1: on; 0: the time alone, to measure what it costs)
    secondary_weight = par[n_road + 1 + n_rider]
    # Each interval's constraints and share of the objective depend only on its window of w:
    # its start state beside its block (ocp.derivatives), and with a step limit the interval
    # before's rider power ahead of them (the first interval's: the parameter before the start).
    window, window_funs = _window_parts(p, degree, scheme, rider_parameters)
    columns = contiguous_columns(N, ns + n_w, n_w)
    z = ca.vertcat(X0, W)
    if window_lead(p):
        before = ca.horzcat(par[n_road] / scaling.control[0], W[0, : N - 1])
        z = ca.vertcat(before, z)
        before_cols = np.concatenate([[-1], ns + n_w * np.arange(N - 1)])
        columns = np.hstack([before_cols[:, None], columns])
    windows = [z, PAR, RIDER, ca.repmat(secondary_weight, 1, N)]
    # The rest of the objective is linear: the battery energy left at the finish.
    f_linear = secondary_weight * secondary_objective(p, ends[2, N - 1], 0.0, 0.0)
    nlp, derivatives = windowed_nlp(window, w=w, par=par, windows=windows, f_linear=f_linear,
                                    columns=columns, derivatives=window_funs)

    solver = _nlpsol(nlp, ipopt_options or {}, derivatives)
    return Transcription(
        n_intervals=N,
        dx_m=dx_m,
        scheme=sch,
        scaling=scaling,
        solver=solver,
        n_w=n_w,
        n_g=n_g,
        g_groups=groups,
        build_time_s=time.perf_counter() - t0,
        params=p,
        nlp=nlp,
        rider_parameters=rider_parameters,
        derivatives=derivatives,
        n_states=ns,
    )


def constraint_bounds(tr: Transcription) -> tuple[np.ndarray, np.ndarray]:
    """lbg, ubg: equalities for collocation and continuity, margin >= 0."""
    lb = np.zeros(tr.n_g)
    ub = np.zeros(tr.n_g)
    for name, rows in tr.g_groups:
        if name not in ("collocation", "continuity"):
            ub[rows] = np.inf  # margins >= 0
    return np.tile(lb, tr.n_intervals), np.tile(ub, tr.n_intervals)


def state_box(p: Params, sof_max: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The states' bounds (physical), in the NLP's order: v within the limits, SOF in
    [0, ``sof_max``], SOC in [0, 1], and T_m, where carried, from 50 K below ambient to the
    drive's cut-off."""
    lim = p.limits
    rows = state_rows(p)
    lo_extra = {"temp": thermal_of(p.motor).ambient_c - 50.0}
    hi_extra = {"temp": thermal_of(p.motor).cutoff_c}
    return (np.array([lim.v_min_mps, 0.0, 0.0, *(lo_extra[k] for k in rows)]),
            np.array([lim.v_max_mps, sof_max, 1.0, *(hi_extra[k] for k in rows)]))


def variable_bounds(
    tr: Transcription,
    x_initial: np.ndarray,
    soc_final_min: float | None,
    sof_max: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """lbx, ubx (scaled): Eq. 8 box constraints, the initial state fixed, final SOC bound,
    SOF at most ``sof_max`` (the --effort goal)."""
    p = tr.params
    d = tr.scheme.degree
    lim = p.limits
    x_lo, x_hi = state_box(p, sof_max)
    u_lo = np.zeros(N_CONTROLS)
    e_hi = p.rider.p_max_w if rider_model(p).lifts_excess_power else 0.0
    u_hi = np.array(
        [p.rider.p_max_w, p.motor.p_motoring_max_w, p.motor.p_regen_max_w, lim.brake_max_n,
         e_hi]
    )
    xs, us = tr.scaling.state, tr.scaling.control
    n_ends = 0 if tr.radau else 1
    blk_lo = np.concatenate([u_lo / us, np.tile(x_lo / xs, d + n_ends)])
    blk_hi = np.concatenate([u_hi / us, np.tile(x_hi / xs, d + n_ends)])
    x0 = full_initial_state(p, x_initial) / xs
    lbx = np.concatenate([x0, np.tile(blk_lo, tr.n_intervals)])
    ubx = np.concatenate([x0, np.tile(blk_hi, tr.n_intervals)])
    if soc_final_min is not None:  # the final node's SOC (T_m, if carried, comes after it)
        k = tr.n_variables - tr.n_states + 2
        lbx[k] = max(lbx[k], soc_final_min)
    if tr.control_caps is not None:  # each interval's controls lead its block
        blocks = ubx[x0.size:].reshape(tr.n_intervals, blk_hi.size)
        blocks[:, :N_CONTROLS] = np.minimum(blocks[:, :N_CONTROLS], tr.control_caps / us)
    return lbx, ubx
