"""Intensity in a coach's terms: normalised power, intensity factor, TSS, variability index, work.

Computed from a plan's or a ride's rider power, a piecewise-constant record (``power_w[i]`` held
from ``time_s[i]`` to ``time_s[i + 1]``, as plan.csv's rows are; for a simulated ride its own time
steps, whose work is the ride's energy account's: ``Plan.rider_power_record``), with the
definitions of Allen & Coggan (*Training and Racing with a Power Meter*, 2nd ed. 2010) and
TrainingPeaks:

* **NP**, normalised power: the record resampled to 1 s (each second's mean power, the energy
  exact), its 30-s rolling (trailing) mean from the 30th second on, raised to the 4th power,
  averaged, and the 4th root taken. A record shorter than 30 s has NP = its mean power.
* **IF** = NP / FTP; **TSS** = 100 x (T / 3600) x IF^2 (T the record's duration, s; the same as
  TrainingPeaks' (T NP IF) / (FTP 3600) x 100); **VI** = NP / mean power;
* **work**, kJ: the integral of power over time.

A bound that an NLP can pose without a 30-s window (``ebike_ocp.ocp.goals``): for any record,
NP^4 <= (integral of P^4 dt) / (T - 30 s) (Jensen's inequality twice: a rolling mean's 4th power
is at most the rolling mean of P^4, and each second's mean's 4th power at most that second's
mean of P^4; every second lies in at most 30 of the T - 29 windows). :func:`np_upper_bound_w`
evaluates it, and the tests check it.

This is analysis, not model physics: numpy only, no rider model, no solver.
"""

from __future__ import annotations

import numpy as np

from ebike_ocp.riders.mmp import record_energy_j

NP_WINDOW_S = 30  # Coggan's rolling window for normalised power


def _per_second_w(time_s: np.ndarray, power_w: np.ndarray) -> np.ndarray:
    """Each whole second's mean power, W, of a piecewise-constant record (the last partial
    second dropped)."""
    t, energy = record_energy_j(time_s, power_w)
    n = int(np.floor(t[-1] - t[0] + 1e-9))
    if n < 1:
        return np.array([])
    e = np.interp(t[0] + np.arange(n + 1, dtype=float), t, energy)
    return np.diff(e)


def normalized_power_w(time_s: np.ndarray, power_w: np.ndarray) -> float:
    """NP, W (module docstring)."""
    p1 = _per_second_w(time_s, power_w)
    if p1.size == 0:
        return 0.0
    if p1.size < NP_WINDOW_S:
        return float(p1.mean())
    c = np.concatenate([[0.0], np.cumsum(p1)])
    rolling = (c[NP_WINDOW_S:] - c[:-NP_WINDOW_S]) / NP_WINDOW_S
    return float(np.mean(rolling ** 4) ** 0.25)


def np_upper_bound_w(time_s: np.ndarray, power_w: np.ndarray) -> float:
    """(integral of P^4 dt / (T - 30 s))^(1/4), W: at least NP for any record over 30 s."""
    t = np.asarray(time_s, dtype=float)
    p = np.asarray(power_w, dtype=float)
    if p.size == t.size:
        p = p[:-1]
    span = float(t[-1] - t[0])
    return float((np.sum(p ** 4 * np.diff(t)) / max(span - NP_WINDOW_S, 1.0)) ** 0.25)


def intensity(time_s: np.ndarray, power_w: np.ndarray, ftp_w: float | None) -> dict[str, float]:
    """summary.json's intensity figures: ``np_w``, ``mean_power_w``, ``variability_index``,
    ``work_kj``, and with an FTP ``ftp_w``, ``intensity_factor`` and ``tss``."""
    t = np.asarray(time_s, dtype=float)
    p = np.asarray(power_w, dtype=float)
    pp = p[:-1] if p.size == t.size else p
    duration = float(t[-1] - t[0])
    work = float(np.sum(pp * np.diff(t)))
    mean = work / duration if duration > 0 else 0.0
    np_w = normalized_power_w(t, p)
    out = {"np_w": np_w, "mean_power_w": mean,
           "variability_index": np_w / mean if mean > 0 else float("nan"),
           "work_kj": work / 1000.0, "duration_s": duration}
    if ftp_w is not None and ftp_w > 0:
        if_ = np_w / ftp_w
        out.update(ftp_w=float(ftp_w), intensity_factor=if_,
                   tss=100.0 * duration / 3600.0 * if_ ** 2)
    return out


