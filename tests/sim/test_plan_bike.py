"""``simulate --strategy plan`` rides a plan on the bike and rider it was made for (its
summary.json ``params`` and ``rider``), says so in its first lines, says on stderr when told
to ride it on another (a what-if), and refuses up front, nothing on stdout, a plan whose
assist modes the bike given has not (cli/plan_inputs.py, plan/made_with.py)."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest

from ebike_ocp.cli import main
from ebike_ocp.errors import InputError
from ebike_ocp.io.json_text import json_text
from ebike_ocp.params import Params, load_params, with_ebike
from ebike_ocp.params.riders import load_rider
from ebike_ocp.plan.made_with import changed, recorded_params, recorded_rider


@pytest.fixture(scope="module")
def plans(short_climb_csv: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The 5-km climb planned on the US class-2 bike (no modes) and on the EU pedelec (the
    plan sets its assist modes)."""
    tmp = tmp_path_factory.mktemp("plans")
    out = {}
    for bike in ("us-class-2", "eu-pedelec"):
        out[bike] = tmp / bike
        assert main(["optimize", str(short_climb_csv), "--ebike", bike, "--dx", "250", "-q",
                     "--out", str(out[bike])]) == 0
    return out


def ride(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, list[str], str]:
    rc = main(["simulate", *args])
    out, err = capsys.readouterr()
    return rc, out.splitlines(), err


def test_a_plan_is_ridden_on_its_own_bike_and_rider(plans, short_climb_csv: Path,
                                                     tmp_path: Path, capsys) -> None:
    out = tmp_path / "s"
    rc, lines, err = ride([str(short_climb_csv), "--strategy", "plan", "--plan",
                           str(plans["us-class-2"]), "--out", str(out)], capsys)
    assert rc == 0 and err == ""
    assert lines[0].startswith("bike us-class-2: assist to 32.19 km/h")
    assert lines[2].startswith("rider: trained-amateur")
    assert lines[3] == "ridden on the plan's bike, rider and other parameters (its summary.json)"
    s = json.loads((out / "summary.json").read_text())
    made = json.loads((plans["us-class-2"] / "summary.json").read_text())
    assert s["ebike"]["name"] == "us-class-2" and s["rider"]["name"] == "trained-amateur"
    assert s["params"] == made["params"]
    # on its bike the ride keeps to the plan (on the paper's it took 43 % longer)
    assert s["travel_time_s"] == pytest.approx(made["travel_time_s"], rel=0.03)


def test_another_bike_given_is_ridden_and_said_on_stderr(plans, short_climb_csv: Path,
                                                          tmp_path: Path, capsys) -> None:
    rc, lines, err = ride([str(short_climb_csv), "--strategy", "plan", "--plan",
                           str(plans["us-class-2"]), "--ebike", "paper", "--rider", "elite",
                           "--out", str(tmp_path / "s")], capsys)
    assert rc == 0 and lines[0].startswith("bike paper:") and lines[2].startswith("rider: elite")
    assert lines[3] == ("ridden on the plan's other parameters (its summary.json); the bike of "
                        "--ebike and the rider of --rider")
    assert err.count("\n") == 1, err
    assert (f"the plan in {plans['us-class-2']} was made for bike us-class-2 and rider "
            "trained-amateur; riding it on bike paper and by rider elite, as asked") in err


def test_the_same_bike_given_says_nothing(plans, short_climb_csv: Path, tmp_path: Path,
                                          capsys) -> None:
    rc, lines, err = ride([str(short_climb_csv), "--strategy", "plan", "--plan",
                           str(plans["us-class-2"]), "--ebike", "us-class-2",
                           "--out", str(tmp_path / "s")], capsys)
    assert rc == 0 and err == ""
    assert lines[3] == ("ridden on the plan's rider and other parameters (its summary.json); "
                        "the bike of --ebike")


def test_params_given_apply_to_the_plans_own(plans, short_climb_csv: Path, tmp_path: Path,
                                             capsys) -> None:
    wind = tmp_path / "wind.toml"
    wind.write_text("[environment]\nwind_speed_mps = 3.0\n")
    out = tmp_path / "s"
    rc, lines, err = ride([str(short_climb_csv), "--strategy", "plan", "--plan",
                           str(plans["us-class-2"]), "--params", str(wind), "--out", str(out)],
                          capsys)
    assert rc == 0 and lines[0].startswith("bike us-class-2:")
    assert "made with other parameters; riding it with environment.wind_speed_mps changed" in err
    s = json.loads((out / "summary.json").read_text())
    assert s["params"]["environment"]["wind_speed_mps"] == 3.0
    assert s["params"]["motor"]["p_motoring_max_w"] == 750.0  # the plan's bike, not the paper's


