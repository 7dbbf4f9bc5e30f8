"""Throughput of ``ebike-ocp sweep``: a 300-case sweep on a local Dask cluster against the
same cases run one after another in one process.

3 routes (sections of the bundled century: a climb, rolling roads, a descent) x 10 battery
capacities x 10 motor powers, the NLP on each on the reused, warm-started uniform mesh
(``refine_rounds = 0``: what is measured is the sweep's machinery, and the refinement that
``optimize`` and a default sweep add — ``--refine`` — takes about ten times the CPU time,
mostly in the case's own refined builds, past the 10 minutes this script may take). The
serial run is the same worker code in this process (the same NLP reuse and warm starts, the
same one BLAS thread as each worker has), so the ratio is what the cluster adds. Prints, for
each run: the cases, the wall time, the CPU time per case (of the cases alone, and of every
process of the run), how many cores the run kept busy, and the load average before and
after; then the speed-up, and checks that both runs found the same travel times, built as
many NLPs and warm-started as often.

    .venv/bin/python benchmarks/sweep_throughput.py [--workers 2] [--section-km 10] [--dx 50]
        [--capacities 10] [--powers 10] [--refine]

About 2-3 minutes on an idle 2-core machine. The cases take about a third of a second each
(200 mesh intervals): short, so the sweep's own overhead per case (Dask's scheduling, the
worker's bookkeeping) shows; real studies' cases (the century: tens of seconds) hide it better.

**Read the figure on an idle machine only.** Under Linux's autogroup scheduling (on when
``/proc/sys/kernel/sched_autogroup_enabled`` is 1) every process of this script — the serial
run, the cluster's workers, its scheduler — shares one session's CPU share: with other
sessions busy, two workers together get no more CPU than the serial run had, and the
wall-clock ratio measures the other sessions, not the sweep. The script says so when the load
average exceeds half the cores, and prints the estimate from CPU times (each worker on a core of
its own) beside the measured ratio.
"""

from __future__ import annotations

import os

# One BLAS/OpenMP thread in this process too (before numpy and CasADi load), as the cluster's
# workers have (studies.cluster.LOCAL_CLUSTER_CONFIG): the serial baseline does the same work
# the same way, rather than borrowing the second core for BLAS calls.
for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import resource  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from ebike_ocp.routes import load_route  # noqa: E402
from ebike_ocp.studies.cluster import local_cluster  # noqa: E402
from ebike_ocp.studies.sweep import load_spec, run_sweep  # noqa: E402

# start (km along the century) of each section: a climb, rolling roads, a long descent
SECTIONS_KM = {"climb": 49.0, "rolling": 20.0, "descent": 64.0}