# A plan whose mean-maximal power reaches this fraction of the rider's power-duration curve at
# some duration is a maximal effort there: an all-out race ride, not a training ride.
MAXIMAL_PD_FRACTION = 0.97


MAXIMAL_SOF = 0.95  # ... or whose fatigue state reaches this (W' nearly spent): all-out too


def effort_statement(time_s: np.ndarray, power_w: np.ndarray,
                     power_duration: list[list[float]],
                     max_sof: float | None = None) -> dict[str, object]:
    """How close the record comes to the rider's power-duration curve (``[duration_s,
    power_w]`` pairs): the highest ratio of its mean-maximal power to the curve, where, and a
    sentence a coach reads ("a maximal effort ..." when the ratio is MAXIMAL_PD_FRACTION or
    more, or the plan's ``max_sof`` MAXIMAL_SOF or more: W' nearly spent). Durations of 1 min
    to the record's length (a sprint says little of a plan)."""
    from ebike_ocp.riders.mmp import mean_maximal_power_w

    pairs = np.asarray(power_duration, dtype=float).reshape(-1, 2)
    span = float(np.asarray(time_s, dtype=float)[-1] - np.asarray(time_s, dtype=float)[0])
    keep = (pairs[:, 0] >= 60.0) & (pairs[:, 0] <= span) & (pairs[:, 1] > 0)
    if not keep.any():
        return {}
    d, pd = pairs[keep, 0], pairs[keep, 1]
    ratio = mean_maximal_power_w(time_s, power_w, d, step_s=5.0) / pd
    i = int(np.nanargmax(ratio))
    r, at = float(ratio[i]), float(d[i])
    label = f"{at / 60:.0f} min" if at < 5400 else f"{at / 3600:.1f} h"
    spent = max_sof is not None and max_sof >= MAXIMAL_SOF
    maximal = r >= MAXIMAL_PD_FRACTION or spent
    if maximal:
        why = ([f"{r:.2f} of the rider's power-duration curve at {label}"]
               if r >= MAXIMAL_PD_FRACTION else []) + (
            [f"fatigue state (SOF) up to {max_sof:.2f}"] if spent else [])
        text = (f"a maximal effort: {' and '.join(why)} (an all-out race ride; --target-if or "
                "--target-tss set an easier one)")
    else:
        text = f"submaximal: at most {r:.2f} of the rider's power-duration curve (at {label})"
    return {"max_fraction_of_power_duration": r, "at_duration_s": at,
            "maximal": bool(maximal), "statement": text}


def attach_intensity(summary: dict, time_s: np.ndarray, power_w: np.ndarray,
                     record: str | None = None) -> None:
    """summary.json's ``np_w``, ``intensity_factor``, ``tss``, ``variability_index``,
    ``rider_work_kj`` and ``intensity`` (the figures, the FTP used, the effort statement),
    with the FTP and curve of ``summary["rider"]`` when present. ``record``: what the power
    record is (``intensity.record``; :meth:`ebike_ocp.plan.plan.Plan.rider_power_record`
    gives a plan's record and this: a simulated ride's steps, else the plan's rows)."""
    rider = summary.get("rider") or {}
    ftp = rider.get("ftp_w")
    fig = intensity(time_s, power_w, ftp)
    block: dict[str, object] = {**fig, "definition": "NP: 4th-power mean of the 30-s rolling "
                                "mean on a 1-s grid (Allen & Coggan 2010); IF = NP / FTP; "
                                "TSS = 100 x hours x IF^2; VI = NP / mean power"}
    if record is not None:
        block["record"] = record
    if fig["duration_s"] < NP_WINDOW_S:
        block["note"] = (f"a ride of {fig['duration_s']:.0f} s, under NP's {NP_WINDOW_S}-s "
                         "window: NP is its mean power, and IF and TSS say little")
    if ftp is not None:
        block["ftp_source"] = rider.get("ftp_source", "")
    if rider.get("power_duration"):
        block.update(effort_statement(time_s, power_w, rider["power_duration"],
                                      summary.get("max_sof")))
    summary["np_w"] = fig["np_w"]
    summary["variability_index"] = fig["variability_index"]
    summary["rider_work_kj"] = fig["work_kj"]
    if "intensity_factor" in fig:
        summary["intensity_factor"] = fig["intensity_factor"]
        summary["tss"] = fig["tss"]
    summary["intensity"] = block
