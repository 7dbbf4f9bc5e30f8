"""The NLP's adaptive mesh: where a plan's held controls, ridden on the real road, leave the
plan (an overspeed between the rows, an end speed off the plan's, motor against the brake),
the mesh is cut finer and the problem solved again (docs/model.md, "Constraints along the
road"). Also the plan's control figures that a rider reading it sees.

The solver's own defect estimate, not the auditor: :mod:`ebike_ocp.checks.reintegration`
re-integrates the whole ride independently (a solver never imports its auditor).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ebike_ocp.mesh import MeshInputs, Road
from ebike_ocp.model import brake_power_w, rider_model, smooth_cadence_radps
from ebike_ocp.model.integrate import interval_steps_m, rk4_distance_step
from ebike_ocp.ocp.settings import OcpSettings
from ebike_ocp.ocp.transcription import Transcription
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import Plan

#: Thresholds of "the motor assists" and "the rider brakes" for the plan's control figures.
ASSIST_THRESHOLD_W = 5.0
BRAKE_THRESHOLD_N = 5.0
#: A cut this close to a node would only make a sliver, m.
SLIVER_M = 0.25


@dataclass(frozen=True)
class IntervalRides:
    """Each interval of a plan ridden on its own, from the plan's state at its start, under
    its controls: the fastest speed inside it (m/s), its time (s) and its end speed (m/s);
    infinite where the ride stalls or diverges."""

    max_v_mps: np.ndarray
    time_s: np.ndarray
    end_v_mps: np.ndarray


#: The audit's RK4 step, m: on the road's own cells the rides are smooth; on the century's
#: first mesh 4 m steps end 2e-4 m/s off rides in 0.25 m steps (2 m: 3e-5), 70 times below
#: the 0.014 m/s the audit judges by, and no verdict differs (0.08 s a ride, 2 m: 0.14 s).
AUDIT_STEP_M = 4.0


def ride_intervals(plan: Plan, params: Params, road: Road, *, step_m: float = AUDIT_STEP_M
                   ) -> IntervalRides:
    """Ride every interval of ``plan`` at once (RK4 vectorised across intervals, the smooth
    drivetrain of the NLP) on ``road``: each interval cut at the road's cell edges, each
    piece in steps of at most ``step_m`` (:func:`ride_steps`), so that no step straddles a
    change of grade. The intervals ride longest first: those still riding at a step are a
    prefix of the batch, and a terrain mesh's intervals of 10-150 m cost their own steps,
    not the longest one's."""
    t = plan.table
    x = t["distance_m"].to_numpy(float)
    pr, pem, fb = (t[c].to_numpy(float)[:-1] for c in ("p_rider_w", "p_em_w", "brake_n"))
    # an e-bike with a cut-off: hold the motor's command, faded by the cut-off as in the NLP
    fade = "p_motor_command_w" in t.columns
    if fade:
        pem = np.where(pem < 0.0, pem, t["p_motor_command_w"].to_numpy(float)[:-1])
    # at walking pace on a ramp the audit's steps shorten to what RK4 rides stably
    steps = ride_steps(x, road, interval_steps_m(
        t["v_mps"].to_numpy(float), pr + t["p_em_w"].to_numpy(float)[:-1], step_m, params))
    order = np.argsort(-steps.count, kind="stable")
    h, grade, wind = (a[:, order] for a in (steps.h_m, steps.grade, steps.headwind_mps))
    pr, pem, fb = pr[order], pem[order], fb[order]
    y = np.vstack([np.zeros(len(order))]
                  + [t[c].to_numpy(float)[:-1][order] for c in ("v_mps", "sof", "soc")])
    v_top = y[1].copy()
    rider = rider_model(params)
    count = steps.count[order]
    riding = np.searchsorted(-count, -np.arange(int(count[0])), side="left")  # count > s
    with np.errstate(all="ignore"):  # a diverging interval is flagged below
        for s, n in enumerate(riding):
            y[:, :n] = rk4_distance_step(y[:, :n], h[s, :n], pr[:n], pem[:n], fb[:n],
                                         grade[s, :n], wind[s, :n], smooth_cadence_radps,
                                         params, rider, fade_assist=fade)
            v_top[:n] = np.maximum(v_top[:n], y[1, :n])
    back = np.empty_like(order)
    back[order] = np.arange(len(order))
    y, v_top = y[:, back], v_top[back]
    bad = ~np.all(np.isfinite(y), axis=0) | (y[1] <= 0.1)
    return IntervalRides(max_v_mps=np.where(bad, np.inf, v_top),
                         time_s=np.where(bad, np.inf, y[0]),
                         end_v_mps=np.where(bad, np.inf, y[1]))


