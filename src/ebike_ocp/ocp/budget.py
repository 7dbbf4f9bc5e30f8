"""What an NLP solve will cost, estimated before anything is built, and the refusal beyond a limit.

The figures are empirical (``benchmarks/fuzz_cli.py`` does not measure them;
``tests/ocp`` does not assert them): peak resident memory grew by about 40 kB per mesh interval
at collocation degree 2 (the bundled climb at dx 5 m: 4,000 intervals, +156 MB; the century at
dx 1 m: 151,700 intervals, 5.6 GB) and roughly with the square of the number of collocation
points per interval; IPOPT's time was about 3 ms per interval at degree 2 on an idle core.
They are rough: the refusal is a guard against a run that would take the machine down, not a
prediction.

The estimate before the solve is for the uniform mesh at ``--dx``. The adaptive mesh
(``ocp.refine``) then cuts intervals where the ride shows a defect: on the century at 125 m,
1,214 intervals become about 4,900. The most it can make is :func:`refined_mesh_bound` (the
uniform nodes plus the road's 10 m edges: 16,390 on the century), and the refinement itself
respects the limit: before each pass :func:`refinement_budget_stop` estimates the next NLP
(with the current one, alive while the solution is carried over) and stops the refinement,
saying so in the summary and on the terminal, rather than exceed it.
"""

from __future__ import annotations

import math

from ebike_ocp.errors import InputError
from ebike_ocp.support.durations import rough_duration

#: Peak memory per mesh interval at degree 2, kB (measured, see the module docstring).
KB_PER_INTERVAL_DEGREE2 = 40.0
#: IPOPT time per mesh interval at degree 2, s (measured, see the module docstring).
S_PER_INTERVAL_DEGREE2 = 3e-3
#: The interpreter, NumPy, CasADi and IPOPT before any problem is built, MB.
BASELINE_MB = 120.0
#: Default memory limit of one NLP solve, MB (raise it with ``--max-memory-mb``).
DEFAULT_MAX_MEMORY_MB = 2048.0


def n_intervals_for(length_m: float, dx_m: float) -> int:
    """Number of mesh intervals of a route of ``length_m`` at step ``dx_m`` (as the mesh makes)."""
    return max(1, math.ceil(length_m / dx_m * (1.0 - 1e-12)))


def nlp_estimate(n_intervals: int, degree: int) -> tuple[float, float]:
    """(peak memory, MB; solve time, s) of the collocation NLP with ``n_intervals`` intervals."""
    scale = ((degree + 1) / 3.0) ** 2
    memory_mb = BASELINE_MB + n_intervals * KB_PER_INTERVAL_DEGREE2 * scale / 1024.0
    time_s = n_intervals * S_PER_INTERVAL_DEGREE2 * scale
    return memory_mb, time_s


def check_nlp_budget(
    length_m: float,
    dx_m: float,
    degree: int,
    *,
    max_memory_mb: float | None = DEFAULT_MAX_MEMORY_MB,
    raise_hint: str = "raise --max-memory-mb",
) -> tuple[float, float]:
    """The estimate (MB, s); InputError naming it and the options to change beyond the limit."""
    if max_memory_mb is not None and not (math.isfinite(max_memory_mb) and max_memory_mb > 0):
        raise InputError.bad_value("ocp.max_memory_mb", max_memory_mb,
                                   "must be a positive number of MB")
    n = n_intervals_for(length_m, dx_m)
    mem, secs = nlp_estimate(n, degree)
    if max_memory_mb is not None and mem > max_memory_mb:
        raise InputError(
            f"NLP too large: {n:,} intervals (route {length_m / 1000:.1f} km at --dx {dx_m:g} m, "
            f"degree {degree}) need about {mem:,.0f} MB and {rough_duration(secs)} (estimate), "
            f"more than the limit of {max_memory_mb:,.0f} MB; use a larger --dx or {raise_hint}"
        )
    return mem, secs


def refined_mesh_bound(length_m: float, dx_m: float, *, road_step_m: float = 10.0,
                       min_dx_m: float = 4.0, refine_split: int = 4) -> int:
    """The most intervals the adaptive mesh (``ocp.refine``) can make of a route: every node of
    a refined mesh is a node of the uniform mesh or an edge of the road it is audited on (cuts
    land on road edges), plus, only where an interval lies inside one road cell and is at
    least ``refine_split`` x ``min_dx_m`` long, equal cuts no closer than ``min_dx_m``."""
    n0 = n_intervals_for(length_m, dx_m)
    n_edges = math.ceil(length_m / road_step_m) + 1
    # an interval inside one road cell (plus the slivers refine.SLIVER_M the cuts avoid)
    equal_cuts = road_step_m + 0.5 >= refine_split * min_dx_m
    return n0 + n_edges + (math.ceil(length_m / min_dx_m) if equal_cuts else 0)


def refinement_budget_stop(n_now: int, n_next: int, settings: object) -> str | None:
    """Why the mesh refinement must stop before a mesh of ``n_next`` intervals, or None: the
    memory estimate of the next NLP and the current one (both are alive while the solution is
    carried over) exceeds ``settings.max_memory_mb``."""
    limit = getattr(settings, "max_memory_mb", None)
    if limit is None:
        return None
    degree = int(getattr(settings, "degree", 2))
    mem = nlp_estimate(n_next, degree)[0] + nlp_estimate(n_now, degree)[0] - BASELINE_MB
    if mem <= limit:
        return None
    return (f"mesh refinement stopped at {n_now:,} intervals: the next pass ({n_next:,} "
            f"intervals) would need about {mem:,.0f} MB (estimate), more than the limit of "
            f"{limit:,.0f} MB; the plan may not hold its bounds between the rows (raise "
            f"--max-memory-mb or use a larger --dx)")
