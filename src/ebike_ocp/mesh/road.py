"""The piecewise-constant road and the mesh inputs (per interval and per collocation cell)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ebike_ocp.mesh.collocation import CollocationScheme, collocation_scheme
from ebike_ocp.mesh.defaults import DEFAULT_DEGREE, DEFAULT_SCHEME
from ebike_ocp.model import headwind_mps
from ebike_ocp.params import Params
from ebike_ocp.routes import Route


def segment_headwinds_mps(route: Route, nodes_m: np.ndarray, p: Params) -> np.ndarray:
    """Mean headwind (m/s, > 0 against the rider) of each interval between ``nodes_m``.

    Without a wind field on the route, the parameters' constant wind along each interval's
    heading (:func:`ebike_ocp.model.headwind_mps`). With one (a forecast, ``--wind``), the
    same equation at each node with that node's wind, averaged over the interval: the wind
    of speed ``s`` from direction ``phi`` met at heading ``h`` is ``s`` times the headwind
    of a unit wind from north met at heading ``h - phi``.
    """
    if route.wind_east_mps is None or route.wind_north_mps is None:
        return headwind_mps(route.segment_headings(nodes_m), p)
    east, north = route.wind_east_mps, route.wind_north_mps
    speed = np.hypot(east, north)
    from_rad = np.arctan2(-east, -north)
    unit = dataclasses.replace(p, environment=dataclasses.replace(
        p.environment, wind_speed_mps=1.0, wind_from_deg=0.0))
    per_node = speed * headwind_mps(route.heading_rad - from_rad, unit)
    return route.segment_means(per_node, nodes_m)


def default_scheme() -> CollocationScheme:
    """The collocation scheme of the NLP's default settings."""
    return collocation_scheme(DEFAULT_DEGREE, DEFAULT_SCHEME)


#: A road edge this close to a node is the node (a rounding: 32.4 / 3 against 3 * 3.6 m), m.
SAME_POINT_M = 1e-6


@dataclass(frozen=True)
class RoadSteps:
    """The integration steps that ride the intervals between some nodes on a road, flat and in
    order along it: each step's length, m, grade, -, headwind, m/s, and interval
    (``owner``); ``count``: the steps of each interval. No step straddles a cell edge."""

    h_m: np.ndarray
    grade: np.ndarray
    headwind_mps: np.ndarray
    owner: np.ndarray
    count: np.ndarray

    @property
    def index_in_interval(self) -> np.ndarray:
        """Each step's place in its interval (0 for an interval's first step)."""
        return np.arange(len(self.owner)) - np.repeat(np.cumsum(self.count) - self.count,
                                                      self.count)


