"""The DP's value function as a feedback table: the best control from any state, and its
npz file.

File layout (``numpy.savez``; every array named below, nothing pickled):

=================  =============================  ==========================================
name               shape, dtype                   meaning
=================  =============================  ==========================================
``value_s``        (N+1, n_v, n_sof, n_soc) f4     minimum time to go from node i, s (inf:
                                                  no feasible continuation)
``v_mps``          (n_v,) f8                      speed grid (uniform)
``sof``            (n_sof,) f8                    SOF grid (uniform, 0..1)
``soc``            (n_soc,) f8                    SOC grid (uniform, 0..1)
``p_rider_w``      (n_r,) f8                      rider-power grid (uniform, from 0)
``nodes_m``        (N+1,) f8                      mesh nodes, m from the start
``grade``          (N,) f8                        grade of each segment (rise / run)
``headwind_mps``   (N,) f8                        headwind of each segment, m/s
``elapsed_ref_s``  (N,) f8, optional             reference time since the start of each
                                                  segment, s (a rider with a long-ride decline)
``meta_json``      () str                         JSON: ``format`` ("ebike-ocp-dp-table"),
                                                  ``version`` (1), ``params`` (Params.to_dict),
                                                  ``settings`` (DPSettings), ``route``
=================  =============================  ==========================================
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ebike_ocp.dp.grid import StateGrid
from ebike_ocp.dp.settings import DPSettings
from ebike_ocp.dp.transitions import Candidates, candidates
from ebike_ocp.errors import InputError
from ebike_ocp.io.atomic import write_with_atomic
from ebike_ocp.model.drivetrain import CADENCE_MODELS, CadenceFn
from ebike_ocp.params import Params

TABLE_FORMAT = "ebike-ocp-dp-table"
TABLE_VERSION = 1
_SNAP = 1e-9


def _cells(x: Any, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cell index j, weight a in [0, 1) and validity of x on a uniform grid; a point at the
    top end is (n - 1, 0). Values within 1e-9 cells of a grid point snap onto it."""
    n = len(grid)
    s = (np.asarray(x, dtype=float) - grid[0]) / (grid[1] - grid[0])
    with np.errstate(invalid="ignore"):  # inf - inf where x is infinite: not valid below
        r = np.round(s)
        s = np.where(np.abs(s - r) < _SNAP, r, s)
        j = np.floor(s)
        a = s - j
    valid = np.isfinite(s) & (j >= 0) & ((j < n - 1) | ((j == n - 1) & (a == 0)))
    j = np.where(valid, j, 0).astype(np.int64)
    return j, np.where(valid, a, 0.0), valid


def interpolate(values: np.ndarray, axes: list[tuple[Any, np.ndarray | None]]) -> np.ndarray:
    """Multilinear interpolation of ``values`` (one axis per entry of ``axes``); each entry is
    (point, uniform grid) or (integer index, None) for an axis the points sit on exactly.
    Out of the grid, or touching an infinite corner with positive weight: inf."""
    gridded = [(x, g) for x, g in axes if g is not None]
    if len(gridded) == len(axes) == values.ndim == 3 and values.dtype == np.float32:
        return _trilinear(values, gridded)
    return _interpolate_loop(values, axes)


def _interpolate_loop(values: np.ndarray, axes: list[tuple[Any, np.ndarray | None]]
                      ) -> np.ndarray:
    """:func:`interpolate` in numpy, corner by corner (any number of axes)."""
    idx, wts, ok = [], [], None
    for x, grid in axes:
        if grid is None:
            j = np.asarray(x, dtype=np.int64)
            idx.append((j, j))
            wts.append((np.ones(j.shape), np.zeros(j.shape)))
            continue
        j, a, valid = _cells(x, grid)
        idx.append((j, np.minimum(j + 1, len(grid) - 1)))
        wts.append((1.0 - a, a))
        ok = valid if ok is None else ok & valid
    shape = np.broadcast_shapes(*(i[0].shape for i in idx))
    total = np.zeros(shape)
    n = len(axes)
    with np.errstate(invalid="ignore"):
        for corner in range(2**n):
            bits = [(corner >> d) & 1 for d in range(n)]
            w = np.ones(shape)
            for d, bit in enumerate(bits):
                w = w * wts[d][bit]
            vals = values[tuple(idx[d][bit] for d, bit in enumerate(bits))]
            total = total + np.where(w > 0, w * vals, 0.0)
    if ok is not None:
        total = np.where(ok, total, np.inf)
    return total