@dataclass(frozen=True)
class RideSteps:
    """The integration steps of each interval (a column each; row s: its step s, zero past
    its ``count``): lengths, m, and the road's grade, -, and headwind, m/s, on them."""

    h_m: np.ndarray
    grade: np.ndarray
    headwind_mps: np.ndarray
    count: np.ndarray


def ride_steps(nodes_m: np.ndarray, road: Road, step_m: float | np.ndarray) -> RideSteps:
    """The steps that ride each interval between ``nodes_m`` on ``road``
    (:meth:`~ebike_ocp.mesh.Road.steps`, ``step_m`` one or one per interval), an interval a
    column."""
    flat = road.steps(nodes_m, step_m)
    row, n = flat.index_in_interval, len(flat.count)
    out = [np.zeros((int(flat.count.max()), n)) for _ in range(3)]
    for a, per_step in zip(out, (flat.h_m, flat.grade, flat.headwind_mps), strict=True):
        a[row, flat.owner] = per_step
    return RideSteps(h_m=out[0], grade=out[1], headwind_mps=out[2], count=flat.count)


def splittable(mesh: MeshInputs, road: Road, settings: OcpSettings) -> np.ndarray:
    """Intervals that may be cut: across a road edge (at it), or long enough to be cut in
    ``refine_split`` parts no shorter than ``min_dx_m``."""
    edges = road.edges_m
    n_edges = (np.searchsorted(edges, mesh.nodes_m[1:] - SLIVER_M)
               - np.searchsorted(edges, mesh.nodes_m[:-1] + SLIVER_M, side="right"))
    return (n_edges > 0) | (mesh.h_m / settings.refine_split >= settings.min_dx_m - 1e-9)


def refine_nodes(nodes_m: np.ndarray, split: np.ndarray, parts: int,
                 road_edges_m: np.ndarray | None = None) -> np.ndarray:
    """The nodes with every interval where ``split`` is true cut into ``parts``.

    With ``road_edges_m`` (the cell edges of the road the plan is audited on) the cuts land on
    road edges: an interval longer than ``parts`` road cells is cut at the edges nearest to
    its equal parts, a shorter one at every road edge inside it, and one inside a single
    road cell in equal parts. A collocation interval that straddles a change of grade cannot
    follow the kink in the speed (the polynomial is smooth); aligned, every interval of a
    refined stretch has one grade per collocation cell, as the audit's road has.
    """
    nodes = np.asarray(nodes_m, dtype=float)
    frac = np.arange(1, parts) / parts
    new: list[np.ndarray] = []
    for i in np.flatnonzero(split):
        a, b = nodes[i], nodes[i + 1]
        equal = a + (b - a) * frac
        if road_edges_m is None:
            new.append(equal)
            continue
        inside = road_edges_m[(road_edges_m > a + SLIVER_M) & (road_edges_m < b - SLIVER_M)]
        if len(inside) == 0:
            new.append(equal)
        elif len(inside) >= parts:
            new.append(inside[np.argmin(np.abs(inside[None, :] - equal[:, None]), axis=1)])
        else:
            new.append(inside)
    return np.unique(np.concatenate([nodes, *new]))


def transfer_solution(tr_old: Transcription, mesh_old: MeshInputs, w_old: np.ndarray,
                      tr_new: Transcription, mesh_new: MeshInputs) -> np.ndarray:
    """A solution on a coarser mesh as the starting point on a refinement of it: each new
    interval takes the controls of the old interval it lies in, the states are interpolated
    in distance through the old nodes and collocation points."""
    old = tr_old.unpack(w_old)
    tau_old = tr_old.scheme.tau[1:]
    x_pts = np.concatenate([mesh_old.nodes_m[:1],
                            (mesh_old.nodes_m[:-1, None]
                             + mesh_old.h_m[:, None] * tau_old).ravel()])
    x_pts, keep = np.unique(x_pts, return_index=True)
    coll_old = old["collocation"].transpose(0, 2, 1).reshape(tr_old.n_states, -1)
    vals = np.hstack([old["nodes"][:, :1], coll_old])[:, keep]
    nodes = mesh_new.nodes_m
    x_coll = nodes[:-1, None] + mesh_new.h_m[:, None] * tr_new.scheme.tau[1:]  # (N, d)
    states = np.vstack([np.interp(nodes, x_pts, v) for v in vals])
    coll = np.stack([np.interp(x_coll, x_pts, v) for v in vals])  # (3, N, d)
    mid = 0.5 * (nodes[:-1] + nodes[1:])
    owner = np.clip(np.searchsorted(mesh_old.nodes_m, mid) - 1, 0, mesh_old.n_intervals - 1)
    controls = old["controls"][:, owner]
    return tr_new.pack(states, controls, coll.transpose(0, 2, 1))


