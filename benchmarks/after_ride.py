"""Measure: the figures of docs/after-ride.md, with the three after-the-ride commands on real
and synthetic files.

1. ``bike fit``: synthetic rides of known CdA and Crr over km 10-40 of the century (the
   project's model, ``ebike_ocp.ride.synthetic``, written as GPX with power), and the field
   file with a power meter (``tests/riders/data/p_edge810_vector_power_78min.fit``).
2. ``review``: the century planned by ``optimize`` (or ``--plan DIR``), against the recorded
   century ``routes/mt_tam_century_2014.gpx``; the page's screenshot in headless Chromium.
3. ``optimize --from-ride``: the first 80 km of the recorded century (no power: the rider
   fresh), of a synthetic ride of the century with power (SOF from its power), and of the
   plan itself (``ride_of_plan``: its rest must come back), SOC the century plan's at km 80.

Writes the ride files, outputs and figures into ``--out`` (default a temporary folder);
``--docs DIR`` copies the figures there. Run:
``python benchmarks/after_ride.py [--plan DIR] [--out DIR] [--docs docs/after-ride]``.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import json
import shutil
import tempfile
from pathlib import Path

import gpxpy
import numpy as np
import pandas as pd

from ebike_ocp.cli import main as cli
from ebike_ocp.params import load_params
from ebike_ocp.ride.align import align_ride
from ebike_ocp.ride.fit_drag import fit_drag, params_for_mass, with_drag
from ebike_ocp.ride.recording import read_recording
from ebike_ocp.ride.synthetic import (
    SyntheticRide,
    climbed_elevation_m,
    ride_of_plan,
    simulate_ride,
    write_ride_fit,
    write_ride_gpx,
)
from ebike_ocp.routes import load_route

REPO = Path(__file__).resolve().parents[1]
CENTURY_GPX = REPO / "routes" / "mt_tam_century_2014.gpx"
FIELD = REPO / "tests" / "riders" / "data" / "p_edge810_vector_power_78min.fit"
MASS_KG = 85.0
PARTIAL_M = 80000.0


def run(args: list[str]) -> tuple[int, str]:
    """One command line; its exit code and what it printed."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = cli(args)
    print("$ ebike-ocp " + " ".join(args))
    print(buf.getvalue().rstrip())
    return code, buf.getvalue()


def cut_gpx(src: Path, dst: Path, to_m: float) -> float:
    """The points of ``src`` until the ride reaches ``to_m`` along the century; the time
    reached, s."""
    route = load_route("mt-tam-century")
    rec = read_recording(src)
    al = align_ride(route.distance_m, route.lat_deg, route.lon_deg, rec.time_s, rec.lat_deg,
                    rec.lon_deg)
    t_end = float(rec.time_s[int(np.argmax(al.route_m >= to_m))])
    gpx = gpxpy.parse(src.read_text())
    t0 = min(p.time for tr in gpx.tracks for sg in tr.segments for p in sg.points if p.time)
    for track in gpx.tracks:
        for seg in track.segments:
            seg.points = [p for p in seg.points
                          if p.time is not None and (p.time - t0).total_seconds() <= t_end]
    dst.write_text(gpx.to_xml())
    return t_end


