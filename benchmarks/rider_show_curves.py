"""The presets' `rider show NAME --json` curves at 1, 4, 8 and 24 h against what real riders hold
(issue 23, item 2; docs/rider.md). It reads the CLI's own output, so the table is what a user
sees. Run: ``python benchmarks/rider_show_curves.py`` (a few seconds).
"""

from __future__ import annotations

import json
import subprocess
import sys

HOURS = (1, 4, 8, 24)
# What real riders hold, as a fraction of FTP (= CP here), and where the figure comes from.
LITERATURE = {
    1: "1.00 (FTP: the best ~1-h power, Allen & Coggan 2010)",
    4: "about 0.85 (100-mile time trials)",
    8: "<= 0.78 (Ironman bike legs 0.70-0.75 for ~5 h, submaximal; Friel, TrainingPeaks)",
    24: "<= 0.67 (12-h solo about 0.67, the 24-h record about 0.66)",
}
BOUND = {8: 0.78, 24: 0.67}


def show(name: str) -> dict:
    out = subprocess.run([sys.executable, "-m", "ebike_ocp", "rider", "show", name, "--json"],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def main() -> None:
    print("| rider | CP W | " + " | ".join(f"{h} h W (x CP)" for h in HOURS) + " |")
    print("|---|---|" + "---|" * len(HOURS))
    for name in ("recreational", "trained-amateur", "elite"):
        d = show(name)
        curve = dict((int(t), w) for t, w in d["power_duration"])
        cells = []
        for h in HOURS:
            w = curve[h * 3600]
            ok = "" if h not in BOUND else (" ok" if w / d["cp_w"] <= BOUND[h] else " OVER")
            cells.append(f"{w:.0f} ({w / d['cp_w']:.2f}{ok})")
        print(f"| `{name}` | {d['cp_w']:.0f} | " + " | ".join(cells) + " |")
    print("| literature (x FTP) | | " + " | ".join(LITERATURE[h] for h in HOURS) + " |")


if __name__ == "__main__":
    main()
