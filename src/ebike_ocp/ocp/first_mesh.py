"""The NLP's first mesh, laid out for the terrain: short intervals where a held control would
last long or the grade changes, long ones on steady fast road.

A collocation interval holds its controls, so its accuracy is set by how long the rider spends
in it and how much the road changes inside it, not by its length. The nodes equidistribute a
density of three parts, each normalised over the route: distance (a floor, so no stretch is
left coarse), the time the initial guess rides there (a climb ridden at 4 m/s gets three times
the nodes of a descent at 13 m/s) and the change of grade between road cells (the foot and the
crest of a climb). Cut at road cells' edges, so each interval of the mesh has whole cells.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ebike_ocp.mesh import Road
from ebike_ocp.ocp.initial_guess import guess_speeds_mps
from ebike_ocp.params import Params


@dataclass(frozen=True)
class TerrainWeights:
    """Shares of the node density: distance, guessed time and grade change (sum 1)."""

    distance: float = 0.25
    time: float = 0.55
    grade_change: float = 0.20


def terrain_nodes(road: Road, params: Params, n_intervals: int, *, min_dx_m: float,
                  max_dx_m: float, weights: TerrainWeights = TerrainWeights()) -> np.ndarray:
    """Nodes (m, increasing, from 0 to the road's end) of about ``n_intervals`` intervals,
    each between ``min_dx_m`` and ``max_dx_m`` long (as far as whole road cells allow),
    spread by the density of :class:`TerrainWeights`."""
    edges = road.edges_m
    cell_m = np.diff(edges)
    x0 = np.array([params.initial.v_mps, params.initial.sof, params.initial.soc])
    v = np.maximum(guess_speeds_mps(edges, road.grade, road.headwind_mps, params, x0), 0.5)
    dgrade = np.abs(np.diff(road.grade, prepend=road.grade[0]))
    parts = (cell_m, cell_m / v, dgrade)
    density = sum(w * x / max(float(np.sum(x)), 1e-12)
                  for w, x in zip((weights.distance, weights.time, weights.grade_change),
                                  parts, strict=True))
    cum = np.concatenate([[0.0], np.cumsum(density)])
    cum /= cum[-1]
    n = max(1, int(n_intervals))
    # the road edge nearest to each equal share of the density
    idx = np.unique(np.searchsorted(cum, np.arange(1, n) / n))
    nodes = np.unique(np.concatenate([[edges[0]], edges[idx], [edges[-1]]]))
    return _within_lengths(nodes, edges, min_dx_m, max_dx_m)


def _within_lengths(nodes: np.ndarray, edges: np.ndarray, min_dx_m: float,
                    max_dx_m: float) -> np.ndarray:
    """``nodes`` with intervals shorter than ``min_dx_m`` merged into a neighbour and those
    longer than ``max_dx_m`` cut at road edges into equal parts."""
    keep = [nodes[0]]
    for x in nodes[1:-1]:
        if x - keep[-1] >= min_dx_m and nodes[-1] - x >= min_dx_m:
            keep.append(x)
    keep.append(nodes[-1])
    out = [keep[0]]
    for a, b in itertools.pairwise(keep):
        parts = int(np.ceil((b - a) / max_dx_m - 1e-9))
        if parts > 1:
            inside = edges[(edges > a) & (edges < b)]
            if len(inside):
                targets = a + (b - a) * np.arange(1, parts) / parts
                out.extend(np.unique(inside[np.argmin(np.abs(inside[None, :]
                                                             - targets[:, None]), axis=1)]))
        out.append(b)
    return np.unique(np.asarray(out, dtype=float))
