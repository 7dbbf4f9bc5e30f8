"""Piecewise-linear scaling curves (the conservative strategy's C_SOF, C_mot, C_gen)."""

from __future__ import annotations

import bisect
import itertools
from dataclasses import dataclass

from ebike_ocp.errors import InputError


@dataclass(frozen=True)
class Curve:
    """y(x) through the points (xs[i], ys[i]), linear between them, held beyond the ends."""

    xs: tuple[float, ...]
    ys: tuple[float, ...]

    def __post_init__(self) -> None:
        xs, ys = tuple(float(v) for v in self.xs), tuple(float(v) for v in self.ys)
        if len(xs) < 2 or len(xs) != len(ys):
            raise InputError("a scaling curve needs at least two points and as many xs as ys")
        if any(b <= a for a, b in itertools.pairwise(xs)):
            raise InputError(f"scaling curve: xs must increase strictly, got {xs}")
        if any(not 0.0 <= y <= 1.0 for y in ys):
            raise InputError(f"scaling curve: factors must lie in [0, 1], got {ys}")
        object.__setattr__(self, "xs", xs)
        object.__setattr__(self, "ys", ys)

    def __call__(self, x: float) -> float:
        xs, ys = self.xs, self.ys
        if x <= xs[0]:
            return ys[0]
        if x >= xs[-1]:
            return ys[-1]
        i = bisect.bisect_right(xs, x) - 1
        f = (x - xs[i]) / (xs[i + 1] - xs[i])
        return ys[i] + f * (ys[i + 1] - ys[i])
