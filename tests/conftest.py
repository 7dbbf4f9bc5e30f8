"""Fixtures shared by the whole suite."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params
from ebike_ocp.routes import Route, load_route

# Property tests explore the same examples on every run, so CI is reproducible; set
# HYPOTHESIS_PROFILE=explore to search fresh random examples locally.
settings.register_profile("default", derandomize=True, deadline=None)
settings.register_profile("explore", derandomize=False, deadline=None, max_examples=200)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

REPO = Path(__file__).resolve().parents[1]

# The route cache (ebike_ocp.routes.cache) in a folder of the run's own, not the user's
# ~/.cache: the suite is hermetic, and every CLI the tests start inherits it.
if "EBIKE_OCP_CACHE_DIR" not in os.environ:
    import tempfile

    os.environ["EBIKE_OCP_CACHE_DIR"] = tempfile.mkdtemp(prefix="ebike-ocp-test-cache-")
# plan.png drawn in the test's own process (ebike_ocp.report.figure_process): whether a core
# is free would otherwise decide it, run by run; tests/report/test_figure_process.py turns the
# figure process on where it tests it.
os.environ.setdefault("EBIKE_OCP_FIGURE_PROCESS", "off")
SHARED_ROUTES = REPO.parent / "shared" / "routes"


@pytest.fixture(scope="session")
def paper_params() -> Params:
    return Params()


@pytest.fixture(scope="session")
def climb_route() -> Route:
    """The bundled 20 km Mt. Tam climb: short enough for fast tests, real GPS data."""
    return load_route("mt-tam-climb")


@pytest.fixture(scope="session")
def climb_result(climb_route: Route, paper_params: Params):
    """The paper's bicycle on the bundled climb at dx 125 m, refined, with its secondary solve:
    the plan that the NLP's tests (ocp/test_solve, test_along_road, test_checkers_reject_forgeries,
    test_budget_refined), the plan follower's (sim/test_follower) and the DP's comparison
    (dp/test_route) all use: one solve instead of one per module (SHARED_FIXTURE_GROUPS). Tests
    must not change it: they copy its table before forging a row."""
    return solve_route(climb_route, paper_params,
                       OcpSettings(dx_m=125.0, measure_secondary_cost=True))


SHORT_CLIMB_M = 5000.0


@pytest.fixture(scope="session")
def short_climb_csv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The first 5 km of the bundled climb (237 m to 457 m, real GPS rows) as a route file.

    For the tests of a command's plumbing (exit codes, what it prints and writes) and of
    behaviour that any climb shows: the climb's 20 km would only make them slower (a refined
    solve about 5 s instead of 40 s)."""
    text = (REPO / "routes" / "mt_tam_climb.csv").read_text()
    lines = text.splitlines()
    header = [line for line in lines if line.startswith("#")]
    body = [line for line in lines if not line.startswith("#")]
    rows = [r for r in body[1:] if float(r.split(",")[0]) <= SHORT_CLIMB_M]
    path = tmp_path_factory.mktemp("routes") / "mt_tam_climb_5k.csv"
    path.write_text("\n".join([*header, "# First 5 km only (tests/conftest.py).", body[0], *rows])
                    + "\n")
    return path


@pytest.fixture(scope="session")
def short_climb(short_climb_csv: Path) -> Route:
    """The first 5 km of the bundled climb as a Route (see ``short_climb_csv``)."""
    return load_route(short_climb_csv)


def pytest_configure(config: pytest.Config) -> None:
    """Byte-compile the package once, in the controller, before the workers start: where
    PYTHONDONTWRITEBYTECODE is set (as on the CI machines) nothing else writes the
    ``.pyc`` files, and every worker and every command a test starts (about a hundred) would
    compile the modules it imports again: about 0.3 s of CPU each."""
    if hasattr(config, "workerinput"):  # a pytest-xdist worker: the controller did it
        return
    import compileall

    compileall.compile_dir(REPO / "src" / "ebike_ocp", quiet=1)


#: Files whose tests share an expensive session fixture, each set run on one pytest-xdist
#: worker (its fixture then made once per run instead of once per worker: 3-6 s each).
SHARED_FIXTURE_GROUPS: dict[str, tuple[str, ...]] = {
    "climb_result": ("ocp/test_solve.py", "ocp/test_along_road.py",
                     "ocp/test_checkers_reject_forgeries.py", "ocp/test_budget_refined.py",
                     "sim/test_follower.py", "dp/test_route.py"),
    "climb_plan_dir": ("export/test_decode.py", "export/test_cli_export.py",
                       "export/test_page.py", "export/test_cues.py"),
    "hilly_dp": ("dp/test_plan_invariants.py", "dp/test_table.py"),
    "short_plan_dir": ("ride/test_review.py", "ride/test_replan.py"),
}
_GROUP_OF_FILE = {f"tests/{f}": g for g, files in SHARED_FIXTURE_GROUPS.items() for f in files}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Every test in an xdist group (``--dist loadgroup``, pyproject.toml): its file's, or
    its file's set's in SHARED_FIXTURE_GROUPS."""
    for item in items:
        path = item.nodeid.split("::", 1)[0]
        item.add_marker(pytest.mark.xdist_group(_GROUP_OF_FILE.get(path, path)))
