"""A deterministic corpus of mutated route files, generated from the shared route files.

Seeds are small valid files cut from real ones (``../shared/routes``, else the bundled routes):
the first few hundred track points of the Mt. Tam century GPX, the whole multitrack and hiking
GPX files, the first rows of the bundled climb CSV, a TCX written from the GPX seed, and the
first records of the Edge 810 FIT activity (header size and CRCs rewritten so it is valid).
Each seed is mutated in the categories of :data:`CATEGORIES`; :func:`run_case` loads one case
in-process and classifies the outcome. Used by ``tests/fuzz`` and ``benchmarks/fuzz_cli.py``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import random
import re
import resource
import signal
import time
import traceback
from collections.abc import Iterator
from pathlib import Path

import fitdecode
import fitdecode.utils
import numpy as np

REPO = Path(__file__).resolve().parents[2]
SHARED = REPO.parent / "shared" / "routes"
BUNDLED = REPO / "routes"

CATEGORIES = (
    "truncation", "byte flip", "chunk deletion", "chunk duplication", "extreme numbers",
    "GPS glitch",
)
#: Numbers no real file holds.
EXTREMES = ("1e308", "-1e308", "1e999", "nan", "inf", "-inf", "0", "-0", "1e-320",
            "99999999999999999999999", "-2147483648", "2.5e34", "4e6", "1e15")
#: Per-case caps.
TIME_CAP_S = 20.0
MEMORY_CAP_MB = 1500.0


@dataclasses.dataclass(frozen=True)
class Case:
    category: str
    name: str
    data: bytes
    suffix: str


# ---------------------------------------------------------------------------- seeds
def _source(shared_name: str, bundled_name: str | None = None) -> Path | None:
    p = SHARED / shared_name
    if p.is_file():
        return p
    if bundled_name is not None and (BUNDLED / bundled_name).is_file():
        return BUNDLED / bundled_name
    return None


def _gpx_head(path: Path, n_points: int) -> bytes:
    text = path.read_text(encoding="utf-8-sig")
    first = text.index("<trkpt")
    blocks = re.findall(r"<trkpt\b.*?</trkpt>", text[first:], flags=re.S)[:n_points]
    return (text[:first] + "\n".join(blocks) + "\n</trkseg></trk></gpx>\n").encode()


def _tcx_from_gpx(gpx: bytes) -> bytes:
    pts = re.findall(rb'<trkpt lat="([-0-9.]+)" lon="([-0-9.]+)">\s*<ele>([-0-9.]+)</ele>', gpx)
    lat = np.array([float(a) for a, _, _ in pts])
    lon = np.array([float(b) for _, b, _ in pts])
    ele = [float(c) for _, _, c in pts]
    r = 6371008.8
    la, lo = np.radians(lat), np.radians(lon)
    h = (np.sin(np.diff(la) / 2) ** 2
         + np.cos(la[:-1]) * np.cos(la[1:]) * np.sin(np.diff(lo) / 2) ** 2)
    dist = np.concatenate(([0.0], np.cumsum(2 * r * np.arcsin(np.sqrt(h)))))
    rows = "".join(
        f"<Trackpoint><Position><LatitudeDegrees>{lat[k]:.7f}</LatitudeDegrees>"
        f"<LongitudeDegrees>{lon[k]:.7f}</LongitudeDegrees></Position>"
        f"<AltitudeMeters>{ele[k]:.1f}</AltitudeMeters>"
        f"<DistanceMeters>{dist[k]:.1f}</DistanceMeters></Trackpoint>\n"
        for k in range(len(ele))
    )
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<TrainingCenterDatabase xmlns="http://www.garmin.com/xmlschemas/'
        'TrainingCenterDatabase/v2"><Activities><Activity Sport="Biking"><Lap><Track>\n'
        f"{rows}</Track></Lap></Activity></Activities></TrainingCenterDatabase>\n"
    ).encode()


def _fit_head(path: Path, n_records: int) -> bytes:
    """The header, definitions and the first ``n_records`` records of a FIT file, with the
    header's data size and both CRCs rewritten."""
    data = path.read_bytes()
    end = None
    seen = 0
    with fitdecode.FitReader(str(path), keep_raw_chunks=True) as reader:
        for frame in reader:
            if isinstance(frame, fitdecode.FitDataMessage) and frame.name == "record":
                seen += 1
                if seen == n_records:
                    end = frame.chunk.offset + len(frame.chunk.bytes)
                    break
    if end is None:
        return data
    header_size = data[0]
    body = bytearray(data[:end])
    body[4:8] = (end - header_size).to_bytes(4, "little")
    if header_size >= 14:
        body[12:14] = fitdecode.utils.compute_crc(body, end=12).to_bytes(2, "little")
    crc = fitdecode.utils.compute_crc(body)
    return bytes(body) + crc.to_bytes(2, "little")


