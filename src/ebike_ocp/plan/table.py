"""Assemble the per-node plan table from states and segment controls (shared by all methods)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from ebike_ocp.model import motor_model, pedal_force_n, rider_model
from ebike_ocp.params import Params
from ebike_ocp.plan.plan import PLAN_COLUMNS
from ebike_ocp.routes import Route


def _per_node(segment_values: np.ndarray) -> np.ndarray:
    """Segment values (N) as node values (N+1): the last node repeats the last segment."""
    seg = np.asarray(segment_values, dtype=float)
    return np.append(seg, seg[-1])


#: A ride's states as the plan table names them, in the model's order y = (t, v, SOF, SOC)
#: (s, m/s, -, -), and its controls (rider crank power W, motor power at the wheel W, brake N).
STATE_COLUMNS = ("time_s", "v_mps", "sof", "soc")
CONTROL_COLUMNS = ("p_rider_w", "p_em_w", "brake_n")


def ride_columns(states: np.ndarray, controls: np.ndarray) -> dict[str, np.ndarray]:
    """The plan table's state and control columns of ``states`` (N+1 rows of
    :data:`STATE_COLUMNS`) and ``controls`` (N or N+1 rows of :data:`CONTROL_COLUMNS`), as
    :func:`make_plan_table` takes them."""
    states, controls = np.asarray(states, dtype=float), np.asarray(controls, dtype=float)
    return {**dict(zip(STATE_COLUMNS, states.T, strict=True)),
            **dict(zip(CONTROL_COLUMNS, controls.T, strict=True))}


def make_plan_table(
    *,
    distance_m: np.ndarray,
    elevation_m: np.ndarray,
    grade: np.ndarray,
    time_s: np.ndarray,
    v_mps: np.ndarray,
    sof: np.ndarray,
    soc: np.ndarray,
    p_rider_w: np.ndarray,
    p_em_w: np.ndarray,
    brake_n: np.ndarray,
    cadence_radps: np.ndarray,
    params: Params,
    headwind_mps: np.ndarray | None = None,
) -> pd.DataFrame:
    """The plan table of :data:`ebike_ocp.plan.plan.PLAN_COLUMNS`.

    Node arrays have N+1 entries; ``grade``, the controls and ``cadence_radps`` have N (one
    per segment) or N+1. Pedal force and the force limit are evaluated at the segment's start
    state and cadence. With wind, ``headwind_mps`` (per segment) adds a ``headwind_mps``
    column, so the plan can be re-checked without its route.
    """
    n = len(distance_m)

    def node(a: Any) -> np.ndarray:
        a = np.asarray(a, dtype=float)
        return a if len(a) == n else _per_node(a)

    pr, pem, cad = node(p_rider_w), node(p_em_w), node(cadence_radps)
    table = pd.DataFrame(
        {
            "distance_m": np.asarray(distance_m, dtype=float),
            "elevation_m": np.asarray(elevation_m, dtype=float),
            "grade": node(grade),
            "time_s": np.asarray(time_s, dtype=float),
            "v_mps": np.asarray(v_mps, dtype=float),
            "sof": np.asarray(sof, dtype=float),
            "soc": np.asarray(soc, dtype=float),
            "p_rider_w": pr,
            "p_em_w": pem,
            "p_batt_w": motor_model(params).battery_power_w(pem),
            "f_rider_n": np.where(cad > 0, pedal_force_n(pr, np.maximum(cad, 1e-9), params), 0.0),
            "f_max_n": rider_model(params).max_pedal_force_n(np.asarray(sof, dtype=float), cad,
                                                             np.asarray(time_s, dtype=float)),
            "cadence_radps": cad,
            "brake_n": node(brake_n),
        }
    )
    table = table[list(PLAN_COLUMNS)]
    if headwind_mps is not None and np.any(np.asarray(headwind_mps) != 0.0):
        table["headwind_mps"] = node(headwind_mps)
    return table


def add_positions(table: pd.DataFrame, route: Route) -> pd.DataFrame:
    """``table`` with the route's position at each row's distance (``lat_deg``, ``lon_deg``,
    degrees WGS84); unchanged when the route has no positions."""
    if not route.has_positions:
        return table
    lat, lon = route.position_at(table["distance_m"].to_numpy(dtype=float))
    return table.assign(lat_deg=lat, lon_deg=lon)


def route_track_table(route: Route) -> pd.DataFrame | None:
    """The route's own positions on its grid (``track.csv`` beside a plan): distance_m,
    lat_deg, lon_deg, elevation_m; None when the route has no positions."""
    if route.lat_deg is None or route.lon_deg is None:
        return None
    return pd.DataFrame({"distance_m": route.distance_m, "lat_deg": route.lat_deg,
                         "lon_deg": route.lon_deg, "elevation_m": route.elevation_m})
