"""The plans audited along the road: speed bound, reported time, motor against the brake.

For each route (and bike) prints: rows of the uniform mesh, intervals after refinement, the
fastest speed of the plan's held controls ridden on the route at 10 m (``checks.along_road_check``)
and its excess over v_max, the plan's reported time against that ride, intervals assisting
while braking, assist/regeneration sign changes per 10 km, brake and battery energy, and the
time cost of the secondary criterion. With ``--dp`` also the DP, both plans ridden in the
simulator (the same rider, gears, road and cap) and on the 10 m road; the DP on its own
stage length (``--dp-dx``, default 50 m) and forward law (``--dp-law``, default best).

Run: ``python benchmarks/along_road.py [--routes mt-tam-climb mt-tam-century FILE ...]
[--eu] [--dp] [--dp-dx M] [--dp-law best|track|held]``. ``--eu``: also a 25 km/h, 250 W
bike (parameter overrides).
"""

from __future__ import annotations

import argparse
import time

from ebike_ocp.checks.reintegration import along_road_check, along_road_report
from ebike_ocp.ocp import OcpSettings, solve_route
from ebike_ocp.params import Params
from ebike_ocp.routes import load_route

EU_BIKE = {"limits": {"v_max_mps": 25.0 / 3.6}, "motor": {"p_motoring_max_w": 250.0}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--routes", nargs="+",
                    default=["mt-tam-climb", "mt-tam-century",
                             "../shared/routes/c1_tunitas_pagemill_2013.gpx"])
    ap.add_argument("--dx", type=float, default=125.0)
    ap.add_argument("--eu", action="store_true")
    ap.add_argument("--dp", action="store_true")
    ap.add_argument("--dp-dx", type=float, default=None,
                    help="the DP's stage length, m (default: its own, DPSettings().dx_m)")
    ap.add_argument("--dp-law", default=None, help="the DP's forward law (best, track, held)")
    args = ap.parse_args()
    bikes = [("paper", Params())] + ([("25 km/h 250 W", Params().replace(**EU_BIKE))]
                                     if args.eu else [])
    for name in args.routes:
        route = load_route(name)
        for bike, p in bikes:
            t0 = time.perf_counter()
            res = solve_route(route, p, OcpSettings(dx_m=args.dx))
            wall = time.perf_counter() - t0
            plan, s = res.plan, res.plan.summary
            chk = along_road_check(plan, p, route)
            vmax = p.limits.v_max_mps
            sec = s.get("secondary_criterion", {})
            print(f"{route.name} [{bike}] {route.total_distance_m / 1000:.1f} km: rows "
                  f"{s['mesh_refinement'][0]['n_intervals']} -> {s['n_intervals']} intervals "
                  f"({len(s['mesh_refinement'])} solves, {s['iterations_total']} iterations, "
                  f"{wall:.0f} s wall)")
            print(f"  v max along the 10 m road {chk.max_v_mps:.3f} m/s "
                  f"({100 * (chk.max_v_mps / vmax - 1):+.2f} % of v_max); reported "
                  f"{plan.travel_time_s:.1f} s vs ride {chk.travel_time_s:.1f} s "
                  f"({100 * (plan.travel_time_s / chk.travel_time_s - 1):+.3f} %)")
            print(f"  bounds along the road: {along_road_report(chk, p)}")
            print(f"  assist while braking: {s['assist_while_braking_intervals']} intervals "
                  f"(time alone: {sec.get('time_alone_assist_while_braking_intervals')}); "
                  f"sign changes {s['assist_sign_changes_per_10km']:.1f} per 10 km; brake "
                  f"{s['brake_energy_wh']:.1f} Wh (time alone "
                  f"{sec.get('time_alone_brake_energy_wh', float('nan')):.1f}); battery "
                  f"{s['battery_energy_wh']:.1f} Wh (time alone "
                  f"{sec.get('time_alone_battery_energy_wh', float('nan')):.1f})")
            print(f"  secondary criterion costs {sec.get('time_cost_s', float('nan')):.3f} s "
                  f"({100 * sec.get('time_cost_rel', float('nan')):.4f} %)")
            if args.dp and bike == "paper":
                _dp(route, p, plan, args.dp_dx, args.dp_law)


def _dp(route, p: Params, nlp_plan, dx: float | None, law: str | None) -> None:
    from ebike_ocp.dp import DPSettings, solve_route_dp
    from ebike_ocp.sim import SimSettings, simulate
    from ebike_ocp.sim.strategies import PlanFollower

    kw = {k: v for k, v in (("dx_m", dx), ("forward_law", law)) if v is not None}
    dp_res = solve_route_dp(route, p, DPSettings(**kw))
    dp_plan = dp_res.plan
    ds = dp_plan.summary
    print(f"  DP: stages of {ds['dx_m']:.1f} m, forward law {ds['forward_law']} "
          f"({ds['forward_stages_by_way']}), solve {ds['solve_time_s']:.1f} s (backward "
          f"{ds['backward_time_s']:.1f}, forward {ds['forward_time_s']:.1f}), peak "
          f"{ds['peak_memory_mb']:.0f} MB")
    rides = {}
    for name, pl in (("NLP", nlp_plan), ("DP", dp_plan)):
        sim = simulate(route, p, PlanFollower(pl), SimSettings()).plan.travel_time_s
        rides[name] = (pl.travel_time_s, along_road_check(pl, p, route).travel_time_s, sim)
        print(f"  {name}: reported {rides[name][0]:.1f} s, held controls on the 10 m road "
              f"{rides[name][1]:.1f} s, ridden in the simulator {rides[name][2]:.1f} s")
    n, d = rides["NLP"], rides["DP"]
    print(f"  DP vs NLP: reported {100 * (d[0] / n[0] - 1):+.3f} %, ridden in the simulator "
          f"{100 * (d[2] / n[2] - 1):+.3f} %")


if __name__ == "__main__":
    main()
