"""Settings of the grid dynamic programme: state grid, control grid, drivetrain, limits."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from ebike_ocp.errors import InputError
from ebike_ocp.params.components import DRIVETRAIN_MODELS

#: How the forward pass rides a stage's decision on the road: "track" cell by cell as a
#: feedback law (:mod:`ebike_ocp.dp.ride`), "held" with the stage's controls held, "best"
#: both, keeping the one whose time plus the value function's time to go is the smaller.
FORWARD_LAWS = ("best", "track", "held")


@dataclass(frozen=True)
class DPSettings:
    """How the DP is posed.

    dx_m: the DP's stage length, m (a uniform mesh, :func:`ebike_ocp.mesh.mesh_inputs`;
    50 m by default, finer than the NLP's 125 m mesh: the NLP refines its mesh where the
    road asks for it, the DP cannot, and ridden on the 10 m road its stages of 125 m cost it
    0.55-0.8 % against the NLP, of 50 m 0.25-0.4 %, docs/model.md);
    dv_mps, dsof, dsoc: largest state-grid spacings (each grid is uniform from its lower to
    its upper bound, with the smallest number of points that keeps the spacing at or below
    the value given; the paper's 0.44 m/s and 0.042 by default, and dSOC 0.012, half the
    paper's 0.024: a SOC cell of the paper's grid holds about 28 kJ of battery, far more than
    a 50 m stage moves, and its interpolation cost the DP 0.4 % against the NLP with the
    critical-power rider, 0.05 % with the paper's, docs/model.md);
    dp_rider_w: spacing of the rider-power grid from 0 to ``rider.p_max_w`` (to which the
    fatigue-limited rider power of each state and transition is added as one more candidate);
    sustained_offsets_w: more rider-power candidates, the rider's sustainable power (a
    critical-power rider's CP at the stage's reference time) plus each of these offsets, W
    (:func:`ebike_ocp.dp.transitions.sustained_powers_w`; () for none; the 100 W grid holds
    no power near a CP of 260 W, which cost the DP 0.2 % with that rider, docs/model.md);
    anchor_cutoff: on an e-bike with an assist cut-off, the speed grid has the fewest points
    (spacing at most ``dv_mps``) that put one just below the speed where the full assist ends
    (:func:`ebike_ocp.dp.grid.anchored_grid`);
    drivetrain: ``"smooth"`` (the NLP's cadence model; the default, so the DP and the NLP
    solve the same problem) or ``"gears"`` (the real cassette and shifting rule);
    soc_final_min: lower bound on the SOC at the finish (None: SOC >= 0 only);
    max_memory_mb: refuse grids whose memory estimate exceeds this (None: 80 % of the
    memory available when the solve starts);
    forward_substeps: RK4 steps per segment of the forward pass (at least: a step never
    crosses an edge of the road's cells; 4 on a 50 m stage is one step per road cell of up
    to 12.5 m, the 10 m road's: on the first 5 km of the climb the same ride to the
    millisecond as 6, which took two steps per cell);
    forward_law: ``"best"`` (default: each stage ridden both ways below, keeping the one with
    the smaller time plus time to go from the state it reaches), ``"track"`` (each road cell
    of a stage ridden by the stage's transition model from the actual state,
    :mod:`ebike_ocp.dp.ride`) or ``"held"`` (the stage's controls held over it, the speed
    limiter braking inside); docs/model.md compares them;
    forward_v_refine: the forward pass (and the feedback law) chooses the next speed on a grid
    this many times finer than the state grid, the value function being interpolated in speed
    too (1: on the state grid, as the backward pass does);
    forward_candidates: with ``forward_law="best"``, how many of the value function's best
    decisions of a stage are ridden (each every way) before the best ride is kept;
    threads: threads of the backward kernel (None: one on a machine of at most 2 cores,
    where the worker that prepares the next stage has the other, else the faster of 1 and
    all cores, measured on the first stages; ``dp.backward_pass.ONE_THREAD_UP_TO_CORES``);
    keep_value_mb: the value function of every node is kept when it takes at most this, MB
    (None, the default: a quarter of the memory available when the solve starts, at most
    :data:`ebike_ocp.dp.grid.KEEP_VALUE_CAP_MB`; a century at the default grid takes
    800 MB); a larger one is kept at checkpoints about sqrt(N) nodes apart and recomputed
    block by block as the forward pass reaches it (:mod:`ebike_ocp.dp.store`: one more
    backward pass, bit for bit the same values).
    """

    dx_m: float = 50.0
    dv_mps: float = 0.44
    dsof: float = 0.042
    dsoc: float = 0.012
    dp_rider_w: float = 100.0
    sustained_offsets_w: tuple[float, ...] = (0.0, 20.0)
    anchor_cutoff: bool = True
    drivetrain: str = "smooth"
    soc_final_min: float | None = None
    max_memory_mb: float | None = None
    forward_substeps: int = 4
    forward_law: str = "best"
    forward_candidates: int = 3
    forward_v_refine: int = 4
    threads: int | None = None
    keep_value_mb: float | None = None

    def __post_init__(self) -> None:
        def positive(name: str, value: float, lo: float, hi: float, flag: str) -> None:
            if not (isinstance(value, int | float) and math.isfinite(value) and lo <= value <= hi):
                raise InputError(f"{flag} must lie between {lo:g} and {hi:g}, got {value!r}")

        positive("dx_m", self.dx_m, 1.0, 5000.0, "--dx")
        positive("dv_mps", self.dv_mps, 0.01, 10.0, "--dv")
        positive("dsof", self.dsof, 0.002, 0.5, "--dsof")
        positive("dsoc", self.dsoc, 0.002, 0.5, "--dsoc")
        positive("dp_rider_w", self.dp_rider_w, 1.0, 1000.0, "--dp-rider")
        try:
            offsets = tuple(float(o) for o in self.sustained_offsets_w)
        except (TypeError, ValueError):
            raise InputError(f"sustained_offsets_w must be numbers, got "
                             f"{self.sustained_offsets_w!r}") from None
        if len(offsets) > 16 or not all(math.isfinite(o) and abs(o) <= 1000.0 for o in offsets):
            raise InputError(f"sustained_offsets_w: at most 16 offsets within +-1000 W, got "
                             f"{self.sustained_offsets_w!r}")
        object.__setattr__(self, "sustained_offsets_w", offsets)  # a JSON list back to a tuple
        if self.drivetrain not in DRIVETRAIN_MODELS:
            raise InputError(
                f"drivetrain model must be one of {', '.join(DRIVETRAIN_MODELS)}, "
                f"got {self.drivetrain!r}"
            )
        if self.soc_final_min is not None and not (
            math.isfinite(self.soc_final_min) and 0.0 <= self.soc_final_min <= 1.0
        ):
            raise InputError.bad_value("dp.soc_final_min", self.soc_final_min,
                                       "must lie between 0 and 1", shown=f"{self.soc_final_min:g}")
        if self.max_memory_mb is not None and not self.max_memory_mb > 0:
            raise InputError(f"max_memory_mb must be positive, got {self.max_memory_mb!r}")
        if not 1 <= self.forward_substeps <= 1000:
            raise InputError(f"forward_substeps must lie in 1..1000, got {self.forward_substeps}")

        if self.forward_law not in FORWARD_LAWS:
            raise InputError(f"forward law must be one of {', '.join(FORWARD_LAWS)}, "
                             f"got {self.forward_law!r}")
        if not 1 <= self.forward_candidates <= 64:
            raise InputError(f"forward_candidates must lie in 1..64, got "
                             f"{self.forward_candidates}")
        if self.threads is not None and not 1 <= self.threads <= 256:
            raise InputError.bad_value("dp.threads", self.threads, "must lie in 1..256")
        if self.keep_value_mb is not None and not (
                isinstance(self.keep_value_mb, int | float) and self.keep_value_mb >= 0):
            raise InputError(f"keep_value_mb must be a size >= 0 MB, got {self.keep_value_mb!r}")
        if not 1 <= self.forward_v_refine <= 64:
            raise InputError(f"forward_v_refine must lie in 1..64, got {self.forward_v_refine}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)
