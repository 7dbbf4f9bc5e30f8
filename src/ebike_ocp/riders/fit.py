"""Fit a critical-power rider (CP, W', P_max) to mean-maximal power, and say what each figure is.

The model curve is :func:`ebike_ocp.model.critical_power.power_duration_w` (the omni-domain
power-duration model, OmPD, Puchowicz, Baker & Clarke 2020, with its kink rounded). CP, W' and
P_max are fitted by least squares in log power to the mean-maximal power (MMP) of all files
together at log-spaced durations in the **fit window**, :data:`MIN_DURATION_S` to
:data:`FIT_WINDOW_MAX_S` (30 min, OmPD's TCPmax, past which the long-ride term acts). The window
follows GoldenCheetah's and WKO's practice of fitting CP and W' to efforts of about 2-30 min
(Monod & Scherrer 1965; Morton 1996's 3-parameter model; GoldenCheetah's CP fit windows 2-3 min
to 20-30 min): past it the MMP of ordinary rides shows pacing and stops, not the limit.

The long-ride term A is **assumed** (the durable-power value of the presets, docs/model.md): a
long easy ride cannot tell fatigue from pacing. The MMP curve bounds the rider's curve from
below, equal to it only where the files hold a maximal effort, so each figure is labelled
``fitted``, ``lower bound``, ``not determined`` or ``assumed`` with its reason
(:attr:`RiderFit.labels`), and a fit that cannot be trusted has its reasons in
:attr:`RiderFit.refusals` (on a bound of the fit, rms over :data:`RMS_LIMIT_PCT`, or files that
disagree); the CLI refuses it (exit 3) without ``--force``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq, least_squares

from ebike_ocp.errors import InputError
from ebike_ocp.model.critical_power import power_duration_w
from ebike_ocp.params.cp_rider import LATE_DECLINE_TIME_S, OMPD_TCP_MAX_S, CpRider
from ebike_ocp.params.riders import CRITICAL_POWER, RIDER_PRESETS, RiderSpec
from ebike_ocp.riders.activity import Activity
from ebike_ocp.riders.mmp import activity_mmp_w, duration_grid_s

MIN_DURATION_S = 5.0
FIT_WINDOW_MAX_S = OMPD_TCP_MAX_S  # the fit window's longest duration, s
# A is not fitted: it is set in proportion to CP as in the trained-amateur preset (durable
# long-ride power, docs/model.md).
_TA = RIDER_PRESETS["trained-amateur"].cp
_DEFAULT_DECLINE_PER_CP = _TA.decline_w / _TA.cp_w
_DEFAULT_LATE_PER_CP = _TA.late_decline_w / _TA.cp_w  # durable long-ride power, likewise
MIN_FIT_DURATION_S = 720.0  # CP and W' need efforts of 2-3 and 12+ minutes to separate
# A fit whose rms residual exceeds this is refused: a good fit of the 3-parameter model to
# maximal efforts leaves 1-3 % (Puchowicz et al. 2020 report a standard error of the estimate
# of about 1-2 % for OmPD); 5 % means the curve does not describe the data.
RMS_LIMIT_PCT = 5.0
# A file's MMP more than this above another file's own curve, each way round, says the curves
# cross: no one rider's ceiling explains both (different riders, or fitness that changed).
DISAGREE_PCT = 5.0
# P_max is a lower bound when it is within this factor of the files' best 5 s (the fitted peak is
# then no more than the data's own 5-s mean), or when the best 5 s is under SPRINT_PER_20MIN x the
# best 20 min: Allen & Coggan's power profile puts 5-s power at 3-5 x FTP in every category, so a
# lower ratio means no maximal sprint in the files.
PMAX_NEAR_5S = 1.05
#: A lower-bound P_max is raised to reach the best 5 s, but not past this many times it.
P_MAX_RAISE_LIMIT = 4.0
SPRINT_PER_20MIN = 2.5
_LO = np.array([30.0, 500.0, 60.0])  # the box the fit may roam: CP, W', P_max
_HI = np.array([700.0, 100000.0, 3000.0])
_NAMES = ("cp_w", "w_prime_j", "p_max_w")
FITTED, LOWER_BOUND, ASSUMED = "fitted", "lower bound", "assumed"
#: A figure the files cannot fix either way (W' beside a CP that is only a lower bound: the
#: curve's long end fitted low lets W' come out high, as 41 kJ did on a 38-min trainer ride)
NOT_DETERMINED = "not determined"


@dataclass
class RiderFit:
    """The fitted rider, the data it came from, how well it fits and what each figure is."""

    rider: CpRider
    durations_s: np.ndarray
    mmp_w: np.ndarray
    model_w: np.ndarray
    std_errors: dict[str, float]  # one standard error of each fitted parameter (same units)
    maximal_efforts: bool
    statements: list[str] = field(default_factory=list)
    # field -> (FITTED | LOWER_BOUND | NOT_DETERMINED | ASSUMED, the reason)
    labels: dict[str, tuple[str, str]] = field(default_factory=dict)
    refusals: list[str] = field(default_factory=list)  # why the fit should not be used
    decline_fitted: bool = False  # A is always assumed (module docstring)
    per_file_cp_w: dict[str, float] = field(default_factory=dict)

    @property
    def residuals_w(self) -> np.ndarray:
        """Data minus model at each duration, W."""
        return self.mmp_w - self.model_w

    @property
    def rms_residual_pct(self) -> float:
        return float(100.0 * np.sqrt(np.mean((self.residuals_w / self.model_w) ** 2)))

    def spec(self, name: str, *, forced: bool = False) -> RiderSpec:
        """The rider file's content: each figure's source is its label and reason; a forced
        fit keeps its refusals as warnings in the notes."""
        src = "ebike-ocp rider fit (least squares to the files' mean-maximal power, 5 s-30 min)"
        sources = {k: f"{lab}: {why} ({src})" if lab != ASSUMED else f"{lab}: {why}"
                   for k, (lab, why) in self.labels.items()}
        sources["mass_kg"] = self.labels.get("mass_kg", (ASSUMED, "not in the files"))[1]
        notes = list(self.statements)
        if forced:
            notes += [f"WARNING (written with --force): {r}" for r in self.refusals]
        return RiderSpec(name=name, model=CRITICAL_POWER, cp=self.rider, sources=sources,
                         notes=tuple(notes))


def combined_mmp(activities: Sequence[Activity],
                 longest_s: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Durations, s (up to ``longest_s``, default the longest file), and the best MMP over all
    files at each, W (NaN where no file lasts that long)."""
    longest = max(a.duration_s for a in activities)
    grid = duration_grid_s(min(longest, longest_s or longest), MIN_DURATION_S)
    curves = np.vstack([activity_mmp_w(a.power_w, grid) for a in activities])
    return grid, np.nanmax(curves, axis=0)