def control_figures(table: Any) -> dict[str, Any]:
    """What a rider reading the plan sees of its controls: intervals that assist while
    braking, assist/regeneration sign changes (and per 10 km), the energy braked away, drawn
    from the battery (net) and pedalled, from the plan's interval times."""
    dt = np.diff(table["time_s"].to_numpy(float))
    p_em = table["p_em_w"].to_numpy(float)[:-1]
    brake = table["brake_n"].to_numpy(float)[:-1]
    v = table["v_mps"].to_numpy(float)
    v_mid = 0.5 * (v[:-1] + v[1:])
    length_m = float(table["distance_m"].iloc[-1] - table["distance_m"].iloc[0])
    both = (p_em > ASSIST_THRESHOLD_W) & (brake > BRAKE_THRESHOLD_N)
    sign = np.where(p_em > ASSIST_THRESHOLD_W, 1, np.where(p_em < -ASSIST_THRESHOLD_W, -1, 0))
    nz = sign[sign != 0]
    changes = int(np.sum(nz[1:] != nz[:-1]))
    return {
        "assist_while_braking_intervals": int(np.sum(both)),
        "assist_sign_changes": changes,
        "assist_sign_changes_per_10km": changes / (length_m / 1e4) if length_m > 0 else 0.0,
        "brake_energy_wh": float(np.sum(brake_power_w(brake, v_mid) * dt) / 3600.0),
        "battery_energy_wh": float(np.sum(table["p_batt_w"].to_numpy(float)[:-1] * dt)
                                   / 3600.0),
        "rider_work_kj": float(np.sum(table["p_rider_w"].to_numpy(float)[:-1] * dt) / 1000.0),
    }


def _owners(mesh_old: MeshInputs, mesh_new: MeshInputs) -> np.ndarray:
    """The old interval each interval of a refinement lies in."""
    mid = 0.5 * (mesh_new.nodes_m[:-1] + mesh_new.nodes_m[1:])
    return np.clip(np.searchsorted(mesh_old.nodes_m, mid) - 1, 0, mesh_old.n_intervals - 1)


def transfer_duals(tr_old: Transcription, mesh_old: MeshInputs, lam_x_old: np.ndarray,
                   lam_g_old: np.ndarray, tr_new: Transcription, mesh_new: MeshInputs,
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The multipliers of a solution on a coarser mesh for a refinement of it (lam_x, lam_g in
    the new layout), so a refined solve starts primal-dual warm.

    How each kind scales with the interval's length h (from the KKT conditions of the
    collocation NLP): a collocation equation's multiplier is the quadrature weight times the
    costate, independent of h, so the costate (multiplier / weight) is interpolated in
    distance through the old collocation points; the multipliers of inequalities (rider and
    motor margins) and of the variables' bounds are densities times h, so each new interval
    takes its old interval's, times h_new / h_old. The bound multipliers of the last state
    (the final-SOC bound is a point condition, not a density) are kept as they are.
    """
    d = tr_old.scheme.degree
    ns = tr_old.n_states  # states (v, SOF, SOC and T_m if carried)
    n_coll = ns * d
    B = np.asarray(tr_old.scheme.B[1:], dtype=float)
    owner = _owners(mesh_old, mesh_new)
    ratio = mesh_new.h_m / mesh_old.h_m[owner]
    G_old = np.asarray(lam_g_old, float).reshape(mesh_old.n_intervals, tr_old.n_g)
    G_new = G_old[owner].copy()
    # collocation rows: row j * ns + s is state s at collocation point j
    x_old = mesh_old.nodes_m[:-1, None] + mesh_old.h_m[:, None] * tr_old.scheme.tau[1:]
    x_new = mesh_new.nodes_m[:-1, None] + mesh_new.h_m[:, None] * tr_new.scheme.tau[1:]
    coll_old = G_old[:, :n_coll].reshape(-1, d, ns) / B[None, :, None]
    order = np.argsort(x_old.ravel(), kind="stable")
    xs = x_old.ravel()[order]
    for s in range(ns):
        costate = coll_old[:, :, s].ravel()[order]
        G_new[:, s:n_coll:ns] = B[None, :] * np.interp(x_new, xs, costate)
    margins = slice(n_coll, tr_old.n_g)
    continuity = [rows for name, rows in tr_old.g_groups if name == "continuity"]
    G_new[:, margins] *= ratio[:, None]
    for rows in continuity:  # a node's multiplier, like the costate: not a density
        G_new[:, rows] = G_old[owner][:, rows]
    lx_old = np.asarray(lam_x_old, float)
    X_old = lx_old[ns:].reshape(mesh_old.n_intervals, tr_old.n_w)
    X_new = X_old[owner] * ratio[:, None]
    X_new[-1, -ns:] = X_old[-1, -ns:]  # the finish state's bounds
    return (np.concatenate([lx_old[:ns], X_new.ravel()]), G_new.ravel())