def _trilinear(values: np.ndarray, axes: list[tuple[Any, np.ndarray]]) -> np.ndarray:
    """:func:`interpolate` of a float32 value function at points on three uniform grids,
    compiled (:func:`ebike_ocp.dp.kernel.trilinear_at`: the cells of :func:`_cells` and the
    corners of :func:`_interpolate_loop`, the same arithmetic in the same order)."""
    from ebike_ocp.dp.kernel import trilinear_at  # numba: imported by the DP's use only

    xs = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x, _ in axes))
    shape = xs[0].shape
    flat = [np.ascontiguousarray(x).ravel() for x in xs]
    (g0, h0), (g1, h1), (g2, h2) = ((float(g[0]), float(g[1] - g[0])) for _, g in axes)
    if values.shape != tuple(len(g) for _, g in axes):
        raise ValueError(f"values {values.shape} on grids of {[len(g) for _, g in axes]}")
    x0, x1, x2 = flat
    out = np.empty(x0.shape)
    trilinear_at(values, x0, x1, x2, g0, h0, g1, h1, g2, h2, out)
    return out.reshape(shape)


@dataclass
class Decision:
    """The control the value function picks on one segment from one state."""

    segment: int
    v_target_mps: float
    p_rider_w: float
    p_em_w: float
    brake_w: float
    brake_n: float
    coast: bool
    expected_time_to_go_s: float
    predicted: dict[str, float] = field(default_factory=dict)


