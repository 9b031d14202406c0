"""The long robustness campaign (issue 15, item 2): thousands of checked cases.

Runs the families of tests/stress_cases.py, each case (family, seed, switch-set name,
transform) in a forked child process with a deadline, so that a hang is detected and a
crash stays in its child; checks every result exactly (tests/stress_check.py); compares
the triangle count with PyPI triangle's on the same input (in the same child, after
delmesh, with its own deadline: it can loop forever or crash the interpreter); prints
every failure with the command that reruns it as it happens, and at the end a summary
table per family and per transform and the smallest failing case of each failure class.

    python bench/stress.py [--cases N] [--minutes M] [--families lattice,star] [--first-seed S] [--dump F]
    python bench/stress.py --family lattice --seed 123 --switches pq25 --transform shift1e6

The second form reruns one case and prints everything about it (add --write PREFIX to
save its input as PREFIX.poly; --dump FILE writes one line per case, its key, outcome,
triangle count and warnings, for comparing two trees case by case). Run it against a
fixed tree with
``PYTHONPATH=path/to/src``. Failure kinds: invalid (an invalid mesh), nan (non-finite
coordinates), not-delaunay (a valid mesh without the promised Delaunay property),
budget (the "safety budget" RuntimeError), exception (any other), hang (no result
within --timeout seconds), crash (the child died); angle misses (triangles below the
bound outside the wedges of input angles below 60 degrees) are counted separately for
inputs whose input angles are all >= 60 degrees and for the others.
"""
from __future__ import annotations

import argparse
import multiprocessing
import re
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import triangle

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from stress_cases import (FAMILIES, TRANSFORMS, Case, CaseUnavailable, make_case, plan,  # noqa: E402
                          precision_limited, run_and_check, warm_up)

CASCADE_WARNING = "could only continue a cascade"
FAILURES = ("invalid", "nan", "not-delaunay", "budget", "exception", "hang", "crash")


@dataclass
class Result:
    """One case's record: ``kind`` is one of valid, FAILURES, or unavailable."""

    key: tuple
    kind: str
    message: str = ""
    label: str = ""
    n_input: int = 0
    min_input_angle: float = 180.0
    n_triangles: int = 0
    angle_misses: int = 0
    wedge_misses: int = 0
    area_misses: int = 0
    user_misses: int = 0
    seconds: float = 0.0
    triangle: str = ""  # PyPI triangle: ok, timeout, crash, error, skipped
    triangle_count: int | None = None
    warnings: list = field(default_factory=list)

    @property
    def limited(self) -> bool:
        """delmesh warned that features below double precision were left unrefined, or
        that it left triangles where splitting them could only continue a cascade."""
        return precision_limited(self.warnings) or any(CASCADE_WARNING in w for w in self.warnings)

    @property
    def unexplained_miss(self) -> bool:
        """Triangles below the bound on an input whose angles are all >= 60 degrees,
        without a precision-limit warning: the failure of the issue's criterion."""
        return self.angle_misses > 0 and self.min_input_angle >= 60 and not self.limited

    @property
    def rerun(self) -> str:
        family, seed, switches, transform = self.key
        return (f"python bench/stress.py --family {family} --seed {seed} --switches {switches} "
                f"--transform {transform}")


def _child(send, key, compare: bool) -> None:
    """In the forked child: build, mesh, check, compare; report each stage to the parent."""
    try:
        case = make_case(*key)
    except CaseUnavailable as exc:
        send.send(("unavailable", str(exc)))
        return
    send.send(("ready", case.label, len(case.data["vertices"]), case.min_input_angle))
    outcome = run_and_check(case)
    send.send(("checked", outcome))
    if compare and case.triangle is not None:
        out = triangle.triangulate(case.triangle_data, case.triangle)
        send.send(("triangle", len(out.get("triangles", ()))))