def _solve(durations: np.ndarray, mmp: np.ndarray, decline_per_cp: float) -> tuple:
    """Least squares of CP, W', P_max in log power; the solution and the curve's parameters."""
    p_long = float(np.interp(min(1200.0, durations[-1]), durations, mmp))
    cp0 = 0.95 * p_long
    w0 = max(2000.0, (float(np.interp(180.0, durations, mmp)) - cp0) * 180.0)
    pmax0 = max(1.2 * float(mmp[0]), cp0 * 1.5)
    x0 = np.clip([cp0, w0, pmax0], _LO * 1.0001, _HI * 0.9999)

    def curve_of(x: np.ndarray) -> _Curve:
        return _Curve(cp_w=x[0], w_prime_j=x[1], p_max_w=max(x[2], x[0] + 1.0),
                      decline_w=decline_per_cp * x[0],
                      late_decline_w=_DEFAULT_LATE_PER_CP * x[0])

    def residual(x: np.ndarray) -> np.ndarray:
        return np.log(_curve_w(durations, curve_of(x))) - np.log(mmp)

    sol = least_squares(residual, x0, bounds=(_LO, _HI), x_scale=np.abs(x0))
    return sol, curve_of(sol.x)


def _window(activities: Sequence[Activity]) -> tuple[np.ndarray, np.ndarray]:
    durations, mmp = combined_mmp(activities, FIT_WINDOW_MAX_S)
    ok = np.isfinite(mmp) & (mmp > 0)
    durations, mmp = durations[ok], mmp[ok]
    if durations.size < 4 or durations[-1] < MIN_FIT_DURATION_S:
        raise InputError(
            f"the activity files last {durations[-1] if durations.size else 0:.0f} s at most: "
            f"fitting CP and W' needs at least {MIN_FIT_DURATION_S / 60:.0f} minutes of power"
        )
    return durations, mmp


