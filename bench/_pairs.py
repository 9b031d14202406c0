"""Timing delmesh against Triangle call by call, shared by the bench scripts."""
from __future__ import annotations

import time
from collections.abc import Callable

MAX_SMALL_REPEATS = 500


def alternate(ours: Callable, theirs: Callable, repeats: int):
    """Run ours() and theirs() alternately; return (our times, their times, per-run
    ratios, our last result, their last result).

    The first pair is untimed: it may load compiled code (a kernel signature not used
    before in this process takes ~0.1 s to load from numba's cache, which made a 70 us
    case look large). A small case (a pair of calls under 10 ms) gets a second untimed
    pair (caches, allocator), then enough pairs to be timed for about 0.3 s: three
    calls of 0.1 ms each measured mostly the noise of this shared machine. A large case
    counts its second pair as the first of ``repeats`` runs.
    """
    ours_s, theirs_s, ratios = [], [], []

    def pair():
        t0 = time.perf_counter()
        a = ours()
        t1 = time.perf_counter()
        b = theirs()
        t2 = time.perf_counter()
        return a, b, t1 - t0, t2 - t1

    pair()
    out, ref, t_ours, t_theirs = pair()
    if t_ours + t_theirs > 0.01:
        ours_s.append(t_ours)
        theirs_s.append(t_theirs)
        ratios.append(t_ours / t_theirs)
        repeats -= 1
    else:
        repeats = max(repeats, min(MAX_SMALL_REPEATS, int(0.3 / (t_ours + t_theirs))))
    for _ in range(repeats):
        out, ref, t_ours, t_theirs = pair()
        ours_s.append(t_ours)
        theirs_s.append(t_theirs)
        ratios.append(t_ours / t_theirs)
    return ours_s, theirs_s, ratios, out, ref
