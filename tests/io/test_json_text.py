"""Strict JSON (``io.json_text``): every file and ``--json`` print the tool writes parses with
a strict reader (no NaN or Infinity), non-finite numbers are null, and the tool's own readers
take null back as what it stood for."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ebike_ocp.io.atomic import write_json_atomic
from ebike_ocp.io.json_text import finite_or_null, json_text, number_or
from ebike_ocp.metrics.followable import rider_power_steps


def _strict(text: str) -> object:
    def refuse(name: str) -> None:
        raise ValueError(f"not strict JSON: {name}")

    return json.loads(text, parse_constant=refuse)


_leaf = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=5))
_data = st.recursive(_leaf, lambda kids: st.one_of(
    st.lists(kids, max_size=4), st.dictionaries(st.text(max_size=4), kids, max_size=4)),
    max_leaves=20)


@given(_data)
def test_any_data_is_written_as_strict_json_with_its_finite_numbers_kept(data: object) -> None:
    back = _strict(json_text(data))

    def same(a: object, b: object) -> bool:
        if isinstance(a, float):
            return b is None if not math.isfinite(a) else b == a
        if isinstance(a, dict):
            return isinstance(b, dict) and a.keys() == b.keys() and all(
                same(a[k], b[k]) for k in a)
        if isinstance(a, list):
            return isinstance(b, list) and len(a) == len(b) and all(map(same, a, b))
        return a == b

    assert same(data, back)


def test_numpy_values_paths_and_the_file_writer(tmp_path: Path) -> None:
    data = {"a": np.float64(np.inf), "b": np.array([1.5, np.nan]), "c": np.int64(3),
            "d": Path("x/y"), "e": (np.float32(2.0), -math.inf)}
    assert finite_or_null(data) == {"a": None, "b": [1.5, None], "c": 3, "d": "x/y",
                                    "e": [2.0, None]}
    write_json_atomic(tmp_path / "s.json", data)
    assert _strict((tmp_path / "s.json").read_text())["b"] == [1.5, None]
    with pytest.raises(TypeError, match="not JSON serialisable: object"):
        json_text({"x": object()})


def test_null_reads_back_as_the_absent_limit() -> None:
    assert number_or(None, math.inf) == math.inf and number_or(2, 0.0) == 2.0
    t = pd.DataFrame({"p_rider_w": [200.0, 260.0, 250.0], "grade": [0.05, 0.05, 0.05],
                      "p_em_w": [0.0, 0.0, 0.0]})
    # a summary.json read back from disk: the fastest plan's unlimited step is null
    loaded = _strict(json_text({"rider_step_max_w": math.inf, "climb_min_power_w": 0.0}))
    assert isinstance(loaded, dict)
    steps = rider_power_steps(t, "nlp", loaded)
    assert not steps["limited"] and "not limited" in steps["how"]


def test_compact_text_for_a_pages_json_parse() -> None:
    text = json_text({"a": [1.0, math.nan], "b": {"c": math.inf}}, compact=True)
    assert text == '{"a":[1.0,null],"b":{"c":null}}'