def fit_rider(
    activities: Sequence[Activity], *, mass_kg: float = 75.0, compare_files: bool = True
) -> RiderFit:
    """Fit CP, W' and P_max in the fit window; A assumed (:data:`_DEFAULT_DECLINE_PER_CP`).

    With several files each is also fitted alone (``compare_files``) to find files that
    disagree. Raises InputError when the files are too short to fit."""
    if not activities:
        raise InputError("rider fit needs at least one activity file")
    durations, mmp = _window(activities)
    sol, curve = _solve(durations, mmp, _DEFAULT_DECLINE_PER_CP)
    try:
        rider = CpRider(mass_kg=mass_kg, cp_w=float(curve.cp_w), w_prime_j=float(curve.w_prime_j),
                        p_max_w=float(curve.p_max_w), decline_w=float(curve.decline_w),
                        late_decline_w=float(curve.late_decline_w))
    except InputError as exc:
        raise InputError(f"the fitted rider is not plausible: {exc}") from None
    model = np.asarray(power_duration_w(durations, rider), dtype=float)
    std = _std_errors(sol.jac, sol.fun, list(_NAMES))
    fit = RiderFit(rider=rider, durations_s=durations, mmp_w=mmp, model_w=model,
                   std_errors=std, maximal_efforts=True)
    fit.statements = _assess(fit, activities)
    if fit.labels["p_max_w"][0] == LOWER_BOUND:
        _raise_p_max_to_the_data(fit)
    fit.refusals += _on_bounds(sol.x)
    if fit.rms_residual_pct > RMS_LIMIT_PCT:
        fit.refusals.append(
            f"the curve does not describe the data: rms residual {fit.rms_residual_pct:.1f} % "
            f"over the limit of {RMS_LIMIT_PCT:.0f} %")
    if compare_files and len(activities) > 1:
        fit.refusals += _disagreements(fit, activities, mass_kg)
    return fit


def _raise_p_max_to_the_data(fit: RiderFit) -> None:
    """A lower bound on P_max is at least what the files hold: the least P_max whose curve
    reaches their best power at the shortest duration (5 s). The least squares in log power
    can leave the curve below it there (the indoor trainer file: P_max 283 W, its best 5 s
    297 W, +5 % at 5 s); a lower bound under the data says less than the data. The label
    says so; the rest of the curve (CP, W') is the fit's."""
    r = fit.rider
    t, best = float(fit.durations_s[0]), float(fit.mmp_w[0])

    def short_w(p_max_w: float) -> float:
        return float(power_duration_w(t, dataclasses.replace(r, p_max_w=p_max_w))) - best

    if short_w(r.p_max_w) >= 0.0:
        return
    hi = 2.0 * r.p_max_w
    while short_w(hi) < 0.0 and hi < P_MAX_RAISE_LIMIT * best:
        hi *= 2.0
    if short_w(hi) < 0.0:  # W' too small for any sprint to reach it: leave the fit's
        return
    p_max_w = float(brentq(short_w, r.p_max_w, hi, xtol=0.1))
    fit.rider = dataclasses.replace(r, p_max_w=p_max_w)
    fit.model_w = np.asarray(power_duration_w(fit.durations_s, fit.rider), dtype=float)
    label, why = fit.labels["p_max_w"]
    fit.labels["p_max_w"] = (label, f"{why}; raised from the fit's {r.p_max_w:.0f} W to "
                                    f"{p_max_w:.0f} W, the least whose curve reaches the "
                                    f"files' best {t:.0f} s ({best:.0f} W)")


