"""Fast scalar cadence and gear lookups for the per-step loop.

The shifting rule and the smooth cadence are the model's (:func:`ebike_ocp.model.select_gear`,
:func:`ebike_ocp.model.smooth_cadence_radps`); they are vectorised numpy functions, slow on one
float at a time. This module evaluates them once on a fine speed grid and answers scalar
queries by bisection, so the simulator calls the model's rule, not a copy of it.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field

import numpy as np

from ebike_ocp.errors import InputError
from ebike_ocp.model import (
    cadence_in_gear_radps,
    gear_ratio_at_cadence,
    gear_ratios,
    select_gear,
    smooth_cadence_radps,
)
from ebike_ocp.params import Params
from ebike_ocp.params.components import DRIVETRAIN_MODELS


@dataclass
class CadenceTable:
    """Gear ratio and cadence as functions of speed, for one drivetrain model.

    ``model="gears"``: the real cassette and the shifting rule, shift speeds located to 1e-9 m/s.
    ``model="smooth"``: the NLP's smooth cadence, tabulated every 2 mm/s and interpolated.
    """

    params: Params
    model: str = "gears"
    _shift_v: list[float] = field(default_factory=list, repr=False)
    _ratios: list[float] = field(default_factory=list, repr=False)
    _grid_dv: float = 0.002
    _cad: np.ndarray | None = field(default=None, repr=False)
    _g_min: float = 0.0

    def __post_init__(self) -> None:
        if self.model not in DRIVETRAIN_MODELS:
            raise InputError(
                f"drivetrain model must be one of {', '.join(DRIVETRAIN_MODELS)}, "
                f"got {self.model!r}"
            )
        p = self.params
        self._g_min = float(gear_ratios(p)[0])
        v_top = 3.0 * p.limits.v_max_mps + 10.0
        if self.model == "gears":
            grid = np.linspace(0.0, v_top, 20001)
            g = select_gear(grid, p)
            change = np.flatnonzero(np.diff(g) != 0)
            self._ratios = [float(g[0])]
            for i in change:
                lo, hi = float(grid[i]), float(grid[i + 1])
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    if select_gear(mid, p) == g[i]:
                        lo = mid
                    else:
                        hi = mid
                self._shift_v.append(hi)
                self._ratios.append(float(g[i + 1]))
        else:
            n = int(v_top / self._grid_dv) + 2
            grid = np.arange(n) * self._grid_dv
            self._cad = np.maximum(np.asarray(smooth_cadence_radps(grid, p), dtype=float), 0.0)

    def gear_ratio(self, v_mps: float) -> float:
        """Wheel turns per crank turn at speed ``v_mps`` (effective ratio for "smooth")."""
        if self.model == "gears":
            return self._ratios[bisect.bisect_right(self._shift_v, v_mps)]
        cad = self.cadence(v_mps)
        if v_mps <= 1e-6 or cad <= 1e-9:
            return self._g_min
        return float(gear_ratio_at_cadence(v_mps, cad, self.params))

    def cadence(self, v_mps: float) -> float:
        """Cadence, rad/s, at speed ``v_mps`` >= 0."""
        if self.model == "gears":
            return float(cadence_in_gear_radps(v_mps, self.gear_ratio(v_mps), self.params))
        assert self._cad is not None
        u = v_mps / self._grid_dv
        i = int(u)
        if i >= len(self._cad) - 1:
            return float(self._cad[-1])
        f = u - i
        return float(self._cad[i] * (1.0 - f) + self._cad[i + 1] * f)