def seeds() -> dict[str, tuple[bytes, str]]:
    """Seed name -> (bytes, suffix)."""
    out: dict[str, tuple[bytes, str]] = {}
    century = _source("c1_mt_tam_century_2014.gpx", "mt_tam_century_2014.gpx")
    if century is not None:
        gpx = _gpx_head(century, 400)
        out["century-head.gpx"] = (gpx, ".gpx")
        out["century-head.tcx"] = (_tcx_from_gpx(gpx), ".tcx")
    for name in ("c4_korita_zbevnica_multitrack.gpx", "c4_mojstrovka_hike_dup_times.gpx",
                 "e_gpx_utf8_bom.gpx", "e_gpx_empty_segment.gpx"):
        p = _source(name)
        if p is not None:
            out[name] = (p.read_bytes(), ".gpx")
    climb = BUNDLED / "mt_tam_climb.csv"
    if climb.is_file():
        lines = climb.read_bytes().splitlines(keepends=True)
        out["climb-head.csv"] = (b"".join(lines[:300]), ".csv")
    fit = _source("p_edge810_vector_power_78min.fit")
    if fit is not None:
        out["edge810-head.fit"] = (_fit_head(fit, 150), ".fit")
    eof = _source("e_fit_unexpected_eof.fit")
    if eof is not None:
        out["e_fit_unexpected_eof.fit"] = (eof.read_bytes(), ".fit")
    return out


