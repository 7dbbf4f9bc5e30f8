"""The dp and validate commands."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ebike_ocp.cli import main
from ebike_ocp.dp import DPTable


@pytest.fixture
def route_csv(tmp_path):
    path = tmp_path / "r.csv"
    x = np.linspace(0, 2000, 21)
    z = 30 * np.sin(x / 400.0)
    rows = "\n".join(f"{a},{b}" for a, b in zip(x, z, strict=True))
    path.write_text("distance_m,elevation_m\n" + rows)
    return path


def test_dp_command(route_csv, tmp_path):
    out = tmp_path / "out"
    rc = main(["dp", str(route_csv), "--dv", "0.88", "--dsof", "0.084", "--dsoc", "0.048",
               "--out", str(out), "--save-table", str(out / "table.npz")])
    assert rc == 0
    for name in ("plan.csv", "summary.json", "plan.png", "table.npz"):
        assert (out / name).is_file()
    s = json.loads((out / "summary.json").read_text())
    assert s["method"] == "dp" and s["travel_time_s"] > 0
    assert DPTable.load(out / "table.npz").n_segments == s["n_intervals"]


def test_dp_command_bad_input(route_csv, tmp_path):
    assert main(["dp", str(route_csv), "--dv", "-1", "--out", str(tmp_path)]) == 2
    assert main(["dp", str(tmp_path / "nope.gpx"), "--out", str(tmp_path)]) == 2


def test_validation_report_small(route_csv, params, tmp_path):
    from ebike_ocp.report.validation import write_validation
    from ebike_ocp.routes import load_route
    from ebike_ocp.studies.validation import run_validation

    route = load_route(route_csv)
    v = run_validation(route, params,
                       dp_grids=(("coarse", 1.3, 0.125, 0.1), ("paper", 0.88, 0.084, 0.048)),
                       nlp_dx=(250.0, 125.0))
    paths = write_validation(v, tmp_path / "val", fig_dir="fig")
    md = paths["report.md"].read_text()
    assert "grid convergence" in md and "mesh refinement" in md and "re-integration" in md
    assert "Bike **paper**; goal fastest ride (both methods)." in md  # issue 13, item 5
    # the NLP's mesh as it was: its first mesh's intervals, not a nominal "dx 125 m"
    first = v.nlp.summary["mesh_refinement"][0]["n_intervals"]
    assert f"the NLP on a first mesh of {first:,} intervals" in md
    # the NLP's solve time of all its passes, as optimize prints it (was its last pass's)
    total = v.nlp.summary["solve_time_total_s"]
    assert f"| solve time (s) | {total:.2f} |" in md
    html = paths["report.html"].read_text()
    assert "data:image/png;base64," in html and 'src="fig/' not in html
    assert (tmp_path / "val" / "fig" / "trajectories.png").is_file()


@pytest.mark.slow
def test_validate_command(tmp_path):
    assert main(["validate", "mt-tam-climb", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "report.html").is_file()


def test_validation_says_plainly_whether_the_dp_beats_the_nlp():
    """The verdict: 'NOT the best plan' when the DP is faster than the NLP by more than its
    grid error (the change between its two finest grids), 'locally optimal' otherwise."""
    from ebike_ocp.plan.results import Validation
    from ebike_ocp.studies.validation import grid_error, optimality_verdict

    def val(gap: float) -> Validation:
        rows = [{"travel_time_s": 1000.0, "gap_integrated": gap + 0.004},
                {"travel_time_s": 996.0, "gap_integrated": gap}]
        # (the ignore below: a Validation with only what the report reads (None for the plans))
        return Validation("r", 1.0, 1.0, None, None, rows, [], {}, {})  # type: ignore[arg-type]

    assert grid_error(val(0.0).dp_rows) == pytest.approx(4.0 / 996.0)
    beaten = optimality_verdict(val(-0.01))
    assert "beats the NLP by 1.00 %" in beaten and "NOT the best plan" in beaten
    within = optimality_verdict(val(-0.002))  # faster, but within the grid error
    assert "does not beat the NLP beyond its grid error" in within
    assert "locally optimal" in within
    assert "locally optimal" in optimality_verdict(val(0.02))
    # a DP plan whose independent ride does not reproduce it gives no verdict either way
    broken = val(-0.02)
    broken.checks["DP"] = {"travel_time_rel_error": 2.74, "plan_travel_time_s": 3615.0,
                           "integrated_travel_time_s": 13519.2}
    says = optimality_verdict(broken)
    assert says.startswith("No verdict") and "NOT the best plan" not in says
    held = val(-0.01)
    held.checks["DP"] = {"travel_time_rel_error": 0.0007, "plan_travel_time_s": 1.0,
                         "integrated_travel_time_s": 1.0}
    assert "NOT the best plan" in optimality_verdict(held)


@pytest.mark.parametrize(("table", "says"), [
    ("plan.csv", "would overwrite the result's own plan.csv"),
    (".", "is the --out folder"),
])
def test_a_table_that_would_take_a_result_file_is_refused_before_any_work(
        route_csv, tmp_path, capsys, table, says) -> None:
    out = tmp_path / "out"
    rc = main(["dp", str(route_csv), "--dv", "0.88", "--dsof", "0.084", "--dsoc", "0.048",
               "--out", str(out), "--save-table", str(out / table)])
    assert rc == 2
    assert says in capsys.readouterr().err
    assert not out.exists()  # nothing written (nor solved: the check comes first)


def test_the_commit_refuses_an_extra_onto_one_of_the_sets_files(tmp_path) -> None:
    from ebike_ocp.errors import InputError
    from ebike_ocp.io.atomic import result_set

    out = tmp_path / "out"
    with pytest.raises(InputError, match=r"would overwrite the result's own cues\.csv"), \
            result_set(out, extras={"table": out / "cues.csv"},
                       extra_options={"table": "--save-table"}) as rs:
        (rs.dir / "cues.csv").write_text("a cue sheet\n")  # a name the command did not declare
        rs.extra("table").write_bytes(b"PK")
    assert not out.exists()
