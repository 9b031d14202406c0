"""Instructions and cache misses per call, delmesh against Triangle, under valgrind.

Timings of a 70 us call on this shared machine drift by +-5% with its load, more than
the changes still worth measuring on small inputs; valgrind's callgrind counts
instead. It runs (delmesh, Triangle) pairs alternately, as bench_refine.py does,
with instrumentation switched on after the warm-up, and prints per pair the
instructions (Ir) and simulated L1 instruction and data cache misses, by where the
code lives: numba's compiled code (JIT, "???"), Triangle's C, its Cython wrapper, the
Python interpreter (both libraries' Python glue), libc's memory functions, numba's
runtime. Needs valgrind (not a test dependency); a run takes ~20 minutes, most of it
loading numba under valgrind.

    python bench/count_instructions.py [--stem face] [--switches pq33Q] [--pairs 200]
"""
from __future__ import annotations

import argparse
import collections
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

DATA = Path(__file__).resolve().parent.parent / "tests" / "data"


def workload(stem: str, switches: str, pairs: int) -> None:
    """The measured process: warm up, then instrument ``pairs`` alternating calls."""
    import triangle

    from delmesh.compat import triangle as compat

    d = triangle.load(str(DATA), stem)
    for _ in range(30):
        compat.triangulate(d, switches)
        triangle.triangulate(d, switches)
    subprocess.run(["callgrind_control", "-i", "on", str(os.getpid())], capture_output=True)
    for _ in range(pairs):
        compat.triangulate(d, switches)
        triangle.triangulate(d, switches)
    subprocess.run(["callgrind_control", "-i", "off", str(os.getpid())], capture_output=True)


def category(location: str) -> str:
    if "???" in location:
        return "delmesh: numba-compiled code"
    if "triangle.c" in location:
        return "Triangle: C"
    if "core.c" in location:
        return "Triangle: Cython wrapper"
    if "nrt" in location.lower() or "numba" in location:
        return "delmesh: numba runtime"
    if "Python-3" in location or "cpython" in location:
        return "Python interpreter, C extensions (both)"
    if any(name in location for name in ("malloc", "memset", "memcpy", "memmove")):
        return "libc memory functions (both)"
    return "other"


def summarise(profile: str, pairs: int) -> None:
    """Sum callgrind_annotate's per-function rows by category; print per pair."""
    text = subprocess.run(["callgrind_annotate", "--threshold=100", profile], capture_output=True,
                          text=True, check=True).stdout
    events = None
    totals: dict[str, list[int]] = collections.defaultdict(lambda: [0] * 9)
    for line in text.splitlines():
        if line.startswith("Events shown:"):
            events = line.split(":", 1)[1].split()
        if "file:function" in line or not re.match(r"^\s*[\d,]+ ", line):
            continue
        if "PROGRAM TOTALS" in line:
            continue
        # columns: count (percent) or '.', one per event, then the location
        tokens = re.sub(r"\(\s*[\d.]+%\)", " ", line).split()
        n_events = len(events or [])
        counts = [0 if token == "." else int(token.replace(",", "")) for token in tokens[:n_events]]
        location = " ".join(tokens[n_events:])
        row = totals[category(location)]
        for i, c in enumerate(counts):
            row[i] += c
    if not events:
        raise SystemExit("callgrind_annotate printed no events")
    col = {name: i for i, name in enumerate(events)}
    print(f"per (delmesh, Triangle) pair, {pairs} pairs")
    print(f"{'where':34s}{'instructions':>14}{'L1i misses':>12}{'L1d misses':>12}")
    for name, row in sorted(totals.items(), key=lambda kv: -kv[1][col["Ir"]]):
        d1 = row[col["D1mr"]] + row[col["D1mw"]] if "D1mr" in col else 0
        i1 = row[col["I1mr"]] if "I1mr" in col else 0
        print(f"{name:34s}{row[col['Ir']] // pairs:>14}{i1 // pairs:>12}{d1 // pairs:>12}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stem", default="face")
    parser.add_argument("--switches", default="pq33Q")
    parser.add_argument("--pairs", type=int, default=200)
    parser.add_argument("--workload", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.workload:
        workload(args.stem, args.switches, args.pairs)
        return
    with tempfile.TemporaryDirectory() as tmp:
        profile = os.path.join(tmp, "callgrind.out")
        subprocess.run(["valgrind", "--tool=callgrind", "--instr-atstart=no", "--cache-sim=yes",
                        f"--callgrind-out-file={profile}", sys.executable, __file__, "--workload",
                        "--stem", args.stem, "--switches", args.switches, "--pairs", str(args.pairs)],
                       check=True, capture_output=True)
        summarise(profile, args.pairs)


if __name__ == "__main__":
    main()