@dataclass(frozen=True)
class Road:
    """A piecewise-constant road: grade and headwind (m/s) on the cells between ``edges_m``."""

    edges_m: np.ndarray
    grade: np.ndarray
    headwind_mps: np.ndarray

    def __post_init__(self) -> None:
        if not len(self.edges_m) == len(self.grade) + 1 == len(self.headwind_mps) + 1:
            raise ValueError("a road needs one grade and headwind per cell")

    @classmethod
    def from_route(cls, route: Route, params: Params, step_m: float | None = 10.0) -> Road:
        """The route at ``step_m`` (None: at its own resolution, its own segments)."""
        edges = route.distance_m if step_m is None else route.resample(step_m).distance_m
        return cls(edges, route.segment_grades(edges),
                   segment_headwinds_mps(route, edges, params))

    def at(self, x_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Grade and headwind at positions ``x_m`` (the cell containing each)."""
        i = np.clip(np.searchsorted(self.edges_m, x_m, side="right") - 1, 0, len(self.grade) - 1)
        return self.grade[i], self.headwind_mps[i]

    def steps(self, nodes_m: np.ndarray, step_m: float | np.ndarray) -> RoadSteps:
        """The steps that ride each interval between ``nodes_m`` (increasing) on this road:
        the interval cut at the road's cell edges, each piece in equal steps of at most
        ``step_m`` (m: one for all, or one per interval), each with its cell's grade and
        headwind. (A step whose midpoint samples the road would ride the wrong grade for
        part of any step across an edge.)"""
        x = np.asarray(nodes_m, dtype=float)
        n = len(x) - 1
        edges = self.edges_m[(self.edges_m > x[0]) & (self.edges_m < x[-1])]
        j = np.searchsorted(x, edges)
        gap = np.minimum(np.abs(edges - x[np.minimum(j, n)]),
                         np.abs(edges - x[np.maximum(j - 1, 0)]))
        cuts = np.union1d(x, edges[gap > SAME_POINT_M])  # no sliver between edge and node
        length = np.diff(cuts)
        owner = np.clip(np.searchsorted(x, cuts[:-1], side="right") - 1, 0, n - 1)
        longest = np.broadcast_to(np.asarray(step_m, dtype=float), (n,))[owner]
        parts = np.maximum(1, np.ceil(length / longest - 1e-9)).astype(int)
        grade, wind = self.at(cuts[:-1] + 0.5 * length)
        step_owner = np.repeat(owner, parts)
        return RoadSteps(h_m=np.repeat(length / parts, parts), grade=np.repeat(grade, parts),
                         headwind_mps=np.repeat(wind, parts), owner=step_owner,
                         count=np.bincount(step_owner, minlength=n))


class UniformRoadLookup:
    """Grade and headwind of a road with uniform cells, by position in constant time (the
    simulator asks at every step)."""

    def __init__(self, road: Road) -> None:
        e = road.edges_m
        self.step = float(e[1] - e[0])
        self.n = len(e) - 1
        self.grade = [float(g) for g in road.grade]
        self.headwind = [float(h) for h in road.headwind_mps]

    def index(self, x: float) -> int:
        return min(max(int(x / self.step), 0), self.n - 1)


@dataclass
class MeshInputs:
    """The route as the NLP and the DP see it.

    ``grade`` and ``headwind_mps``: the mean over each interval (N), for the plan table and
    the DP. ``grade_points`` / ``headwind_points`` (N x d): the means over the cell of each
    collocation point, which the NLP's dynamics use, so a coarse mesh still sees the route's
    shape inside its intervals. Cell j of an interval is as long as the quadrature weight of
    point j. When absent, every point takes its interval's mean.
    """

    nodes_m: np.ndarray
    elevation_m: np.ndarray
    grade: np.ndarray
    headwind_mps: np.ndarray
    grade_points: np.ndarray | None = None
    headwind_points: np.ndarray | None = None
    cell_edges_m: np.ndarray | None = None

    def road(self) -> Road:
        """The piecewise-constant road these inputs describe (cells if known, else intervals)."""
        if self.cell_edges_m is not None:
            assert self.grade_points is not None and self.headwind_points is not None
            return Road(self.cell_edges_m, self.grade_points.ravel(), self.headwind_points.ravel())
        return Road(self.nodes_m, self.grade, self.headwind_mps)

    def point_inputs(self, degree: int) -> tuple[np.ndarray, np.ndarray]:
        """Grade and headwind at each collocation point (N x degree)."""
        if self.grade_points is not None and self.grade_points.shape[1] == degree:
            assert self.headwind_points is not None
            return self.grade_points, self.headwind_points
        return (
            np.repeat(self.grade[:, None], degree, axis=1),
            np.repeat(self.headwind_mps[:, None], degree, axis=1),
        )

    @property
    def n_intervals(self) -> int:
        return len(self.nodes_m) - 1

    @property
    def dx_m(self) -> float:
        """The first interval's length, m (every interval's, on a uniform mesh)."""
        return float(self.nodes_m[1] - self.nodes_m[0])

    @property
    def h_m(self) -> np.ndarray:
        """Each interval's length, m (a refined mesh is not uniform)."""
        return np.diff(self.nodes_m)

    @property
    def uniform(self) -> bool:
        h = self.h_m
        return bool(np.allclose(h, h[0], rtol=1e-9, atol=1e-9))


def mesh_inputs(
    route: Route, dx_m: float, p: Params, scheme: CollocationScheme | None = None
) -> MeshInputs:
    """Resample ``route`` to a uniform mesh of about ``dx_m`` and read off the inputs
    (per interval, and per collocation cell of ``scheme`` if given)."""
    return mesh_on_nodes(route, route.resample(dx_m).distance_m, p, scheme)


def mesh_on_nodes(
    route: Route, nodes_m: np.ndarray, p: Params, scheme: CollocationScheme | None = None
) -> MeshInputs:
    """The inputs of the mesh with the given increasing nodes (not necessarily uniform: the
    NLP's refined meshes)."""
    nodes = np.asarray(nodes_m, dtype=float)
    out = MeshInputs(
        nodes_m=nodes,
        elevation_m=route.elevation_at(nodes),
        grade=route.segment_grades(nodes),
        headwind_mps=segment_headwinds_mps(route, nodes, p),
    )
    if scheme is not None:
        # Cells whose lengths are the quadrature weights: the collocation then climbs exactly
        # the route's elevation in every interval (the weights' partial sums interlace with
        # the points, so each point lies in its own cell).
        cell = np.concatenate([[0.0], np.cumsum(scheme.B[1:])])
        cell[-1] = 1.0
        h = np.diff(nodes)
        edges = (nodes[:-1, None] + h[:, None] * cell[None, :]).ravel()
        edges = np.unique(np.clip(edges, 0.0, nodes[-1]))
        d = scheme.degree
        out.grade_points = route.segment_grades(edges).reshape(-1, d)
        out.headwind_points = segment_headwinds_mps(route, edges, p).reshape(-1, d)
        out.cell_edges_m = edges
    return out
