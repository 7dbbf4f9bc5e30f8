"""The rider's fatigue behind one small interface, and the registry of rider models.

Every method, the NLP, the DP, the simulator, the checks and the MPC's estimator, talks to the
rider only through :class:`RiderModel`: they never read a fatigue parameter themselves. A rider
model is bound to its parameter section (``params.rider``, whose ``model`` names the
implementation) and to the bike (crank length: a force-based model converts crank power to
pedal force). Its fields may be numbers, numpy arrays (a bank of riders evaluated at once, as
the MPC's estimator does) or CasADi symbols (the NLP's rider parameters), so every method
works on numpy arrays and CasADi symbols alike unless it says otherwise.

The state is the state of fatigue SOF in [0, 1]: 0 fresh, 1 nothing left above the rider's
sustainable level. What exactly it measures is the model's :attr:`RiderModel.state_meaning`.

A new model: a file in ``model/`` with a subclass decorated ``@register_rider_model``, a
parameter dataclass decorated ``@register_rider_parameters`` with the same ``model`` name,
imported by ``model/__init__.py``. See docs/model.md, "Adding a rider or motor model".
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

from ebike_ocp.errors import named
from ebike_ocp.model.drivetrain import crank_power_w, pedal_force_n
from ebike_ocp.params import Params, scaled_rider


class RiderModel(ABC):
    """A rider's fatigue model bound to parameters ``rider`` (default ``p.rider``).

    Inputs are the rider's crank power ``p_rider_w`` (W) and the cadence (rad/s); ``elapsed_s``
    (time since the start, s) is offered to models whose sustainable power declines over a
    long ride; a model that does not use it ignores it.
    """

    name: ClassVar[str]
    state_meaning: ClassVar[str]
    affine_in_sof: ClassVar[bool] = False
    """True if dSOF/dt is affine in SOF for fixed controls (the DP's exact step needs it)."""
    uses_elapsed_time: ClassVar[bool] = False
    """True if the model reads ``elapsed_s`` (a long-ride decline): the methods then supply
    the time since the start (the NLP and the DP from a reference time profile)."""
    sustainable_power_uses_cadence: ClassVar[bool] = True
    """Whether :meth:`sustainable_power_w` depends on the cadence (False: one number for every
    cadence, which callers may evaluate once)."""
    p_max_is_only_a_bound: ClassVar[bool] = False
    """True if ``p_max_w`` reaches the NLP only as the box bound of the rider's power (not in
    the fatigue dynamics or the power limit): a built NLP can then take it at solve time
    (``ocp/reuse.solve_time_fields``)."""

    lifts_excess_power: ClassVar[bool] = False
    """True if dSOF/dt has a kink, max(P - P_c, 0), that a derivative-based solver should not
    see: the NLP then carries the excess power e >= max(P - P_c, 0) as a control of its own
    (an epigraph lift, :meth:`excess_power_w` gives P - P_c) and passes it to
    :meth:`dsof_dt_per_s` as ``excess_w``. Since SOF only ever limits the rider, a plan never
    gains from more fatigue, so at the optimum e = max(P - P_c, 0): the exact model, with no
    smoothing. On numpy arrays the model evaluates the kink exactly."""

    def __init__(self, p: Params, rider: Any = None) -> None:
        self.p = p
        self.rider = p.rider if rider is None else rider

    def excess_power_w(self, p_rider_w: Any, elapsed_s: Any = None) -> Any:
        """P - P_c, W: the power above the level where fatigue starts (a model with
        :attr:`lifts_excess_power` only)."""
        raise NotImplementedError(f"the {self.name} rider model has no excess-power lift")

    # -- what every model implements --------------------------------------------------------

    @abstractmethod
    def dsof_dt_per_s(
        self, sof: Any, p_rider_w: Any, cadence_radps: Any, elapsed_s: Any = None
    ) -> Any:
        """dSOF/dt, 1/s, while the rider delivers ``p_rider_w`` at ``cadence_radps``."""

    @abstractmethod
    def max_crank_power_w(self, sof: Any, cadence_radps: Any, elapsed_s: Any = None) -> Any:
        """The crank power the rider can deliver at this state and cadence, W (>= 0; written
        without division so that it holds at zero power)."""

    @abstractmethod
    def sustainable_power_w(self, cadence_radps: float, elapsed_s: Any = None) -> float:
        """The largest crank power the rider can hold indefinitely at this cadence, W
        (numpy only; ``elapsed_s``: at that time into the ride, for a model with a long-ride
        decline; the others ignore it)."""

    @abstractmethod
    def sof_at_limit(self, p_rider_w: Any, cadence_radps: Any, elapsed_s: Any = None) -> Any:
        """The SOF at which ``p_rider_w`` is exactly the available power at this cadence
        and time since the start (``elapsed_s``, for a model whose limit declines over a
        long ride; None: fresh), the available-power relation inverted (the estimator reads
        SOF from a rider seen at the limit), numpy; NaN where the limit says nothing."""

    # -- derived, overridable where a model knows better -------------------------------------
    def sustainable_powers_w(self, cadences_radps: np.ndarray, elapsed_s: Any = None
                             ) -> np.ndarray:
        """:meth:`sustainable_power_w` at each of an array of cadences, W (a model with an
        array form overrides it: the DP asks for ~120 cadences a stage)."""
        one = ((lambda c: self.sustainable_power_w(c, elapsed_s)) if self.uses_elapsed_time
               else self.sustainable_power_w)
        return np.vectorize(one, otypes=[float])(cadences_radps)

    def dsof_dt_force_per_s(self, sof: Any, f_pedal_n: Any, cadence_radps: Any,
                            elapsed_s: Any = None) -> Any:
        """dSOF/dt, 1/s, while the rider holds pedal force ``f_pedal_n`` at this cadence (the
        simulator holds a force over a step)."""
        return self.dsof_dt_per_s(sof, crank_power_w(f_pedal_n, cadence_radps, self.p),
                                  cadence_radps, elapsed_s)

    def sof_at_force_limit(self, f_pedal_n: Any, cadence_radps: Any,
                           elapsed_s: Any = None) -> Any:
        """:meth:`sof_at_limit` for a pedal force, N."""
        return self.sof_at_limit(crank_power_w(f_pedal_n, cadence_radps, self.p),
                                 cadence_radps, elapsed_s)

    def max_pedal_force_n(self, sof: Any, cadence_radps: Any, elapsed_s: Any = None) -> Any:
        """The pedal force available at this state and cadence, N."""
        return pedal_force_n(self.max_crank_power_w(sof, cadence_radps, elapsed_s),
                             cadence_radps, self.p)

    def limit_margin(self, sof: Any, p_rider_w: Any, cadence_radps: Any,
                     elapsed_s: Any = None) -> Any:
        """>= 0 where the rider can deliver ``p_rider_w`` (the limit of Eq. 8). Its unit is
        the model's (the force model: N); only its sign and zero are meaningful to callers."""
        return self.max_crank_power_w(sof, cadence_radps, elapsed_s) - p_rider_w

    def sof_affine(self, p_rider_w: Any, cadence_radps: Any,
                   elapsed_s: Any = None) -> tuple[Any, Any]:
        """(r0, lam) with dSOF/dt = r0 + lam SOF for these fixed controls (models with
        :attr:`affine_in_sof`; the DP's exact step and equilibrium come from it)."""
        if not self.affine_in_sof:
            raise NotImplementedError(f"rider model {self.name!r} is not affine in SOF")
        r0 = self.dsof_dt_per_s(0.0, p_rider_w, cadence_radps, elapsed_s)
        return r0, self.dsof_dt_per_s(1.0, p_rider_w, cadence_radps, elapsed_s) - r0

    def sof_after(self, sof0: Any, p_rider_w: Any, cadence_radps: Any, dt_s: Any,
                  elapsed_s: Any = None) -> Any:
        """SOF after ``dt_s`` under constant power and cadence (numpy). Exact for models
        affine in SOF: SOF_eq + (SOF0 - SOF_eq) exp(lam dt); otherwise one midpoint step."""
        if not self.affine_in_sof:
            return self.sof_step(sof0, p_rider_w, cadence_radps, dt_s, elapsed_s)
        r0, lam = self.sof_affine(p_rider_w, cadence_radps, elapsed_s)
        sof_eq = -r0 / lam
        return sof_eq + (sof0 - sof_eq) * np.exp(lam * dt_s)

    def sof_step(self, sof: Any, p_rider_w: Any, cadence_radps: Any, dt_s: Any,
                 elapsed_s: Any = None) -> Any:
        """One explicit midpoint step of SOF over ``dt_s`` at constant power, not clipped."""
        return self.sof_step_force(sof, pedal_force_n(p_rider_w, cadence_radps, self.p),
                                   cadence_radps, dt_s, elapsed_s)

    def sof_step_force(self, sof: Any, f_pedal_n: Any, cadence_radps: Any, dt_s: Any,
                       elapsed_s: Any = None) -> Any:
        """One explicit midpoint step of SOF over ``dt_s`` with the pedal force held (the
        simulator's and the MPC estimator's one SOF step), not clipped."""
        rate = self.dsof_dt_force_per_s
        mid = sof + 0.5 * dt_s * rate(sof, f_pedal_n, cadence_radps, elapsed_s)
        return sof + dt_s * rate(mid, f_pedal_n, cadence_radps, elapsed_s)

    def step_power_limit_w(self, sof0: Any, dt_s: Any, elapsed_s: Any = None) -> Any:
        """The largest constant power whose limit holds at both ends of a step of ``dt_s``
        seconds from ``sof0`` (numpy, SOF0 in [0, 1]), W, in closed form; None for a model
        that has none or whose limit depends on the cadence (the DP then solves
        :meth:`limit_margin` for it, :func:`ebike_ocp.dp.transitions.fatigue_limited_power_w`)."""
        return None

    def equilibrium_sof(self, p_rider_w: Any, cadence_radps: Any) -> Any:
        """The SOF constant power at this cadence drives the rider to (dSOF/dt = 0)."""
        r0, lam = self.sof_affine(p_rider_w, cadence_radps)
        return -r0 / lam

    def scaled(self, factors: Any) -> RiderModel:
        """The same model with its ``identified_fields`` multiplied by ``factors`` (numbers,
        arrays or CasADi symbols: the NLP takes them as parameters)."""
        return type(self)(self.p, scaled_rider(self.rider, factors))

    @property
    def force_scale_n(self) -> float:
        """A typical pedal force, N: the scale of tolerances on the force limit (default the
        force of ``p_max_w`` at the preferred cadence)."""
        return float(pedal_force_n(self.rider.p_max_w, self.p.drivetrain.preferred_cadence_radps,
                                   self.p))

    @property
    def identified_fields(self) -> tuple[str, ...]:
        """The parameters the MPC identifies and the NLP can take as parameters."""
        return type(self.rider).identified_fields

    # -- the --effort goal: "at most the fraction X of the rider's capacity" ----------------

    effort_meaning: ClassVar[str] = (
        "SOF <= X: at most the fraction X of the model's fatigable capacity is used"
    )
    """What ``--effort X`` bounds for this model, in words (docs/goals.md)."""

    def effort_sof_max(self, effort: float) -> float:
        """The largest SOF a ride at ``effort`` (0 < X <= 1) may reach: SOF is the used
        fraction of the model's fatigable capacity, so X by default."""
        return float(effort)

    def power_for_duration_w(self, duration_s: Any) -> Any:
        """The highest mean power the rider can hold for ``duration_s`` from fresh, W (the
        power-duration curve), or None for a model that does not state one."""
        return None

    def window_work_bound_j(self, duration_s: Any) -> Any:
        """The most crank work, J, that any ``duration_s`` seconds of any ride the model allows
        can hold, wherever in the ride they fall (a bound of the power-duration kind that holds
        for every window, not only from fresh), nondecreasing in the duration; None for a
        model that states none (the feasibility check then bounds the rider by ``p_max_w``)."""
        return None

    def fresh_power_for_duration_w(self, duration_s: float) -> float:
        """The highest constant power the rider holds from fresh for ``duration_s`` at the
        preferred cadence, W: the curve summary.json reports for every rider. Default: the
        model's power-duration curve (:meth:`power_for_duration_w`)."""
        power = self.power_for_duration_w(duration_s)
        if power is None:
            raise NotImplementedError(f"{self.name}: no power-duration curve")
        return float(power)

    def effort_margins(self, effort: float, ride_time_s: Any, rider_work_j: Any) -> list[Any]:
        """Whole-ride conditions of a ride at ``effort`` besides :meth:`effort_sof_max`, each
        >= 0 where met, in joules (numpy or CasADi: the NLP poses them as constraints on its
        travel time and the rider's work, the checks evaluate them on a ridden plan).
        Default: none."""
        return []

    def sustainable_pedal_force_n(self, cadence_radps: float) -> float:
        """:meth:`sustainable_power_w` as a pedal force, N."""
        return float(pedal_force_n(self.sustainable_power_w(cadence_radps), cadence_radps,
                                   self.p))


RIDER_MODELS: dict[str, type[RiderModel]] = {}
"""Rider model implementations by name (the ``model`` of a rider parameter section)."""


def register_rider_model(cls: type[RiderModel]) -> type[RiderModel]:
    """Class decorator: make a :class:`RiderModel` selectable by its ``name``."""
    RIDER_MODELS[cls.name] = cls
    return cls


def rider_model(p: Params, rider: Any = None) -> RiderModel:
    """The rider model of ``rider`` (default ``p.rider``), bound to ``p``."""
    section = p.rider if rider is None else rider
    cls = named(RIDER_MODELS, section.model, "no rider model {name!r} (known: {known})",
                error=ValueError)
    return cls(p, section)


__all__ = ["RIDER_MODELS", "RiderModel", "register_rider_model", "rider_model"]
