"""The readers and load_route on small hand-written files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ebike_ocp.errors import InputError
from ebike_ocp.routes import load_route
from ebike_ocp.routes.geo import haversine_m

GPX_HEAD = '<?xml version="1.0"?>\n<gpx version="1.1" xmlns="http://www.topografix.com/GPX/1/1">'


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _trkpts(lats: list[float], eles: list[float | None], lon: float = 8.0) -> str:
    out = []
    for lat, ele in zip(lats, eles, strict=True):
        inner = f"<ele>{ele}</ele>" if ele is not None else ""
        out.append(f'<trkpt lat="{lat}" lon="{lon}">{inner}</trkpt>')
    return "".join(out)


def test_csv_distance_elevation(tmp_path: Path) -> None:
    path = _write(tmp_path, "r.csv", "distance_m,elevation_m\n0,100\n500,125\n1000,150\n")
    r = load_route(path, smoothing_window_m=0.0)
    assert r.total_distance_m == 1000.0
    assert r.climbing_m == pytest.approx(50.0)
    assert any("north" in n for n in r.notes)


def test_csv_distance_km_and_comments(tmp_path: Path) -> None:
    text = "# a comment\nDistance_km ; Elevation_m\n0;10\n1.5;40\n"
    r = load_route(_write(tmp_path, "r.csv", text), smoothing_window_m=0.0)
    assert r.total_distance_m == 1500.0
    assert r.max_grade() == pytest.approx(0.02)


def test_csv_lat_lon_ele(tmp_path: Path) -> None:
    text = "latitude,longitude,elevation_m\n45.0,7.0,0\n45.001,7.0,5\n45.002,7.0,10\n"
    r = load_route(_write(tmp_path, "r.csv", text), smoothing_window_m=0.0)
    assert r.total_distance_m == pytest.approx(float(haversine_m(45.0, 7.0, 45.002, 7.0)))
    np.testing.assert_allclose(r.heading_rad, 0.0, atol=1e-9)  # due north


def test_csv_distance_and_positions_uses_distance_column(tmp_path: Path) -> None:
    text = "distance_m,lat,lon,elevation_m\n0,45.0,7.0,0\n120,45.0,7.001,1\n240,45.0,7.002,2\n"
    r = load_route(_write(tmp_path, "r.csv", text))
    assert r.total_distance_m == 240.0
    np.testing.assert_allclose(r.heading_rad, np.pi / 2, atol=1e-3)  # due east


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("distance_m,elevation_m\n0,1\n10,nan\n", "line 3: elevation_m is 'nan'"),
        ("distance_m,elevation_m\n0,1\n10,abc\n", "line 3: elevation_m is not a number"),
        ("distance_m,elevation_m\n0,1\n10,\n", "line 3: elevation_m is not a number"),
        ("distance_m,elevation_m\n0,1\n10,2\n10,3\n", "line 4: distance_m 10 does not increase"),
        ("distance_m,elevation_m\n0,1\n10,2\n5,3\n", "line 4: distance_m 5 does not increase"),
        ("distance_m,elevation_m\n0,1\n10\n", "line 3: missing elevation_m"),
        ("distance_m,speed\n0,1\n10,2\n", "has no elevation data"),
        ("elevation_m,foo\n0,1\n10,2\n", "needs a distance_m or distance_km column"),
        ("distance_m,elevation_m\n0,1\n", "fewer than two data rows"),
        ("", "empty CSV"),
        ("lat,lon,ele\n95,7,1\n45,7,2\n", "line 2: lat 95 is outside"),
    ],
)
def test_csv_refusals(tmp_path: Path, text: str, match: str) -> None:
    path = _write(tmp_path, "bad.csv", text)
    with pytest.raises(InputError, match=match) as info:
        load_route(path)
    assert str(path) in str(info.value)
    assert "\n" not in str(info.value)


def test_gpx_route_points_when_no_track(tmp_path: Path) -> None:
    rte = "".join(f'<rtept lat="{45 + i * 0.001}" lon="8"><ele>{i}</ele></rtept>' for i in range(5))
    r = load_route(_write(tmp_path, "r.gpx", f"{GPX_HEAD}<rte>{rte}</rte></gpx>"))
    assert r.total_distance_m == pytest.approx(4 * 111.195, rel=1e-3)
    assert any("route" in n for n in r.notes)


def test_gpx_missing_elevation_interpolated(tmp_path: Path) -> None:
    lats = [45 + i * 0.001 for i in range(5)]
    pts = _trkpts(lats, [0.0, None, 20.0, None, 40.0])
    r = load_route(_write(tmp_path, "r.gpx", f"{GPX_HEAD}<trk><trkseg>{pts}</trkseg></trk></gpx>"),
                   smoothing_window_m=0.0)
    assert any("interpolated 2 points" in n for n in r.notes)
    assert r.climbing_m == pytest.approx(40.0)


def test_gpx_too_few_elevations_refused(tmp_path: Path) -> None:
    lats = [45 + i * 0.001 for i in range(5)]
    pts = _trkpts(lats, [0.0, None, None, None, 40.0])
    path = _write(tmp_path, "r.gpx", f"{GPX_HEAD}<trk><trkseg>{pts}</trkseg></trk></gpx>")
    with pytest.raises(InputError, match="only 2 of 5 points have an elevation"):
        load_route(path)


def test_gpx_duplicates_dropped_and_spike_removed(tmp_path: Path) -> None:
    lats = [45 + i * 0.0001 for i in range(30)]  # 11 m apart
    eles: list[float | None] = [100.0 + 0.5 * i for i in range(30)]
    eles[15] = 160.0  # a 50 m spike
    pts = _trkpts([*lats[:10], lats[9], *lats[10:]], [*eles[:10], eles[9], *eles[10:]])
    r = load_route(_write(tmp_path, "r.gpx", f"{GPX_HEAD}<trk><trkseg>{pts}</trkseg></trk></gpx>"))
    assert any("dropped 1 point" in n for n in r.notes)
    assert any("spike" in n for n in r.notes)
    assert r.max_grade(50.0) < 0.1


def test_tcx(tmp_path: Path) -> None:
    tps = "".join(
        f"<Trackpoint><Position><LatitudeDegrees>{45 + i * 0.001}</LatitudeDegrees>"
        f"<LongitudeDegrees>8</LongitudeDegrees></Position>"
        f"<AltitudeMeters>{10 * i}</AltitudeMeters><DistanceMeters>{111 * i}</DistanceMeters>"
        "</Trackpoint>"
        for i in range(6)
    )
    text = (
        '<?xml version="1.0"?><TrainingCenterDatabase '
        'xmlns="http://www.garmin.com/xmlschemas/TrainingCenterDatabase/v2"><Activities>'
        f'<Activity Sport="Biking"><Lap><Track>{tps}</Track></Lap></Activity>'
        "</Activities></TrainingCenterDatabase>"
    )
    r = load_route(_write(tmp_path, "r.tcx", text), smoothing_window_m=0.0)
    assert r.total_distance_m == pytest.approx(5 * 111.195, rel=1e-3)
    assert r.climbing_m == pytest.approx(50.0)


def test_tcx_malformed(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="malformed TCX"):
        load_route(_write(tmp_path, "r.tcx", "<TrainingCenterDatabase><Activities>"))


def test_unsupported_suffix_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"supported: \.csv, \.fit, \.gpx, \.tcx"):
        load_route(_write(tmp_path, "r.kml", "<kml/>"))
    with pytest.raises(InputError, match="no such file"):
        load_route(tmp_path / "nothing.gpx")
    with pytest.raises(InputError, match="is not a file"):
        load_route(tmp_path)


def test_bad_parameters(tmp_path: Path) -> None:
    path = _write(tmp_path, "r.csv", "distance_m,elevation_m\n0,1\n10,2\n")
    with pytest.raises(InputError, match="step"):
        load_route(path, step_m=0.0)
    with pytest.raises(InputError, match="smoothing"):
        load_route(path, smoothing_window_m=-1.0)


def test_binary_garbage_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "r.gpx"
    path.write_bytes(b"\xff\xfe\x00\x81garbage")
    with pytest.raises(InputError):
        load_route(path)
    fit = tmp_path / "r.fit"
    fit.write_bytes(b"not a fit file at all")
    with pytest.raises(InputError, match="FIT"):
        load_route(fit)
