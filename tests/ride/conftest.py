"""Synthetic rides of known drag over a real road: part of the bundled century, ridden with
the project's model (ebike_ocp.ride.synthetic) and written as GPX files with power."""

from __future__ import annotations

from pathlib import Path

import pytest

from ebike_ocp.params import Params, load_params
from ebike_ocp.ride.fit_drag import params_for_mass, with_drag
from ebike_ocp.ride.synthetic import simulate_ride, write_ride_gpx
from ebike_ocp.routes import Route, load_route

MASS_KG = 85.0
#: km 10-40 of the century: a climb, a descent with braking, rolling roads.
START_M, END_M = 10000.0, 40000.0


@pytest.fixture(scope="session")
def century_route() -> Route:
    return load_route("mt-tam-century")


def ride_file(route: Route, tmp: Path, cda_m2: float, crr: float, *, power: bool = True,
              headwind=None, name: str = "ride.gpx") -> Path:
    truth = with_drag(params_for_mass(load_params(), MASS_KG), cda_m2, crr)
    ride = simulate_ride(route, truth, START_M, END_M, headwind=headwind)
    return write_ride_gpx(ride, tmp / name, with_power=power)


@pytest.fixture(scope="session")
def paper() -> Params:
    return load_params()


@pytest.fixture(scope="session")
def short_plan_dir(tmp_path_factory: pytest.TempPathFactory, short_climb_csv: Path) -> Path:
    """The first 5 km of the bundled climb planned by the command line (plan.csv, track.csv)."""
    from ebike_ocp.cli import main

    out = tmp_path_factory.mktemp("short_plan") / "plan"
    assert main(["optimize", str(short_climb_csv), "--dx", "250", "--out", str(out)]) == 0
    return out