def _on_bounds(x: np.ndarray) -> list[str]:
    out = []
    for name, xi, lo, hi in zip(_NAMES, x, _LO, _HI, strict=True):
        for bound, side in ((lo, "lower"), (hi, "upper")):
            if abs(xi - bound) <= 1e-3 * bound:
                out.append(f"{name} sits on the fit's {side} bound ({bound:g}): the data do "
                           "not determine it")
    return out


def _disagreements(fit: RiderFit, activities: Sequence[Activity], mass_kg: float) -> list[str]:
    """Fit each file alone; two files disagree when each one's MMP beats the other's own curve
    by more than :data:`DISAGREE_PCT` somewhere (the curves cross)."""
    alone: list[tuple[Activity, RiderFit]] = []
    for a in activities:
        try:
            f = fit_rider([a], mass_kg=mass_kg, compare_files=False)
        except InputError:
            continue  # too short to fit alone: it cannot disagree on its own
        alone.append((a, f))
        fit.per_file_cp_w[a.path.name] = f.rider.cp_w

    def beats(data: RiderFit, other: RiderFit) -> tuple[float, float]:
        curve = np.asarray(power_duration_w(data.durations_s, other.rider), dtype=float)
        excess = 100.0 * (data.mmp_w / curve - 1.0)
        i = int(np.argmax(excess))
        return float(excess[i]), float(data.durations_s[i])

    out = []
    for i, (a, fa) in enumerate(alone):
        for b, fb in alone[i + 1:]:
            (ea, da), (eb, db) = beats(fa, fb), beats(fb, fa)
            if ea > DISAGREE_PCT and eb > DISAGREE_PCT:
                out.append(
                    f"the files disagree: fitted alone, {a.path.name} gives CP "
                    f"{fa.rider.cp_w:.0f} W and {b.path.name} CP {fb.rider.cp_w:.0f} W, and "
                    f"each beats the other's curve ({ea:+.0f} % at {da:.0f} s, {eb:+.0f} % at "
                    f"{db:.0f} s): different riders, or fitness that changed; fit them apart")
    return out


@dataclass(frozen=True)
class _Curve:
    """The four parameters of the curve, unvalidated (the optimiser may roam its box)."""

    cp_w: float
    w_prime_j: float
    p_max_w: float
    decline_w: float
    decline_onset_s: float = OMPD_TCP_MAX_S
    late_decline_w: float = 0.0
    late_decline_time_s: float = LATE_DECLINE_TIME_S


def _curve_w(durations: np.ndarray, c: _Curve) -> np.ndarray:
    return np.maximum(np.asarray(power_duration_w(durations, c), dtype=float), 1e-3)


def _std_errors(jac: np.ndarray, fun: np.ndarray, names: list[str]) -> dict[str, float]:
    """Standard errors from the Jacobian at the optimum (Gauss-Newton covariance)."""
    dof = max(1, fun.size - jac.shape[1])
    s2 = float(fun @ fun) / dof
    try:
        cov = np.linalg.inv(jac.T @ jac) * s2
        se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    except np.linalg.LinAlgError:
        se = np.full(len(names), np.inf)
    return dict(zip(names, (float(v) for v in se), strict=True))