# ---------------------------------------------------------------------------- mutations
_NUMBER = re.compile(rb"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def _mutate(rng: random.Random, category: str, data: bytes, suffix: str) -> bytes | None:
    b = bytearray(data)
    n = len(b)
    if n == 0:
        return None
    if category == "truncation":
        return bytes(b[: rng.randrange(n)])
    if category == "byte flip":
        for _ in range(rng.randint(1, 8)):
            j = rng.randrange(n)
            b[j] ^= 1 << rng.randrange(8)
        return bytes(b)
    if category == "chunk deletion":
        a = rng.randrange(n)
        del b[a: a + rng.randint(1, 512)]
        return bytes(b)
    if category == "chunk duplication":
        a = rng.randrange(n)
        chunk = b[a: a + rng.randint(1, 512)]
        at = rng.randrange(n)
        b[at:at] = chunk * rng.randint(1, 3)
        return bytes(b)
    if category == "extreme numbers":
        if suffix == ".fit":
            for _ in range(rng.randint(1, 4)):
                j = rng.randrange(max(1, n - 4))
                b[j: j + 4] = rng.choice([b"\xff\xff\xff\xff", b"\xff\xff\xff\x7f",
                                          b"\x00\x00\x00\x80", b"\x00\x00\x00\x00"])
            return bytes(b)
        spans = [m.span() for m in _NUMBER.finditer(data)]
        if not spans:
            return None
        chosen = sorted({rng.randrange(len(spans)) for _ in range(rng.randint(1, 3))},
                        reverse=True)
        for i in chosen:  # from the end, so earlier offsets stay valid
            start, end = spans[i]
            b[start:end] = rng.choice(EXTREMES).encode()
        return bytes(b)
    if category == "GPS glitch":
        text = data.decode("utf-8", "replace")
        if suffix == ".csv":
            rows = text.splitlines()
            head = next(i for i, r in enumerate(rows) if r and not r.startswith("#"))
            k = rng.randrange(head + 1, len(rows))
            cells = rows[k].split(",")
            if len(cells) >= 4:
                cells[1], cells[2] = "0", "0"
                rows[k] = ",".join(cells)
            if rng.random() < 0.5:  # alternate longitudes, as a broken logger writes them
                for i in range(head + 1, min(len(rows), head + 101)):
                    cells = rows[i].split(",")
                    if len(cells) >= 4:
                        cells[2] = "0" if i % 2 else "179.9"
                        rows[i] = ",".join(cells)
            return ("\n".join(rows) + "\n").encode()
        attrs = list(re.finditer(r'lat="[-0-9.]+" lon="[-0-9.]+"', text))
        tags = list(re.finditer(r"<LatitudeDegrees>[-0-9.]+</LatitudeDegrees>"
                                r"<LongitudeDegrees>[-0-9.]+</LongitudeDegrees>", text))
        if attrs:
            if rng.random() < 0.6:
                m = rng.choice(attrs)
                return (text[: m.start()] + 'lat="0" lon="0"' + text[m.end():]).encode()
            out, last = [], 0
            for i, m in enumerate(attrs[:100]):
                out.append(text[last: m.start()])
                out.append(f'lat="0" lon="{0 if i % 2 else 179.9}"')
                last = m.end()
            return ("".join(out) + text[last:]).encode()
        if tags:
            m = rng.choice(tags)
            return (text[: m.start()] + "<LatitudeDegrees>0</LatitudeDegrees>"
                    "<LongitudeDegrees>0</LongitudeDegrees>" + text[m.end():]).encode()
        return None
    raise ValueError(category)


def cases(per_seed_and_category: int, seed: int = 11) -> Iterator[Case]:
    """``per_seed_and_category`` mutants of every seed in every category (deterministic)."""
    rng = random.Random(seed)
    for seed_name, (data, suffix) in seeds().items():
        yield Case("seed", seed_name, data, suffix)
        for category in CATEGORIES:
            if category == "GPS glitch" and suffix == ".fit":
                continue
            for k in range(per_seed_and_category):
                mutated = _mutate(rng, category, data, suffix)
                if mutated is not None:
                    yield Case(category, f"{seed_name}-{category.replace(' ', '_')}-{k}",
                               mutated, suffix)


# ---------------------------------------------------------------------------- running
class CaseTimeout(BaseException):
    """A case ran past its time cap."""


@contextlib.contextmanager
def caps(time_s: float = TIME_CAP_S, memory_mb: float = MEMORY_CAP_MB) -> Iterator[None]:
    """Run the block under a wall-time cap (SIGALRM) and an address-space cap of ``memory_mb``
    above what the process has mapped now (RLIMIT_AS); both restored afterwards."""
    def on_alarm(signum, frame):
        raise CaseTimeout

    old_handler = signal.signal(signal.SIGALRM, on_alarm)
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    vm_mb = _vm_size_mb()
    if vm_mb is not None:
        cap = int((vm_mb + memory_mb) * 2**20)
        if hard == resource.RLIM_INFINITY or cap < hard:
            resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    signal.setitimer(signal.ITIMER_REAL, time_s)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old_handler)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def _vm_size_mb() -> float | None:
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("VmSize:"):
                    return float(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


@dataclasses.dataclass
class Outcome:
    case: Case
    kind: str  # "route", "refused", "traceback", "hang", "memory", "implausible"
    detail: str
    seconds: float


def run_case(case: Case, folder: Path) -> Outcome:
    """Load ``case`` with :func:`ebike_ocp.routes.load_route` in-process and classify it."""
    from ebike_ocp.errors import InputError
    from ebike_ocp.routes import load_route
    from ebike_ocp.routes.limits import ELEVATION_RANGE_M, MAX_ROUTE_LENGTH_M

    path = folder / f"{case.name}{case.suffix}"
    path.write_bytes(case.data)
    t0 = time.perf_counter()
    try:
        with caps():
            route = load_route(path)
            summary = route.summary()
    except InputError as exc:
        msg = str(exc)
        kind = "refused" if msg and "\n" not in msg else "traceback"
        return Outcome(case, kind, msg, time.perf_counter() - t0)
    except CaseTimeout:
        return Outcome(case, "hang", f"over {TIME_CAP_S:g} s", time.perf_counter() - t0)
    except MemoryError:
        return Outcome(case, "memory", f"over {MEMORY_CAP_MB:g} MB", time.perf_counter() - t0)
    except BaseException as exc:
        if isinstance(exc, KeyboardInterrupt):
            raise
        tb = traceback.format_exc().strip().splitlines()
        return Outcome(case, "traceback", " | ".join(tb[-3:]), time.perf_counter() - t0)
    finally:
        path.unlink(missing_ok=True)
    lo, hi = ELEVATION_RANGE_M
    if not (0 < summary["distance_m"] <= MAX_ROUTE_LENGTH_M
            and lo <= summary["elevation_min_m"] <= summary["elevation_max_m"] <= hi):
        return Outcome(case, "implausible", str(summary), time.perf_counter() - t0)
    return Outcome(case, "route", "", time.perf_counter() - t0)
