"""Disturbance scenarios: how the plant (the simulated rider, wind and battery) differs from the
nominal parameters the controllers plan with. Named, or loaded from a TOML file; seeded.

TOML layout (every table and key optional; factors multiply the nominal values)::

    name = "weak-rider-headwind"
    description = "..."
    seed = 7
    [rider]      # fatigue_k_factor, recovery_r_factor, mvc_factor in [0.5, 1.5]
    mvc_factor = 0.8
    [execution]  # the rider delivers target x (1 + power_bias + noise), noise ~ N(0, power_noise)
    power_bias = -0.05
    power_noise = 0.05
    [wind]       # along the route heading (> 0 headwind); gusts: Ornstein-Uhlenbeck in time
    headwind_mps = 3.0
    gust_std_mps = 1.5
    gust_time_s = 60.0
    [battery]
    capacity_factor = 0.8
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from ebike_ocp.errors import InputError
from ebike_ocp.params import Params
from ebike_ocp.params.toml_file import read_toml


@dataclass(frozen=True)
class Scenario:
    """One plant disturbance. Factors are relative to the nominal parameters."""

    name: str = "none"
    description: str = "no disturbance: the plant is the nominal model"
    seed: int = 0
    fatigue_k_factor: float = 1.0
    recovery_r_factor: float = 1.0
    mvc_factor: float = 1.0
    power_bias: float = 0.0
    power_noise: float = 0.0
    headwind_mps: float = 0.0
    gust_std_mps: float = 0.0
    gust_time_s: float = 60.0
    capacity_factor: float = 1.0
    extra: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name in ("name", "description", "extra", "seed"):
                continue
            lo, hi = _RANGES[f.name]
            val = getattr(self, f.name)
            if isinstance(val, bool) or not isinstance(val, int | float) or not (
                math.isfinite(val) and lo <= val <= hi
            ):
                raise InputError(
                    f"scenario {self.name!r}: {_TOML_NAME[f.name]} must be a number in "
                    f"[{lo:g}, {hi:g}], got {val!r}"
                )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not (
            0 <= self.seed < 2**63
        ):
            shown = (repr(self.seed) if not isinstance(self.seed, int)
                     or abs(self.seed) < 10**30 else "an out-of-range integer")
            raise InputError(
                f"scenario {self.name!r}: seed must be an integer in [0, 2^63), got {shown[:40]}"
            )

    # --- what the plant is
    @property
    def disturbs_rider(self) -> bool:
        return (self.fatigue_k_factor, self.recovery_r_factor, self.mvc_factor) != (1, 1, 1)

    @property
    def disturbs_execution(self) -> bool:
        return self.power_bias != 0.0 or self.power_noise != 0.0

    @property
    def disturbs_wind(self) -> bool:
        return self.headwind_mps != 0.0 or self.gust_std_mps != 0.0

    @property
    def is_nominal(self) -> bool:
        return not (self.disturbs_rider or self.disturbs_execution or self.disturbs_wind
                    or self.capacity_factor != 1.0)

    def plant_params(self, nominal: Params) -> Params:
        """The plant's parameters: the nominal ones with the rider and battery factors. The
        factors are the paper rider's k, R, MVC; every rider model takes them as what they
        mean for it (``disturbed_fields`` of its parameter section: for the critical-power
        rider strength scales CP and P_max, faster fatigue shrinks W')."""
        r, b = nominal.rider, nominal.battery
        return nominal.replace(
            rider=r.disturbed_fields(self.fatigue_k_factor, self.recovery_r_factor,
                                     self.mvc_factor),
            battery={"capacity_ah": b.capacity_ah * self.capacity_factor},
        )

    def headwind_fn(
        self, max_time_s: float = 48 * 3600.0
    ) -> Callable[[float, float], float] | None:
        """Extra headwind along the heading, m/s, as a function of (t, x); None if still air.

        Gusts: an Ornstein-Uhlenbeck process of standard deviation ``gust_std_mps`` and
        correlation time ``gust_time_s`` on a 1 s grid, drawn from ``seed``.
        """
        if not self.disturbs_wind:
            return None
        mean = float(self.headwind_mps)
        if self.gust_std_mps <= 0.0:
            return lambda t, x: mean
        rng = np.random.default_rng(self.seed + 1)
        n = int(max_time_s) + 2
        a = math.exp(-1.0 / self.gust_time_s)
        noise = rng.standard_normal(n) * self.gust_std_mps * math.sqrt(1.0 - a * a)
        gust = np.empty(n)
        gust[0] = rng.standard_normal() * self.gust_std_mps
        for i in range(1, n):
            gust[i] = a * gust[i - 1] + noise[i]
        values = (mean + gust).tolist()

        def fn(t: float, x: float) -> float:
            i = min(max(int(t), 0), n - 1)
            return values[i]

        return fn

    def to_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name != "extra"}


