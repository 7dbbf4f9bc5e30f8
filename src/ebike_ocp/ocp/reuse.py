"""Solve many parameter sets on one built NLP, warm-starting each from the last.

A built :class:`Transcription` takes the route (grade and headwind at each collocation point)
as NLP parameters, and the limits of the controls and states, the initial state and the
final-SOC bound as solve-time bounds. Parameter sets that differ only in those
(:data:`SOLVE_TIME_FIELDS`) therefore share one NLP: :func:`nlp_key` names the NLP a parameter
set needs, and a :class:`ReusableNlp` solves any parameter set with that key without building
anything. A sweep over motor power, speed limit, wind or initial charge builds one NLP per mesh;
one over battery capacity or mass builds one per value (everything else is built in as a
constant, which keeps the derivatives cheap).

A solve may start from the last converged solution of the same NLP (a neighbouring case of a
sweep); if that warm solve does not converge the case is solved again from the cold initial
guess, so a warm start can only save time, not lose a solution. A rider whose sustainable
power declines over a long ride is solved as :func:`~ebike_ocp.ocp.solve.solve_route` solves
him (the elapsed-time fixed point), from the neighbour's solution as the first guess.

:meth:`ReusableNlp.solve_refined` is what ``optimize`` computes: the uniform mesh solved on the
reused NLP, then the adaptive refinement of :func:`~ebike_ocp.ocp.solve.solve_route` (its
refined meshes are the case's own, built for it).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from ebike_ocp.mesh import MeshInputs, collocation_scheme, mesh_inputs
from ebike_ocp.model import motor_model, rider_model
from ebike_ocp.ocp import ipopt
from ebike_ocp.ocp.receding import WARM_START_OPTIONS
from ebike_ocp.ocp.settings import OcpSettings
from ebike_ocp.ocp.solve import (
    IPOPT_CONVERGED,
    OcpResult,
    make_plan,
    solve_mesh,
    solve_route,
    solve_with_time_reference,
)
from ebike_ocp.ocp.transcription import Transcription, build_transcription, variable_bounds
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.routes import Route

#: Parameters that reach the built NLP only through solve-time inputs: the box bounds of the
#: controls (rider.p_max_w, the motor's limits, the brake) and states (speed limits), the fixed
#: initial state, and the headwind parameters (the wind). ``rider.p_max_w`` and the motor's
#: limits also set the variables' scaling, which then stays that of the parameter set the NLP
#: was built for (a change of scaling moves the solution only within the solver's tolerance).
#: For the paper's rider and a motor whose limits are box bounds; see :func:`solve_time_fields`.
SOLVE_TIME_FIELDS: dict[str, tuple[str, ...]] = {
    "rider": ("p_max_w",),
    "motor": ("p_motoring_max_w", "p_regen_max_w"),
    "limits": ("v_max_mps", "v_min_mps", "brake_max_n"),
    "initial": ("v_mps", "sof", "soc"),
    "environment": ("wind_speed_mps", "wind_from_deg"),
}
#: Roads whose last solution an NLP keeps for warm starts.
WARM_STARTS_KEPT = 16


def solve_time_fields(params: Params) -> dict[str, tuple[str, ...]]:
    """:data:`SOLVE_TIME_FIELDS` that are solve-time inputs for ``params``' models: a motor
    whose limits depend on speed or rider power has them in the NLP's path constraints, and
    another rider model may use its power limit in the dynamics, so those stay built in."""
    fields = dict(SOLVE_TIME_FIELDS)
    if motor_model(params).limits_depend_on_state:
        fields.pop("motor")
    if not rider_model(params).p_max_is_only_a_bound:
        fields.pop("rider")
    return fields


def built_in_fields(params: Params) -> dict[str, Any]:
    """The parameters a built NLP holds as constants: all but the solve-time ones (and the
    set's name), with the rider's and the motor's model names."""
    built = params.to_dict()
    built.pop("name", None)
    for section, names in solve_time_fields(params).items():
        for n in names:
            built[section].pop(n, None)
    built["models"] = [getattr(type(params.rider), "model", ""),
                       getattr(type(params.motor), "model", "")]
    return built


def nlp_key(params: Params, n_intervals: int, dx_m: float, settings: OcpSettings,
            extra_options: dict[str, Any] | None = None) -> str:
    """A name for the NLP that ``params`` needs on a mesh of ``n_intervals`` x ``dx_m``: equal
    for parameter sets that differ only in :data:`SOLVE_TIME_FIELDS` (and their name)."""
    blob = json.dumps(
        {"params": built_in_fields(params), "n": n_intervals, "dx_m": round(dx_m, 9),
         "degree": settings.degree, "scheme": settings.scheme,
         "ipopt": settings.ipopt_options(), "extra": extra_options or {}},
        sort_keys=True, default=str,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


@dataclass
class _Solution:
    """What a warm start needs: the primal and dual solution."""

    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray


@dataclass
class ReuseSolve:
    """One solve on a reused NLP: the plan, and how it was reached."""

    plan: Plan
    warm_started: bool  # the returned plan came from a warm start
    warm_failed: bool  # a warm start did not converge; the plan is from the cold retry
    solve_time_s: float  # all IPOPT runs of this solve, s
    iterations: int  # all IPOPT iterations of this solve
    transcription: Transcription | None = dataclasses.field(repr=False, default=None)
    raw: dict[str, Any] = dataclasses.field(repr=False, default_factory=dict)
    time_reference: dict[str, Any] | None = None  # the elapsed-time fixed point's report
    failed_iterations: int = 0  # IPOPT iterations of a warm start that did not converge

    @property
    def converged(self) -> bool:
        return self.plan.converged


@dataclass
class RefinedSolve:
    """A reused NLP's uniform solve refined as ``optimize`` refines it: the final result, and
    the uniform solve it started from."""

    result: OcpResult
    uniform: ReuseSolve

    @property
    def plan(self) -> Plan:
        return self.result.plan

    @property
    def iterations(self) -> int:
        """Every IPOPT iteration of the case as solve_route counts them, and a failed warm
        start's on the uniform mesh."""
        s = self.plan.summary
        total = int(s.get("iterations_total", s.get("iterations", 0)))
        return total + self.uniform.failed_iterations


class ReusableNlp:
    """One built NLP and its solvers (cold and warm-start), reused across parameter sets.

    ``extra_ipopt``: options over the settings' own for both solvers, e.g. ``max_wall_time``
    (a per-solve time limit, s).
    """

    def __init__(self, params: Params, mesh: MeshInputs, settings: OcpSettings,
                 extra_ipopt: dict[str, Any] | None = None) -> None:
        self.settings = settings
        self.extra_ipopt = dict(extra_ipopt or {})
        # the rider model's measured IPOPT preferences, as a fresh build's (ocp.ipopt)
        opts = ipopt.options({**settings.ipopt, **self.extra_ipopt},
                             rider_model=rider_model(params).name)
        self.key = nlp_key(params, mesh.n_intervals, mesh.dx_m, settings, self.extra_ipopt)
        self.transcription: Transcription = build_transcription(
            params, mesh.n_intervals, mesh.dx_m, degree=settings.degree,
            scheme=settings.scheme, ipopt_options=opts,
        )
        self.warm_solver = self.transcription.make_solver({**opts, **WARM_START_OPTIONS})
        self.build_time_s = self.transcription.build_time_s
        # the last converged solution for each road (one NLP serves every route of its mesh
        # length: a warm start from another road would be a poor one)
        self._last: OrderedDict[str, _Solution] = OrderedDict()
        self.n_solves = 0

    def accepts(self, params: Params, mesh: MeshInputs) -> bool:
        """Can this NLP solve ``params`` on ``mesh``?"""
        return self.key == nlp_key(params, mesh.n_intervals, mesh.dx_m, self.settings,
                                   self.extra_ipopt)

    def solve(self, route: Route, params: Params, mesh: MeshInputs, *,
              warm_start: bool = True) -> ReuseSolve:
        """The minimum-time plan for ``params`` (which this NLP must accept) on ``mesh``,
        warm-started (if ``warm_start``) from the last converged solution on the same road."""
        if not self.accepts(params, mesh):
            raise ValueError("this NLP was built for parameters that differ in built-in fields")
        init = params.initial
        x0 = np.array([init.v_mps, init.sof, init.soc])
        tr = dataclasses.replace(self.transcription, params=params)
        total_time, total_iter = 0.0, 0
        warm_failed = False
        failed_iter = 0
        road = _road_key(mesh)
        last = self._last.get(road)
        uses_time = rider_model(params).uses_elapsed_time
        if warm_start and last is not None:
            lbx, ubx = variable_bounds(tr, x0, self.settings.soc_final_min,
                                       self.settings.sof_max)
            start = _Solution(np.clip(last.w, lbx, ubx), last.lam_x, last.lam_g)
            if uses_time:  # the fixed point, from the neighbour's solution
                raw, ref = solve_with_time_reference(tr, mesh, x0, self.settings, start.w)
            else:
                # (the ignore below: a _Solution has the w, lam_x, lam_g a warm start reads;
                # no common base type)
                raw = solve_mesh(dataclasses.replace(tr, solver=self.warm_solver), mesh, x0,
                                 self.settings, warm_start=start)  # type: ignore[arg-type]
                ref = None
            total_time += raw["solve_time_s"]
            total_iter += _iterations(raw, ref)
            if str(raw["stats"].get("return_status")) in IPOPT_CONVERGED:
                return self._finish(tr, mesh, raw, ref, route, params, True, False,
                                    total_time, total_iter)
            warm_failed = True
            failed_iter = total_iter
        if uses_time:
            raw, ref = solve_with_time_reference(tr, mesh, x0, self.settings)
        else:
            raw, ref = solve_mesh(tr, mesh, x0, self.settings), None
        total_time += raw["solve_time_s"]
        total_iter += _iterations(raw, ref)
        return self._finish(tr, mesh, raw, ref, route, params, False, warm_failed, total_time,
                            total_iter, failed_iter)

    def solve_refined(self, route: Route, params: Params, *,
                      warm_start: bool = True) -> RefinedSolve:
        """What :func:`~ebike_ocp.ocp.solve.solve_route` computes with this NLP's settings:
        the uniform mesh solved here (reused, warm-started as :meth:`solve`), then refined
        where the ride shows a defect (``settings.refine_rounds``; 0: the uniform solve)."""
        first: list[ReuseSolve] = []

        def first_solve(mesh: MeshInputs, x_initial: np.ndarray
                        ) -> tuple[Transcription, dict[str, Any], dict[str, Any] | None]:
            res = self.solve(route, params, mesh, warm_start=warm_start)
            first.append(res)
            return cast(Transcription, res.transcription), res.raw, res.time_reference

        result = solve_route(route, params, self.settings, raise_on_failure=False,
                             first_solve=first_solve)
        uniform = first[0]
        s = result.plan.summary
        s["nlp_reused"] = uniform.plan.summary["nlp_reused"]
        s["warm_started"] = uniform.warm_started
        s["uniform_build_time_s"] = uniform.plan.summary["build_time_s"]  # 0: reused
        return RefinedSolve(result, uniform)

    def _finish(self, tr: Transcription, mesh: MeshInputs, raw: dict[str, Any],
                ref: dict[str, Any] | None, route: Route, params: Params, warm: bool,
                warm_failed: bool, total_time: float, total_iter: int,
                failed_iter: int = 0) -> ReuseSolve:
        self.n_solves += 1
        plan = make_plan(tr, mesh, raw, route, self.settings, params=params)
        if ref is not None:
            plan.summary["elapsed_time_reference"] = ref
        plan.summary["build_time_s"] = self.build_time_s if self.n_solves == 1 else 0.0
        plan.summary["nlp_reused"] = self.n_solves > 1
        plan.summary["warm_started"] = warm
        if plan.converged:
            road = _road_key(mesh)
            self._last[road] = _Solution(raw["w"], raw["lam_x"], raw["lam_g"])
            self._last.move_to_end(road)
            while len(self._last) > WARM_STARTS_KEPT:
                self._last.popitem(last=False)
        return ReuseSolve(plan, warm, warm_failed, total_time, total_iter, tr, raw, ref,
                          failed_iter)


def _iterations(raw: dict[str, Any], ref: dict[str, Any] | None) -> int:
    """IPOPT iterations of one solve (every pass of the elapsed-time fixed point)."""
    if ref is not None:
        return int(ref["ipopt_iterations_all_passes"])
    return int(raw["stats"].get("iter_count", 0))


def _road_key(mesh: MeshInputs) -> str:
    """The road a solution was found on: its grades and headwinds at the collocation points."""
    h = hashlib.sha256(np.ascontiguousarray(mesh.grade, dtype=float).tobytes())
    h.update(np.ascontiguousarray(mesh.headwind_mps, dtype=float).tobytes())
    if mesh.grade_points is not None:
        h.update(np.ascontiguousarray(mesh.grade_points, dtype=float).tobytes())
    return h.hexdigest()[:16]


def reusable_mesh(route: Route, params: Params, settings: OcpSettings) -> MeshInputs:
    """The NLP's inputs for ``route`` under ``params`` (the wind enters here)."""
    scheme = collocation_scheme(settings.degree, settings.scheme)
    return mesh_inputs(route, settings.dx_m, params, scheme)


__all__ = ["SOLVE_TIME_FIELDS", "RefinedSolve", "ReusableNlp", "ReuseSolve", "built_in_fields",
           "nlp_key", "reusable_mesh", "solve_time_fields"]

