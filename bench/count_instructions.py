"""Instructions and cache misses per call, delmesh against Triangle, under valgrind.

Timings of a 70 us call on this shared machine drift by +-5% with its load, more than
the changes still worth measuring on small inputs; valgrind's callgrind counts
instead. It runs (delmesh, Triangle) pairs alternately, as bench_refine.py does,
with instrumentation switched on after the warm-up, and prints per pair the
instructions (Ir) and simulated L1 instruction and data cache misses, by where the
code lives: numba's compiled code (JIT, "???"), Triangle's C, its Cython wrapper, the
Python interpreter (both libraries' Python glue), libc's memory functions, numba's
runtime. With --functions, per function instead (delmesh's kernels named through a map
of their machine-code addresses that the measured process writes). Needs valgrind (not
a test dependency); a run takes ~20 minutes, most of it loading numba under valgrind.

    python bench/count_instructions.py [--stem face] [--switches pq33Q] [--pairs 200] [--functions]
"""
from __future__ import annotations

import argparse
import bisect
import collections
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

DATA = Path(__file__).resolve().parent.parent / "tests" / "data"


def workload(stem: str, switches: str, pairs: int, address_map: str | None) -> None:
    """The measured process: warm up, then instrument ``pairs`` alternating calls."""
    import triangle

    from delmesh.compat import triangle as compat

    d = triangle.load(str(DATA), stem)
    for _ in range(30):
        compat.triangulate(d, switches)
        triangle.triangulate(d, switches)
    if address_map:
        write_address_map(address_map)
    subprocess.run(["callgrind_control", "-i", "on", str(os.getpid())], capture_output=True)
    for _ in range(pairs):
        compat.triangulate(d, switches)
        triangle.triangulate(d, switches)
    subprocess.run(["callgrind_control", "-i", "off", str(os.getpid())], capture_output=True)


def write_address_map(path: str) -> None:
    """Start address and name of every compiled function of every numba dispatcher."""
    import gc

    from numba.core.registry import CPUDispatcher

    rows = set()
    for obj in gc.get_objects():
        if isinstance(obj, CPUDispatcher):
            for compiled in obj.overloads.values():
                library = compiled.library
                # (numba internals: a library loaded from the cache keeps its functions
                # in the module it links into others, not in its final module)
                modules = [m for m in (library._final_module, getattr(library, "_shared_module", None)) if m]
                for function in (f for module in modules for f in module.functions):
                    if function.is_declaration:
                        continue
                    try:
                        address = library.get_pointer_to_function(function.name)
                    except Exception:  # noqa: BLE001 (not every symbol resolves)
                        continue
                    if address:
                        rows.add((address, _demangled(function.name)))
    with open(path, "w") as handle:
        for address, name in sorted(rows):
            handle.write(f"{address} {name}\n")


def _demangled(symbol: str) -> str:
    """module.function from numba's mangled name (_ZN7delmesh7kernels6refine4name...)."""
    parts = []
    rest = symbol[3:] if symbol.startswith("_ZN") else symbol
    while rest[:1].isdigit():
        digits = len(rest) - len(rest.lstrip("0123456789"))
        length = int(rest[:digits])
        parts.append(rest[digits:digits + length])
        rest = rest[digits + length:]
    return ".".join(parts[-2:]) if parts else symbol[:60]


