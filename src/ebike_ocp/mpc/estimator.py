"""SOF estimation (the paper's Fig. 2) and online identification of the rider.

SOF is not measured. The paper's estimator runs the fatigue model on the measured pedal force
(power meter and cadence) with the nominal rider parameters; :class:`SofEstimator` with
``factor_levels=None`` is exactly that, integrated like the simulator integrates it (explicit
midpoint, the force held over a step), so with the nominal rider it reproduces the simulator's
SOF.

A nominal model cannot describe a rider weaker than it: no SOF of the nominal model gives a
sustainable force below the nominal F_th. So by default the estimator runs a bank of candidate
riders at once, the nominal k, R and MVC scaled by a grid of factors (9 levels from 0.7 to 1.3
for each, 729 riders), every one the shared fatigue model on the same measured force, and
weighs them by what the power meter shows:

- the rider delivered ``f``: a candidate whose F_max is below ``f`` cannot be him
  (``lower_sigma`` is the tolerance);
- asked for ``r`` near his limit, the rider delivers ``r e`` (his execution e, whose mean and
  spread are learned online on requests far from the limit) unless the simulator clips him at
  F_max, so a delivered force below what he usually delivers of a request is evidence that
  F_max is right there; the likelihood of both cases is worked out for every candidate (see
  :meth:`SofEstimator.measure`), so a rider who always under-delivers by a bias, or with
  noise, is not mistaken for a tired one;
- a prior favours the nominal rider (log-normal, ``prior_sigma``), which is the estimate until
  the power meter says otherwise.

Planners and the force cap get the most probable candidate (:meth:`candidate_rider`,
:attr:`sof` on that candidate's scale, :meth:`f_max_n`). A delivery clipped at the rider's
limit is detected at once (the execution is known), the candidate's states are corrected to it
and the controller keeps a wider margin for a while (:meth:`recently_clipped`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ebike_ocp.model import RiderModel, rider_model
from ebike_ocp.params import Params, Rider, scaled_rider

DEFAULT_FACTOR_LEVELS: tuple[float, ...] = tuple(np.linspace(0.7, 1.3, 9))
SOF_CEILING = 1.5  # a candidate driven past its F_max: it is ruled out, keep its SOF finite


@dataclass
class SofEstimator:
    """Fatigue model(s) on measured force; see the module docstring.

    ``rider``: the nominal rider. ``factor_levels``: the factors of k, R and MVC the bank spans
    (None: the nominal rider alone, the paper's estimator). ``exec_std_min``: the least spread
    of the rider's execution assumed (None: requests near the limit are not used, only the
    delivered forces). ``learn_below``: requests below this fraction of the estimated F_max
    teach the execution statistics. (The force cap uses the most probable candidate: a low
    posterior quantile of F_max, tried, is safer but, with a prior that admits weaker riders,
    holds a nominal rider below his limit for good.)
    ``clip_z``: a delivery this many standard deviations of the execution below the usual one
    is a clip at F_max, to which every candidate's state is corrected after it has been judged
    (``clip_sigma``: relative tolerance of a candidate's prediction).
    ``memory_s``: time constant over which evidence fades (None: never). With few execution
    samples the clip threshold is raised; a run of moderately short steps is a clip too
    (a CUSUM with allowance ``cusum_k`` and threshold ``cusum_h``, in standard deviations),
    and so are ``smooth_steps`` short steps in a row without the rider's execution noise.
    """

    rider: Rider
    sof0: float = 0.0
    factor_levels: Sequence[float] | None = DEFAULT_FACTOR_LEVELS
    exec_std_min: float | None = 0.0001
    learn_below: float = 0.6
    prior_sigma: float = 0.1
    lower_sigma: float = 0.005
    clip_z: float = 4.0
    clip_sigma: float = 0.01
    cusum_k: float = 1.0
    cusum_h: float = 8.0
    smooth_steps: int = 5
    prior_exec_std: float = 0.05
    prior_exec_samples: int = 50
    memory_s: float | None = 900.0
    params: Params | None = None  # the bike the rider rides (None: the paper's, with ``rider``)
    # state, kept by advance() and measure()
    t_s: float | None = None
    f_applied_n: float = 0.0
    corrections: int = 0  # deliveries read as clipped at the rider's limit
    t_last_clip_s: float | None = None
    exec_mean: float = 1.0  # delivered / requested, far below the limit
    exec_var: float = 0.0
    exec_samples: int = 0
    _cusum: float = 0.0
    _smooth_run: int = 0
    _prev_ratio: float = math.nan
    EXEC_EMA = 0.01

    def __post_init__(self) -> None:
        levels = [1.0] if self.factor_levels is None else list(self.factor_levels)
        fields = type(self.rider).identified_fields
        grids = np.meshgrid(*([np.asarray(levels, dtype=float)] * len(fields)), indexing="ij")
        self.factors = np.vstack([g.ravel() for g in grids])  # (3, M)
        # array-valued fields; one candidate (the paper's estimator) keeps the rider's numbers,
        # so that the model takes its scalar paths (the same values, without numpy's dispatch)
        one = [float(x) for x in self.factors[:, 0]] if self.factors.shape[1] == 1 else None
        self.bank: Rider = scaled_rider(self.rider, self.factors if one is None else one)
        # the rider model of the whole bank at once (the bike only converts force and power)
        self.bank_model: RiderModel = rider_model(
            self.params or Params(rider=self.rider), self.bank)
        self.cadence_radps = 0.0  # of the force applied since the last measure()
        self.sofs = np.full(self.factors.shape[1], float(self.sof0))
        self.log_prior = -0.5 * np.sum((np.log(self.factors) / self.prior_sigma) ** 2, axis=0)
        self.log_lik = np.zeros_like(self.sofs)
        self._best = int(np.argmax(self.log_prior))
        # One candidate (the paper's estimator, ``factor_levels=None``): its posterior is 1,
        # so there is nothing to weigh, and its state is stepped on floats (the model's scalar
        # paths: the same values as on an array of one, without numpy's dispatch per step).
        self._one = self.factors.shape[1] == 1
        self._f_max_memo: tuple[np.ndarray, float, float | None, Any] | None = None

    # --- the model, on every candidate at once
    def advance(self, t_s: float) -> float:
        """Integrate up to ``t_s`` with the force applied since the last call; the estimate."""
        if self.t_s is not None:
            dt = t_s - self.t_s
            if dt > 0.0:
                if self.memory_s is not None and not self._one:
                    # evidence fades (time constant memory_s): the candidates are models, none
                    # is exactly the rider, and the best one may change over a ride
                    self.log_lik *= math.exp(-dt / self.memory_s)
                if self._one:
                    sof = float(self.bank_model.sof_step_force(
                        float(self.sofs[0]), self.f_applied_n, self.cadence_radps, dt, self.t_s))
                    self.sofs = np.array([min(max(sof, 0.0), SOF_CEILING)])
                else:
                    sofs = self.bank_model.sof_step_force(self.sofs, self.f_applied_n,
                                                          self.cadence_radps, dt, self.t_s)
                    self.sofs = np.clip(sofs, 0.0, SOF_CEILING)
        self.t_s = t_s
        return self.sof

    def measure(self, f_delivered_n: float, f_requested_n: float, cadence_radps: float,
                f_power_limit_n: float = math.inf) -> None:
        """The force the rider delivers from now on (power meter), and what was asked of him;
        ``f_power_limit_n``: the force of the rider's power limit at this cadence (a delivery
        clipped there says nothing about his fatigue).

        Two facts weigh the candidates. He delivered f, so a candidate whose F_max is below f
        (beyond ``lower_sigma``) cannot be him. And asked for r near his limit, he delivers
        r e (his execution e, whose mean and spread are learned online on requests far below
        the limit) unless the simulator clips him at F_max: a delivery more than ``clip_z``
        standard deviations short of the usual one is a clip, f is his F_max, each candidate
        is judged by its miss (``clip_sigma``) and all candidates' states are corrected to it.
        """
        f = max(float(f_delivered_n), 0.0)
        self.f_applied_n = f
        self.cadence_radps = float(cadence_radps)
        f_max = None if self._one else self._bank_f_max(cadence_radps)
        f_max_best = self._f_max_best(cadence_radps)
        r = float(f_requested_n)
        if r > 1e-6 and f > 0.0 and self.exec_std_min is not None:
            ratio = f / r
            prev, self._prev_ratio = self._prev_ratio, ratio
            if r < self.learn_below * f_max_best:
                self._learn_execution(ratio)
            else:
                self._near_the_limit(f, ratio, prev, f_max, cadence_radps, f_power_limit_n)
        if f_max is None:  # one candidate: nothing to weigh
            return
        if f > 0.0:
            self.log_lik += np.log(self._below_factor(f, f_max) + 1e-300)
        self.log_lik -= self.log_lik.max()  # keep the numbers small; only differences count
        self._best = int(np.argmax(self.log_prior + self.log_lik))

    def _near_the_limit(self, f: float, ratio: float, prev: float, f_max: Any,
                        cadence_radps: float, f_power_limit_n: float) -> None:
        """A request near the limit: was the delivery ``f`` (``ratio`` of the request, the
        step before's ``prev``) clipped at F_max? If so, judge each candidate by its miss
        (``f_max``: the candidates' F_max, None for one) and correct their states to it."""
        std_learned = math.sqrt(self.exec_var)
        noisy = std_learned > 10.0 * self.exec_std_min
        # A spread learned from few samples is shrunk towards a prior one (``prior_exec
        # _std`` worth ``prior_exec_samples`` samples), so that early in a ride a noisy
        # rider's short steps are not read as clips. A rider whose every delivery so far
        # has matched his request exactly is taken as noise-free at once.
        n = self.exec_samples
        if noisy:
            n0 = self.prior_exec_samples
            std = math.sqrt((n0 * self.prior_exec_std**2 + n * self.exec_var) / (n0 + n))
        else:
            std = max(std_learned, self.exec_std_min)
        mean = self.exec_mean
        z = (ratio - mean) / std
        # few samples give a poor spread: demand more (like Student's t would)
        z_clip = self.clip_z * (1.0 + 10.0 / max(self.exec_samples, 1))
        at_power_limit = f >= (1.0 - 1e-6) * f_power_limit_n
        # A clip is one step far short of the usual execution, or a run of steps
        # each somewhat short (a clipped delivery has none of the execution's noise,
        # so a noisy rider held at his limit stays short step after step): a CUSUM
        # of the shortfall in standard deviations, beyond ``cusum_k`` per step.
        self._cusum = 0.0 if at_power_limit else max(0.0, self._cusum - z - self.cusum_k)
        # A noisy rider held at his limit is also given away by a delivery with none of
        # his noise: ``smooth_steps`` steps in a row whose ratio moves by under a tenth
        # of the execution's spread (the power meter is taken as exact; by noise alone
        # that has a chance of about 6e-7).
        smooth = noisy and abs(ratio - prev) < 0.1 * std
        self._smooth_run = self._smooth_run + 1 if smooth else 0
        # (a single short step gives a noisy rider away only through the CUSUM: with
        # a spread learned from a few hundred samples a 4-sigma test alone would see
        # several false clips a ride)
        clipped = not at_power_limit and (
            (z < -z_clip and not noisy) or self._cusum > self.cusum_h
            or self._smooth_run >= self.smooth_steps)
        # at this time since the start, as F_max is (a long-ride decline lowers it)
        target = (self.bank_model.sof_at_force_limit(f, cadence_radps, self.t_s)
                  if clipped else None)
        if clipped and (math.isfinite(target) if type(target) is float
                        else bool(np.all(np.isfinite(target)))):
            self._cusum = 0.0
            self._smooth_run = 0
            # clearly short of his usual execution: he is at his limit, f is his F_max.
            # Each candidate is judged by how far off its prediction was, then every
            # candidate's state is corrected to the measurement, so between two clips
            # they are judged on their dynamics (k, R), not on an old offset.
            if f_max is not None:
                miss = (f_max - f) / (self.clip_sigma * f + 1.0)
                self.log_lik -= 0.5 * miss * miss
            self.sofs = np.clip(np.broadcast_to(np.asarray(target, float),
                                                self.sofs.shape), 0.0, SOF_CEILING)
            self.corrections += 1
            self.t_last_clip_s = self.t_s

    def _learn_execution(self, ratio: float) -> None:
        """A delivery far below the limit: the rider's execution (delivered over requested:
        its running mean and variance), nothing about his strength."""
        a = max(self.EXEC_EMA, 1.0 / (self.exec_samples + 1))
        dev = ratio - self.exec_mean
        self.exec_mean += a * dev
        self.exec_var = (1.0 - a) * (self.exec_var + a * dev * dev)
        self.exec_samples += 1

    def _below_factor(self, f: float, f_max: np.ndarray) -> np.ndarray:
        """How possible it is that a rider with limit ``f_max`` delivered ``f``: one up to a
        tolerance (``lower_sigma``: the candidates are models, and a per-step penalty on a
        candidate just at the limit would add up over a climb ridden at it), then falling
        off like a Gaussian."""
        tol = self.lower_sigma * f + 1.0
        deficit = np.maximum(f - f_max - tol, 0.0) / tol
        return np.exp(-0.5 * deficit * deficit)

    def _bank_f_max(self, cadence_radps: float) -> np.ndarray:
        """Every candidate's F_max at its SOF, at this cadence and time (a bank of several)."""
        return self._memo_f_max(cadence_radps, lambda: np.asarray(
            self.bank_model.max_pedal_force_n(self.sofs, cadence_radps, self.t_s), float))

    def _f_max_best(self, cadence_radps: float) -> float:
        """The most probable candidate's F_max at this cadence and time, N."""
        if not self._one:
            return float(self._bank_f_max(cadence_radps)[self._best])
        return float(self._memo_f_max(cadence_radps, lambda: float(
            self.bank_model.max_pedal_force_n(float(self.sofs[0]), cadence_radps, self.t_s))))

    def _memo_f_max(self, cadence_radps: float, compute: Callable[[], Any]) -> Any:
        """F_max as ``compute`` gives it, kept for the state it was computed at (``sofs`` is
        replaced, never changed in place, so it is known by identity): a bike computer asks
        for F_max, then measures at the same state and cadence, which needs it again."""
        key = (self.sofs, cadence_radps, self.t_s)
        last = self._f_max_memo
        if last is not None and last[0] is key[0] and last[1:3] == key[1:]:
            return last[3]
        value = compute()
        self._f_max_memo = (*key, value)
        return value

    # --- what the controller reads
    def recently_clipped(self, t_s: float) -> bool:
        """A delivery was clipped at the rider's limit within the last ``memory_s``."""
        if self.t_last_clip_s is None:
            return False
        return self.memory_s is None or t_s - self.t_last_clip_s < self.memory_s

    @property
    def sof(self) -> float:
        """The most probable candidate's SOF (on that rider's scale)."""
        return float(self.sofs[self._best])

    @property
    def best_index(self) -> int:
        """Index of the most probable candidate."""
        return self._best

    def log_posterior(self) -> np.ndarray:
        """Unnormalised log posterior of every candidate."""
        return self.log_prior + self.log_lik

    def candidate_rider(self, i: int) -> Rider:
        """Candidate ``i``: the nominal rider with k, R, MVC scaled by its factors."""
        return scaled_rider(self.rider, [float(x) for x in self.factors[:, i]])

    @property
    def factor_estimate(self) -> np.ndarray:
        """The most probable candidate's factors of (k, R, MVC)."""
        return self.factors[:, self._best].copy()

    def posterior(self) -> np.ndarray:
        """Normalised weights of the candidates."""
        lp = self.log_prior + self.log_lik
        w = np.exp(lp - lp.max())
        return w / w.sum()

    def f_max_n(self, cadence_radps: float) -> float:
        """The most probable candidate's F_max at ``cadence_radps``, N."""
        return self._f_max_best(cadence_radps)
