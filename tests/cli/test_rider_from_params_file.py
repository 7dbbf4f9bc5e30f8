"""A parameter file that sets the rider itself: its [rider] table stands, whatever the model,
and the spec the commands print and record says so (cli.common.resolve_rider_params)."""

from __future__ import annotations

from pathlib import Path

from ebike_ocp.cli.common import resolve_rider_params


def test_a_parameter_files_own_rider_stands(tmp_path: Path) -> None:
    paper = tmp_path / "strong_paper_rider.toml"
    paper.write_text("[rider]\nmvc_n = 1100.0\n")
    params, spec = resolve_rider_params(paper, None)
    assert params.rider.mvc_n == 1100.0
    assert spec.model == "force-fatigue" and spec.force_fatigue == params.rider
    assert spec.cp is None and spec.apply(params) == params
    assert str(paper) in spec.name and str(paper) in spec.sources["all"]

    cp = tmp_path / "cp_rider.toml"
    cp.write_text('[rider]\nmodel = "critical-power"\ncp_w = 280.0\nw_prime_j = 18000.0\n')
    params, spec = resolve_rider_params(cp, None)
    assert params.rider.cp_w == 280.0
    assert spec.model == "critical-power" and spec.cp == params.rider
    assert spec.force_fatigue is None and spec.apply(params) == params
    assert "CP 280 W" in spec.headline()
