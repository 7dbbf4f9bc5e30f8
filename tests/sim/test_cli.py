"""The simulate and compare commands."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from ebike_ocp.cli import main


def test_simulate_writes_outputs(tmp_path):
    out = tmp_path / "agg"
    assert main(["simulate", "mt-tam-climb", "--strategy", "aggressive", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "finished" and summary["strategy"] == "aggressive"
    assert {"stops", "rest_time_s", "travel_time_s", "final_soc"} <= set(summary)
    assert (out / "plan.png").stat().st_size > 0
    assert len(pd.read_csv(out / "plan.csv")) > 100


@pytest.mark.parametrize(
    "args",
    [
        ["simulate", "mt-tam-climb", "--strategy", "nonsense"],
        ["simulate", "mt-tam-climb", "--strategy", "plan"],
        ["simulate", "mt-tam-climb", "--strategy", "plan", "--plan", "/nonexistent/dir"],
        ["simulate", "mt-tam-climb", "--drivetrain", "belt"],
        ["simulate", "no-such-route"],
        ["compare", "mt-tam-climb", "--dx", "0"],
        ["compare", "mt-tam-climb", "--workers", "-1"],
    ],
)
def test_bad_input_exit_2(args, tmp_path, capsys):
    assert main([*args, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:")


def test_simulate_follows_a_plan(tmp_path, short_climb_csv):
    plan_dir = tmp_path / "opt"
    route = str(short_climb_csv)
    assert main(["optimize", route, "--out", str(plan_dir)]) == 0
    out = tmp_path / "follow"
    assert main(["simulate", route, "--strategy", "plan", "--plan", str(plan_dir),
                 "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    ref = json.loads((plan_dir / "summary.json").read_text())
    assert s["travel_time_s"] == pytest.approx(ref["travel_time_s"], rel=0.03)


@pytest.mark.slow
def test_compare_writes_table_and_figures(tmp_path):
    out = tmp_path / "cmp"
    assert main(["compare", "mt-tam-climb", "--out", str(out)]) == 0
    df = pd.read_csv(out / "comparison.csv")
    assert list(df.columns[:2]) == ["strategy", "label"] or "travel_time_s" in df.columns
    assert {"nlp", "nlp-follow", "even", "even-no-regen", "aggressive", "conservative"} == set(
        df["strategy"]
    )
    assert (df["worst_constraint_violation"] == 0).all()
    for name in df["strategy"]:
        assert (out / f"{name}.png").is_file()
    assert (out / "overlay.png").is_file()
    md = (out / "comparison.md").read_text()
    assert "| strategy |" in md
    assert md.splitlines()[0].endswith("; bike paper; goal fastest ride")  # issue 13, item 5


def test_simulate_says_when_the_drive_derated_the_assist(tmp_path, capsys,
                                                          short_climb_csv) -> None:
    """A drive that heats in 5 min (thermal time constant 300 s, 20 in the named set) on the
    climb's first 5 km at full assist: its windings pass the derate onset and the ride's
    output says so, with the summary's figures (the line ``mpc`` prints too); a cool ride
    prints none."""
    hot = tmp_path / "hot.toml"
    hot.write_text("[motor]\nthermal_time_constant_s = 300.0\n")
    args = ["simulate", str(short_climb_csv), "--ebike", "eu-pedelec", "--strategy",
            "aggressive"]
    assert main([*args, "--params", str(hot), "--out", str(tmp_path / "hot")]) == 0
    s = json.loads((tmp_path / "hot" / "summary.json").read_text())
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("motor heat:")]
    derated = s["counters"]["motor_derated_steps"]
    assert s["motor_heat"]["exceeds_derate"] and derated > 0 and len(lines) == 1
    assert f"{s['motor_temp_max_c']:.1f} degC at most" in lines[0]
    assert f"derated the assist on {derated} steps" in lines[0]
    assert main([*args, "--out", str(tmp_path / "cool")]) == 0
    cool = json.loads((tmp_path / "cool" / "summary.json").read_text())
    assert not cool["motor_heat"]["exceeds_derate"]
    assert "motor heat:" not in capsys.readouterr().out
