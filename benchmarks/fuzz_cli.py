"""Reliability table: how the tool handles bad input, interruptions and concurrent runs.

    .venv/bin/python benchmarks/fuzz_cli.py [--per-category N] [--pairs N] [--quick]

Runs, and prints as a Markdown table (category, cases tried, handled cleanly, tracebacks,
hangs, wrong exit codes, half-written folders):

* the real route files (``../shared/routes``) and mutants of them from ``tests/fuzz/corpus.py``
  (truncations, byte flips, chunk deletions and duplications, extreme numbers, GPS glitches),
  loaded in-process under a time and memory cap: a route or a one-line InputError is clean;
* random CSV route tables and random / mutated parameter files (in-process);
* ``ebike-ocp route info`` on mutants, and bad options and output paths for every command
  (subprocesses): exit 0 or 2 with one line on stderr, nothing written;
* SIGINT and SIGTERM during optimize, dp, compare, validate and mpc on a 5 km route: exit
  130 / 143, the output folder unchanged, no temporary file;
* pairs of runs into one folder at once: both succeed, one whole set remains.

Timings are not the point; the counts are.
"""

from __future__ import annotations

import argparse
import collections
import importlib.util
import json
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "routes"
CHILD = REPO / "tests" / "cli" / "interrupt_child.py"
CLI = [sys.executable, "-m", "ebike_ocp.cli"]
COLUMNS = ("cases", "clean", "tracebacks", "hangs", "wrong exit", "half-written")


def _corpus():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("fuzz_corpus",
                                                  REPO / "tests" / "fuzz" / "corpus.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["fuzz_corpus"] = mod
    spec.loader.exec_module(mod)
    return mod


class Table:
    def __init__(self) -> None:
        self.rows: dict[str, collections.Counter] = {}
        self.examples: dict[str, list[str]] = collections.defaultdict(list)

    def add(self, category: str, outcome: str, detail: str = "") -> None:
        row = self.rows.setdefault(category, collections.Counter())
        row["cases"] += 1
        row[outcome] += 1
        if outcome != "clean" and len(self.examples[category]) < 3:
            self.examples[category].append(f"{outcome}: {detail[:200]}")

    def markdown(self) -> str:
        lines = ["| category | " + " | ".join(COLUMNS) + " |",
                 "|---|" + "---:|" * len(COLUMNS)]
        total: collections.Counter = collections.Counter()
        for cat, row in self.rows.items():
            lines.append(f"| {cat} | " + " | ".join(str(row[c]) for c in COLUMNS) + " |")
            total.update(row)
        lines.append("| **all** | " + " | ".join(f"**{total[c]}**" for c in COLUMNS) + " |")
        for cat, ex in self.examples.items():
            for e in ex:
                lines.append(f"\n- {cat}: {e}")
        return "\n".join(lines)


# ---------------------------------------------------------------------------- in-process
def route_files(table: Table, per_category: int, work: Path) -> None:
    corpus = _corpus()
    kind_to_outcome = {"route": "clean", "refused": "clean", "traceback": "tracebacks",
                       "hang": "hangs", "memory": "hangs", "implausible": "wrong exit"}
    for f in sorted(SHARED.glob("*")) if SHARED.is_dir() else []:
        if f.suffix.lower() not in (".gpx", ".fit", ".tcx", ".csv"):
            continue
        case = corpus.Case("real ride files", f.stem, f.read_bytes(), f.suffix.lower())
        out = corpus.run_case(case, work)
        table.add("real ride files", kind_to_outcome[out.kind], out.detail)
    for case in corpus.cases(per_category):
        if case.category == "seed":
            continue
        out = corpus.run_case(case, work)
        table.add(f"route files: {case.category}", kind_to_outcome[out.kind],
                  f"{case.name}: {out.detail}")


def _random_csv(rng: random.Random) -> bytes:
    names = ["distance_m", "distance_km", "elevation_m", "ele", "lat", "lon", "power", ""]
    header = [rng.choice(names) for _ in range(rng.randint(1, 5))]
    cells = ["1e308", "-1e308", "nan", "inf", "", "x", "0", "-0", "1e-320", "9" * 400, "1,5"]
    rows, x = [], 0.0
    for _ in range(rng.randint(0, 40)):
        row = []
        for h in header:
            if h.startswith("distance") and rng.random() < 0.9:
                x += rng.uniform(-1.0, 2000.0)
                row.append(f"{x:.3f}")
            elif h in ("elevation_m", "ele") and rng.random() < 0.9:
                row.append(f"{rng.uniform(-600, 9500):.1f}")
            elif h == "lat" and rng.random() < 0.9:
                row.append(f"{rng.uniform(-91, 91):.6f}")
            elif h == "lon" and rng.random() < 0.9:
                row.append(f"{rng.uniform(-181, 181):.6f}")
            else:
                row.append(rng.choice(cells).replace(",", ""))
        rows.append(",".join(row))
    return (",".join(header) + "\n" + "\n".join(rows) + "\n").encode()


def csv_tables(table: Table, n: int, work: Path) -> None:
    from ebike_ocp.errors import InputError
    from ebike_ocp.routes import load_route

    rng = random.Random(7)
    corpus = _corpus()
    for k in range(n):
        path = work / f"t{k}.csv"
        path.write_bytes(_random_csv(rng))
        try:
            with corpus.caps():
                load_route(path)
            table.add("random CSV tables", "clean")
        except InputError as exc:
            table.add("random CSV tables", "clean" if "\n" not in str(exc) else "tracebacks")
        except corpus.CaseTimeout:
            table.add("random CSV tables", "hangs", path.name)
        except Exception as exc:  # counted, not hidden
            table.add("random CSV tables", "tracebacks", f"{type(exc).__name__}: {exc}")


def parameter_files(table: Table, n: int, work: Path) -> None:
    from ebike_ocp.errors import InputError
    from ebike_ocp.params import Params, load_params, params_to_toml

    rng = random.Random(5)
    template = ("\ufeff" + params_to_toml(Params())).encode()
    fields = [(s, f) for s, comp in Params().to_dict().items() if s != "name" for f in comp]
    values = ["1e999", "9" * 5000, "-1", "nan", "0", "1e-300", "true", '"x"', "[]", "{}",
              "[1e308, 0]", "1e30", "-inf"]
    for k in range(n):
        if k % 2:
            b = bytearray(template)
            op = rng.randrange(3)
            if op == 0:
                b = b[: rng.randrange(len(b))]
            elif op == 1:
                for _ in range(rng.randint(1, 6)):
                    j = rng.randrange(len(b))
                    b[j] ^= 1 << rng.randrange(8)
            else:
                a = rng.randrange(len(b))
                del b[a: a + rng.randint(1, 64)]
            data = bytes(b)
        else:
            section, field = rng.choice(fields)
            data = f"[{section}]\n{field} = {rng.choice(values)}\n".encode()
        path = work / f"p{k}.toml"
        path.write_bytes(data)
        try:
            load_params(path)
            table.add("parameter files", "clean")
        except InputError as exc:
            table.add("parameter files", "clean" if "\n" not in str(exc) else "tracebacks")
        except Exception as exc:  # counted, not hidden
            table.add("parameter files", "tracebacks", f"{type(exc).__name__}: {exc}")


# ---------------------------------------------------------------------------- subprocesses
def _snapshot(folder: Path) -> dict[str, bytes]:
    if not folder.exists():
        return {}
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*")
            if p.is_file()}


