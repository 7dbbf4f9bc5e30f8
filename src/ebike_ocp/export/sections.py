"""Sections a rider can remember: the plan cut into climbs, descents and flats.

A plan has a row every 50-125 m and its targets swing from one row to the next; nobody can
follow that on the road. A :class:`Section` is a stretch of road of one kind (climb, descent,
flat) at least :data:`DEFAULT_MIN_LENGTH_M` long, with the plan's targets averaged over it the
way a rider would hold them: over time, not over distance.

Everything here reads the plan table (SI units) and computes nothing but averages: no model,
no solver.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ebike_ocp.errors import InputError
from ebike_ocp.export.options import MAX_SECTION_KM, MIN_SECTION_KM
from ebike_ocp.plan.plan import Plan
from ebike_ocp.routes.climbs import MIN_GAIN_M, find_climbs

#: A section's mean grade above this is a climb, below its negative a descent (fraction).
CLIMB_GRADE = 0.02
#: Default shortest section, m: about five minutes on a climb, short enough to keep the
#: climbs of the bundled century apart, long enough to fit its sections on one page (the
#: figure is export.options's, which the command line reads without this module's imports).
DEFAULT_MIN_LENGTH_M = 1000.0 * MIN_SECTION_KM
#: Longest section, m: a longer one is cut into equal parts, so a long rolling stretch still
#: gets a target (and a time check) every few kilometres.
DEFAULT_MAX_LENGTH_M = 1000.0 * MAX_SECTION_KM

KINDS = ("climb", "flat", "descent")
#: A stretch between two climbs (or a climb and the finish) shorter than this, m, is ridden
#: as part of the climb: no section of a few hundred metres between a top and the next foot.
SHORT_GAP_M = 500.0


def classify_grade(grade: float) -> str:
    """'climb', 'descent' or 'flat' for a mean grade (fraction), at :data:`CLIMB_GRADE`."""
    if grade >= CLIMB_GRADE:
        return "climb"
    if grade <= -CLIMB_GRADE:
        return "descent"
    return "flat"


@dataclass(frozen=True)
class Section:
    """One stretch of the plan, nodes ``start_row`` to ``end_row`` (inclusive) of its table.

    Attributes (SI units; the cue sheet converts):
        index: 1-based number along the route.
        kind: 'climb', 'flat' or 'descent' (from the mean grade).
        start_row, end_row: plan rows where the section starts and ends.
        start_m, end_m: distance from the start of the route, m.
        grade: mean grade, rise over run (fraction).
        p_rider_w: the rider's power held over the section (time-weighted mean), W.
        p_em_w: the motor's power over the section (time-weighted mean; < 0 regenerates), W.
        v_mps: expected mean speed (length over split time), m/s.
        start_time_s, end_time_s: plan time at the section's start and end, s.
        soc_end, sof_end: state of charge and of fatigue at its end (fractions).
        assist_mode: the motor's assist mode held longest over the section, or None when the
            plan has no ``assist_mode`` column.
    """

    index: int
    kind: str
    start_row: int
    end_row: int
    start_m: float
    end_m: float
    grade: float
    p_rider_w: float
    p_em_w: float
    v_mps: float
    start_time_s: float
    end_time_s: float
    soc_end: float
    sof_end: float
    assist_mode: str | None = None

    @property
    def length_m(self) -> float:
        """Length of the section, m."""
        return self.end_m - self.start_m

    @property
    def split_s(self) -> float:
        """Time spent on the section, s."""
        return self.end_time_s - self.start_time_s


def _runs(labels: list[str]) -> list[list[int]]:
    """[kind index, first segment, last segment + 1] for each run of equal labels."""
    runs: list[list[int]] = []
    for i, lab in enumerate(labels):
        k = KINDS.index(lab)
        if runs and runs[-1][0] == k:
            runs[-1][2] = i + 1
        else:
            runs.append([k, i, i + 1])
    return runs


def _mean_grade(d: np.ndarray, e: np.ndarray, a: int, b: int) -> float:
    return float((e[b] - e[a]) / (d[b] - d[a]))


def terrain_breaks(
    plan: Plan,
    min_length_m: float = DEFAULT_MIN_LENGTH_M,
    max_length_m: float = DEFAULT_MAX_LENGTH_M,
    climb_gain_m: float | None = MIN_GAIN_M,
) -> list[int]:
    """Row indices where sections start (and the last row), by terrain.

    First the climbs (:func:`ebike_ocp.routes.climbs.find_climbs`, gain of at least
    ``climb_gain_m``; None: none): each starts a section at its foot and ends one at its
    top, and a long one gets one section per part where its grade changes (a part longer
    than ``max_length_m`` is cut into equal parts). A stretch between climbs shorter than
    :data:`SHORT_GAP_M` joins the climb after it (or before it, at the finish).

    The stretches between climbs are cut by grade: each segment is labelled by its grade;
    runs of one label are merged, the shortest run under ``min_length_m`` first, into the
    neighbour whose mean grade is closest, and the merged run relabelled by its own mean
    grade, until every run is long enough (or one is left). Equal neighbours are joined
    after each merge. Runs longer than ``max_length_m`` are then cut into equal parts (at
    the nearest rows).
    """
    if not (max_length_m >= min_length_m):
        raise InputError(
            f"longest section ({max_length_m!r} m) must not be shorter than the shortest"
            f" ({min_length_m!r} m)"
        )
    if not (min_length_m > 0.0 and np.isfinite(min_length_m)):
        raise InputError(f"minimum section length must be positive, got {min_length_m!r} m")
    if climb_gain_m is not None and not (climb_gain_m > 0.0 and np.isfinite(climb_gain_m)):
        raise InputError(f"climb gain must be positive, got {climb_gain_m!r} m")
    d, e = plan.column("distance_m"), plan.column("elevation_m")
    n = d.size - 1
    if n < 1:
        raise InputError("plan has fewer than two rows: nothing to cut into sections")
    starts: list[int] = []
    for a, b, climb in _stretches(d, e, climb_gain_m):
        starts += (_equal_parts(d, a, b, max_length_m) if climb else
                   _grade_starts(d, e, a, b, min_length_m, max_length_m))
    return [*starts, n]


def _stretches(d: np.ndarray, e: np.ndarray, climb_gain_m: float | None
               ) -> list[tuple[int, int, bool]]:
    """(first row, last row, is a climb's part) covering the plan, in order."""
    n = d.size - 1
    out: list[tuple[int, int, bool]] = []
    pos = 0
    climbs = find_climbs(d, e, min_gain_m=climb_gain_m) if climb_gain_m is not None else []
    for c in climbs:
        marks = c.boundaries()
        if marks[0] > pos:
            out.append((pos, marks[0], False))
        out += [(a, b, True) for a, b in itertools.pairwise(marks)]
        pos = marks[-1]
    if pos < n:
        out.append((pos, n, False))
    merged: list[tuple[int, int, bool]] = []
    i = 0
    while i < len(out):
        a, b, climb = out[i]
        if not climb and d[b] - d[a] < SHORT_GAP_M and len(out) > 1:
            if i + 1 < len(out):  # into the climb after it
                _, nb, nc = out[i + 1]
                out[i + 1] = (a, nb, nc)
            else:  # the finish: into the climb before it
                pa, _, pc = merged[-1]
                merged[-1] = (pa, b, pc)
            i += 1
            continue
        merged.append((a, b, climb))
        i += 1
    return merged


def _equal_parts(d: np.ndarray, a: int, b: int, max_length_m: float) -> list[int]:
    """Starts of the equal parts (none over ``max_length_m``) of rows a..b, at the nearest
    rows."""
    parts = max(1, math.ceil((d[b] - d[a]) / max_length_m - 1e-9))
    marks = d[a] + (d[b] - d[a]) * np.arange(parts) / parts
    cuts = {int(np.argmin(np.abs(d - m))) for m in marks[1:]}
    return sorted({a} | {r for r in cuts if a < r < b})  # never an empty section


def _grade_starts(d: np.ndarray, e: np.ndarray, a0: int, b0: int, min_length_m: float,
                  max_length_m: float) -> list[int]:
    """Section starts on rows a0..b0 by grade (see :func:`terrain_breaks`)."""
    seg_grade = np.diff(e[a0:b0 + 1]) / np.diff(d[a0:b0 + 1])
    runs = [[k, a + a0, b + a0] for k, a, b in _runs([classify_grade(g) for g in seg_grade])]
    # runs as [kind, a, b] with nodes a..b
    while len(runs) > 1:
        lengths = [d[b] - d[a] for _, a, b in runs]
        j = int(np.argmin(lengths))
        if lengths[j] >= min_length_m:
            break
        g = _mean_grade(d, e, runs[j][1], runs[j][2])
        cands = [i for i in (j - 1, j + 1) if 0 <= i < len(runs)]
        k = min(cands, key=lambda i: abs(_mean_grade(d, e, runs[i][1], runs[i][2]) - g))
        lo, hi = min(j, k), max(j, k)
        a, b = runs[lo][1], runs[hi][2]
        runs[lo:hi + 1] = [[KINDS.index(classify_grade(_mean_grade(d, e, a, b))), a, b]]
        merged: list[list[int]] = []
        for r in runs:
            if merged and merged[-1][0] == r[0]:
                merged[-1][2] = r[2]
            else:
                merged.append(list(r))
        runs = merged
    starts: list[int] = []
    for _, a, b in runs:
        starts += _equal_parts(d, a, b, max_length_m)
    return starts


def fixed_breaks(plan: Plan, every_m: float) -> list[int]:
    """Row indices where sections start every ``every_m`` metres (snapped to the nearest row),
    and the last row."""
    if not (every_m > 0.0 and np.isfinite(every_m)):
        raise InputError(f"section length must be positive, got {every_m!r} m")
    d = plan.column("distance_m")
    marks = np.arange(0.0, d[-1], every_m)
    rows = sorted({int(np.argmin(np.abs(d - m))) for m in marks} | {0})
    rows = [r for r in rows if r < d.size - 1]
    return [*rows, d.size - 1]


def _mode_by_time(modes: np.ndarray, dt: np.ndarray) -> str:
    totals: dict[str, float] = {}
    for m, t in zip(modes, dt, strict=True):
        totals[str(m)] = totals.get(str(m), 0.0) + float(t)
    return max(totals, key=lambda m: totals[m])


def plan_sections(
    plan: Plan,
    *,
    min_length_m: float = DEFAULT_MIN_LENGTH_M,
    max_length_m: float = DEFAULT_MAX_LENGTH_M,
    every_m: float | None = None,
    climb_gain_m: float | None = MIN_GAIN_M,
) -> list[Section]:
    """The plan's sections: by terrain (the climbs of ``climb_gain_m`` or more, then
    ``min_length_m`` to ``max_length_m`` each; :func:`terrain_breaks`) or, with ``every_m``,
    every ``every_m`` metres.

    Rider and motor power are time-weighted means of the segment values (each plan row's
    control holds for the segment that starts at it), so a section's energy is its mean power
    times its split time.
    """
    rows = fixed_breaks(plan, every_m) if every_m is not None else terrain_breaks(
        plan, min_length_m, max_length_m, climb_gain_m)
    d, e, t = plan.column("distance_m"), plan.column("elevation_m"), plan.column("time_s")
    pr, pem = plan.column("p_rider_w"), plan.column("p_em_w")
    soc, sof = plan.column("soc"), plan.column("sof")
    modes = plan.table["assist_mode"].to_numpy() if "assist_mode" in plan.table else None
    dt = np.diff(t)
    out: list[Section] = []
    for i, (a, b) in enumerate(itertools.pairwise(rows)):
        w = dt[a:b]
        total = float(np.sum(w))
        if total > 0.0:
            p_r, p_m = float(np.sum(pr[a:b] * w) / total), float(np.sum(pem[a:b] * w) / total)
        else:
            p_r, p_m = float(np.mean(pr[a:b])), float(np.mean(pem[a:b]))
        grade = _mean_grade(d, e, a, b)
        out.append(Section(
            index=i + 1,
            kind=classify_grade(grade),
            start_row=a,
            end_row=b,
            start_m=float(d[a]),
            end_m=float(d[b]),
            grade=grade,
            p_rider_w=p_r,
            p_em_w=p_m,
            v_mps=float((d[b] - d[a]) / total) if total > 0.0 else float("nan"),
            start_time_s=float(t[a]),
            end_time_s=float(t[b]),
            soc_end=float(soc[b]),
            sof_end=float(sof[b]),
            assist_mode=_mode_by_time(modes[a:b], w) if modes is not None else None,
        ))
    return out