def test_a_plan_the_bike_cannot_ride_is_refused_before_the_header(
        plans, short_climb_csv: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "s"
    rc, lines, err = ride([str(short_climb_csv), "--strategy", "plan", "--plan",
                           str(plans["eu-pedelec"]), "--ebike", "us-class-2", "--out", str(out)],
                          capsys)
    assert rc == 2 and lines == [], lines
    assert err.startswith("error: the plan's assist modes ") and err.count("\n") == 1, err
    assert "not modes of bike us-class-2" in err and "made for bike eu-pedelec" in err
    assert not out.exists()


def test_a_plan_of_another_length_is_refused_before_the_header(plans, tmp_path: Path,
                                                                capsys) -> None:
    rc, lines, err = ride(["mt-tam-climb", "--strategy", "plan", "--plan",
                           str(plans["us-class-2"]), "--out", str(tmp_path / "s")], capsys)
    assert rc == 2 and lines == [] and "ride it on the route it was made for" in err


@pytest.mark.parametrize("args", [["--strategy", "plan"], ["--strategy", "even", "--plan", "P"]])
def test_a_strategy_without_its_plan_is_refused_before_the_header(
        args: list[str], plans, short_climb_csv: Path, tmp_path: Path, capsys) -> None:
    args = [str(plans["us-class-2"]) if a == "P" else a for a in args]
    rc, lines, err = ride([str(short_climb_csv), *args, "--out", str(tmp_path / "s")], capsys)
    assert rc == 2 and lines == [] and err.count("\n") == 1, err


def test_a_plan_without_records_is_ridden_as_before(plans, short_climb_csv: Path,
                                                    tmp_path: Path, capsys) -> None:
    old = tmp_path / "old"
    shutil.copytree(plans["us-class-2"], old)
    s = json.loads((old / "summary.json").read_text())
    for key in ("params", "rider", "ebike"):
        del s[key]
    (old / "summary.json").write_text(json.dumps(s))
    rc, lines, err = ride([str(short_climb_csv), "--strategy", "plan", "--plan", str(old),
                           "--out", str(tmp_path / "s")], capsys)
    assert rc == 0 and err == ""
    assert lines[0].startswith("bike paper:") and not lines[3].startswith("ridden on")


def test_unreadable_records_are_said_and_ridden_as_before(plans, short_climb_csv: Path,
                                                          tmp_path: Path, capsys) -> None:
    old = tmp_path / "old"
    shutil.copytree(plans["us-class-2"], old)
    s = json.loads((old / "summary.json").read_text())
    s["params"]["motor"]["a_removed_field"] = 1.0
    (old / "summary.json").write_text(json.dumps(s))
    rc, lines, err = ride([str(short_climb_csv), "--strategy", "plan", "--plan", str(old),
                           "--out", str(tmp_path / "s")], capsys)
    assert rc == 0 and lines[0].startswith("bike paper:")
    assert "its summary.json params cannot be read (unknown parameter motor.a_removed_field)" \
        in err and err.count("\n") == 1


@pytest.mark.parametrize("bike", ["paper", "eu-pedelec", "us-class-2", "s-pedelec"])
def test_recorded_params_read_back_what_was_written(bike: str) -> None:
    p = load_rider("elite").apply(with_ebike(Params(), bike))
    summary = {"params": json.loads(json_text(p.to_dict())), "rider": {"name": "elite"}}
    assert recorded_params(summary) == p  # the nulls of absent limits read back as inf
    assert math.isinf(p.limits.rider_step_max_w)
    assert recorded_rider(summary, p).name == "elite"
    assert recorded_params({}) is None
    with pytest.raises(InputError, match="params cannot be read"):
        recorded_params({"params": {"nonsense": {}}})


def test_changed_sorts_the_differences_by_part() -> None:
    made = with_ebike(Params(), "us-class-2")
    assert changed(made, made) == {"bike": [], "rider": [], "other": []}
    other = load_params(None, base=with_ebike(Params(), "paper")).replace(
        environment={"wind_speed_mps": 2.0}, rider={"mass_kg": 70.0})
    diff = changed(made, other)
    assert "ebike" in diff["bike"] and "motor.p_motoring_max_w" in diff["bike"]
    assert diff["rider"] == ["rider.mass_kg"]
    assert diff["other"] == ["environment.wind_speed_mps"]
