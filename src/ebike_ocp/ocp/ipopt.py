"""The solver seam: every IPOPT option, run and reading of its answer goes through here.

The transcription builds an NLP (``casadi.nlpsol``); this module says how IPOPT is set for
it (the defaults, the rider model's measured preferences, a warm start's), runs it and parses
what comes back once: return status, iterations, wall time, success. A second NLP back-end
would be a second ``run`` behind the same raw-result dict, with no change to the
transcription.
"""

from __future__ import annotations

import functools
import sys
import time
from typing import TYPE_CHECKING, Any

from ebike_ocp.errors import InputError
from ebike_ocp.plan.status import Status

if TYPE_CHECKING:
    from ebike_ocp.params import Params

#: IPOPT over every NLP of the project, unless a setting or a rider model says otherwise.
DEFAULT_OPTIONS: dict[str, Any] = {
    "tol": 1e-8,
    "acceptable_tol": 1e-6,
    "constr_viol_tol": 1e-8,
    "max_iter": 1000,
    "mu_strategy": "adaptive",
    # Keep the adaptive barrier update from falling back to the monotone mode: it halves the
    # iterations on long routes (the paper's rider).
    "adaptive_mu_globalization": "never-monotone-mode",
    "linear_solver": "mumps",
    # MUMPS's workspace: 100 % over its own estimate, not IPOPT's default 1000 %. The larger
    # one is allocated afresh as the mesh grows and faulting its pages in was 0.39 s of
    # system time of the century's default plan, 0.11 s now (same iterations, +4 MB peak).
    # Where 100 % is short, IPOPT's MUMPS interface doubles it and factorises again.
    "mumps_mem_percent": 100,
    # Return a point inside the original bounds (IPOPT relaxes them by ~1e-8 internally).
    "honor_original_bounds": "yes",
    "print_level": 0,
    "sb": "yes",
}

#: Options by rider model (``RiderModel.name``), chosen by measurement (docs/performance.md).
#: The critical-power rider's W' balance has its kink lifted into a variable of its own; from
#: the initial guess the adaptive barrier rule wanders (mu between 1e-3 and 1e-10, heavy
#: Hessian regularisation) and takes 323 iterations on the century's 1,214 intervals, the
#: monotone rule from IPOPT's own mu_init 0.1 takes 117 (0.01: 135; 1e-3: 227).
RIDER_MODEL_OPTIONS: dict[str, dict[str, Any]] = {
    "critical-power": {"mu_strategy": "monotone", "mu_init": 0.1},
}

#: A solve that starts from a solution, primal and dual (a refined mesh, the next pass of the
#: elapsed-time fixed point): the start's multipliers are used and the barrier parameter
#: starts small, as near a solution it should (from 0.1 IPOPT would first walk away from it).
#: The start is pushed 1e-2 off its bounds, not 1e-6 as the MPC's re-plans are: a refined
#: mesh's start is not feasible (the coarse controls held on the finer intervals). Measured on
#: the century's default plan (critical-power rider, 5 refinement passes after the first
#: solve; IPOPT iterations of all passes, benchmarks/speed.py): push 1e-7 447, 1e-5 441,
#: 1e-3 327, 3e-3 298, 1e-2 274, 3e-2 316, 1e-1 611; on the climb 1e-3 153, 1e-2 117.
#: mu_init: under the adaptive rule (the paper's rider) 1e-3..1e-6 made no difference; under
#: the critical-power rider's monotone one (push 1e-3) the century's refinement passes took
#: 394 iterations in all from 1e-5, 342 from 1e-6, 344 from 1e-8, 592 from 1e-3.
WARM_START_BOUND_PUSH = 1e-2

