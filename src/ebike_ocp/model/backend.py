"""Elementary functions that work on numpy arrays and on CasADi symbols alike.

The physics in this package is written once, in terms of these functions, so the same
expression is evaluated symbolically by the NLP and numerically by the DP, the simulator and
the checks.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)
# Scalars take the math module's path: the simulator and the bike computer's estimator call
# these millions of times per ride on Python floats, where numpy's ufunc dispatch is ~20x
# slower (the century's comparison spent 30 of its 250 profiled seconds here). Same values.
_SCALARS = (float, np.float64)


def is_symbolic(*xs: Any) -> bool:
    """True if any argument is a CasADi matrix (SX, MX or DM)."""
    # a loop, not any(...): no generator on the simulator's hot path
    for x in xs:  # noqa: SIM110
        if isinstance(x, _CASADI_TYPES):
            return True
    return False


def sqrt(x: Any) -> Any:
    if type(x) in _SCALARS and x >= 0.0:
        return math.sqrt(x)
    return ca.sqrt(x) if is_symbolic(x) else np.sqrt(x)


def cos(x: Any) -> Any:
    if type(x) in _SCALARS and math.isfinite(x):
        return math.cos(x)
    return ca.cos(x) if is_symbolic(x) else np.cos(x)


def fmax(a: Any, b: Any) -> Any:
    """Elementwise max (not differentiable at a = b)."""
    if type(a) in _SCALARS and type(b) in _SCALARS and a == a and b == b:  # not NaN
        return a if a >= b else b
    return ca.fmax(a, b) if is_symbolic(a, b) else np.maximum(a, b)


def smooth_abs(x: Any, width: float) -> Any:
    """sqrt(x^2 + width^2): |x| rounded within ``width`` of zero (differentiable)."""
    return sqrt(x * x + width * width)


def smooth_min(a: Any, b: Any, width: float) -> Any:
    """A differentiable min(a, b), within ``width`` of the true one (equal far from a = b)."""
    return 0.5 * (a + b - smooth_abs(a - b, width))


def exp(x: Any) -> Any:
    if type(x) in _SCALARS and -700.0 < x < 700.0:
        return math.exp(x)
    return ca.exp(x) if is_symbolic(x) else np.exp(x)


def log(x: Any) -> Any:
    if type(x) in _SCALARS and x > 0.0 and x != math.inf:
        return math.log(x)
    return ca.log(x) if is_symbolic(x) else np.log(x)


def smooth_pos(x: Any, width: float) -> Any:
    """A differentiable max(x, 0), within ``width / 2`` of the true one (at x = 0)."""
    return 0.5 * (x + smooth_abs(x, width))
