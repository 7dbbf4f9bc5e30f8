"""Strict JSON text (RFC 8259) for every file and ``--json`` print: ``NaN`` and ``Infinity``
are not JSON (Python writes them, a browser's ``JSON.parse``, jq and most other readers
refuse them), so a non-finite number is written as ``null``: a figure that is undefined (a
standard error of one sample) or a limit that is absent (``limits.rider_step_max_w`` of the
fastest plan, ``motor.assist_cutoff_kmh`` of a bike without a cut-off). Readers of the
tool's own files take ``null`` back as that (:func:`number_or`)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any


def finite_or_null(value: Any) -> Any:
    """``value`` with every non-finite float (numpy's too) replaced by None, NumPy scalars and
    arrays as plain numbers and lists, paths as strings; containers copied."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_null(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite_or_null(v) for v in value]
    if isinstance(value, bool | int | str) or value is None:
        return value
    if isinstance(value, Path):
        return str(value)
    if hasattr(value, "tolist"):  # a NumPy scalar or array
        return finite_or_null(value.tolist())
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def json_text(data: Any, indent: int | None = 2, *, compact: bool = False) -> str:
    """``data`` as strict JSON text (non-finite numbers as null); ``compact``: on one line
    without spaces (a page's embedded data, which its script reads with ``JSON.parse``)."""
    return json.dumps(finite_or_null(data), indent=None if compact else indent,
                      separators=(",", ":") if compact else None, allow_nan=False)


def number_or(value: Any, default: float) -> float:
    """A number read back from the tool's JSON: ``default`` where it was written as null
    (``math.inf`` for an absent limit, ``math.nan`` for an undefined figure)."""
    return default if value is None else float(value)
