"""The presets' power-duration curves at 1, 4, 8, 12 and 24 h, before and after durable long-ride
power (model/fatigue_decline.py), against what real riders hold (issue 23, item 2).

"Before" is the same rider with B = 0 (OmPD's term alone); "after" is the model as it runs.
Run: ``python benchmarks/durable_power.py`` (instant).
"""

from __future__ import annotations

import dataclasses

from ebike_ocp.model import critical_power as cpm
from ebike_ocp.params.riders import RIDER_PRESETS

H = 3600.0
HOURS = (1, 4, 8, 12, 24)
LITERATURE = ("1 h: FTP (= CP here); 4 h: 100-mile TT about 0.85 FTP; 5 h: Ironman bike legs "
              "0.70-0.75 FTP (submaximal, a marathon follows); 12 h solo about 0.67; 24 h record "
              "about 0.66 (issue 23)")


def row(name: str, r: object, cp: float) -> str:
    pd = [float(cpm.power_duration_w(h * H, r)) for h in HOURS]
    return f"| {name} | " + " | ".join(f"{p:.0f} W ({p / cp:.2f})" for p in pd) + " |"


def hours_at(r: object, frac: float, cp: float) -> float:
    """The longest duration, h, the curve holds ``frac`` x CP (bisection on the log of T)."""
    lo, hi = 1800.0, 400 * H
    if float(cpm.power_duration_w(hi, r)) >= frac * cp:
        return float("inf")
    for _ in range(80):
        mid = (lo * hi) ** 0.5
        lo, hi = (mid, hi) if float(cpm.power_duration_w(mid, r)) >= frac * cp else (lo, mid)
    return lo / H


if __name__ == "__main__":
    print("| rider | " + " | ".join(f"{h} h (x CP)" for h in HOURS) + " |")
    print("|---|" + "---|" * len(HOURS))
    for name in ("recreational", "trained-amateur", "elite"):
        r = RIDER_PRESETS[name].cp
        before = dataclasses.replace(r, late_decline_w=0.0)
        print(row(f"{name} before (OmPD only)", before, r.cp_w))
        print(row(f"{name} after (+ B {r.late_decline_w:.0f} W)", r, r.cp_w))
    for name in ("trained-amateur", "elite"):
        r = RIDER_PRESETS[name].cp
        before = dataclasses.replace(r, late_decline_w=0.0)
        for frac in (0.85, 0.80):
            print(f"{name}: {frac:.0%} of CP held for {hours_at(before, frac, r.cp_w):.1f} h "
                  f"before, {hours_at(r, frac, r.cp_w):.1f} h after")
    print("literature:", LITERATURE)
