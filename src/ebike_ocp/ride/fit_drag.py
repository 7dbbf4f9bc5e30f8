"""CdA and Crr from rides with power, by Chung's virtual-elevation method.

Eq. 1's energy balance turns each second of a ride into the rise of the road it implies
(:func:`ebike_ocp.model.elevation_change_from_energy_m`); summed, that is the *virtual
elevation*. With the right CdA and Crr it follows the recorded elevation; the fit chooses them
by least squares over segments of the ride (the laps, cut to at most :data:`SEGMENT_S`), each
segment with its own offset, so recorded elevation is only compared within a segment.

The virtual elevation step is linear in CdA and in Crr, so the model is evaluated three times
(with no drag and no rolling resistance, with unit CdA, with unit Crr) and the differences give
the least-squares design exactly: no equation of the model is written here.

Left out: stops and slow riding (below :data:`MIN_SPEED_MPS`), gaps in the record, braking
(coasting while the virtual elevation rises above the road faster than :data:`BRAKE_RISE_MPS`:
the brake takes energy the balance does not know of), and segments whose misfit is an outlier
among the segments (wind that changes along the ride: a constant wind cannot be told from
drag). The interval is a bootstrap over segments (the residuals within a segment are
correlated, so per-sample errors would be far too small); it holds the noise of the ride, not
a bias of its speed or power sensor.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ebike_ocp.errors import InputError
from ebike_ocp.model import elevation_change_from_energy_m
from ebike_ocp.params import Params
from ebike_ocp.ride.recording import Recording

MIN_SPEED_MPS = 2.5  # slower than this is a stop, a U-turn or walking
MAX_GAP_S = 5.0  # a longer gap in the record ends a segment
SEGMENT_S = 300.0  # longest segment, s
MIN_SEGMENT_S = 60.0  # a shorter run of usable samples is dropped
BRAKE_RISE_MPS = 0.15  # virtual elevation rising this much faster than the road, m/s
COAST_POWER_W = 30.0  # below this crank power the rider may be braking
OUTLIER_Z = 3.5  # robust z-score of a segment's misfit that marks it as wind or a bad record
N_BOOTSTRAP = 400
#: Above this Crr a paved-road bicycle is unlikely: typical values are about 0.002-0.005 for
#: road tyres and 0.005-0.008 for touring ones (Wilson 2004, Bicycling Science, 3rd ed.);
#: 0.012, half again the touring tyres' top, is an assumption. The fit says so (a note, not a
#: refusal: gravel is a real road)
CRR_ROAD_MAX = 0.012
_CDA_UNIT_M2 = 0.1  # the unit steps the design is taken with (inside the parameters' ranges)
_CRR_UNIT = 0.01


@dataclass(frozen=True)
class RideSeries:
    """One ride on a 1-s grid (SI units); ``usable[i]`` for step i -> i + 1."""

    name: str
    time_s: NDArray[np.float64]
    distance_m: NDArray[np.float64]
    elevation_m: NDArray[np.float64]
    v_mps: NDArray[np.float64]
    p_rider_w: NDArray[np.float64]
    usable: NDArray[np.bool_]
    lap_start_s: NDArray[np.float64]


@dataclass(frozen=True)
class Estimate:
    """A fitted figure in its own unit, with its standard error and 95 % interval from the
    bootstrap's draws."""

    value: float
    se: float
    ci95: tuple[float, float]

    @classmethod
    def from_draws(cls, value: float, draws: NDArray[np.float64]) -> Estimate:
        """The estimate ``value`` with the spread of its bootstrap ``draws``."""
        lo, hi = np.percentile(draws, [2.5, 97.5])
        return cls(float(value), float(draws.std()), (float(lo), float(hi)))

    def interval(self, digits: int, between: str = " .. ") -> str:
        """The 95 % interval as text, ``digits`` decimals: ``0.3101 .. 0.3301``."""
        lo, hi = self.ci95
        return f"{lo:.{digits}f}{between}{hi:.{digits}f}"