def _assess(fit: RiderFit, activities: Sequence[Activity]) -> list[str]:
    """Label each figure and say what the files can and cannot tell."""
    out: list[str] = []
    r = fit.rider
    d, mmp = fit.durations_s, fit.mmp_w
    p3 = float(np.interp(180.0, d, mmp))
    p12 = float(np.interp(min(720.0, d[-1]), d, mmp))
    p20 = float(np.interp(min(1200.0, d[-1]), d, mmp))
    p5s = float(mmp[0])
    # Two-point work-time estimate of W' from the 3- and 12-min bests (the classic CP test).
    w_2pt = (p3 - p12) * 180.0 * 720.0 / (720.0 - 180.0)
    rel_w = fit.std_errors.get("w_prime_j", np.inf) / r.w_prime_j
    rel_cp = fit.std_errors.get("cp_w", np.inf) / r.cp_w
    flat = w_2pt < 8000.0 or p3 < 1.1 * p20
    labels = fit.labels
    if flat:
        fit.maximal_efforts = False
        why = (f"the files hold no maximal effort between 3 and 20 min (best 3 min {p3:.0f} W, "
               f"best 20 min {p20:.0f} W)")
        labels["cp_w"] = (LOWER_BOUND, f"{why}: CP is a lower bound")
        labels["w_prime_j"] = (NOT_DETERMINED, f"{why}: with CP only a lower bound, W' may "
                                               "come out too high or too low")
        out.append(f"{why}: CP is a lower bound and W' is not determined. Ride a 3-min and "
                   "a 12-min all-out "
                   "effort (a CP test) to fit yourself")
    else:
        labels["cp_w"] = (FITTED, f"efforts from 3 to 20 min in the files ({p3:.0f} W, "
                                  f"{p20:.0f} W); one standard error {100 * rel_cp:.0f} %")
        labels["w_prime_j"] = (FITTED, f"one standard error {100 * rel_w:.0f} %")
    if r.w_prime_j < 8000.0 and not flat:
        fit.maximal_efforts = False
        labels["w_prime_j"] = (LOWER_BOUND, f"W' of {r.w_prime_j / 1000:.1f} kJ is below "
                               "trained riders' 10-30 kJ: the short efforts were not all-out")
        out.append(
            f"W' of {r.w_prime_j / 1000:.1f} kJ is below what trained riders have (10-30 kJ, "
            "Jones et al. 2010): the short efforts were probably not all-out, so CP is likely "
            "too high and W' too low"
        )
    if r.p_max_w < PMAX_NEAR_5S * p5s or p5s < SPRINT_PER_20MIN * p20:
        why = (f"the fit's P_max {r.p_max_w:.0f} W is near the files' best 5 s ({p5s:.0f} W, "
               f"{p5s / p20:.1f} x the best 20 min; a maximal sprint is 3-5 x): no maximal "
               "sprint in the files")
        labels["p_max_w"] = (LOWER_BOUND, why)
        out.append(f"no sprint: {why}, so P_max is a lower bound")
    else:
        labels["p_max_w"] = (FITTED, f"a sprint in the files (best 5 s {p5s:.0f} W)")
    if rel_w > 0.2 or rel_cp > 0.05:
        fit.maximal_efforts = fit.maximal_efforts and rel_w <= 0.5
        out.append(
            f"uncertain: one standard error is {100 * rel_cp:.0f} % of CP and "
            f"{100 * rel_w:.0f} % of W'"
        )
    labels["decline_w"] = (ASSUMED, f"long-ride term not fitted (long easy rides show pacing, "
                           f"not the limit): A = {_DEFAULT_DECLINE_PER_CP:.3f} x CP, the "
                           "trained-amateur preset's (docs/model.md)")
    labels["late_decline_w"] = (ASSUMED, f"durable long-ride power not fitted: B = "
                                f"{_DEFAULT_LATE_PER_CP:.3f} x CP, the trained-amateur preset's "
                                "(at most 78 % of CP for 8 h, 67 % for 24 h; docs/model.md)")
    out += _long_durations(fit, activities)
    if not out:
        out.append("the files hold maximal efforts from 5 s to 20 min: the fit is usable")
    return out


def _long_durations(fit: RiderFit, activities: Sequence[Activity]) -> list[str]:
    """The files past the fit window against the curve: a file that beats it says A (an
    assumption) is too pessimistic for this rider."""
    longest = max(a.duration_s for a in activities)
    if longest <= FIT_WINDOW_MAX_S * 1.5:
        return []
    d, mmp = combined_mmp(activities)
    far = d > FIT_WINDOW_MAX_S
    model = np.asarray(power_duration_w(d[far], fit.rider), dtype=float)
    excess = 100.0 * (mmp[far] / model - 1.0)
    i = int(np.nanargmax(excess))
    if excess[i] > DISAGREE_PCT:
        return [f"past the fit window the files beat the curve ({excess[i]:+.0f} % at "
                f"{d[far][i] / 3600:.1f} h): the assumed long-ride term is too pessimistic "
                "for this rider"]
    return []
