"""The DP's uniform grids over speed, SOF and SOC, rider power, and its memory estimate."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ebike_ocp.dp.settings import DPSettings
from ebike_ocp.errors import InputError
from ebike_ocp.model.assist import full_assist_speed_mps
from ebike_ocp.params import Params

BYTES_PER_VALUE = 4  # the value function is float32
BASELINE_MB = 250.0  # interpreter, numpy, numba, casadi, pandas, matplotlib once imported


def uniform_grid(lo: float, hi: float, max_step: float) -> np.ndarray:
    """Uniform points from ``lo`` to ``hi`` (both included), spacing at most ``max_step``."""
    n = max(2, math.ceil((hi - lo) / max_step - 1e-9) + 1)
    return np.linspace(lo, hi, n)


#: How close below the anchor speed a point of the speed grid must lie, in grid spacings.
ANCHOR_TOL = 0.1


def anchored_grid(lo: float, hi: float, max_step: float, anchor: float | None) -> np.ndarray:
    """:func:`uniform_grid`, with the fewest points that also put one at most
    :data:`ANCHOR_TOL` spacings below ``anchor`` (when it lies inside (lo, hi)); the plain
    grid if no grid of up to four times as many points does."""
    base = uniform_grid(lo, hi, max_step)
    if anchor is None or not lo < anchor < hi:
        return base
    for n in range(len(base), 4 * len(base)):
        h = (hi - lo) / (n - 1)
        k = math.floor((anchor - lo) / h + 1e-9)
        if anchor - (lo + k * h) <= ANCHOR_TOL * h:
            return np.linspace(lo, hi, n)
    return base


@dataclass(frozen=True)
class StateGrid:
    """The grids: speed (m/s), SOF, SOC (-) and the rider-power candidates (W)."""

    v: np.ndarray
    sof: np.ndarray
    soc: np.ndarray
    p_rider: np.ndarray

    @classmethod
    def build(cls, settings: DPSettings, p: Params) -> StateGrid:
        lim = p.limits
        return cls(
            # an e-bike's cut-off: a grid speed where its full assist ends (docs/model.md)
            v=anchored_grid(lim.v_min_mps, lim.v_max_mps, settings.dv_mps,
                            full_assist_speed_mps(p) if settings.anchor_cutoff else None),
            sof=uniform_grid(0.0, 1.0, settings.dsof),
            soc=uniform_grid(0.0, 1.0, settings.dsoc),
            p_rider=uniform_grid(0.0, p.rider.p_max_w, settings.dp_rider_w),
        )

    @property
    def shape(self) -> tuple[int, int, int]:
        return (len(self.v), len(self.sof), len(self.soc))

    @property
    def n_states(self) -> int:
        return int(np.prod(self.shape))

    @property
    def spacing(self) -> tuple[float, float, float]:
        return (
            float(self.v[1] - self.v[0]),
            float(self.sof[1] - self.sof[0]),
            float(self.soc[1] - self.soc[0]),
        )

    def describe(self) -> dict[str, float | int]:
        dv, dsof, dsoc = self.spacing
        return {
            "n_v": len(self.v),
            "n_sof": len(self.sof),
            "n_soc": len(self.soc),
            "n_p_rider": len(self.p_rider),
            "dv_mps": dv,
            "dsof": dsof,
            "dsoc": dsoc,
            "dp_rider_w": float(self.p_rider[1] - self.p_rider[0]),
            "n_states_per_stage": self.n_states,
        }


#: The largest value function kept whole by default, MB (``DPSettings.keep_value_mb`` None).
KEEP_VALUE_CAP_MB = 4096.0
#: The share of the memory available that the default keeps whole at most.
KEEP_VALUE_SHARE = 0.25


def keep_value_limit_mb(keep_value_mb: float | None) -> float:
    """The size up to which the value function is kept whole, MB: ``keep_value_mb`` if set,
    else :data:`KEEP_VALUE_SHARE` of the memory available now, at most
    :data:`KEEP_VALUE_CAP_MB` (kept whole, the forward pass recomputes nothing)."""
    if keep_value_mb is not None:
        return float(keep_value_mb)
    return min(KEEP_VALUE_SHARE * available_memory_mb(), KEEP_VALUE_CAP_MB)


def value_nodes_kept(n_segments: int, keep_value_mb: float, n_states: int) -> int:
    """Nodes of the value function a solve holds at once: every one when they take at most
    ``keep_value_mb``, else its checkpoints and one block (:mod:`ebike_ocp.dp.store`)."""
    if (n_segments + 1) * n_states * BYTES_PER_VALUE / 2**20 <= keep_value_mb:
        return n_segments + 1
    every = max(1, math.ceil(math.sqrt(n_segments)))
    return math.ceil(n_segments / every) + 1 + every + 1


def memory_estimate_mb(grid: StateGrid, n_segments: int, n_sustained: int = 0,
                       keep_value_mb: float = math.inf) -> float:
    """What a solve needs, MB: the value function's nodes held at once (float32,
    :func:`value_nodes_kept`), the stage-independent transition tables of two bands, and
    the interpreter with its libraries (``n_sustained``: rider-power candidates besides the
    grid, ``sustained_offsets_w``)."""
    n_v, n_sof, _ = grid.shape
    n_r = len(grid.p_rider) + 1 + n_sustained
    value = value_nodes_kept(n_segments, keep_value_mb, grid.n_states) * grid.n_states \
        * BYTES_PER_VALUE
    # sof index (int32) + weight (float32) per (v0, v1, rider candidate, sof0), plus float64
    # temporaries of the same size while they are built.
    tables = n_v * n_v * n_r * n_sof * (4 + 4 + 4 * 8)
    per_stage = n_v * n_v * (n_r + n_sof) * 8 * 12
    return (value + tables + per_stage) / 2**20 + BASELINE_MB


def time_estimate_s(grid: StateGrid, n_segments: int, n_sustained: int = 0) -> float:
    """Rough backward-pass time, s: about 0.2 us per (segment, speed pair, SOF, rider
    candidate) on one idle core (the bundled climb on the paper's grid: 27 M in 5.5 s), plus
    the kernel's compilation. The SOC axis is vectorised and nearly free."""
    n_v, n_sof, _ = grid.shape
    n_r = len(grid.p_rider) + 1 + n_sustained
    return 2.0 + n_segments * n_v * n_v * n_sof * n_r * 2e-7


def available_memory_mb() -> float:
    """Memory the machine can still give, MB (MemAvailable; physical memory if unknown)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    try:
        import os

        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**20
    except (ValueError, OSError, AttributeError):
        return math.inf


def check_memory(grid: StateGrid, n_segments: int, settings: DPSettings) -> float:
    """The estimate, MB; InputError (with the estimate) if it exceeds the limit."""
    n_sus = len(settings.sustained_offsets_w)
    est = memory_estimate_mb(grid, n_segments, n_sus, keep_value_limit_mb(settings.keep_value_mb))
    limit = settings.max_memory_mb
    origin = "the limit set"
    if limit is None:
        limit = 0.8 * available_memory_mb()
        origin = "80 % of the memory available"
    if est > limit:
        n_v, n_sof, n_soc = grid.shape
        raise InputError(
            f"DP grid too large: {n_segments} segments x {n_v} x {n_sof} x {n_soc} states "
            f"needs about {est:.0f} MB and {time_estimate_s(grid, n_segments, n_sus):.0f} s "
            f"(estimate), more than {origin} ({limit:.0f} MB); "
            "coarsen dp.dv_mps/dp.dsof/dp.dsoc, increase dp.dx_m or raise dp.max_memory_mb"
        )
    return est
