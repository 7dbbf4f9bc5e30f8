"""One way of writing units across commands (durations h:mm:ss), and ``params`` starting its
template from the chosen rider and bike."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import pytest

from ebike_ocp.cli import main
from ebike_ocp.cli.sweep_cmd import _progress_line
from ebike_ocp.params import load_params
from ebike_ocp.report.comparison import comparison_markdown


def test_params_template_is_the_chosen_rider_on_the_chosen_bike(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "p.toml"
    assert main(["params", "--rider", "trained-amateur", "--ebike", "eu-pedelec", "--out",
                 str(out)]) == 0
    text = out.read_text()
    assert 'model = "critical-power"' in text and "cp_w = 260.0" in text
    p = load_params(out)  # the template loads back as that rider on that bike
    # (the ignore below: p.rider is a RiderParameters: this file's rider is a CpRider)
    assert p.rider.cp_w == 260.0 and p.battery.capacity_ah == 13.4  # type: ignore[attr-defined]
    # (the ignore below: p.motor is a MotorParameters: the e-bike's is a Motor)
    assert p.motor.assist_cutoff_kmh == 25.0  # type: ignore[attr-defined]
    capsys.readouterr()


def test_params_template_gives_the_chosen_riders_own_sources(
        capsys: pytest.CaptureFixture[str]) -> None:
    """The elite's figures with the elite's sources, not the trained amateur's defaults'."""
    assert main(["params", "--rider", "elite"]) == 0
    rider = capsys.readouterr().out.split("[rider]")[1].split("\n[")[0]
    cp_line = next(line for line in rider.splitlines() if line.startswith("cp_w"))
    assert cp_line.startswith("cp_w = 400.0") and "Leo et al. 2022" in cp_line
    assert "trained-amateur" not in rider
    assert "late_decline_w = 124.0  # assumption: the late drop B = 0.31 x CP" in rider
    assert main(["params", "--rider", "paper"]) == 0
    assert "cp_w" not in capsys.readouterr().out
    assert main(["params", "--rider", "nobody"]) == 2


def test_durations_are_h_mm_ss_everywhere() -> None:
    df = pd.DataFrame([{
        "strategy": "nlp", "label": "NLP", "travel_time_s": 3 * 3600 + 61.4,
        "avg_speed_kmh": 20.0, "battery_energy_wh": 200.0, "rider_work_wh": 400.0,
        "stops": 1, "rest_time_s": 95.0, "final_soc": 0.05, "clipped_steps": 0,
        "status": "locally_optimal"}])
    md = comparison_markdown(df, reference="nlp")
    assert "travel time (h:mm:ss)" in md and "| 3:01:01 |" in md and "| 0:01:35 |" in md
    case = SimpleNamespace(override={"battery.capacity_ah": 4.8},
                           route=SimpleNamespace(name="r"), method=SimpleNamespace(name="nlp"))
    line = _progress_line(1, 2, case, {"status": "ok", "travel_time_s": 1842.0})
    assert line.endswith("ok 0:30:42")