def run_case(key, timeout: float, triangle_timeout: float, compare: bool = True) -> Result:
    """Run one case in a forked child with deadlines: building it (refined inputs run
    PyPI triangle) and meshing + checking it get ``timeout`` seconds each, PyPI triangle
    ``triangle_timeout``."""
    ctx = multiprocessing.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(send, key, compare))  # (not a daemon: refined builds fork)
    t0 = time.perf_counter()
    proc.start()
    send.close()
    res = Result(key, "hang")

    def message(deadline):
        if not recv.poll(deadline):
            return None
        try:
            return recv.recv()
        except EOFError:
            return "eof"

    try:
        msg = message(timeout)
        if msg is None or msg == "eof":
            res.kind = "unavailable"
            res.message = "building the case: " + ("timed out" if msg is None else "crashed")
            return res
        if msg[0] == "unavailable":
            res.kind, res.message = "unavailable", msg[1]
            return res
        _, res.label, res.n_input, res.min_input_angle = msg
        t1 = time.perf_counter()
        msg = message(timeout)
        if msg is None:
            res.kind, res.message, res.seconds = "hang", f"no result in {timeout:g} s", time.perf_counter() - t1
            return res
        if msg == "eof":
            proc.join()
            res.kind, res.message = "crash", f"the child died (exit code {proc.exitcode})"
            return res
        outcome = msg[1]
        res.kind, res.message, res.seconds = outcome.kind, outcome.message, outcome.seconds
        res.warnings = outcome.warnings
        if outcome.verdict is not None:
            v = outcome.verdict
            res.n_triangles, res.angle_misses, res.wedge_misses = v.n_triangles, v.angle_misses, v.wedge_misses
            res.area_misses, res.user_misses = v.area_misses, v.user_misses
        res.triangle = "skipped"
        if compare and not key[2].endswith("u"):
            msg = message(triangle_timeout)
            res.triangle = "timeout" if msg is None else "crash" if msg == "eof" else "ok"
            res.triangle_count = msg[1] if res.triangle == "ok" else None
        return res
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join()
        recv.close()
        res.seconds = res.seconds or time.perf_counter() - t0


def failure_class(res: Result) -> str:
    """A failure's class: its kind and its message without the exception's name, the
    details after a colon or semicolon, and the numbers."""
    text = re.sub(r"^\w+(Error|Exception): ", "", res.message)
    text = re.sub(r"[:;(\[].*", "", text)
    text = re.sub(r"[-+]?\d[\d.e+-]*", "#", text).strip()
    if res.kind == "budget":  # the criterion: none with input angles >= 60 and bounds <= 33
        hard = res.min_input_angle >= 60 and int(re.search(r"q(\d+)", res.key[2]).group(1)) <= 33
        text += " (input angles >= 60, bound <= 33)" if hard else " (small input angles or bound 34)"
    return f"{res.kind}: {text}" if text else res.kind


def summary(results: list[Result]) -> str:
    """The per-family and per-transform tables and the smallest case of each failure class."""
    cols = ["cases", "valid"] + list(FAILURES) + ["miss>=60", "limited", "miss<60", "wedge", "area/u", "unavail",
                                                  "tri ok", "ratio"]
    lines = []

    def row(name, rs):
        done = [r for r in rs if r.kind != "unavailable"]
        ratios = [r.n_triangles / r.triangle_count for r in done
                  if r.kind == "valid" and r.triangle == "ok" and r.triangle_count]
        vals = [len(done), sum(r.kind == "valid" for r in done)]
        vals += [sum(r.kind == k for r in done) for k in FAILURES]
        vals += [sum(r.unexplained_miss for r in done), sum(r.limited for r in done),
                 sum(r.angle_misses > 0 for r in done if r.min_input_angle < 60),
                 sum(r.wedge_misses > 0 and r.angle_misses == 0 for r in done),
                 sum(r.area_misses + r.user_misses > 0 for r in done),
                 sum(r.kind == "unavailable" for r in rs), sum(r.triangle == "ok" for r in done)]
        vals.append(f"{statistics.median(ratios):.3f}" if ratios else "-")
        lines.append(f"{name:<12}" + "".join(f"{v!s:>{max(len(c), 5) + 1}}" for v, c in zip(vals, cols)))

    for title, groups in (("family", sorted({r.key[0] for r in results})),
                          ("transform", [t for t in TRANSFORMS if any(r.key[3] == t for r in results)])):
        lines.append(f"{title:<12}" + "".join(f"{c:>{max(len(c), 5) + 1}}" for c in cols))
        index = 0 if title == "family" else 3
        for g in groups:
            row(g, [r for r in results if r.key[index] == g])
        row("all", results)
        lines.append("")
    lines.append("miss>=60 / miss<60: cases with triangles below the bound outside every small-angle wedge,")
    lines.append("  on inputs whose input angles are all >= 60 degrees (without a precision-limit warning)")
    lines.append("  / not; limited: cases where delmesh warned that features below double precision were")
    lines.append("  left unrefined (their misses are not counted in miss>=60); wedge: such triangles only in")
    lines.append("  wedges of input angles < 60; ratio: median delmesh / Triangle triangle count (valid cases")
    lines.append("  where Triangle finished)")
    classes: dict[str, list[Result]] = {}
    for r in results:
        if r.kind in FAILURES:
            classes.setdefault(failure_class(r), []).append(r)
        elif r.unexplained_miss:
            classes.setdefault("angle miss (input angles >= 60)", []).append(r)
    if classes:
        lines.append("")
        lines.append("failure classes (count, smallest case):")
        for name, rs in sorted(classes.items(), key=lambda kv: -len(kv[1])):
            r = min(rs, key=lambda r: (r.n_input, r.key[1]))
            lines.append(f"  {len(rs):5d}  {name}")
            lines.append(f"         {r.rerun}   # {r.label}: {r.message[:100]}")
    return "\n".join(lines)


