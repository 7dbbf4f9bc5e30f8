"""The DP's backward pass: one stage at a time from the finish, the compiled kernel
(:mod:`ebike_ocp.dp.kernel`) relaxing every state over every control.

:class:`StageSolver` holds what a stage needs (the stage-independent transition tables of
each long-ride band, the thread choice) and computes one node's value from the next one's;
:func:`backward` runs it over the whole route and keeps every node (what the brute-force
tests and a saved table need). The solve itself keeps the value function in a
:class:`~ebike_ocp.dp.store.ValueStore`, which keeps only checkpoints when the whole would be
large and recomputes a block of nodes from its checkpoint when the forward pass reaches it.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from ebike_ocp.dp.grid import StateGrid
from ebike_ocp.dp.kernel import (
    LANES,
    NO_SOC_SHIFT,
    backward_stage,
    backward_stage_one_thread,
    sof_cells,
)
from ebike_ocp.dp.settings import DPSettings
from ebike_ocp.dp.transitions import (
    Cadences,
    fatigue_limited_power_w,
    motor_split,
    rider_step,
    segment_time_s,
    soc_change,
    sustained_powers_w,
    wheel_power_needed_w,
)
from ebike_ocp.mesh import MeshInputs
from ebike_ocp.model import mean_assist_factor, rider_model
from ebike_ocp.model.assist import motor_section
from ebike_ocp.model.drivetrain import CADENCE_MODELS, CadenceFn
from ebike_ocp.params import Params
from ebike_ocp.support.machine import usable_cores

Progress = Callable[[str, int, int], None]
"""progress(stage, done, total): stage is "prepare", "backward" or "forward"."""


def _noop(stage: str, done: int, total: int) -> None:
    return None


# The long-ride decline in the DP: time is the value, not a state, so each stage's rider is the
# one at a reference time (from the previous pass's plan), its CP quantised to this width.
DECLINE_BAND_W = 0.5


def decline_bands(elapsed_ref_s: np.ndarray | None, p: Params, n: int
                  ) -> tuple[np.ndarray, dict[int, float]] | None:
    """Each stage's band (CP drop / DECLINE_BAND_W, rounded) and each band's reference time
    (the mean of its stages'), s; None without a time reference."""
    if elapsed_ref_s is None:
        return None
    t = np.asarray(elapsed_ref_s, dtype=float).reshape(n)
    rider = rider_model(p)
    cp = np.asarray(rider.max_crank_power_w(1.0, 0.0, t), dtype=float)
    key = np.round((cp[0] - cp) / DECLINE_BAND_W).astype(int)
    return key, {int(k): float(np.mean(t[key == k])) for k in np.unique(key)}


def band_times_s(elapsed_ref_s: np.ndarray, p: Params) -> np.ndarray:
    """The reference time each stage's decisions use (its band's), s."""
    bands = decline_bands(elapsed_ref_s, p, len(elapsed_ref_s))
    assert bands is not None  # None only without reference times
    key, times = bands
    return np.array([times[int(k)] for k in key])


@dataclass
class _Tables:
    """What does not change from stage to stage (the mesh is uniform) within one band."""

    dt: np.ndarray  # (n_v, n_v)
    pr: np.ndarray  # (n_v, n_v, n_r) rider-power candidates: the grid, then the sustained ones
    J: np.ndarray  # (n_v, n_v, n_r, n_sof) int32, -1 infeasible
    A: np.ndarray  # float32 weights
    Jf: np.ndarray  # the fatigue-limited power's, (n_v, n_v, n_sof)
    Af: np.ndarray
    fat_idx: np.ndarray  # flat indices into (n_v, n_v, n_sof) where the fatigue candidate is used
    fat_pair: np.ndarray  # the (v0, v1) pair of each used fatigue candidate
    fat_p: np.ndarray  # its power, W
    fat_dt: np.ndarray  # its segment time, s


def _sof_cells(sof1: np.ndarray, ok: np.ndarray, grid: StateGrid) -> tuple[np.ndarray, np.ndarray]:
    """SOF1's cell index on the grid (int32, -1 where infeasible or off it) and the upper
    corner's weight (float32): :func:`~ebike_ocp.dp.table._cells` with the feasibility mask,
    compiled in one pass (:func:`~ebike_ocp.dp.kernel.sof_cells`, the same arithmetic)."""
    x, m = np.broadcast_arrays(np.asarray(sof1, dtype=float), np.asarray(ok, dtype=bool))
    shape = x.shape
    J = np.empty(shape, dtype=np.int32)
    A = np.empty(shape, dtype=np.float32)
    sof = grid.sof
    sof_cells(np.ascontiguousarray(x).ravel(), np.ascontiguousarray(m).ravel(), float(sof[0]),
              float(sof[1] - sof[0]), len(sof), J.ravel(), A.ravel())
    return J, A


#: Speeds v0 whose tables :func:`stage_tables` computes together (a block's temporaries fit
#: the cache: the century's default grid 13 -> 7 ms a table, the same numbers).
TABLE_BLOCK_V0 = 8


def stage_tables(grid: StateGrid, settings: DPSettings, dx: float, cadence: CadenceFn,
                 p: Params, elapsed_s: float | None = None) -> _Tables:
    """The SOF transitions of every (v0, v1, rider candidate, SOF0) over a stage of ``dx``."""
    v0 = grid.v[:, None]
    v1 = grid.v[None, :]
    dt = segment_time_s(v0, v1, dx)
    cad = Cadences.of(v0, v1, cadence, p)

    def expand(c: Cadences, extra: int) -> Cadences:
        idx = (...,) + (None,) * extra
        return Cadences(c.start[idx], c.mid[idx], c.end[idx])

    n_v, n_sof = len(grid.v), len(grid.sof)
    p_sus = sustained_powers_w(cad.mid, p, settings.sustained_offsets_w, elapsed_s)
    pr3 = np.concatenate([np.broadcast_to(grid.p_rider, (n_v, n_v, len(grid.p_rider))), p_sus],
                         axis=2)
    sof0 = grid.sof[None, None, None, :]
    n_r = pr3.shape[2]
    J = np.empty((n_v, n_v, n_r, n_sof), dtype=np.int32)
    A = np.empty((n_v, n_v, n_r, n_sof), dtype=np.float32)
    # The 4-D step a few speeds v0 at a time: the model's temporaries of a block stay in the
    # cache (those of every v0 at once are megabytes); elementwise, so the same numbers.
    for first in range(0, n_v, TABLE_BLOCK_V0):
        b = slice(first, first + TABLE_BLOCK_V0)
        cb = Cadences(cad.start[b], cad.mid[b], cad.end)
        sof1, ok = rider_step(pr3[b][..., None], sof0, dt[b][:, :, None, None], expand(cb, 2),
                              p, elapsed_s)
        J[b], A[b] = _sof_cells(sof1, ok, grid)

    cad3 = expand(cad, 1)
    p_fat = fatigue_limited_power_w(grid.sof[None, None, :], dt[:, :, None], cad3, p,
                                    elapsed_s=elapsed_s)
    sof1f, okf = rider_step(p_fat, grid.sof[None, None, :], dt[:, :, None], cad3, p, elapsed_s)
    # Where the limit does not bind below P_rider_max the candidate repeats the grid's top one.
    okf = okf & (p_fat < p.rider.p_max_w) & (p_fat > 0.0)
    Jf, Af = _sof_cells(sof1f, okf, grid)
    fat_idx = np.flatnonzero(Jf >= 0)
    fat_pair = fat_idx // n_sof
    return _Tables(dt=dt, pr=pr3, J=J, A=A, Jf=Jf, Af=Af, fat_idx=fat_idx, fat_pair=fat_pair,
                   fat_p=p_fat.ravel()[fat_idx], fat_dt=dt.ravel()[fat_pair])


def soc_shift(p_wheel: np.ndarray, p_r: np.ndarray, dt: np.ndarray, h_soc: float, p: Params,
              factor: np.ndarray) -> np.ndarray:
    """SOC change in SOC cells of each (v0, v1, rider) combination; inf where infeasible.
    ``factor``: each combination's mean cut-off factor (``model.mean_assist_factor``)."""
    p_em, brake_w, ok = motor_split(p_wheel, p_r, p, assist_factor=factor)
    # pedalling while braking: dominated by coasting where the segment needs no drive
    ok = ok & ~((brake_w > 0.0) & (p_r > 0.0) & (p_wheel < 0.0))
    with np.errstate(invalid="ignore"):  # beyond the motor's limit Eq. 6 has no real root
        s = soc_change(p_em, dt, p) / h_soc
    r = np.round(s)
    s = np.where(np.abs(s - r) < 1e-9, r, s)
    return np.where(ok, s, NO_SOC_SHIFT)


def shift_bounds(S: np.ndarray, Sf: np.ndarray) -> tuple[int, int]:
    """The floors of the smallest and largest SOC shift of a stage's controls (``S``, ``Sf``;
    coasting shifts by 0): how far :func:`padded_rows` pads."""
    shifts = np.concatenate([S[S < 1e30], Sf[Sf < 1e30], [0.0]])
    return int(np.floor(shifts.min())), int(np.floor(shifts.max()))


def padded_rows(v_next: np.ndarray, S: np.ndarray, Sf: np.ndarray,
                bounds: tuple[int, int] | None = None) -> tuple[np.ndarray, int, int]:
    """The next node's value with each SOC row padded for :func:`backward_stage`: (the
    padded array, the offset of each row's first cell, the output's row length, a multiple
    of :data:`~ebike_ocp.dp.kernel.LANES`). The pads hold the largest SOC shifts of this
    stage's controls (``S``, ``Sf``; coasting shifts by 0; ``bounds``: their
    :func:`shift_bounds`, when computed already). Below an empty battery the pad is inf (no
    charge to draw); above a full one it repeats the full battery's value: a charge past
    full stops at full, its surplus braked (as ``transitions.candidates`` rides it)."""
    n_v, n_sof, n_soc = v_next.shape
    k_lo, k_hi = shift_bounds(S, Sf) if bounds is None else bounds
    n_out = -(-n_soc // LANES) * LANES
    pad = max(1, -k_lo)
    width = pad + n_out + max(k_hi, 0) + 2
    vp = np.full((n_v, n_sof, width), np.inf, dtype=np.float32)
    vp[:, :, pad:pad + n_soc] = v_next
    vp[:, :, pad + n_soc:] = v_next[:, :, -1:]
    return vp, pad, n_out


#: On this many cores or fewer the kernel runs on one thread (unless ``DPSettings.threads``
#: says otherwise): the worker computing the next stage's inputs has the other core. On 2
#: cores two kernel threads took as long over the century as one, for a third more CPU
#: (benchmarks/dp_threads.py, four runs each: the paper's grid 5.05 / 5.07 / 4.84 / 4.46 s
#: against 4.99 / 5.09 / 4.53 / 4.53 s on one thread, 8.7-10.1 against 6.2-6.9 s of CPU; the
#: default grid 11.30 against 10.99 s, 21.8 against 14.3 s of CPU), while a trial of a few
#: stages on each (:class:`_ThreadChoice`) measured two threads 25-40 % faster a stage.
ONE_THREAD_UP_TO_CORES = 2


def fixed_kernel_threads(settings: DPSettings) -> int | None:
    """The backward kernel's threads when they are fixed before the pass (``settings.threads``,
    or one on :data:`ONE_THREAD_UP_TO_CORES` cores or fewer); None: measured as it runs
    (:class:`_ThreadChoice`)."""
    if settings.threads is not None:
        return settings.threads
    return 1 if usable_cores() <= ONE_THREAD_UP_TO_CORES else None


def kernels_for(settings: DPSettings) -> tuple[Any, ...]:
    """The compiled kernels a backward pass with ``settings`` may call: the one-thread kernel
    on one thread, the parallel one on more, both where the choice is measured."""
    threads = fixed_kernel_threads(settings)
    if threads == 1:
        return (backward_stage_one_thread,)
    return (backward_stage,) if threads is not None else (backward_stage_one_thread,
                                                            backward_stage)


class _ThreadChoice:
    """Threads for the kernel. A fixed number, or (None) the faster of one thread and all
    cores, measured on a few stages with each and measured again after :data:`RECHECK`
    stages (twice as many each time the choice holds): a stage takes a few milliseconds,
    when another process shares a core the wake-up of a second thread costs more than it
    saves, and on a shared machine that changes within a solve (the century's default rider
    on 2 cores: 22.2 s of kernel with the two threads chosen at the start as the other job's
    load rose, 11.4 s on one). The values do not depend on it: each speed v0 is one thread's
    task, the same operations in the same order.

    What is timed is the whole stage, from one stage's start to the next's: the kernel and
    the wait for the next stage's inputs, which a worker thread computes meanwhile on another
    core. On 2 cores neither timing chooses well (both measure two threads faster a stage,
    and over a whole pass they are not): there the kernel runs on one thread
    (:data:`ONE_THREAD_UP_TO_CORES`) and this choice is not made."""

    TRIAL = 8  # stages timed with each choice at the start
    RETRIAL = 2  # and again later
    RECHECK = 256  # stages before the next trial; doubled while the choice holds, to 4096
    RECHECK_MAX = 4096

    def __init__(self, threads: int | None) -> None:
        top = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]  # set at import
        self.fixed = None if threads is None else max(1, min(int(threads), top))
        self.options = [1, top] if top > 1 else [1]
        self.times: dict[int, list[float]] = {k: [] for k in self.options}
        self.current = self.fixed or self.options[0]
        self.chosen = self.fixed
        self.since = 0  # stages run on the choice since the last trial
        self.every = self.RECHECK  # stages between trials now
        self.trials = 0
        self.used: dict[int, int] = {}  # stages run with each thread count
        self.last: int | None = None  # the choice before the trial running

    @property
    def most_used(self) -> int:
        """The thread count most stages ran with (the summary's ``kernel_threads``)."""
        if not self.used:
            return self.chosen or self.current
        return max(self.used, key=lambda k: (self.used[k], -k))

    def next(self) -> int:
        if self.fixed is not None:
            return self._use(self.fixed)
        if self.chosen is not None:
            self.since += 1
            if self.since <= self.every:
                return self._use(self.chosen)
            self.last, self.chosen, self.since = self.chosen, None, 0  # measure again
            self.times = {k: [] for k in self.options}
        done = sum(len(t) for t in self.times.values())
        if done >= (self.TRIAL if self.trials == 0 else self.RETRIAL) * len(self.options):
            self.chosen = min(self.options, key=lambda k: float(np.median(self.times[k])))
            # a choice that holds is measured less often (a trial on the slower choice costs)
            held = self.trials > 0 and self.chosen == self.last
            self.every = min(2 * self.every, self.RECHECK_MAX) if held else self.RECHECK
            self.trials += 1
            return self._use(self.chosen)
        self.current = self.options[done % len(self.options)]
        return self._use(self.current)

    def _use(self, k: int) -> int:
        self.used[k] = self.used.get(k, 0) + 1
        return k

    def record(self, seconds: float) -> None:
        """The last stage took ``seconds`` (call it before :meth:`next` for the stage after)."""
        if self.chosen is None:
            self.times[self.current].append(seconds)


class StageSolver:
    """One backward stage at a time: :meth:`step` gives node ``i``'s value from node
    ``i + 1``'s. ``elapsed_ref_s`` (N): each stage's reference time since the start, for a
    rider with a long-ride decline; each band's tables (:data:`DECLINE_BAND_W`) are built
    when a stage of it is first met and the last two bands' kept."""

    KEEP_BANDS = 2

    def __init__(self, mesh: MeshInputs, grid: StateGrid, settings: DPSettings, p: Params,
                 elapsed_ref_s: np.ndarray | None = None) -> None:
        self.mesh, self.grid, self.settings, self.p = mesh, grid, settings, p
        self.n = mesh.n_intervals
        self.cadence = CADENCE_MODELS[settings.drivetrain]
        self.bands = decline_bands(elapsed_ref_s, p, self.n)
        self._tables: dict[int, _Tables] = {}
        self.h_soc = float(grid.soc[1] - grid.soc[0])
        v0, v1 = grid.v[:, None], grid.v[None, :]
        self.factor = mean_assist_factor(v0 + 0.0 * v1, v1 + 0.0 * v0, motor_section(p))
        # the next stage's inputs on a worker thread (:meth:`stages`) when there is a core
        # for it
        cores = usable_cores()
        self.prefetch = cores > 1
        self.threads = _ThreadChoice(fixed_kernel_threads(settings))
        self._last_start: float | None = None  # perf_counter at the last stage's start

    def band(self, i: int) -> int:
        return 0 if self.bands is None else int(self.bands[0][i])

    def tables(self, i: int) -> _Tables:
        """The transition tables of stage ``i``'s band."""
        key = self.band(i)
        tab = self._tables.get(key)
        if tab is None:
            elapsed = None if self.bands is None else self.bands[1][key]
            tab = stage_tables(self.grid, self.settings, self.mesh.dx_m, self.cadence, self.p,
                               elapsed)
            while len(self._tables) >= self.KEEP_BANDS:
                self._tables.pop(next(iter(self._tables)))
            self._tables[key] = tab
        return tab

    def terminal(self) -> np.ndarray:
        """The value at the finish: 0, inf below the final SOC bound."""
        out = np.zeros(self.grid.shape, dtype=np.float32)
        if self.settings.soc_final_min is not None:
            out[:, :, self.grid.soc < self.settings.soc_final_min - 1e-12] = np.inf
        return out

    def kernel_inputs(self, i: int) -> tuple[np.ndarray, ...]:
        """Stage ``i``'s arrays for the kernel, after the next node's value: dt, J, A, S, Jf,
        Af, Sf and where coasting is a candidate (:func:`~ebike_ocp.dp.kernel.backward_stage`)."""
        tab = self.tables(i)
        grid, p, mesh = self.grid, self.p, self.mesh
        n_v, n_sof = len(grid.v), len(grid.sof)
        p_wheel = wheel_power_needed_w(grid.v[:, None], grid.v[None, :], tab.dt, mesh.grade[i],
                                       mesh.headwind_mps[i], mesh.dx_m, p)
        S = soc_shift(p_wheel[:, :, None], tab.pr, tab.dt[:, :, None], self.h_soc, p,
                      self.factor[:, :, None])
        Sf = np.full((n_v, n_v, n_sof), NO_SOC_SHIFT)
        Sf.ravel()[tab.fat_idx] = soc_shift(p_wheel.ravel()[tab.fat_pair], tab.fat_p,
                                            tab.fat_dt, self.h_soc, p,
                                            self.factor.ravel()[tab.fat_pair])
        return tab.dt, tab.J, tab.A, S, tab.Jf, tab.Af, Sf, p_wheel < 0.0

    def stage_inputs(self, i: int) -> tuple[tuple[np.ndarray, ...], tuple[int, int]]:
        """Stage ``i``'s :meth:`kernel_inputs` and their :func:`shift_bounds`: everything a
        stage needs before the next node's value is known."""
        args = self.kernel_inputs(i)
        return args, shift_bounds(args[3], args[6])

    def stages(self, order: Sequence[int]
               ) -> Iterator[tuple[int, tuple[tuple[np.ndarray, ...], tuple[int, int]]]]:
        """(i, :meth:`stage_inputs`) for the stages of ``order``, in order. With more than one
        core, the next stage's inputs (the model on numpy arrays, a band's tables) are
        computed on a worker thread while the caller runs this one's kernel, which releases
        the GIL: the same inputs, computed the same way, only sooner. Only the worker calls
        :meth:`tables` while the iteration runs."""
        self._last_start = None  # a new run of stages: nothing before it to time
        if not self.prefetch or len(order) < 2:
            for i in order:
                yield i, self.stage_inputs(i)
            return
        with ThreadPoolExecutor(1, thread_name_prefix="dp-stage-inputs") as pool:
            nxt = pool.submit(self.stage_inputs, order[0])
            for k, i in enumerate(order):
                inputs = nxt.result()
                if k + 1 < len(order):
                    nxt = pool.submit(self.stage_inputs, order[k + 1])
                yield i, inputs

    def step(self, i: int, v_next: np.ndarray, out: np.ndarray,
             inputs: tuple[tuple[np.ndarray, ...], tuple[int, int]] | None = None
             ) -> np.ndarray:
        """Node ``i``'s value (into ``out``, float32 C-contiguous) from node ``i + 1``'s
        (``inputs``: stage ``i``'s :meth:`stage_inputs`, when computed already)."""
        start = time.perf_counter()
        if self._last_start is not None:  # the stage before, with the wait for this one
            self.threads.record(start - self._last_start)
        args, bounds = self.stage_inputs(i) if inputs is None else inputs
        dt, J, A, S, Jf, Af, Sf, coast = args
        n_v, n_sof, n_soc = v_next.shape
        vp, pad, n_out = padded_rows(v_next, S, Sf, bounds)
        wide = np.empty((n_v, n_sof, n_out), dtype=np.float32)
        threads = self.threads.next()
        if threads == 1:  # the same loops compiled without a thread pool (kernel docstring)
            backward_stage_one_thread(vp, pad, dt, J, A, S, Jf, Af, Sf, coast, wide)
        else:
            numba.set_num_threads(threads)
            backward_stage(vp, pad, dt, J, A, S, Jf, Af, Sf, coast, wide)
        out[...] = wide[:, :, :n_soc]
        self._last_start = start
        return out


class KernelSettings:
    """Context: the kernel's dynamic scheduling in small chunks (a stage is short and a core
    may be shared), and the thread count restored afterwards."""

    def __enter__(self) -> KernelSettings:
        self.old_chunk = numba.set_parallel_chunksize(4)
        self.old_threads = numba.get_num_threads()
        return self

    def __exit__(self, *exc: Any) -> None:
        numba.set_parallel_chunksize(self.old_chunk)
        numba.set_num_threads(self.old_threads)


def backward(
    mesh: MeshInputs,
    grid: StateGrid,
    settings: DPSettings,
    p: Params,
    progress: Progress = _noop,
    info: dict[str, Any] | None = None,
    elapsed_ref_s: np.ndarray | None = None,
) -> np.ndarray:
    """The value function at every node, (N+1, n_v, n_sof, n_soc) float32, s to go.
    ``info``, if given, receives ``kernel_threads`` (the thread count used).
    ``elapsed_ref_s``: see :class:`StageSolver`."""
    n = mesh.n_intervals
    progress("prepare", 0, 1)
    solver = StageSolver(mesh, grid, settings, p, elapsed_ref_s)
    solver.tables(n - 1)
    progress("prepare", 1, 1)
    value = np.empty((n + 1, *grid.shape), dtype=np.float32)
    value[n] = solver.terminal()
    every = max(1, n // 200)
    with KernelSettings():
        for i, inputs in solver.stages(range(n - 1, -1, -1)):
            solver.step(i, value[i + 1], value[i], inputs)
            if i % every == 0:
                progress("backward", n - i, n)
    if info is not None:
        info["kernel_threads"] = solver.threads.most_used
    progress("backward", n, n)
    return value