def _temps(folder: Path) -> list[Path]:
    from ebike_ocp.io.atomic import TEMP_PREFIX

    return [p for p in folder.rglob("*") if TEMP_PREFIX in p.name]


def _classify(proc_code: int | None, stderr: str, expected: set[int], changed: bool) -> str:
    if proc_code is None:
        return "hangs"
    if "Traceback" in stderr:
        return "tracebacks"
    if proc_code not in expected:
        return "wrong exit"
    if proc_code != 0 and stderr.strip().count("\n") > 0 and proc_code == 2:
        return "wrong exit"  # more than one line for bad input
    if changed:
        return "half-written"
    return "clean"


def _run(args: list[str], timeout: float = 300.0) -> tuple[int | None, str]:
    try:
        proc = subprocess.run(args, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return None, ""
    return proc.returncode, proc.stderr


def cli_mutants(table: Table, n: int, work: Path) -> None:
    corpus = _corpus()
    picked = [c for c in corpus.cases(3) if c.category != "seed"]
    random.Random(3).shuffle(picked)
    for case in picked[:n]:
        path = work / f"{case.name}{case.suffix}"
        path.write_bytes(case.data)
        code, err = _run([*CLI, "route", "info", str(path)], timeout=120)
        table.add("route info on mutants (CLI)", _classify(code, err, {0, 2}, False),
                  f"{case.name}: {err[-200:]}")


def option_cases(table: Table, work: Path, route: Path) -> None:
    afile = work / "afile"
    afile.write_text("x")
    bom = work / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf[rider]\nmass_kg = 70\n")
    big = work / "big.toml"
    big.write_text("[battery]\ninternal_resistance_ohm = 1e-300\n")
    huge = work / "huge.toml"
    huge.write_text("[rider]\nmass_kg = " + "9" * 5000 + "\n")
    listsum = work / "plan"
    cases: list[tuple[list[str], set[int]]] = [
        (["optimize", ""], {2}),
        (["optimize", str(route), "--out", str(afile)], {2}),
        (["optimize", str(route), "--out", str(afile / "x")], {2}),
        (["optimize", str(route), "--out", "/proc/ebike-ocp"], {2}),
        (["optimize", str(route), "--dx", "0"], {2}),
        (["optimize", str(route), "--dx", "nan"], {2}),
        (["optimize", str(route), "--soc-final", "2"], {2}),
        (["optimize", str(route), "--degree", "99"], {2}),
        (["optimize", str(route), "--scheme", "euler"], {2}),
        (["optimize", "mt-tam-century", "--dx", "1"], {2}),
        (["optimize", str(route), "--params", str(big)], {2}),
        (["optimize", str(route), "--params", str(huge)], {2}),
        (["optimize", str(route), "--params", str(work)], {2}),
        (["dp", str(route), "--save-table", "/proc/t.npz"], {2}),
        (["dp", str(route), "--save-table", str(work)], {2}),
        (["dp", str(route), "--dv", "-1"], {2}),
        (["dp", str(route), "--drivetrain", "chain"], {2}),
        (["mpc", str(route), "--replan-every", "50000"], {2}),
        (["mpc", str(route), "--scenario", "nonexistent"], {2}),
        (["mpc", str(route), "--budget", "-1"], {2}),
        (["simulate", str(route), "--strategy", "plan", "--plan", str(listsum)], {2}),
        (["simulate", str(route), "--strategy", "fastest"], {2}),
        (["simulate", str(route), "--dt", "0"], {2}),
        (["validate", str(route), "--fig-dir", "/abs"], {2}),
        (["compare", str(route), "--dx", "1e9"], {2}),
        (["params", "--set", "nope"], {2}),
        (["params", "--out", str(work)], {2}),
        (["route", "info", str(work / "missing.gpx")], {2}),
        (["optimize", str(route), "--params", str(bom), "--dx", "100"], {0}),
    ]
    listsum.mkdir(exist_ok=True)
    (listsum / "plan.csv").write_text("distance_m\nabc\n")
    (listsum / "summary.json").write_text("[]")
    for k, (argv, expected) in enumerate(cases):
        out = work / f"opt{k}"
        with_out = [*argv, "--out", str(out)] if argv[0] not in ("params", "route") and \
            "--out" not in argv else argv
        code, err = _run([*CLI, *with_out], timeout=300)
        changed = 0 not in expected and (out.exists() or bool(_temps(work)))
        table.add("options and output paths (CLI)", _classify(code, err, expected, changed),
                  f"{' '.join(argv)[:80]} -> {code}: {err.strip()[-160:]}")


def interruptions(table: Table, work: Path, route: Path, rounds: int) -> None:
    commands = {
        "optimize": (["--dx", "5"], 1.0), "dp": (["--dsoc", "0.012"], 0.3),
        "compare": (["--dx", "10"], 0.3), "validate": ([], 0.3),
        "mpc": (["--replan-every", "500", "--dx", "50"], 0.5),
    }
    plan = [(signum, code, command, extra, delay * (0.25 + 0.75 * (r % 2 == 0)), r)
            for r in range(rounds)
            for signum, code in ((signal.SIGINT, 130), (signal.SIGTERM, 143))
            for command, (extra, delay) in commands.items()]
    for signum, code_expected, command, extra, delay, r in plan:
        folder = work / f"int-{command}-{signum}-{r}"
        out = folder / "out"
        out.mkdir(parents=True)
        (out / "plan.csv").write_text("old\n")
        before = _snapshot(out)
        flag = folder / "flag"
        proc = subprocess.Popen(
            [sys.executable, str(CHILD), str(flag), "ebike_ocp.cli.common:resolve_route",
             command, str(route), *extra, "--out", str(out)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        t0 = time.monotonic()
        while not flag.exists() and proc.poll() is None and time.monotonic() - t0 < 120:
            time.sleep(0.02)
        time.sleep(delay)
        proc.send_signal(signum)
        try:
            _, err = proc.communicate(timeout=60)
            code: int | None = proc.returncode
        except subprocess.TimeoutExpired:
            proc.kill()
            _, err = proc.communicate()
            code = None
        changed = _snapshot(out) != before or bool(_temps(folder))
        outcome = _classify(code, err, {code_expected}, changed)
        if outcome == "clean" and err.strip().splitlines()[-1:] != [
                f"interrupted ({signal.Signals(signum).name}); nothing written"]:
            outcome = "wrong exit"
        table.add("interruptions (SIGINT, SIGTERM)", outcome,
                  f"{command} {signal.Signals(signum).name} -> {code}: {err[-200:]}")


def concurrent_pairs(table: Table, n: int, work: Path, route: Path) -> None:
    from ebike_ocp.io.atomic import MANIFEST_NAME

    for k in range(n):
        out = work / f"pair{k}" / "out"
        procs = [subprocess.Popen([*CLI, "optimize", str(route), "--dx", "50", *extra,
                                   "--out", str(out)],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for extra in ([], ["--soc-final", "0.6"])]
        codes, errs = [], ""
        for p in procs:
            try:
                _, err = p.communicate(timeout=300)
                codes.append(p.returncode)
                errs += err
            except subprocess.TimeoutExpired:
                p.kill()
                codes.append(None)
        if None in codes:
            table.add("concurrent runs into one folder", "hangs")
            continue
        whole = False
        try:
            files = json.loads((out / MANIFEST_NAME).read_text())["files"]
            summary = json.loads((out / "summary.json").read_text())
            rows = (out / "plan.csv").read_text().strip().splitlines()
            t_last = float(rows[-1].split(",")[rows[0].split(",").index("time_s")])
            whole = (sorted(files) == ["plan.csv", "plan.png", "summary.json"]
                     and math.isclose(t_last, summary["travel_time_s"], rel_tol=1e-5)
                     and not _temps(out.parent))
        except (OSError, ValueError, KeyError):
            whole = False
        outcome = _classify(0 if codes == [0, 0] else max(c for c in codes if c is not None),
                            errs, {0}, not whole)
        table.add("concurrent runs into one folder", outcome, f"codes {codes}: {errs[-200:]}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--per-category", type=int, default=40, help="mutants per seed and category")
    ap.add_argument("--tables", type=int, default=500, help="random CSV tables")
    ap.add_argument("--param-files", type=int, default=300, help="random parameter files")
    ap.add_argument("--cli-mutants", type=int, default=20, help="route info runs on mutants")
    ap.add_argument("--pairs", type=int, default=5, help="concurrent pairs")
    ap.add_argument("--rounds", type=int, default=2,
                    help="rounds of interruptions (5 commands x 2 signals each; every other "
                         "round signals sooner)")
    ap.add_argument("--quick", action="store_true", help="small numbers, for a smoke run")
    args = ap.parse_args()
    if args.quick:
        args.per_category, args.tables, args.param_files = 3, 50, 50
        args.cli_mutants, args.pairs, args.rounds = 3, 1, 1
    work = Path(tempfile.mkdtemp(prefix="ebike-ocp-fuzz-cli-"))
    t0 = time.time()
    table = Table()
    try:
        src = (REPO / "routes" / "mt_tam_climb.csv").read_text().splitlines()
        rows = [r for r in src if not r.startswith("#")]
        route = work / "climb5k.csv"
        route.write_text("\n".join([rows[0]] + [r for r in rows[1:]
                                                if float(r.split(",")[0]) <= 5000.0]) + "\n")
        steps = [
            ("route files", lambda: route_files(table, args.per_category, work)),
            ("CSV tables", lambda: csv_tables(table, args.tables, work)),
            ("parameter files", lambda: parameter_files(table, args.param_files, work)),
            ("route info on mutants", lambda: cli_mutants(table, args.cli_mutants, work)),
            ("options and output paths", lambda: option_cases(table, work, route)),
            ("interruptions", lambda: interruptions(table, work, route, args.rounds)),
            ("concurrent pairs", lambda: concurrent_pairs(table, args.pairs, work, route)),
        ]
        for name, step in steps:
            t = time.time()
            step()
            print(f"# {name}: {time.time() - t:.0f} s", file=sys.stderr, flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(table.markdown())
    print(f"\n{sum(r['cases'] for r in table.rows.values())} cases in {time.time() - t0:.0f} s "
          f"(python {sys.version.split()[0]}, {os.cpu_count()} cores; shared machine)")


if __name__ == "__main__":
    main()
