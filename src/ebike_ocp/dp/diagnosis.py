"""Where a DP solve finds no ride, read from its value function (inf: no ride to the finish).

Called only when the value at the initial state is inf, so the solve itself pays nothing. Two
cases, told apart by node 0:

* **No state of the grid reaches the finish from some node on.** Each node's value is the
  least over transitions to the next node's, so a node whose values are all inf makes every
  node before it so too: the nodes from which nothing reaches the finish are a prefix of the
  route, and its last node k is where the DP's ride dies. Its stage (node k to k + 1, its
  grade) leads from no state of the grid to one that reaches the finish; what the states at
  node k + 1 that do reach it need (a speed, a SOF, a SOC) is said with it. Found on the
  checkpoints a :class:`~ebike_ocp.dp.store.ValueStore` keeps, then in one block between two
  of them (one block recomputed, about sqrt(N) stages).
* **Some states reach the finish from every node, the initial state not.** Then where the
  initial state is off the feasible set at node 0 (a speed, SOF or SOC outside what reaches
  the finish, the others held at the initial state's grid cell) and the node where the states
  that reach the finish are fewest, with its stage's grade (on the nodes the store keeps;
  with a final-SOC bound that is often the finish itself, and said so).

The messages name the grid's settings a finer grid would change: a DP ride on a grid is a
restriction of the continuous problem, and the up-front bound of
:mod:`ebike_ocp.checks.feasibility` found nothing certain.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ebike_ocp.dp.grid import StateGrid
from ebike_ocp.mesh import MeshInputs
from ebike_ocp.params import Params

if TYPE_CHECKING:
    from ebike_ocp.dp.store import ValueStore

GRID_HINT = ("the grid may be too coarse (dp.dx_m, dp.dv_mps, dp.dsof, dp.dsoc, "
             "dp.dp_rider_w) or the route too steep for the limits")


def dead_node(store: ValueStore) -> int | None:
    """The last node (nearest the finish) from which no state of the grid reaches the
    finish, or None if some state at every node does."""
    kept = sorted(store.checkpoints)
    dead = [k for k in kept if not np.isfinite(store.checkpoints[k]).any()]
    if not dead:  # node 0 is always kept: the dead nodes are a prefix
        return None
    last = max(dead)
    alive = min((k for k in kept if k > last), default=None)
    if alive is None:  # the finish itself: no SOC of the grid meets the final-SOC bound
        return last
    for k in range(alive - 1, last, -1):  # the nodes between: one block recomputed
        if not np.isfinite(store[k]).any():
            return k
    return last


def feasible_ranges(value: np.ndarray, grid: StateGrid) -> list[str]:
    """The bounds of the states of one node that reach the finish, where they are tighter
    than the grid's (empty: any speed, SOF and SOC of the grid, or none at all)."""
    ok = np.isfinite(value)
    if not ok.any():
        return []
    out = []
    for axis, (name, values, unit) in enumerate(
            (("v", grid.v, " m/s"), ("SOF", grid.sof, ""), ("SOC", grid.soc, ""))):
        others = tuple(a for a in range(3) if a != axis)
        idx = np.flatnonzero(ok.any(axis=others))
        lo, hi = int(idx[0]), int(idx[-1])
        if lo > 0:
            out.append(f"{name} >= {values[lo]:.2f}{unit}")
        if hi < len(values) - 1:
            out.append(f"{name} <= {values[hi]:.2f}{unit}")
    return out


def _stage(mesh: MeshInputs, k: int) -> str:
    return (f"the stage km {mesh.nodes_m[k] / 1000:.2f}-{mesh.nodes_m[k + 1] / 1000:.2f} "
            f"at {100 * mesh.grade[k]:.1f} %")


def _off_start(value: np.ndarray, grid: StateGrid, p: Params) -> list[str]:
    """Where the initial state lies outside the states of node 0 that reach the finish: for
    each of v, SOF and SOC that alone brings it in, the range that does (the other two at
    the initial state's nearest grid points); else the bounds of all that do."""
    init = p.initial
    state = (init.v_mps, init.sof, init.soc)
    axes = (grid.v, grid.sof, grid.soc)
    near = [int(np.argmin(np.abs(a - x))) for a, x in zip(axes, state, strict=True)]
    out = []
    for axis, (name, unit) in enumerate((("v", " m/s"), ("SOF", ""), ("SOC", ""))):
        index: list[int | slice] = list(near)
        index[axis] = slice(None)
        ok = np.flatnonzero(np.isfinite(value[tuple(index)]))
        if ok.size == 0:
            continue
        x = state[axis]
        lo, hi = float(axes[axis][ok[0]]), float(axes[axis][ok[-1]])
        if x < lo - 1e-9 or x > hi + 1e-9:
            full = (" (the DP puts the rider's power beyond what the road needs into "
                    "regeneration, which a fuller battery cannot take)"
                    if name == "SOC" and x > hi else "")
            out.append(f"{name} in {lo:.2f}..{hi:.2f}{unit} (the start has {x:.2f}){full}")
    return out or feasible_ranges(value, grid)


def _fewest(store: ValueStore) -> tuple[int, float]:
    """The kept node (the finish included) with the smallest share of states that reach the
    finish, and the share; of equal shares the one nearest the finish (a narrowing of the
    feasible set is carried backwards from where it arises)."""
    share = {k: float(np.isfinite(v).mean()) for k, v in store.checkpoints.items()}
    k = min(share, key=lambda i: (share[i], -i))
    return k, share[k]


def explain_no_ride(store: ValueStore, grid: StateGrid, mesh: MeshInputs, p: Params,
                    soc_final_min: float | None = None) -> str:
    """One line: where the DP's value function says no ride reaches the finish."""
    k = dead_node(store)
    if k is not None and k >= mesh.n_intervals:
        return ("DP: no feasible ride on this grid: no SOC of the grid meets the final-SOC "
                "bound at the finish")
    if k is not None:
        after = feasible_ranges(store[k + 1], grid)
        need = (f" (at km {mesh.nodes_m[k + 1] / 1000:.2f} only states with "
                f"{', '.join(after)} reach the finish)" if after else "")
        return (f"DP: no feasible ride on this grid: from km {mesh.nodes_m[k] / 1000:.2f} "
                f"no state of the grid reaches the finish: {_stage(mesh, k)} leads from "
                f"none of them to a state that does{need}; {GRID_HINT}")
    init = p.initial
    off = _off_start(store[0], grid, p)
    where = (f"at km 0.00 the finish is reached only with {', '.join(off)}" if off else
             "the initial state lies next to grid states that do not reach the finish")
    fewest, share = _fewest(store)
    if fewest == mesh.n_intervals and soc_final_min is not None:
        at = (f"at the finish (km {mesh.nodes_m[-1] / 1000:.2f}), where the final-SOC bound "
              f"(dp.soc_final_min {soc_final_min:g}) leaves {100 * share:.0f} % of the "
              "grid's states; a lower final SOC or a higher initial.soc may be ridden")
    else:
        at = (f"at km {mesh.nodes_m[fewest] / 1000:.2f} ({100 * share:.0f} % of the grid's "
              f"states; {_stage(mesh, min(fewest, mesh.n_intervals - 1))}); {GRID_HINT}")
    return (f"DP: no feasible ride from the initial state (v {init.v_mps:g} m/s, SOF "
            f"{init.sof:g}, SOC {init.soc:g}) on this grid: {where}; the states that reach "
            f"the finish are fewest {at}")