def read_profile(profile: str, address_map: str | None = None) -> tuple[list[str], dict[tuple[str, str], list[int]]]:
    """Self cost per (where, function) from a callgrind profile: (event names, costs).

    where is the source file of the code (that of inlined code where callgrind knows it),
    or for code without one the object file it lies in ("???" for numba's JIT code).
    With an address map (a --dump-instr=yes profile), compiled code without a name
    (numba's) is attributed to the mapped function starting at or below it.
    """
    starts, mapped = [], []
    if address_map:
        for line in open(address_map):
            address, name = line.split(None, 1)
            starts.append(int(address))
            mapped.append(name.strip())
    events: list[str] = []
    n_positions = 1
    names: dict[tuple[str, str], str] = {}  # (fn, fl or ob, id) -> name: callgrind's name compression
    current = {"fl": "?", "fi": "?", "fn": "?", "ob": "???"}
    address = 0
    skip = False
    costs: dict[tuple[str, str], list[int]] = {}
    for line in open(profile):
        if line.startswith("positions:"):
            n_positions = len(line.split()) - 1
        elif line.startswith("events:"):
            events = line.split()[1:]
        elif re.match(r"c?(fl|fi|fe|fn|ob)=", line):
            kind, _, value = line.rstrip("\n").partition("=")
            m = re.match(r"\((\d+)\)(?: (.*))?", value)
            # files (fl, fi, fe, cfi, cfl) share ids, as do objects (ob, cob)
            space = "fn" if kind in ("fn", "cfn") else "ob" if kind in ("ob", "cob") else "fl"
            if m and m.group(2):
                names[(space, m.group(1))] = m.group(2)
            name = names.get((space, m.group(1)), m.group(1)) if m else value
            if kind == "ob":
                current["ob"] = name
            elif kind in ("fi", "fe"):
                current["fi"] = name  # costs of inlined code are the inlined file's
            elif kind in ("fl", "fn"):
                current[kind] = name
                current["fi"] = current["fl"]
        elif line.startswith("calls="):
            skip = True  # the next line is the call's inclusive cost
        elif line[:1] in "0123456789+-*":
            tokens = line.split()
            token = tokens[0]
            if token != "*":
                number = token.lstrip("+-")
                value = int(number, 16) if number.startswith("0x") else int(number)
                address = address + value if token[0] == "+" else address - value if token[0] == "-" else value
            if skip:
                skip = False
                continue
            function = current["fn"]
            if starts and (function.startswith("0x") or "???" in function):
                i = bisect.bisect_right(starts, address) - 1
                function = "delmesh " + mapped[i] if i >= 0 and address - starts[i] < 200_000 else \
                    "compiled code (unmapped)"
            # (numpy's C code has no source files either: its object file tells it apart)
            key = (current["fi"] if "???" not in current["fi"] else current["ob"], function)
            row = costs.setdefault(key, [0] * len(events))
            for i, v in enumerate(tokens[n_positions:]):
                row[i] += int(v)
    return events, costs


def category(location: str) -> str:
    """Where code lives, from its source or object file as read_profile names it."""
    if "???" in location:
        return "delmesh: numba-compiled code"
    if "numpy" in location:
        return "numpy's C code (both)"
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


def report(events: list[str], costs: dict[tuple[str, str], list[int]], pairs: int, by_function: bool,
           top: int = 40) -> None:
    """Print the costs per pair, summed by category (or by function, most L1i misses first)."""
    col = {name: i for i, name in enumerate(events)}
    totals: dict[str, list[int]] = collections.defaultdict(lambda: [0] * len(events))
    for (location, function), row in costs.items():
        total = totals[function if by_function else category(location)]
        for i, v in enumerate(row):
            total[i] += v
    order = "I1mr" if by_function else "Ir"
    rows = sorted(totals.items(), key=lambda kv: -kv[1][col[order]])
    print(f"per (delmesh, Triangle) pair, {pairs} pairs" + ("; by L1i misses" if by_function else ""))
    print(f"{'function' if by_function else 'where':52s}{'instructions':>14}{'L1i misses':>12}{'L1d misses':>12}")
    for name, row in rows[:top] if by_function else rows:
        d1 = row[col["D1mr"]] + row[col["D1mw"]]
        print(f"{name[:52]:52s}{row[col['Ir']] // pairs:>14}{row[col['I1mr']] // pairs:>12}{d1 // pairs:>12}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stem", default="face")
    parser.add_argument("--switches", default="pq33Q")
    parser.add_argument("--pairs", type=int, default=200)
    parser.add_argument("--functions", action="store_true", help="per function instead of per library")
    parser.add_argument("--workload", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--address-map", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.workload:
        workload(args.stem, args.switches, args.pairs, args.address_map)
        return
    with tempfile.TemporaryDirectory() as tmp:
        profile = os.path.join(tmp, "callgrind.out")
        address_map = os.path.join(tmp, "addresses.txt")
        command = ["valgrind", "--tool=callgrind", "--instr-atstart=no", "--cache-sim=yes",
                   f"--callgrind-out-file={profile}"]
        if args.functions:
            command.append("--dump-instr=yes")
        command += [sys.executable, __file__, "--workload", "--stem", args.stem, "--switches", args.switches,
                    "--pairs", str(args.pairs)]
        if args.functions:
            command += ["--address-map", address_map]
        subprocess.run(command, check=True, capture_output=True)
        events, costs = read_profile(profile, address_map if args.functions else None)
        report(events, costs, args.pairs, args.functions)


if __name__ == "__main__":
    main()
