"""``ebike-ocp review``: the ride held against its plan, section by section."""

from __future__ import annotations

from pathlib import Path

import typer

from ebike_ocp.cli import app
from ebike_ocp.errors import InputError


@app.command("review")
def review(
    plan_dir: Path = typer.Argument(..., help="A plan folder (plan.csv, track.csv)."),
    ride_file: Path = typer.Argument(..., help="The ride: a GPX or FIT file with positions."),
    out: Path = typer.Option(None, "--out", help="Folder for review.csv, summary.json, "
                             "review.html (default PLAN_DIR/review)."),
) -> None:
    """Align the ride to the plan by position along the route; per cue-sheet section the
    planned and actual time, speed, power and NP, the time won or lost and its cause."""
    from ebike_ocp.cli.common import echo_written
    from ebike_ocp.export.positions import read_track
    from ebike_ocp.io.atomic import result_set, write_json_atomic, write_text_atomic
    from ebike_ocp.plan.plan import Plan
    from ebike_ocp.report.review_page import review_html
    from ebike_ocp.ride.recording import read_recording
    from ebike_ocp.ride.review import review_ride
    from ebike_ocp.support.durations import format_duration

    out = out if out is not None else plan_dir / "review"
    with result_set(out, command="review") as rs:
        plan = Plan.read(plan_dir)
        track = read_track(plan_dir)
        if track is None:
            raise InputError(f"{plan_dir} has no track.csv (the route's positions): plan it "
                             "again with a route file that has positions")
        rec = read_recording(ride_file)
        rv = review_ride(plan, track, rec)
        t = rv.totals
        title = f"{ride_file.name} against the plan in {plan_dir}"
        paths = [rs.dir / "review.csv", rs.dir / "summary.json", rs.dir / "review.html"]
        write_text_atomic(paths[0], rv.sections.to_csv(index=False, float_format="%.6g"))
        write_json_atomic(paths[1], {"plan_dir": str(plan_dir), "ride_file": str(ride_file),
                                     "totals": t, "notes": rv.notes,
                                     "sections": rv.sections.to_dict(orient="records")})
        write_text_atomic(paths[2], review_html(title, rv.sections, t, rv.series, rv.notes))
    lines = [f"ride {ride_file.name}: {rec.n_points} points, on the route from "
             f"{t['ride_from_m'] / 1000:.1f} to {t['ride_to_m'] / 1000:.1f} km (median "
             f"{t['median_offset_from_route_m']:.0f} m from it)"]
    for _, s in rv.sections.iterrows():
        if not s["ridden"]:
            lines.append(f"  {int(s['section']):2d} {s['kind']:7s} not ridden")
            continue
        lost = s["time_lost_s"]
        lines.append(
            f"  {int(s['section']):2d} {s['kind']:7s} {s['start_m'] / 1000:6.1f}-"
            f"{s['end_m'] / 1000:6.1f} km  plan {format_duration(s['plan_time_s'])}  ride "
            f"{format_duration(s['ride_time_s'])}  {'lost' if lost > 0 else 'won '} "
            f"{format_duration(abs(lost))}  {s['cause']}")
    lines += [
        f"plan {format_duration(t['plan_time_s'])}; ride elapsed "
        f"{format_duration(t['ride_elapsed_s'])}, moving {format_duration(t['ride_moving_s'])}"
        f"; sections {format_duration(t['sections_elapsed_s'])} elapsed "
        f"({t['sections_vs_elapsed_pct']:+.1f} % of the ride's: "
        f"{format_duration(t['before_first_section_s'])} before the first, "
        f"{format_duration(t['after_last_section_s'])} after the last), "
        f"{format_duration(t['sections_moving_s'])} moving ({t['sections_vs_moving_pct']:+.1f} %)",
        *(f"note: {n}" for n in rv.notes),
        echo_written([rs.final(p) for p in paths]),
    ]
    typer.echo("\n".join(lines))