def report(res: Result) -> None:
    """Print a failure (or an angle miss on an input without small angles) as it happens."""
    if res.kind in FAILURES or res.unexplained_miss:
        what = res.kind if res.kind in FAILURES else f"angle miss ({res.angle_misses} triangles)"
        print(f"FAIL {what}: {' '.join(map(str, res.key))} [{res.label}] {res.message[:200]}", flush=True)
        print(f"     rerun: {res.rerun}", flush=True)


def write_poly(case: Case, prefix: str) -> None:
    """Write the case's input as a Triangle .poly file (vertices, segments, holes, regions)."""
    d = case.data
    V, S = d["vertices"], np.asarray(d.get("segments", np.zeros((0, 2))), np.int64).reshape(-1, 2)
    H = np.asarray(d.get("holes", np.zeros((0, 2)))).reshape(-1, 2)
    R = np.asarray(d.get("regions", np.zeros((0, 4)))).reshape(-1, 4)
    out = [f"{len(V)} 2 0 0"] + [f"{i} {x!r} {y!r}" for i, (x, y) in enumerate(V.tolist())]
    out += [f"{len(S)} 0"] + [f"{i} {a} {b}" for i, (a, b) in enumerate(S.tolist())]
    out += [f"{len(H)}"] + [f"{i} {x!r} {y!r}" for i, (x, y) in enumerate(H.tolist())]
    out += [f"{len(R)}"] + [f"{i} {x!r} {y!r} {a!r} {m!r}" for i, (x, y, a, m) in enumerate(R.tolist())]
    Path(prefix + ".poly").write_text("\n".join(out) + "\n")


def one(args) -> None:
    """Rerun one case and print all about it."""
    key = (args.family, args.seed, args.switches, args.transform)
    case = make_case(*key)
    print(f"case {' '.join(map(str, key))}: {case.label}")
    print(f"  delmesh -{case.delmesh}; PyPI triangle -{case.triangle}; {len(case.data['vertices'])} vertices, "
          f"{len(case.expect.segments)} segments; smallest input angle {case.min_input_angle:.4g} degrees")
    if args.write:
        write_poly(case, args.write)
        print(f"  input written to {args.write}.poly")
    res = run_case(key, args.timeout, args.triangle_timeout)
    print(f"  {res.kind} in {res.seconds:.2f} s: {res.n_triangles} triangles, {res.angle_misses} below the bound "
          f"outside small-angle wedges, {res.wedge_misses} inside, {res.area_misses} over the area bound, "
          f"{res.user_misses} flagged by -u")
    if res.message:
        print(f"  {res.message}")
    for w in res.warnings:
        print(f"  warning: {w}")
    print(f"  PyPI triangle: {res.triangle} {res.triangle_count if res.triangle_count is not None else ''}")


def write_dump(results: list[Result], path: str) -> None:
    """One tab-separated line per case: family, seed, switches, transform, outcome,
    triangle count, the warnings' first 80 characters (joined by ' | ')."""
    lines = ["\t".join(map(str, r.key)) + f"\t{r.kind}\t{r.n_triangles}\t"
             + " | ".join(w[:80] for w in r.warnings) for r in results]
    Path(path).write_text("\n".join(lines) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=1000, help="stop after this many cases")
    parser.add_argument("--minutes", type=float, default=40.0, help="stop after this many minutes")
    parser.add_argument("--families", default=",".join(FAMILIES))
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds for delmesh and the check")
    parser.add_argument("--triangle-timeout", type=float, default=30.0)
    parser.add_argument("--no-triangle", action="store_true", help="skip the comparison with PyPI triangle")
    parser.add_argument("--family", help="rerun one case: its family (with --seed, --switches, --transform)")
    parser.add_argument("--seed", type=int)
    parser.add_argument("--switches")
    parser.add_argument("--transform", default="none", choices=list(TRANSFORMS))
    parser.add_argument("--write", help="with one case: write its input to WRITE.poly")
    parser.add_argument("--dump", help="write each case's key, outcome, triangle count and warnings to DUMP")
    args = parser.parse_args()
    if args.family:
        one(args)
        return
    families = args.families.split(",")
    warm_up()
    results: list[Result] = []
    stop = time.time() + 60 * args.minutes
    try:
        for key in plan(families, args.first_seed):
            if len(results) >= args.cases or time.time() > stop:
                break
            res = run_case(key, args.timeout, args.triangle_timeout, compare=not args.no_triangle)
            results.append(res)
            report(res)
            if len(results) % 50 == 0:
                print(f"... {len(results)} cases", flush=True)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
    if args.dump:
        write_dump(results, args.dump)
    print()
    print(summary(results))


if __name__ == "__main__":
    main()