@dataclass(frozen=True)
class DragFit:
    """The fit: CdA, m^2, and Crr, -, each an :class:`Estimate` (bootstrap over segments),
    the rms misfit of the virtual elevation, m, and what was left out."""

    cda: Estimate
    crr: Estimate
    rms_m: float
    n_segments: int
    used_s: float
    total_s: float
    excluded_s: dict[str, float]
    mass_kg: float
    series: list[RideSeries]
    segments: list[tuple[int, int, int]]  # (ride, first step, last step + 1)
    virtual_elevation_m: list[NDArray[np.float64]]  # per ride, NaN outside segments
    notes: list[str] = field(default_factory=list)

    def as_dict(self) -> dict:
        """JSON-ready figures (SI units)."""
        return {"cda_m2": self.cda.value, "cda_se_m2": self.cda.se,
                "cda_ci95_m2": list(self.cda.ci95), "crr": self.crr.value,
                "crr_se": self.crr.se, "crr_ci95": list(self.crr.ci95), "rms_misfit_m": self.rms_m,
                "n_segments": self.n_segments, "used_s": self.used_s,
                "total_s": self.total_s, "excluded_s": self.excluded_s,
                "mass_kg": self.mass_kg, "notes": self.notes}


def params_for_mass(p: Params, mass_kg: float) -> Params:
    """``p`` with the rider's mass set so that rider and bike weigh ``mass_kg``."""
    rider_kg = mass_kg - p.bike.mass_kg
    if not rider_kg > 0.0:
        raise InputError(f"fit_drag.mass_kg {mass_kg:g} kg is not more than the bike's "
                         f"{p.bike.mass_kg:g} kg (it is rider and bike together)")
    return p.replace(rider={"mass_kg": rider_kg})


def with_drag(p: Params, cda_m2: float, crr: float) -> Params:
    """``p`` with CdA and Crr: the frontal area kept, C_d = CdA / A."""
    bike = dataclasses.replace(p.bike, drag_coefficient=cda_m2 / p.bike.frontal_area_m2,
                               rolling_resistance=crr)
    return dataclasses.replace(p, bike=bike)


def ride_series(rec: Recording) -> RideSeries:
    """The recording on a 1-s grid; refuses one without power or without elevation."""
    if not rec.has_power:
        raise InputError(f"{rec.path}: the file records no power (the fit needs a power meter)")
    if not rec.has_elevation:
        raise InputError(f"{rec.path}: the file records no elevation (the fit compares with it)")
    t = rec.time_s
    grid = np.arange(0.0, np.floor(t[-1]) + 1.0)
    ele_ok = np.isfinite(rec.elevation_m)
    p_ok = np.isfinite(rec.power_w)
    near = t[np.clip(np.searchsorted(t, grid, side="right") - 1, 0, t.size - 1)]
    live = (grid - near) <= MAX_GAP_S
    series = RideSeries(
        name=rec.path.name, time_s=grid, distance_m=np.interp(grid, t, rec.distance_m),
        elevation_m=np.interp(grid, t[ele_ok], rec.elevation_m[ele_ok]),
        v_mps=np.interp(grid, t, rec.speed()),
        p_rider_w=np.interp(grid, t[p_ok], rec.power_w[p_ok]),
        usable=live[:-1] & live[1:], lap_start_s=rec.lap_start_s)
    return series


def _steps(s: RideSeries, p: Params, cda_m2: float, crr: float) -> NDArray[np.float64]:
    """Virtual elevation step of each second, m, at this CdA and Crr (the model's balance)."""
    q = with_drag(p, cda_m2, crr)
    p_mean = 0.5 * (s.p_rider_w[:-1] + s.p_rider_w[1:])
    return np.asarray(elevation_change_from_energy_m(s.v_mps[:-1], s.v_mps[1:], p_mean, 0.0,
                                                     1.0, 0.0, q), dtype=float)


def _design(s: RideSeries, p: Params) -> tuple[NDArray, NDArray, NDArray]:
    """(a, b, c) with step = a - CdA b - Crr c, from three evaluations of the model."""
    a = _steps(s, p, 0.0, 0.0)
    b = (a - _steps(s, p, _CDA_UNIT_M2, 0.0)) / _CDA_UNIT_M2
    c = (a - _steps(s, p, 0.0, _CRR_UNIT)) / _CRR_UNIT
    return a, b, c


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    edges = np.diff(np.concatenate(([0], mask.astype(int), [0])))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))


