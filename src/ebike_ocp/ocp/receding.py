"""Shrinking-horizon re-planning on NLPs built once.

The NLP of the whole route is built once (and, with ``shrink_ratio``, a short ladder of NLPs
over the route's tails: N, r N, r^2 N, ... intervals, all built before the ride). To re-plan
from node k with a measured state, the smallest NLP that still covers nodes k .. N is used: the
intervals of it that lie before k are frozen (their variables fixed at the last solution, their
constraints switched off by infinite bounds; IPOPT removes fixed variables), the state at node k
is fixed to the measurement, and IPOPT is warm-started from the last primal and dual solution
(shifted into the smaller NLP) with a small barrier parameter. Bounds and the route inputs are
solve-time arguments, so no expression is rebuilt between re-plans. As the ride proceeds the
problems get smaller, and so does the cost of every IPOPT iteration (function evaluations and
the KKT factorisation scale with the number of intervals).

``soc_min``: a SOC floor along the whole plan (a reserve against a battery that holds less than
its label), applied as a bound on every SOC variable after the start.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ebike_ocp.mesh import MeshInputs, collocation_scheme, mesh_inputs
from ebike_ocp.model import rider_model
from ebike_ocp.ocp import ipopt
from ebike_ocp.ocp.initial_guess import initial_guess
from ebike_ocp.ocp.settings import OcpSettings
from ebike_ocp.ocp.solve import OcpResult, interval_ref_times_s, make_plan, time_fixed_point
from ebike_ocp.ocp.transcription import (
    N_CONTROLS,
    N_STATES,
    Transcription,
    build_transcription,
    constraint_bounds,
    has_step_limit,
    n_rider_parameters,
    rider_inputs,
    state_box,
    variable_bounds,
)
from ebike_ocp.params import Params, Rider
from ebike_ocp.routes import Route

WARM_START_OPTIONS: dict[str, Any] = {
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-6,
    "warm_start_bound_frac": 1e-6,
    "warm_start_slack_bound_push": 1e-6,
    "warm_start_slack_bound_frac": 1e-6,
    "warm_start_mult_bound_push": 1e-6,
    "mu_init": 1e-6,
}
MIN_TAIL_INTERVALS = 8  # the smallest NLP of the ladder
#: The first plan's passes of the elapsed-time fixed point at most (a rider with a long-ride
#: decline): the re-plans refresh the reference from the last plan's times as they go.
FIRST_PLAN_TIME_PASSES = 2
# IPOPT stopped by a budget, not by trouble: the next re-plan resumes from where it stopped
RESUMABLE = ("Maximum_WallTime_Exceeded", "Maximum_Iterations_Exceeded",
             "Maximum_CpuTime_Exceeded")


@dataclass
class _Tail:
    """An NLP over the last ``n`` intervals of the route (offset ``N - n``) and its solver."""

    n: int
    offset: int
    tr: Transcription
    solver: ca.Function
    recovery: ca.Function  # the same NLP with the adaptive barrier rule, for a poor warm start


class ShrinkingHorizonPlanner:
    """Plans a route once, then re-plans the rest of it from measured states.

    ``max_iter`` bounds each re-plan's IPOPT iterations (the budget: it does not depend on the
    machine's load) and ``max_wall_time_s``, if given, its wall time (IPOPT's
    ``max_wall_time``; None: no such cap, so a re-plan's result is the same on any machine);
    a re-plan that does not converge within them is reported as such and the caller keeps
    its last good plan (``last`` is only replaced by converged solutions; the next
    re-plan is warm-started from the iterate such a re-plan stopped at, ``warm``).
    ``replan_options``: IPOPT options of the re-plans only, over the warm-start ones.
    ``shrink_ratio`` (e.g. 0.8): build the ladder of tail NLPs so that re-plans late in the
    ride solve smaller problems; None: every re-plan solves the full-length NLP.
    """

    def __init__(
        self,
        route: Route,
        params: Params,
        settings: OcpSettings | None = None,
        *,
        max_wall_time_s: float | None = None,
        max_iter: int = 200,
        replan_options: dict[str, Any] | None = None,
        shrink_ratio: float | None = None,
        soc_min: float | None = None,
    ) -> None:
        t0 = time.perf_counter()
        self.route = route
        self.params = params
        self.settings = settings or OcpSettings()
        self.soc_min = soc_min
        scheme = collocation_scheme(self.settings.degree, self.settings.scheme)
        self.mesh: MeshInputs = mesh_inputs(route, self.settings.dx_m, params, scheme)
        self.transcription: Transcription = self._build(self.mesh.n_intervals)
        self._warm_opts = {
            **self.settings.ipopt_options(),
            **WARM_START_OPTIONS,
            **({} if max_wall_time_s is None else {"max_wall_time": max_wall_time_s}),
            "max_iter": max_iter,
            **(replan_options or {}),
        }
        # A warm start that is far from the new solution (the rider's parameters have changed,
        # or the last re-plan stopped short) needs the adaptive barrier rule: a fixed small
        # barrier parameter crawls from there.
        self._recovery_opts = {
            **self._warm_opts,
            "mu_strategy": self.settings.ipopt_options().get("mu_strategy", "adaptive"),
            "mu_init": WARM_START_OPTIONS["mu_init"],
        }
        N = self.mesh.n_intervals
        sizes = [N]
        if shrink_ratio is not None:
            if not 0.0 < shrink_ratio < 1.0:
                raise ValueError(f"shrink_ratio must lie in (0, 1), got {shrink_ratio}")
            while sizes[-1] > MIN_TAIL_INTERVALS:
                nxt = max(math.floor(sizes[-1] * shrink_ratio), MIN_TAIL_INTERVALS)
                if nxt >= sizes[-1]:
                    break
                sizes.append(nxt)
        self.tails: list[_Tail] = []
        for n in sizes:
            tr = self.transcription if n == N else self._build(n)
            self.tails.append(_Tail(n, N - n, tr, tr.make_solver(self._warm_opts),
                                    tr.make_solver(self._recovery_opts)))
        grades, winds = self.mesh.point_inputs(self.transcription.scheme.degree)
        self._grades, self._winds = grades, winds
        self.build_time_s = time.perf_counter() - t0
        self.last: OcpResult | None = None
        # warm start of the next re-plan: the last good solution, or the iterate a re-plan
        # stopped at when it ran out of time or iterations (its progress is not thrown away)
        self.warm: OcpResult | None = None
        # the inputs (k, R, MVC factors, usable force, headwind offset) of `last` and `warm`
        n_rider = n_rider_parameters(self.params)
        self._last_inputs = self._warm_inputs = np.append(np.ones(n_rider), 0.0)

    def _build(self, n: int) -> Transcription:
        s = self.settings
        return build_transcription(self.params, n, self.mesh.dx_m, degree=s.degree,
                                   scheme=s.scheme, ipopt_options=s.ipopt_options(),
                                   rider_parameters=True)

    @property
    def nodes_m(self) -> np.ndarray:
        return self.mesh.nodes_m

    # --- bounds and the layout of a tail inside the full vector
    def _bounds(self, tr: Transcription, x0: np.ndarray, soc_floor: float | None = None
                ) -> tuple[Any, Any, Any, Any]:
        lbx, ubx = variable_bounds(tr, x0, self.settings.soc_final_min)
        floor = self.soc_min if soc_floor is None else soc_floor
        if floor is not None and floor > 0.0:
            d = tr.scheme.degree
            ns = tr.n_states
            soc_idx = [N_CONTROLS + ns * j + 2 for j in range(d)]
            if not tr.radau:
                soc_idx.append(N_CONTROLS + ns * d + 2)
            for i in soc_idx:
                sl = slice(ns + i, None, tr.n_w)
                lbx[sl] = np.maximum(lbx[sl], floor / tr.scaling.state[2])
        lbg, ubg = constraint_bounds(tr)
        return lbx, ubx, lbg, ubg

    def _step_from(self, tail: _Tail, base_w: np.ndarray) -> tuple[float, np.ndarray] | None:
        """The rider power (W) and the grade points of the interval before ``tail`` in the
        plan ``base_w`` (the full NLP's vector), from which the tail's first interval may
        step by the limit (None: the route's start, or no step limit)."""
        tr = self.transcription
        if tail.offset == 0 or not has_step_limit(self.params):
            return None
        return tr.rider_power_w(base_w, tail.offset - 1), self._grades[tail.offset - 1]

    def _to_tail(self, tail: _Tail, full: np.ndarray) -> np.ndarray:
        return self.transcription.span(full, tail.offset)

    def _from_tail(self, tail: _Tail, base: np.ndarray, sub: np.ndarray) -> np.ndarray:
        """``base`` with the tail's answer ``sub``, its start state too: a re-plan from the
        tail's first node fixed the measured state there, which the whole route holds as the
        end of the ridden interval before it (its constraints are off: see
        :meth:`_whole_route`)."""
        return self.transcription.with_span(base, tail.offset, sub, start_too=True)

    def initial_plan(self) -> OcpResult:
        """The open-loop plan from the parameters' initial state (cold start)."""
        tr, mesh, p = self.transcription, self.mesh, self.params
        init = p.initial
        x0 = np.array([init.v_mps, init.sof, init.soc])
        lbx, ubx, lbg, ubg = self._bounds(tr, x0)
        t0 = time.perf_counter()
        states, controls = initial_guess(mesh.nodes_m, mesh.grade, mesh.headwind_mps, p, x0)
        tau = tr.scheme.tau[1:]
        coll = states[:, :-1, None] + (states[:, 1:, None] - states[:, :-1, None]) * tau
        w0 = np.clip(tr.pack(states, controls, coll.transpose(0, 2, 1)), lbx, ubx)
        guess_time = time.perf_counter() - t0
        t1 = time.perf_counter()
        bounds = {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        runs: list[dict[str, Any]] = []
        pars: list[np.ndarray] = []  # each run's parameters (the last one's rider: below)

        def solve_once(elapsed_s: np.ndarray) -> dict[str, Any]:
            # a pass after the first starts from its primal solution (no multipliers: the
            # cold solver's options)
            pars.append(tr.parameter_vector(self._grades, self._winds, elapsed_s=elapsed_s))
            runs.append(ipopt.run(tr.solver, {"x0": runs[-1]["w"] if runs else w0,
                                              "p": pars[-1], **bounds}))
            return runs[-1]

        # a long-ride decline: the fixed point of solve.py, from the guess's times (two passes
        # at most: each re-plan refreshes the reference from the last plan's times)
        raw, _ = time_fixed_point(solve_once, lambda w: interval_ref_times_s(tr, mesh, w), p,
                                  np.cumsum(np.diff(mesh.nodes_m) / states[0, 1:]),
                                  FIRST_PLAN_TIME_PASSES if rider_model(p).uses_elapsed_time
                                  else 1)
        raw.update(bounds, solve_time_s=time.perf_counter() - t1, guess_time_s=guess_time)
        plan = make_plan(tr, mesh, raw, self.route, self.settings)
        result = OcpResult(plan, raw["w"], raw["lam_x"], raw["lam_g"], tr, mesh)
        if plan.converged:
            self.last = self.warm = result
            n_rider = n_rider_parameters(self.params)
            self._last_inputs = self._warm_inputs = np.append(rider_inputs(pars[-1], n_rider),
                                                              0.0)
        return result

    def tail_for(self, node: int) -> _Tail:
        """The smallest NLP of the ladder that covers nodes ``node`` .. N."""
        remaining = self.mesh.n_intervals - node
        fits = [t for t in self.tails if t.n >= remaining]
        return min(fits, key=lambda t: t.n)

    def replan(self, node: int, state: np.ndarray, rider: Rider | None = None,
               force_limit_factor: float = 1.0, headwind_offset_mps: float = 0.0,
               t_s: float | None = None) -> OcpResult:
        """Re-plan from ``node`` (0 .. N-1) with the measured ``state`` (v, SOF, SOC and, as a
        drive reports it, the motor's winding temperature T_m, degC).

        The state is clipped into the NLP's bounds (a stopped rider counts as riding at
        ``limits.v_min_mps``). T_m is used where the NLP carries it (a motor whose heat can
        bind) and dropped elsewhere; a state without it, or with NaN there (not measured),
        starts from the last plan's T_m at the node. Warm-started from the last good
        solution. ``rider``: the rider to plan for (his k, R and MVC are NLP parameters;
        None: the nominal rider), with ``state``'s SOF on his scale; ``force_limit_factor``:
        the fraction of his F_max the plan may use; ``headwind_offset_mps``: a headwind
        along the heading added to the route's own over the rest of the route (an estimate
        of the wind met so far); ``t_s``: the ride's measured time at ``node``, where the
        re-plan's clock starts (a rider's long-ride decline CP(t) is taken at it plus the
        last plan's times from the node on); None: the last plan's own time there. The
        plan's table keeps the last plan's clock (its ridden part is the old plan's): its
        finish on the ride's clock is ``t_s`` plus its time from the node on.
        """
        if self.last is None:
            raise RuntimeError("replan needs a converged initial plan first")
        full = self.transcription
        N = full.n_intervals
        if not 0 <= node < N:
            raise ValueError(f"node must lie in [0, {N - 1}], got {node}")
        x = self._measured_state(state)
        tail = self.tail_for(node)
        tr, k = tail.tr, node - tail.offset  # k: the node within the tail
        base = self.warm if self.warm is not None else self.last
        w0 = self._to_tail(tail, base.w)
        lam_x0 = self._to_tail(tail, base.lam_x)
        lam_g0 = base.lam_g[full.n_g * tail.offset:]
        lbx, ubx, lbg, ubg = self._start_at(tr, k, w0, x)
        winds = self._winds[tail.offset:] + headwind_offset_mps
        # the rider's long-ride decline at the last plan's times from the node on (an
        # approximation of the rest of the ride's that each re-plan refreshes), on the ride's
        # clock: the ridden intervals are the old plan's, not the ride's
        elapsed = self._elapsed_reference(base, node, t_s)[tail.offset:]
        par = tr.parameter_vector(self._grades[tail.offset:], winds, rider, force_limit_factor,
                                  elapsed_s=elapsed, step_from=self._step_from(tail, base.w))
        inputs = np.append(rider_inputs(par, n_rider_parameters(self.params)),
                           headwind_offset_mps)
        solver = tail.recovery if self._far_from_warm(inputs) else tail.solver
        bounds = {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        sub = ipopt.run(solver, {"x0": np.clip(w0, lbx, ubx), "lam_x0": lam_x0,
                                 "lam_g0": lam_g0, "p": par, **bounds})
        sub.update(bounds, guess_time_s=0.0)
        raw = self._whole_route(tail, base, sub, k, node)
        w, lam_x, lam_g = raw["w"], raw["lam_x"], raw["lam_g"]
        params = (self.params if rider is None
                  else dataclasses.replace(self.params, rider=rider))
        mesh = self.mesh
        if headwind_offset_mps != 0.0:  # the plan's table shows the wind it was made for
            mesh = dataclasses.replace(
                mesh, headwind_mps=mesh.headwind_mps + headwind_offset_mps,
                headwind_points=(None if mesh.headwind_points is None
                                 else mesh.headwind_points + headwind_offset_mps))
        plan = make_plan(full, mesh, raw, self.route, self.settings, params=params)
        # one result type for a solve and a re-plan: the new plan of the whole route (the
        # ridden part frozen), and its cost (in the plan's summary)
        result = OcpResult(plan, w, lam_x, lam_g, full, mesh, node=node,
                           n_intervals_solved=tail.n)
        self._remember(result, inputs)
        result.recovery = solver is tail.recovery
        return result

    def _start_at(self, tr: Transcription, k: int, w0: np.ndarray, x: np.ndarray
                  ) -> tuple[Any, Any, Any, Any]:
        """The bounds of tail ``tr`` for a re-plan from its node ``k``: the intervals before
        it frozen at the warm start ``w0``, the state at it fixed to the measurement ``x``
        (T_m from ``w0`` where ``x`` has none), which ``w0`` gets too."""
        # a measured SOC below the reserve: the reserve starts from it
        floor = None if self.soc_min is None else min(self.soc_min, float(x[2]))
        lbx, ubx, lbg, ubg = self._bounds(tr, w0[:tr.n_states] * tr.scaling.state, floor)
        if k > 0:
            frozen = slice(tr.n_states, tr.block_slice(k - 1).stop)
            lbx[frozen] = w0[frozen]
            ubx[frozen] = w0[frozen]
            lbg[: tr.n_g * k] = -np.inf
            ubg[: tr.n_g * k] = np.inf
        sl = tr.node_state_slice(k)
        if x.size < tr.n_states:  # T_m not measured: the last plan's at the node
            x = np.append(x, w0[sl][x.size:] * tr.scaling.state[x.size:])
        xs = x / tr.scaling.state
        lbx[sl] = xs
        ubx[sl] = xs
        w0[sl] = xs
        return lbx, ubx, lbg, ubg

    def _measured_state(self, state: np.ndarray) -> np.ndarray:
        """A re-plan's measured ``state`` in the NLP's bounds and with its states only: T_m
        dropped where the NLP does not carry it or it is NaN (not measured)."""
        x = np.asarray(state, dtype=float).ravel()
        n = self.transcription.n_states
        if x.size > n or not np.isfinite(x[N_STATES:]).all():
            x = x[:N_STATES]
        lo, hi = state_box(self.params)
        return np.clip(x, lo[:x.size], hi[:x.size])

    def _elapsed_reference(self, base: OcpResult, node: int, t_s: float | None
                           ) -> np.ndarray:
        """The reference time of each interval of the whole route (the end of it) for a
        re-plan from ``node``: ``base``'s, shifted so that its time at the node is ``t_s``
        (None: not shifted)."""
        ref = interval_ref_times_s(self.transcription, self.mesh, base.w)
        if t_s is None:
            return ref
        return ref + (float(t_s) - (float(ref[node - 1]) if node > 0 else 0.0))

    def _whole_route(self, tail: Any, base: OcpResult, sub: dict[str, Any], k: int,
                     node: int) -> dict[str, Any]:
        """The whole route's vectors of a tail's solution ``sub`` (tail node ``k``, route
        node ``node``): the part before the tail from ``base``, the bounds of the ridden
        part open."""
        full = self.transcription
        assert self.last is not None
        tr = tail.tr
        w = self._from_tail(tail, base.w, sub["w"])
        lam_x = self._from_tail(tail, base.lam_x, sub["lam_x"])
        n_head = full.n_g * tail.offset
        lam_g = np.concatenate([base.lam_g[:n_head], sub["lam_g"]])
        flbx, fubx, flbg, fubg = self._bounds(full,
                                              self.last.w[:full.n_states] * full.scaling.state)
        flbg[: n_head + tr.n_g * k] = -np.inf
        fubg[: n_head + tr.n_g * k] = np.inf
        flbx[: full.n_states + full.n_w * node] = -np.inf
        fubx[: full.n_states + full.n_w * node] = np.inf
        g = np.concatenate([np.zeros(n_head), sub["g"]])
        return {**sub, "w": w, "lam_x": lam_x, "lam_g": lam_g, "g": g,
                "lbx": flbx, "ubx": fubx, "lbg": flbg, "ubg": fubg}

    def _remember(self, result: OcpResult, inputs: np.ndarray) -> None:
        """Keep a converged re-plan as the last good one and the warm start; a resumable
        failure with finite vectors as the warm start only; else warm-start from the last
        good one again."""
        if result.converged:
            self.last = self.warm = result
            self._last_inputs = self._warm_inputs = inputs
        elif (result.solver_status in RESUMABLE
              and all(np.isfinite(a).all() for a in (result.w, result.lam_x, result.lam_g))):
            self.warm = result
            self._warm_inputs = inputs
        else:
            self.warm = self.last
            self._warm_inputs = self._last_inputs

    def _far_from_warm(self, inputs: np.ndarray) -> bool:
        """Is the warm start a poor one: the last re-plan stopped short, or the rider's
        parameters or the wind have changed since (``inputs``: k, R, MVC factors, which count
        at any change, the usable force, by over 1 %, the headwind offset, by over 1 m/s)?"""
        if self.warm is not self.last:
            return True
        prev = self._warm_inputs
        n = n_rider_parameters(self.params)
        return bool(np.any(inputs[: n - 1] != prev[: n - 1])
                    or abs(inputs[n - 1] - prev[n - 1]) > 0.01
                    or abs(inputs[n] - prev[n]) > 1.0)