_RANGES: dict[str, tuple[float, float]] = {
    "fatigue_k_factor": (0.5, 1.5),
    "recovery_r_factor": (0.5, 1.5),
    "mvc_factor": (0.5, 1.5),
    "power_bias": (-0.5, 0.5),
    "power_noise": (0.0, 0.5),
    "headwind_mps": (-15.0, 15.0),
    "gust_std_mps": (0.0, 10.0),
    "gust_time_s": (1.0, 3600.0),
    "capacity_factor": (0.1, 1.5),
}
_TABLES: dict[str, dict[str, str]] = {
    "rider": {"fatigue_k_factor": "fatigue_k_factor", "recovery_r_factor": "recovery_r_factor",
              "mvc_factor": "mvc_factor"},
    "execution": {"power_bias": "power_bias", "power_noise": "power_noise"},
    "wind": {"headwind_mps": "headwind_mps", "gust_std_mps": "gust_std_mps",
             "gust_time_s": "gust_time_s"},
    "battery": {"capacity_factor": "capacity_factor"},
}
_TOML_NAME = {key: f"{table}.{key}" for table, keys in _TABLES.items() for key in keys}

SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario(),
        Scenario("rider-weak", "rider weaker than nominal: k +20 %, R -20 %, MVC -20 %",
                 fatigue_k_factor=1.2, recovery_r_factor=0.8, mvc_factor=0.8),
        Scenario("rider-strong", "rider stronger than nominal: k -20 %, R +20 %, MVC +20 %",
                 fatigue_k_factor=0.8, recovery_r_factor=1.2, mvc_factor=1.2),
        Scenario("rider-mvc-low", "MVC -20 % (k, R nominal)", mvc_factor=0.8),
        Scenario("power-bias", "rider delivers 8 % less than asked, 5 % noise per step",
                 seed=1, power_bias=-0.08, power_noise=0.05),
        Scenario("headwind", "constant 3 m/s headwind along the heading", headwind_mps=3.0),
        Scenario("tailwind", "constant 3 m/s tailwind along the heading", headwind_mps=-3.0),
        Scenario("gusty", "2 m/s headwind with 2 m/s gusts (60 s correlation)", seed=2,
                 headwind_mps=2.0, gust_std_mps=2.0, gust_time_s=60.0),
        Scenario("battery-aged", "battery with 20 % less capacity", capacity_factor=0.8),
    )
}


def scenario_from_dict(data: dict[str, Any], *, origin: str = "scenario") -> Scenario:
    """Validate a TOML-shaped mapping into a :class:`Scenario` (InputError naming the field)."""
    kwargs: dict[str, Any] = {}
    for key, val in data.items():
        if key in ("name", "description"):
            if not isinstance(val, str) or not val.strip():
                raise InputError(f"{origin}: {key} must be a non-empty string, got {val!r}")
            kwargs[key] = val.strip()
        elif key == "seed":
            kwargs["seed"] = val
        elif key in _TABLES:
            if not isinstance(val, dict):
                raise InputError(f"{origin}: [{key}] must be a table, got {val!r}")
            for sub, sval in val.items():
                if sub not in _TABLES[key]:
                    known = ", ".join(_TABLES[key])
                    raise InputError(f"{origin}: unknown field {key}.{sub} (known: {known})")
                if isinstance(sval, bool) or not isinstance(sval, int | float):
                    raise InputError(f"{origin}: {key}.{sub} must be a number, got {sval!r}")
                try:
                    kwargs[_TABLES[key][sub]] = float(sval)
                except OverflowError:
                    raise InputError(f"{origin}: {key}.{sub} is out of range") from None
        else:
            known = ", ".join(["name", "description", "seed", *(f"[{t}]" for t in _TABLES)])
            raise InputError(f"{origin}: unknown field {key!r} (known: {known})")
    kwargs.setdefault("name", "custom")
    kwargs.setdefault("description", f"loaded from {origin}")
    try:
        return Scenario(**kwargs)
    except InputError as exc:
        raise InputError(f"{origin}: {exc}") from None


def load_scenario(name_or_path: str | Path | None) -> Scenario:
    """A named scenario (see :data:`SCENARIOS`) or a TOML file; None: no disturbance."""
    if name_or_path is None:
        return SCENARIOS["none"]
    key = str(name_or_path)
    if key in SCENARIOS:
        return SCENARIOS[key]
    path = Path(key)
    if not path.is_file():
        raise InputError(
            f"unknown scenario {key!r}: neither a name ({', '.join(SCENARIOS)}) nor a file"
        )
    data = read_toml(path, "scenario file")  # the same reader (and BOM handling) as --params
    data.setdefault("name", path.stem)
    return scenario_from_dict(data, origin=str(path))
