"""A parameter file that sets the rider itself: its [rider] table stands, whatever the model,
and the spec the commands print and record says so (cli.common.resolve_rider_params)."""

from __future__ import annotations

from pathlib import Path

import pytest

from ebike_ocp.cli.common import resolve_rider_params


@pytest.mark.parametrize(
    ("table", "model", "field", "value", "spec_field", "headline"),
    [
        ("mvc_n = 1100.0\n", "force-fatigue", "mvc_n", 1100.0, "force_fatigue", "force-fatigue"),
        ('model = "critical-power"\ncp_w = 280.0\nw_prime_j = 18000.0\n', "critical-power",
         "cp_w", 280.0, "cp", "CP 280 W"),
    ],
)
def test_a_parameter_files_own_rider_stands(tmp_path: Path, table: str, model: str, field: str,
                                            value: float, spec_field: str, headline: str) -> None:
    path = tmp_path / "own_rider.toml"
    path.write_text("[rider]\n" + table)
    params, spec = resolve_rider_params(path, None)
    assert getattr(params.rider, field) == value
    assert spec.model == model and getattr(spec, spec_field) == params.rider
    other = "cp" if spec_field == "force_fatigue" else "force_fatigue"
    assert getattr(spec, other) is None and spec.apply(params) == params
    assert str(path) in spec.name and str(path) in spec.sources["all"]
    assert headline in spec.headline()