#: A solve that starts near a solution (a warm start, or the first mesh from the coarse mesh's
#: solution): MUMPS's step taken as solved, no residual of the KKT system computed and refined
#: at every step. From the initial guess the steps keep their check: there IPOPT's detection
#: of an infeasible problem needs it (a 2 km hill that cannot end at SOC 0.5 from 0.2 was
#: proven infeasible in 909 iterations with it, not in 1,000 without). Measured with it on
#: every solve, back to back: the same iterations and plans to 1e-14 on the century (205),
#: the climb (138) and the paper's rider's century (152), the EU pedelec's climb 647 -> 630
#: iterations; CPU of the solve, century 6.4 -> 5.5 s (three runs each), climb 1.5-2.0 ->
#: 1.46-1.49 s, the paper's rider's century 21.2-23.2 -> 18.7 s, the EU climb 9.7-10.1 ->
#: 8.0 s.
NEAR_SOLUTION_OPTIONS: dict[str, Any] = {"fast_step_computation": "yes"}

WARM_START_OPTIONS: dict[str, Any] = {
    **NEAR_SOLUTION_OPTIONS,
    "warm_start_init_point": "yes",
    "warm_start_bound_push": WARM_START_BOUND_PUSH,
    "warm_start_bound_frac": WARM_START_BOUND_PUSH,
    "warm_start_slack_bound_push": WARM_START_BOUND_PUSH,
    "warm_start_slack_bound_frac": WARM_START_BOUND_PUSH,
    "warm_start_mult_bound_push": WARM_START_BOUND_PUSH,
    "mu_init": 1e-6,
}

#: A warm start of an NLP whose motor fades with speed (an assist cut-off: the delivered assist
#: is the command times the fade, bilinear in a control and the speed): the barrier parameter
#: starts at 1e-4, not 1e-6. The refined mesh's start is farther from its solution there, and
#: a small barrier parameter held the iterates against their bounds. Measured (IPOPT
#: iterations of the first refined mesh, CPU of the whole solve): the EU pedelec on the
#: century 401 -> 233 (4,866 intervals), 96.6 -> 76.2 s; on mt-tam-climb 393 -> 163, 11.4 ->
#: 6.2 s (1e-3: 144 there but 54 + 53 in the fixed point's passes after). Not for the paper's
#: bike: the century's refined pass took 33 iterations from 1e-6 and 69 from 1e-4.
FADING_MOTOR_WARM_OPTIONS: dict[str, Any] = {"mu_init": 1e-4}

#: A bicycle without a motor (neither motoring nor regenerating: both limits 0): its motor
#: controls are fixed at 0 in every interval, and IPOPT's default treatment of fixed variables
#: (taking them out of the problem) left the refined mesh's windows with a KKT system it could
#: not factorise ("Problem in step computation", restoration failed at the first iteration);
#: the windows failed, then the whole refined mesh after 90 s. Relaxing their bounds (to
#: +-1e-8, honour_original_bounds returns exactly 0) solves it: mt-tam-climb, the trained
#: amateur without a motor, 2.0 s, 283 iterations, 1:01:28 (3,688.3 s).
MOTORLESS_OPTIONS: dict[str, Any] = {"fixed_variable_treatment": "relax_bounds"}

#: IPOPT's return statuses that are a (local) solution, and the project's status for each.
CONVERGED = {"Solve_Succeeded": Status.LOCALLY_OPTIMAL.value,
             "Solved_To_Acceptable_Level": Status.ACCEPTABLE.value}


def options(overrides: dict[str, Any] | None = None, *, rider_model: str | None = None,
            warm: bool = False, fading_motor: bool = False,
            motorless: bool = False) -> dict[str, Any]:
    """IPOPT's options: the defaults, then the rider model's, then a warm start's (if
    ``warm``; with ``fading_motor``, a motor with an assist cut-off, its own), then a bicycle
    without a motor's (``motorless``, :data:`MOTORLESS_OPTIONS`), then ``overrides`` (a user's
    or a caller's, which win)."""
    warm_options = ({**WARM_START_OPTIONS, **(FADING_MOTOR_WARM_OPTIONS if fading_motor else {})}
                    if warm else {})
    return {**DEFAULT_OPTIONS, **RIDER_MODEL_OPTIONS.get(rider_model or "", {}),
            **warm_options, **(MOTORLESS_OPTIONS if motorless else {}), **(overrides or {})}