def screenshot(html: Path, png: Path) -> None:
    from ebike_ocp.export.browser import chromium_page

    with chromium_page(1420, 1000) as (page, errors):
        page.goto(html.resolve().as_uri())
        page.wait_for_load_state("load")
        page.screenshot(path=str(png), full_page=True)
        assert errors == [], errors


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--plan", type=Path, help="a plan of the century (default: solve it)")
    ap.add_argument("--out", type=Path, help="folder for everything (default: temporary)")
    ap.add_argument("--docs", type=Path, help="copy the figures here")
    a = ap.parse_args()
    out = a.out or Path(tempfile.mkdtemp(prefix="after_ride_"))
    out.mkdir(parents=True, exist_ok=True)
    century = load_route("mt-tam-century")
    paper = load_params()

    print("## 1. bike fit")
    for cda, crr in ((0.32, 0.0045), (0.25, 0.003), (0.40, 0.006)):
        truth = with_drag(params_for_mass(paper, MASS_KG), cda, crr)
        ride = simulate_ride(century, truth, 10000.0, 40000.0)
        path = write_ride_gpx(ride, out / f"synthetic_cda{cda}_crr{crr}.gpx")
        _, text = run(["bike", "fit", str(path), "--mass", str(MASS_KG), "--json"])
        d = json.loads(text)
        err_cda, err_crr = 100 * (d["cda_m2"] / cda - 1), 100 * (d["crr"] / crr - 1)
        print(f"truth CdA {cda} Crr {crr}: CdA {d['cda_m2']:.4f} ({err_cda:+.1f} %), "
              f"Crr {d['crr']:.5f} ({err_crr:+.1f} %)")
    # the bias, one change at a time (docs/after-ride.md): true speed, no braking, a finer
    # simulation step, the elevation the model's rider climbed
    truth = with_drag(params_for_mass(paper, MASS_KG), 0.32, 0.0045)
    variants = {
        "FIT, true speed": simulate_ride(century, truth, 10000.0, 40000.0),
        "FIT, no braking": simulate_ride(century, truth, 10000.0, 40000.0, v_brake_mps=30.0),
    }
    fine = simulate_ride(century, truth, 10000.0, 40000.0, v_brake_mps=30.0, dt_s=0.25)
    n = fine.time_s.size // 4
    variants["FIT, no braking, 0.25-s step"] = SyntheticRide(**{
        **{f: getattr(fine, f)[: 4 * n : 4] for f in SyntheticRide.__dataclass_fields__},
        "p_rider_w": fine.p_rider_w[: 4 * n].reshape(n, 4).mean(axis=1)})
    ride = variants["FIT, no braking"]
    variants["FIT, no braking, climbed elevation"] = dataclasses.replace(
        ride, elevation_m=climbed_elevation_m(century, ride, truth))
    for label, ride in variants.items():
        rec = read_recording(write_ride_fit(ride, out / "variant.fit"))
        f = fit_drag([rec], MASS_KG, paper)
        print(f"{label}: CdA {100 * (f.cda.value / 0.32 - 1):+.2f} % (95 % {f.cda.ci95[0]:.4f} .. "
              f"{f.cda.ci95[1]:.4f}), Crr {100 * (f.crr.value / 0.0045 - 1):+.2f} %")
    run(["bike", "fit", str(out / "synthetic_cda0.32_crr0.0045.gpx"), "--mass", str(MASS_KG),
         "--out", str(out / "synthetic_fit.toml")])
    run(["bike", "fit", str(FIELD), "--mass", str(MASS_KG), "--out", str(out / "field.toml")])

    print("## 2. review")
    plan = a.plan
    if plan is None:
        plan = out / "century"
        run(["optimize", "--out", str(plan)])
    run(["review", str(plan), str(CENTURY_GPX), "--out", str(out / "review")])
    screenshot(out / "review" / "review.html", out / "review.png")

    print("## 3. optimize --from-ride")
    soc = float(np.interp(PARTIAL_M, *pd.read_csv(plan / "plan.csv")[["distance_m", "soc"]]
                          .to_numpy().T))
    t_cut = cut_gpx(CENTURY_GPX, out / "century_first80km.gpx", PARTIAL_M)
    print(f"the recorded century reaches km {PARTIAL_M / 1000:.0f} at {t_cut:.0f} s; "
          f"the plan's SOC there {soc:.3f}")
    synthetic = simulate_ride(century, params_for_mass(paper, MASS_KG), 0.0, PARTIAL_M)
    write_ride_gpx(synthetic, out / "synthetic_first80km.gpx")
    for name in ("century_first80km", "synthetic_first80km"):
        run(["optimize", "--from-ride", str(out / f"{name}.gpx"), "--soc", f"{soc:.3f}",
             "--out", str(out / f"rest_{name}")])
    # the principle of optimality: the plan itself ridden to km 80, the rest re-planned
    table = pd.read_csv(plan / "plan.csv")
    d, t = table["distance_m"].to_numpy(), table["time_s"].to_numpy()
    own = ride_of_plan(d, t, table["p_rider_w"].to_numpy(), century, PARTIAL_M)
    write_ride_gpx(own, out / "plan_first80km.gpx")
    run(["optimize", "--from-ride", str(out / "plan_first80km.gpx"), "--soc", f"{soc:.4f}",
         "--out", str(out / "rest_plan_first80km")])
    print(f"the plan at km {PARTIAL_M / 1000:.0f}: SOF {np.interp(PARTIAL_M, d, table['sof']):.3f},"
          f" {t[-1] - np.interp(PARTIAL_M, d, t):.0f} s to go, finish {t[-1]:.0f} s")
    if a.docs is not None:
        a.docs.mkdir(parents=True, exist_ok=True)
        for src, name in ((out / "review.png", "review.png"),
                          (out / "field.png", "field-fit.png"),
                          (out / "synthetic_fit.png", "synthetic-fit.png"),
                          (out / "rest_synthetic_first80km" / "plan.png", "rest-plan.png")):
            shutil.copyfile(src, a.docs / name)
    print(f"outputs in {out}")


if __name__ == "__main__":
    main()
