"""The methods a sweep runs on a case: the NLP, the DP, and the simulator's strategies.

Each returns a :class:`Plan`; the worker turns it into a row. The NLP reuses a built NLP per
mesh and parameter set's built-in fields (:mod:`ebike_ocp.ocp.reuse`) and warm-starts from the
last case solved on it, then refines the mesh as ``optimize`` does; the DP's numba kernels
are compiled once per worker process (and kept on disk by numba's cache), so only the first
DP case of a worker pays for compilation.
"""

from __future__ import annotations

import dataclasses
from collections import OrderedDict
from typing import Any

from ebike_ocp.errors import InputError
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan
from ebike_ocp.routes import Route

#: The DP's kernel threads in a sweep: one per case, the cluster's workers use the cores.
SWEEP_DP_THREADS = 1
#: Built NLPs a worker keeps (least recently used dropped first).
NLP_CACHE_SIZE = 32


def simulator_strategies() -> tuple[str, ...]:
    """The simulator's strategies a sweep can ride (the plan follower needs a plan file)."""
    from ebike_ocp.sim import STRATEGY_NAMES

    return tuple(s for s in STRATEGY_NAMES if s != "plan")


def _settings_class(method: str) -> type:
    if method == "nlp":
        from ebike_ocp.ocp import OcpSettings

        return OcpSettings
    if method == "dp":
        from ebike_ocp.dp import DPSettings

        return DPSettings
    from ebike_ocp.sim import SimSettings

    return SimSettings


def make_settings(method: str, settings: dict[str, Any]) -> Any:
    """The settings object of ``method`` ("nlp", "dp", "simulate" or "sim:<strategy>")."""
    kind = "simulate" if method.startswith("sim:") else method
    cls = _settings_class(kind)
    values = dict(settings)
    if kind == "dp":
        values.setdefault("threads", SWEEP_DP_THREADS)
    if kind == "nlp":
        # the time the secondary criterion costs is a diagnostic of one plan (one more solve
        # per case; the plan is the same): a sweep measures it only when asked
        values.setdefault("measure_secondary_cost", False)
    fields = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - fields)
    if unknown:
        raise InputError(f"unknown setting {unknown[0]!r} (known: {', '.join(sorted(fields))})")
    return cls(**values)


def check_method_settings(method: str, settings: dict[str, Any], where: str) -> None:
    """InputError naming ``where`` if the settings are unknown or out of range."""
    try:
        make_settings(method, settings)
    except InputError as exc:
        raise InputError(f"sweep spec {where}: {exc}") from None
    except TypeError as exc:  # a value of the wrong type reaching a comparison
        raise InputError(f"sweep spec {where}: {exc}") from None


class NlpCache:
    """The NLPs a worker has built, by :func:`ebike_ocp.ocp.reuse.nlp_key`."""

    def __init__(self, size: int = NLP_CACHE_SIZE) -> None:
        self.size = size
        self._nlps: OrderedDict[str, Any] = OrderedDict()

    def get(self, params: Params, mesh: Any, settings: Any, extra: dict[str, Any]) -> Any:
        from ebike_ocp.ocp.reuse import ReusableNlp, nlp_key

        key = nlp_key(params, mesh.n_intervals, mesh.dx_m, settings, extra)
        nlp = self._nlps.get(key)
        if nlp is None:
            nlp = ReusableNlp(params, mesh, settings, extra)
            self._nlps[key] = nlp
            while len(self._nlps) > self.size:
                self._nlps.popitem(last=False)
        self._nlps.move_to_end(key)
        return nlp

    def __len__(self) -> int:
        return len(self._nlps)


def run_nlp(route: Route, params: Params, settings: dict[str, Any], *, cache: NlpCache,
            warm_start: bool, time_limit_s: float) -> tuple[Plan, dict[str, Any]]:
    """The NLP's plan as ``optimize`` computes it, but from a uniform first mesh (a reused NLP
    keeps its size; ``optimize`` lays its first mesh out for the terrain): the uniform mesh
    on the worker's reused NLP (warm-started), then the adaptive refinement of the settings
    (``refine_rounds``; 0: the uniform mesh only). Every IPOPT run stops itself at the time
    limit (``max_wall_time``)."""
    from ebike_ocp.ocp.reuse import reusable_mesh

    s = make_settings("nlp", settings)
    s = dataclasses.replace(s, ipopt={**s.ipopt, "max_wall_time": float(time_limit_s)})
    mesh = reusable_mesh(route, params, s)
    nlp = cache.get(params, mesh, s, {})
    res = nlp.solve_refined(route, params, warm_start=warm_start)
    plan = res.plan
    rounds = plan.summary.get("mesh_refinement", [])
    uniform = res.uniform.plan
    extra = {"warm_started": res.uniform.warm_started,
             "warm_start_failed": res.uniform.warm_failed,
             "nlp_reused": bool(uniform.summary.get("nlp_reused")),
             # the reused NLP's build (0 when reused); refined meshes are built per case
             "build_time_s": float(uniform.summary.get("build_time_s", 0.0)),
             "iterations_total": res.iterations,
             "n_intervals": plan.summary.get("n_intervals"),
             "refine_rounds": max(0, len(rounds) - 1),
             "uniform_travel_time_s": uniform.travel_time_s if uniform.converged else None}
    return plan, extra


def run_dp(route: Route, params: Params, settings: dict[str, Any],
           check_time: Any) -> tuple[Plan, dict[str, Any]]:
    """The DP's plan (its progress callback checks the time limit between stages)."""
    from ebike_ocp.dp import solve_route_dp

    s = make_settings("dp", settings)
    res = solve_route_dp(route, params, s, progress=lambda stage, done, total: check_time())
    return res.plan, {}


def run_strategy(route: Route, params: Params, strategy: str,
                 settings: dict[str, Any]) -> tuple[Plan, dict[str, Any]]:
    """A simulator strategy's ride."""
    from ebike_ocp.sim import simulate_strategy

    s = make_settings(f"sim:{strategy}", settings)
    res = simulate_strategy(route, params, strategy, settings=s)
    return res.plan, {}