def motorless(params: Params) -> bool:
    """True for a bicycle whose motor can neither motor nor regenerate (both limits 0)."""
    from ebike_ocp.model.motor import no_drive  # here: the options are read without NumPy

    return no_drive(params.motor.p_motoring_max_w, params.motor.p_regen_max_w)


def status_of(return_status: str) -> str:
    """The project's status (``results.Status`` value) for an IPOPT return status."""
    converged = CONVERGED.get(return_status)
    if converged is not None:
        return converged
    return (Status.INFEASIBLE if "Infeasible" in return_status else Status.FAILED).value


#: glibc's malloc: freed memory kept for reuse up to this much at the heap's top, bytes.
HEAP_TRIM_THRESHOLD_B = 128 * 1024 * 1024


@functools.cache
def keep_freed_memory() -> bool:
    """Have glibc's malloc serve large blocks from the heap and keep them when freed (once
    per process; True if set). MUMPS allocates and frees its factor's workspace at every
    factorisation, several per IPOPT iteration; glibc by default maps such blocks afresh
    and unmaps them at free, and faulting the pages in again was the system time of the
    solve: on the century's first mesh 0.8 s of 4.4 s (IPOPT's timing statistics, sys),
    0.01 s with the blocks kept; the whole default plan 9.6 -> 8.4 s of CPU, peak memory
    +14 MB. Not glibc (macOS, musl): nothing to do."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        libc = ctypes.CDLL("libc.so.6")
        libc.gnu_get_libc_version  # noqa: B018 (glibc's, or AttributeError)
    except (OSError, AttributeError):
        return False
    m_trim_threshold, m_mmap_max = -1, -4  # malloc.h
    return bool(libc.mallopt(m_mmap_max, 0)) and bool(
        libc.mallopt(m_trim_threshold, HEAP_TRIM_THRESHOLD_B))


def build(nlp: dict[str, Any], ipopt_options: dict[str, Any], *, name: str = "ebike_ocp",
          **casadi_options: Any) -> Any:
    """IPOPT on the NLP ``nlp`` ({x, p, f, g}: ``casadi.nlpsol``), with ``ipopt_options``
    and CasADi's own ``casadi_options`` (the transcription's derivative functions). An option
    IPOPT does not know is bad input (InputError), not a traceback."""
    import casadi as ca  # here: the settings are read without CasADi

    opts = {"ipopt": ipopt_options, "print_time": False, **casadi_options}
    try:
        return ca.nlpsol(name, "ipopt", nlp, opts)
    except RuntimeError as exc:
        if "Invalid options" not in str(exc):
            raise
        raise InputError(INVALID_OPTION) from None


#: What a user reads when IPOPT refuses an option (at the build or at the solve).
INVALID_OPTION = ("IPOPT refused an option it was given (Invalid_Option): check the names and "
                  "values of OcpSettings.ipopt")


def run(solver: Any, args: dict[str, Any]) -> dict[str, Any]:
    """Run a built ``casadi.nlpsol`` on ``args`` (x0, p, bounds, multipliers): the raw
    result with IPOPT's answer read once (``return_status``, ``iterations``, ``success``,
    ``solve_time_s``; the full ``stats`` kept)."""
    import numpy as np  # here: the settings (DEFAULT_OPTIONS) are read without NumPy

    keep_freed_memory()
    t0 = time.perf_counter()
    sol = solver(**args)
    solve_time = time.perf_counter() - t0
    stats = solver.stats()
    return_status = str(stats.get("return_status", "unknown"))
    if return_status == "Invalid_Option":  # bad input, not a failed solve (its counts unset)
        raise InputError(INVALID_OPTION)
    return {
        "w": np.asarray(sol["x"]).ravel(),
        "g": np.asarray(sol["g"]).ravel(),
        "lam_x": np.asarray(sol["lam_x"]).ravel(),
        "lam_g": np.asarray(sol["lam_g"]).ravel(),
        "stats": stats,
        "return_status": return_status,
        "iterations": int(stats.get("iter_count", 0)),
        "success": bool(stats.get("success", False)) or return_status in CONVERGED,
        "solve_time_s": solve_time,
    }