def write_inputs(folder: Path, section_km: float, dx_m: float, n_capacities: int = 10,
                 n_powers: int = 10, refine: bool = False) -> Path:
    """The sections as route files (distance and the century's smoothed elevation, so the
    spec loads them unsmoothed) and the spec."""
    routes = folder / "routes"
    routes.mkdir()
    century = load_route("mt-tam-century")
    for name, start in SECTIONS_KM.items():
        sel = ((century.distance_m >= start * 1000.0)
               & (century.distance_m <= (start + section_km) * 1000.0))
        d, e = century.distance_m[sel], century.elevation_m[sel]
        rows = ["distance_m,elevation_m"] + [f"{x - d[0]:.2f},{z:.3f}" for x, z in zip(d, e,
                                                                                       strict=True)]
        (routes / f"{name}.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    capacities = [round(float(x), 2) for x in np.linspace(0.5, 5.0, n_capacities)]
    powers = [float(round(x)) for x in np.linspace(150.0, 800.0, n_powers)]
    spec = folder / "spec.toml"
    spec.write_text(f"""name = "throughput"
[routes]
folders = ["routes"]
smoothing_window_m = 0.0
[grid]
battery.capacity_ah = {capacities}
motor.p_motoring_max_w = {powers}
[methods.nlp]
dx_m = {dx_m}
refine_rounds = {6 if refine else 0}
[run]
time_limit_s = 120
""", encoding="utf-8")
    return spec


def _cpu_s() -> float:
    """CPU time of this process so far (all threads), s."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _load() -> str:
    one, five, _ = os.getloadavg()
    return f"{one:.2f} (1 min), {five:.2f} (5 min)"


def _autogroup() -> str:
    try:
        return Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip()
    except OSError:
        return "?"


def _counts(table) -> tuple[int, int]:
    """NLP builds and warm-started cases of a run."""
    return (int((~table["nlp_reused"].fillna(False)).sum()),
            int(table["warm_started"].fillna(False).sum()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--section-km", type=float, default=10.0)
    ap.add_argument("--dx", type=float, default=50.0, help="NLP mesh step, m")
    ap.add_argument("--capacities", type=int, default=10, help="battery sizes (a quick look: 2)")
    ap.add_argument("--powers", type=int, default=10, help="motor powers (a quick look: 2)")
    ap.add_argument("--refine", action="store_true",
                    help="refine the meshes as optimize does (about 10x the CPU time)")
    args = ap.parse_args()
    from distributed import Client

    cores = os.cpu_count() or 1
    print(f"machine: {cores} cores; load average {_load()}; autogroup scheduling "
          f"{_autogroup()}")
    with tempfile.TemporaryDirectory(prefix="sweep-bench-") as tmp:
        folder = Path(tmp)
        spec = load_spec(write_inputs(folder, args.section_km, args.dx, args.capacities,
                                      args.powers, args.refine))
        n = spec.n_cases
        print(f"{n} cases: {len(spec.routes)} routes of {args.section_km:g} km x "
              f"{len(spec.overrides)} (battery, motor) pairs, NLP at dx = {args.dx:g} m "
              + ("refined as optimize refines" if args.refine else "(uniform mesh)"))

        load_serial = [_load()]
        t0 = time.perf_counter()
        cpu0 = _cpu_s()
        serial = run_sweep(spec, folder / "serial", n_workers=0, write=False)
        t_serial = time.perf_counter() - t0
        cpu_serial = _cpu_s() - cpu0
        load_serial.append(_load())

        t0 = time.perf_counter()
        cluster = local_cluster(args.workers)  # as `ebike-ocp sweep --workers N` starts it
        client = Client(cluster)
        client.wait_for_workers(args.workers)
        # the workers import the solver stack once, as a long-lived cluster's workers have
        client.run(lambda: __import__("ebike_ocp.studies.sweep.worker"))
        t_start = time.perf_counter() - t0
        info = client.scheduler_info()["workers"]
        threads = sorted({w["nthreads"] for w in info.values()})
        pids = set(client.run(os.getpid).values())
        try:
            load_dask = [_load()]
            w0, m0 = client.run(_cpu_s), _cpu_s()
            t0 = time.perf_counter()
            par = run_sweep(spec, folder / "dask", client=client, write=False)
            t_par = time.perf_counter() - t0
            w1, m1 = client.run(_cpu_s), _cpu_s()
            load_dask.append(_load())
        finally:
            client.close()
            cluster.close()

    for name, run in (("serial", serial), ("dask", par)):
        bad = run.table[~run.table["ok"]]
        if len(bad):
            print(f"{name}: {len(bad)} cases failed: {bad['reason'].iloc[0]}")
    cpu_workers = sum(w1[k] - w0[k] for k in w0)
    cpu_dask = cpu_workers + (m1 - m0)
    case_serial = float(serial.table["cpu_time_s"].sum())
    case_dask = float(par.table["cpu_time_s"].sum())
    print(f"cluster: {len(info)} worker processes ({len(pids)} distinct pids, none this "
          f"process: {os.getpid() not in pids}), {threads} thread(s) each; start-up "
          f"{t_start:.1f} s, not counted")
    for name, wall, cpu, cases, load in (
            ("serial, 1 process", t_serial, cpu_serial, case_serial, load_serial),
            (f"dask, {args.workers} workers", t_par, cpu_dask, case_dask, load_dask)):
        print(f"{name + ':':<20} {n} cases in {wall:6.1f} s = {n / wall:5.2f} cases/s; CPU "
              f"per case {1000 * cases / n:5.0f} ms in the cases, {1000 * cpu / n:5.0f} ms "
              f"all processes; kept {cpu / wall:.2f} cores busy; load {load[0]} before, "
              f"{load[1]} after")
    print(f"  dask's CPU time: {cpu_workers:.1f} s in the workers ({case_dask:.1f} s in the "
          f"cases), {m1 - m0:.1f} s in this process (scheduler, nannies, client, store); "
          f"serial {cpu_serial:.1f} s ({case_serial:.1f} s in the cases)")
    builds, warm = _counts(serial.table), _counts(par.table)
    print(f"  NLP builds {builds[0]} serial, {warm[0]} dask; warm-started cases "
          f"{builds[1]} serial, {warm[1]} dask; refined cases "
          f"{int((serial.table['refine_rounds'] > 0).sum())} serial, "
          f"{int((par.table['refine_rounds'] > 0).sum())} dask")
    a = serial.table.set_index("key")["travel_time_s"]
    b = par.table.set_index("key").loc[a.index, "travel_time_s"]
    worst = float(np.nanmax(np.abs(a - b) / a))
    print(f"  travel times, dask against serial: largest relative difference {worst:.1e}")
    speed = t_serial / t_par
    print(f"speed-up: {speed:.2f}x measured (with start-up: {t_serial / (t_par + t_start):.2f}x)")
    # Each worker on a core of its own: the run lasts as long as its busiest worker's CPU
    # time, plus its share of this process's (the scheduler and nannies need a core too).
    busiest = max(w1[k] - w0[k] for k in w0) + (m1 - m0) / len(w0)
    print(f"speed-up estimated from CPU times (serial CPU time over the busiest worker's, the "
          f"rest shared out; each worker on a core of its own): {cpu_serial / busiest:.2f}x")
    print(f"  = {cpu_serial / cpu_dask:.2f} (serial CPU over dask's) x "
          f"{cpu_dask / busiest:.2f} (the cores dask would keep busy)")
    loaded = max(float(x.split()[0]) for x in load_serial + load_dask) > 0.5 * cores
    if loaded:
        group = (" (one autogroup: the workers split one session's share)"
                 if _autogroup() == "1" else "")
        print(f"NOTE: the load average exceeded {0.5 * cores:g}: other processes shared the "
              f"CPU. The runs kept {cpu_serial / t_serial:.2f} and {cpu_dask / t_par:.2f} "
              f"cores busy{group}; the measured ratio is the CPU ratio times the ratio of "
              "these, and says little about the sweep: measure on an idle machine.")

if __name__ == "__main__":
    main()