@dataclass
class DPTable:
    """The value function at every mesh node plus what is needed to use it as a feedback law.

    ``table(position_m, v, sof, soc)`` returns the :class:`Decision` for the segment that
    contains ``position_m``: the best target speed at the segment's end and the rider power,
    motor power and brake that reach it, from the actual (off-grid) state.
    """

    # (N+1, n_v, n_sof, n_soc) float32, read node by node (``value_s[node]``): an array, or
    # a solve's :class:`~ebike_ocp.dp.store.ValueStore` (checkpoints, blocks recomputed)
    value_s: Any
    grid: StateGrid
    nodes_m: np.ndarray
    grade: np.ndarray
    headwind_mps: np.ndarray
    params: Params
    settings: DPSettings
    route: str = ""
    # The reference time since the start of each segment's decisions, s (N), for a rider
    # model with a long-ride decline; None: none (the value function was built without it).
    elapsed_ref_s: np.ndarray | None = None

    @property
    def n_segments(self) -> int:
        return len(self.nodes_m) - 1

    @property
    def cadence(self) -> CadenceFn:
        return CADENCE_MODELS[self.settings.drivetrain]

    @property
    def v_candidates(self) -> np.ndarray:
        """The next speeds the feedback law chooses from (the speed grid, refined)."""
        v, r = self.grid.v, self.settings.forward_v_refine
        return np.linspace(v[0], v[-1], (len(v) - 1) * r + 1)

    def value_at(self, node: int, v: Any, sof: Any, soc: Any) -> np.ndarray:
        """Minimum time to go from ``node`` (trilinear in the state), s; inf if infeasible."""
        g = self.grid
        return interpolate(self.value_s[node], [(v, g.v), (sof, g.sof), (soc, g.soc)])

    def segment_of(self, position_m: float) -> int:
        i = int(np.searchsorted(self.nodes_m, position_m, side="right")) - 1
        return min(max(i, 0), self.n_segments - 1)

    def evaluate(
        self, segment: int, v: float, sof: float, soc: float, dx_m: float | None = None
    ) -> tuple[Candidates, np.ndarray]:
        """Every candidate on ``segment`` from (v, sof, soc) and its cost (time + time to go)."""
        g = self.grid
        dx = float(self.nodes_m[segment + 1] - self.nodes_m[segment]) if dx_m is None else dx_m
        c = candidates(
            v, sof, soc, self.v_candidates, g.p_rider, float(self.grade[segment]),
            float(self.headwind_mps[segment]), dx, self.cadence, self.params,
            None if self.elapsed_ref_s is None else float(self.elapsed_ref_s[segment]),
            self.settings.sustained_offsets_w,
        )
        nxt = self.value_s[segment + 1]
        to_go = interpolate(nxt, [(c.v1, g.v), (c.sof1, g.sof), (c.soc1, g.soc)])
        cost = np.where(c.feasible, c.dt_s + to_go, np.inf)
        if not np.isfinite(cost).any():
            # The state sits next to an infeasible grid point: fall back to the nearest one.
            iv1 = np.clip(np.round((c.v1 - g.v[0]) / (g.v[1] - g.v[0])), 0, len(g.v) - 1)
            js = np.round((c.sof1 - g.sof[0]) / (g.sof[1] - g.sof[0]))
            ks = np.round((c.soc1 - g.soc[0]) / (g.soc[1] - g.soc[0]))
            # NaN (beyond the motor's limit, or a rider step past exhaustion): outside, not an
            # index (NaN cast to int is the most negative integer)
            inside = np.isfinite(js) & np.isfinite(ks) & (ks >= 0) & (ks <= len(g.soc) - 1)
            js = np.clip(np.where(np.isfinite(js), js, 0.0), 0, len(g.sof) - 1)
            ks = np.where(np.isfinite(ks), ks, -1.0)
            ks = np.clip(ks, 0, len(g.soc) - 1)
            near = nxt[iv1.astype(int), js.astype(int), ks.astype(int)]
            cost = np.where(c.feasible & inside, c.dt_s + near, np.inf)
        return c, cost

    def decide(
        self, segment: int, v: float, sof: float, soc: float, dx_m: float | None = None
    ) -> Decision | None:
        """The best control on ``segment`` from (v, sof, soc); None if nothing is feasible."""
        best = self.decisions(segment, v, sof, soc, 1, dx_m)
        return best[0] if best else None

    def decisions(
        self, segment: int, v: float, sof: float, soc: float, k: int,
        dx_m: float | None = None,
    ) -> list[Decision]:
        """The ``k`` best feasible controls on ``segment`` from (v, sof, soc), best first (the
        forward pass rides a few of them on the true road and keeps the best ride)."""
        c, cost = self.evaluate(segment, v, sof, soc, dx_m)
        flat = cost.ravel()
        order = np.argsort(flat, kind="stable")[:k]
        dx = float(self.nodes_m[segment + 1] - self.nodes_m[segment]) if dx_m is None else dx_m
        out = []
        for f in order:
            if not np.isfinite(flat[f]):
                break
            r, j = np.unravel_index(int(f), cost.shape)
            dt = float(c.dt_s[r, j])
            out.append(Decision(
                segment=segment,
                v_target_mps=float(c.v1[r, j]),
                p_rider_w=float(c.p_rider_w[r, j]),
                p_em_w=float(c.p_em_w[r, j]),
                brake_w=float(c.brake_w[r, j]),
                brake_n=float(c.brake_w[r, j]) * dt / dx,
                coast=bool(c.coast[r, j]),
                expected_time_to_go_s=float(cost[r, j]),
                predicted={"dt_s": dt, "sof": float(c.sof1[r, j]), "soc": float(c.soc1[r, j])},
            ))
        return out

    def __call__(self, position_m: float, v: float, sof: float, soc: float) -> Decision | None:
        """The feedback law: the control for the rest of the segment containing ``position_m``."""
        i = self.segment_of(position_m)
        dx = float(self.nodes_m[i + 1] - position_m)
        if dx <= 1e-6:
            i = min(i + 1, self.n_segments - 1)
            dx = float(self.nodes_m[i + 1] - position_m)
        return self.decide(i, v, sof, soc, dx_m=max(dx, 1e-3))

    # ----------------------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the table as an npz file (layout in the module docstring), atomically."""
        path = Path(path)
        meta = {
            "format": TABLE_FORMAT,
            "version": TABLE_VERSION,
            "params": self.params.to_dict(),
            "settings": self.settings.to_dict(),
            "route": self.route,
        }
        arrays: dict[str, Any] = {
            "value_s": np.asarray(self.value_s, dtype=np.float32),
            "v_mps": self.grid.v,
            "sof": self.grid.sof,
            "soc": self.grid.soc,
            "p_rider_w": self.grid.p_rider,
            "nodes_m": self.nodes_m,
            "grade": self.grade,
            "headwind_mps": self.headwind_mps,
            "meta_json": np.array(json.dumps(meta)),
        }
        if self.elapsed_ref_s is not None:
            arrays["elapsed_ref_s"] = np.asarray(self.elapsed_ref_s, dtype=float)
        write_with_atomic(path, lambda fh: np.savez(fh, **arrays))
        return path

    @classmethod
    def load(cls, path: str | Path) -> DPTable:
        """Read a table written by :meth:`save`; InputError if it is not one."""
        path = Path(path)
        if not path.is_file():
            raise InputError(f"DP table {path} does not exist")
        try:
            with np.load(path, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
            meta = json.loads(str(data["meta_json"]))
        except (OSError, ValueError, KeyError) as exc:
            raise InputError(f"cannot read DP table {path}: {exc}") from None
        if meta.get("format") != TABLE_FORMAT or meta.get("version") != TABLE_VERSION:
            raise InputError(f"{path} is not an ebike-ocp DP table (version {TABLE_VERSION})")
        params = Params().replace(**meta["params"])
        return cls(
            value_s=data["value_s"],
            grid=StateGrid(
                v=data["v_mps"], sof=data["sof"], soc=data["soc"], p_rider=data["p_rider_w"]
            ),
            nodes_m=data["nodes_m"],
            grade=data["grade"],
            headwind_mps=data["headwind_mps"],
            params=params,
            settings=DPSettings(**meta["settings"]),
            route=str(meta.get("route", "")),
            elapsed_ref_s=data.get("elapsed_ref_s"),
        )
