"""Settings of the spatial-domain minimum-time problem and its transcription."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from ebike_ocp.errors import InputError
from ebike_ocp.mesh.defaults import DEFAULT_DEGREE, DEFAULT_SCHEME
from ebike_ocp.ocp.ipopt import DEFAULT_OPTIONS

#: IPOPT's defaults, kept in the solver seam (:mod:`ebike_ocp.ocp.ipopt`).
DEFAULT_IPOPT_OPTIONS: dict[str, Any] = DEFAULT_OPTIONS


#: The mesh step a plan may ask for, m (``OcpSettings.dx_m``, the MPC's ``MpcConfig.dx_m``).
MIN_DX_M, MAX_DX_M = 1.0, 5000.0


def check_mesh_step(field_name: str, dx_m: float) -> None:
    """InputError naming ``field_name`` unless ``dx_m`` is a mesh step a plan may ask for."""
    if not (math.isfinite(dx_m) and MIN_DX_M <= dx_m <= MAX_DX_M):
        raise InputError.bad_value(field_name, dx_m,
                                   f"must lie between {MIN_DX_M:g} and {MAX_DX_M:g} m",
                                   shown=f"{dx_m:g}")


@dataclass(frozen=True)
class OcpSettings:
    """How the problem is posed and transcribed.

    dx_m: mesh step, m (the route is resampled to the nearest uniform step that ends at the
    finish); degree / scheme: collocation points per interval; soc_final_min: lower bound on
    SOC at the finish (None: only SOC >= 0); sof_max: upper bound on SOF along the ride (the
    ``--effort`` goal, ``ebike_ocp.plan.goal``; 1: none); ipopt: options passed to IPOPT over the
    defaults.

    Mesh refinement (docs/model.md, "Constraints along the road"): after a solve every
    interval is ridden under its controls on the route at ``road_step_m``; an interval inside
    which the speed passes v_max by more than ``refine_speed_tol`` (relative) is split into
    ``refine_split`` equal ones (never shorter than ``min_dx_m``) and the problem solved again,
    at most ``refine_rounds`` times (0: the uniform mesh only).

    max_memory_mb: the refinement stops before a mesh whose memory estimate
    (``ocp.budget.nlp_estimate``) exceeds this, MB, and says so in the summary (None: no limit).

    measure_secondary_cost: solve the final mesh once more for the travel time alone (from
    the solution) and report what the secondary criterion costs (off by default: on the
    century it was 4 s for a 0.0002 s answer; :meth:`accurate` and ``validate`` ask for it).

    refine_off_speed: refine every interval whose ride ends off the plan's speed (the old
    accuracy rule, which cut the century to a 31 m mesh); by default only those near the cap
    (``ocp.solve.audit_between_rows``), the rest reported.

    first_mesh: "terrain" (``ocp.first_mesh``: about ``terrain_intervals_per_uniform`` times
    the uniform mesh's intervals, spread by ``terrain_weights`` = shares of distance, guessed
    riding time and grade change, each between ``terrain_min_dx_m`` and
    ``terrain_max_dx_m``) or "uniform" (``dx_m`` everywhere).

    coarse_start_every: the first mesh's solve starts from the solution of a coarse mesh made
    of every this many of its nodes (``ocp.solve.coarse_start``: a fifth of the intervals
    solve in a fraction of the time, and the first mesh then starts near its answer; 1: from
    the initial guess; None: by the motor, ``ocp.solve.coarse_every``: every 3rd node for a
    drive whose assist fades at a cut-off speed, every 5th otherwise); coarse_start_mu:
    IPOPT's first barrier parameter from that start (a primal start: the coarse multipliers
    do not fit the first mesh's finer structure).

    refine_in_windows: a refined mesh is solved only in windows around the intervals the
    audit cut, each window's ends held at the plan's states (``ocp.windows``: on the century
    a quarter of the whole refined solve's time, for 0.4 s of travel time); False
    (:meth:`accurate`), and the Legendre scheme, solve every refined mesh whole.
    """

    dx_m: float = 125.0
    degree: int = DEFAULT_DEGREE
    scheme: str = DEFAULT_SCHEME
    soc_final_min: float | None = None
    ipopt: dict[str, Any] = field(default_factory=dict)
    sof_max: float = 1.0
    refine_rounds: int = 6
    refine_speed_tol: float = 0.001
    refine_split: int = 4
    min_dx_m: float = 4.0
    road_step_m: float = 10.0
    measure_secondary_cost: bool = False
    refine_off_speed: bool = False
    first_mesh: str = "terrain"
    terrain_weights: tuple[float, float, float] = (0.25, 0.55, 0.20)
    terrain_min_dx_m: float = 20.0
    terrain_max_dx_m: float = 500.0
    # 1.5 x the uniform mesh's intervals. With the durable long-ride power (the rider of
    # 2026-12-24) the fully refined century (--accurate) is 16,258.2 s; 1.25 x gave 16,286.1 s
    # (+0.17 %, over the 0.15 % issue 20 allows) in 214 IPOPT iterations, 1.5 x 16,278.5 s
    # (+0.13 %) in 248, 2.0 x 16,266.7 s (+0.05 %) in 296 and 13 s of CPU (before the coarse
    # start). Before that rider: 1.0 x +0.20 %, 1.25 x +0.10 %, 2.0 x -0.01 %.
    terrain_intervals_per_uniform: float = 1.5
    max_memory_mb: float | None = None
    # On the century's default plan (1,518 first-mesh intervals): from the initial guess 150
    # IPOPT iterations, 4.2 s of CPU for the first mesh; from every 5th node's solve (304
    # intervals, 92 iterations, 0.5 s) 96 more, 2.6 s in all. Every 3rd node 3.0 s, 4th 3.2 s,
    # 6th 3.4 s, 8th 3.7 s; mu_init 1e-4 against 1e-3 (3.3 s), 1e-5 (3.7 s), 1e-6 (3.8 s) and a
    # primal-dual start with the refinement's options (5.3 s)
    coarse_start_every: int | None = None
    coarse_start_mu: float = 1e-4
    refine_in_windows: bool = True

    def __post_init__(self) -> None:
        check_mesh_step("ocp.dx_m", self.dx_m)
        if self.scheme not in ("radau", "legendre"):
            raise InputError(f"collocation scheme must be radau or legendre, got {self.scheme!r}")
        if not 1 <= self.degree <= 9:
            raise InputError(f"collocation degree must lie between 1 and 9, got {self.degree}")
        if not (isinstance(self.refine_rounds, int) and 0 <= self.refine_rounds <= 10):
            raise InputError(f"refine_rounds must lie in 0..10, got {self.refine_rounds!r}")
        if not (isinstance(self.refine_split, int) and 2 <= self.refine_split <= 16):
            raise InputError(f"refine_split must lie in 2..16, got {self.refine_split!r}")
        if not (math.isfinite(self.refine_speed_tol) and 0.0 < self.refine_speed_tol < 0.1):
            raise InputError(f"refine_speed_tol must lie in (0, 0.1), got {self.refine_speed_tol}")
        if not (math.isfinite(self.min_dx_m) and self.min_dx_m >= 0.5):
            raise InputError(f"min_dx_m must be at least 0.5 m, got {self.min_dx_m}")
        if not (math.isfinite(self.road_step_m) and 0.5 <= self.road_step_m <= 100.0):
            raise InputError(f"road_step_m must lie between 0.5 and 100 m, got {self.road_step_m}")
        if self.soc_final_min is not None and not (
            math.isfinite(self.soc_final_min) and 0.0 <= self.soc_final_min <= 1.0
        ):
            raise InputError.bad_value("ocp.soc_final_min", self.soc_final_min,
                                       "must lie between 0 and 1", shown=f"{self.soc_final_min:g}")

        if self.max_memory_mb is not None and not (
            math.isfinite(self.max_memory_mb) and self.max_memory_mb > 0.0
        ):
            raise InputError.bad_value("ocp.max_memory_mb", self.max_memory_mb,
                                       "must be a positive number of MB")
        if self.first_mesh not in ("terrain", "uniform"):
            raise InputError(f"first_mesh must be terrain or uniform, got {self.first_mesh!r}")
        tw = self.terrain_weights
        if not (len(tw) == 3 and all(math.isfinite(w) and w >= 0.0 for w in tw)
                and sum(tw) > 0.0):
            raise InputError(f"terrain_weights must be 3 shares >= 0, not all 0, got {tw!r}")
        if not (0.5 <= self.terrain_min_dx_m < self.terrain_max_dx_m):
            raise InputError(f"terrain_min_dx_m ({self.terrain_min_dx_m}) must be at least "
                             f"0.5 m and below terrain_max_dx_m ({self.terrain_max_dx_m})")
        if not (math.isfinite(self.terrain_intervals_per_uniform)
                and 0.1 <= self.terrain_intervals_per_uniform <= 10.0):
            raise InputError("terrain_intervals_per_uniform must lie in 0.1..10, got "
                             f"{self.terrain_intervals_per_uniform}")
        if self.coarse_start_every is not None and not (
                isinstance(self.coarse_start_every, int) and 1 <= self.coarse_start_every <= 50):
            raise InputError("coarse_start_every must be an integer in 1..50 or None (by the "
                             f"motor), got {self.coarse_start_every!r}")
        if not (math.isfinite(self.coarse_start_mu) and 0.0 < self.coarse_start_mu <= 1.0):
            raise InputError(f"coarse_start_mu must lie in (0, 1], got {self.coarse_start_mu!r}")
        if not (math.isfinite(self.sof_max) and 0.0 < self.sof_max <= 1.0):
            raise InputError.bad_value("ocp.sof_max", self.sof_max, "must lie in (0, 1]",
                                       shown=f"{self.sof_max:g}")

    @classmethod
    def accurate(cls, **overrides: Any) -> OcpSettings:
        """``--accurate``: the uniform first mesh refined wherever a ride ends off the plan's
        speed, every refined mesh solved whole, and the secondary criterion's cost measured (the
        default of 2026-12-22: on the century 4,945 intervals, 16,104.3 s, over a minute)."""
        return cls(**{"first_mesh": "uniform", "refine_off_speed": True,
                      "measure_secondary_cost": True, "coarse_start_every": 1,
                      "refine_in_windows": False, **overrides})

    def ipopt_options(self) -> dict[str, Any]:
        """IPOPT's defaults with this setting's overrides (no rider model's preferences:
        :func:`ebike_ocp.ocp.ipopt.options` adds them)."""
        return {**DEFAULT_IPOPT_OPTIONS, **self.ipopt}