def _segments(s: RideSeries, usable: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Runs of usable steps cut at laps and every :data:`SEGMENT_S` s."""
    cuts = set(np.searchsorted(s.time_s, s.lap_start_s).tolist())
    out: list[tuple[int, int]] = []
    for a, b in _runs(usable):
        inner = sorted(c for c in cuts if a < c < b)
        bounds = [a, *inner, b]
        for lo, hi in itertools.pairwise(bounds):
            parts = max(1, int(np.ceil((hi - lo) / SEGMENT_S)))
            marks = np.linspace(lo, hi, parts + 1).round().astype(int)
            out += [(int(x), int(y)) for x, y in itertools.pairwise(marks)
                    if y - x >= MIN_SEGMENT_S]
    return out


def _rows(design, s: RideSeries, seg: tuple[int, int]) -> tuple[NDArray, NDArray]:
    """Demeaned (y, X) of one segment: recorded rise minus virtual rise = X (CdA, Crr)."""
    a, b, c = design
    lo, hi = seg
    ya = np.concatenate(([0.0], np.cumsum(a[lo:hi])))
    xb = np.concatenate(([0.0], np.cumsum(b[lo:hi])))
    xc = np.concatenate(([0.0], np.cumsum(c[lo:hi])))
    y = ya - (s.elevation_m[lo:hi + 1] - s.elevation_m[lo])
    x = np.column_stack([xb, xc])
    return y - y.mean(), x - x.mean(axis=0)


def _solve(blocks: Sequence[tuple[NDArray, NDArray]]) -> NDArray[np.float64]:
    y = np.concatenate([blk[0] for blk in blocks])
    x = np.vstack([blk[1] for blk in blocks])
    return np.linalg.lstsq(x, y, rcond=None)[0]


def _misfit(blocks, theta) -> NDArray[np.float64]:
    """rms misfit of each segment's virtual elevation against the recorded one, m."""
    return np.array([np.sqrt(np.mean((y - x @ theta) ** 2)) for y, x in blocks])


def _braking(s: RideSeries, design, p: Params, usable: NDArray[np.bool_]) -> NDArray:
    """Steps where the rider coasts and the virtual elevation (at the parameters' own CdA and
    Crr) rises faster than the road by more than :data:`BRAKE_RISE_MPS`, widened by 2 s."""
    a, b, c = design
    cda0 = p.bike.drag_coefficient * p.bike.frontal_area_m2
    excess = (a - cda0 * b - p.bike.rolling_resistance * c) - np.diff(s.elevation_m)
    kernel = np.ones(5) / 5.0
    smooth = np.convolve(excess, kernel, mode="same")
    p_mean = 0.5 * (s.p_rider_w[:-1] + s.p_rider_w[1:])
    brake = usable & (p_mean < COAST_POWER_W) & (smooth > BRAKE_RISE_MPS)
    return np.convolve(brake.astype(float), np.ones(5), mode="same") > 0.0


def _robust_outliers(misfit: NDArray[np.float64]) -> NDArray[np.bool_]:
    med = np.median(misfit)
    mad = 1.4826 * np.median(np.abs(misfit - med))
    if mad <= 0.0:
        return np.zeros(misfit.size, dtype=bool)
    return (misfit - med) / mad > OUTLIER_Z


def _bootstrap(blocks, rng: np.random.Generator) -> NDArray[np.float64]:
    n = len(blocks)
    draws = [_solve([blocks[i] for i in rng.integers(0, n, n)]) for _ in range(N_BOOTSTRAP)]
    return np.array(draws)


def fit_drag(recordings: Sequence[Recording], mass_kg: float, p: Params) -> DragFit:
    """CdA and Crr from the recordings (rider and bike ``mass_kg`` together; drivetrain
    efficiency and air density from ``p``).

    Raises:
        InputError: a file without power or elevation, or too little usable riding (fewer than
            three segments of :data:`MIN_SEGMENT_S` s).
    """
    q = params_for_mass(p, mass_kg)
    series = [ride_series(r) for r in recordings]
    excluded = {"stops_and_slow": 0.0, "gaps": 0.0, "braking": 0.0, "outlier_segments": 0.0}
    designs, usables = [], []
    for s in series:
        design = _design(s, q)
        moving = (s.v_mps[:-1] >= MIN_SPEED_MPS) & (s.v_mps[1:] >= MIN_SPEED_MPS)
        excluded["gaps"] += float((~s.usable).sum())
        excluded["stops_and_slow"] += float((s.usable & ~moving).sum())
        usable = s.usable & moving
        brake = _braking(s, design, q, usable)
        excluded["braking"] += float((usable & brake).sum())
        designs.append(design)
        usables.append(usable & ~brake)
    segs = [(k, lo, hi) for k, s in enumerate(series) for lo, hi in _segments(s, usables[k])]
    blocks = [_rows(designs[k], series[k], (lo, hi)) for k, lo, hi in segs]
    if len(blocks) < 3:
        raise InputError(f"too little steady riding with power to fit drag: {len(blocks)} "
                         f"segment(s) of {MIN_SEGMENT_S:.0f} s or more, 3 needed")
    theta = _solve(blocks)
    for _ in range(3):
        out = _robust_outliers(_misfit(blocks, theta))
        if not out.any() or len(blocks) - int(out.sum()) < 3:
            break
        excluded["outlier_segments"] += float(sum(segs[i][2] - segs[i][1]
                                                 for i in np.flatnonzero(out)))
        segs = [sg for sg, o in zip(segs, out, strict=True) if not o]
        blocks = [blk for blk, o in zip(blocks, out, strict=True) if not o]
        theta = _solve(blocks)
    draws = _bootstrap(blocks, np.random.default_rng(0))
    misfit = np.concatenate([y - x @ theta for y, x in blocks])
    notes = _statements(theta, draws, len(blocks))
    return DragFit(
        cda=Estimate.from_draws(theta[0], draws[:, 0]),
        crr=Estimate.from_draws(theta[1], draws[:, 1]), rms_m=float(np.sqrt(np.mean(misfit ** 2))),
        n_segments=len(blocks), used_s=float(sum(hi - lo for _, lo, hi in segs)),
        total_s=float(sum(s.time_s[-1] for s in series)), excluded_s=excluded,
        mass_kg=mass_kg, series=series, segments=segs,
        virtual_elevation_m=_virtual_elevation(series, designs, segs, theta), notes=notes)


def _virtual_elevation(series, designs, segs, theta) -> list[NDArray[np.float64]]:
    """Each segment's virtual elevation at the fitted CdA and Crr, with its fitted offset."""
    out = [np.full(s.time_s.size, np.nan) for s in series]
    for k, lo, hi in segs:
        a, b, c = designs[k]
        rise = np.concatenate(([0.0], np.cumsum(a[lo:hi] - theta[0] * b[lo:hi]
                                                 - theta[1] * c[lo:hi])))
        rec = series[k].elevation_m[lo:hi + 1]
        out[k][lo:hi + 1] = rise + np.mean(rec - rise)
    return out


def _statements(theta, draws, n_segments: int) -> list[str]:
    notes = []
    if theta[0] <= 0.0 or theta[1] <= 0.0:
        notes.append("a fitted value is not positive: the ride does not tell drag from "
                     "rolling resistance (ride at several steady speeds on a quiet road)")
    spread = (np.percentile(draws[:, 0], 97.5) - np.percentile(draws[:, 0], 2.5)) / 2
    if theta[0] > 0.0 and spread / theta[0] > 0.1:
        notes.append(f"CdA is uncertain (+-{100 * spread / theta[0]:.0f} % at 95 %, "
                     f"{n_segments} segments): more laps at steady, different speeds narrow it")
    if theta[1] > CRR_ROAD_MAX:
        notes.append(f"Crr {theta[1]:.4f} is above {CRR_ROAD_MAX:g}, more than a bicycle's on "
                     "paved road (typically 0.002-0.008 for road to touring tyres, Wilson "
                     "2004): gravel, a soft tyre, a dragging brake, or a power or speed sensor "
                     "that reads off; check before planning with it")
    notes.append("a wind that blows the same way over the whole ride cannot be told from drag: "
                 "fit on a still day or on out-and-back laps")
    return notes
