"""Spatial ordering of points for incremental insertion.

Inserting points in the order of a space-filling curve keeps consecutive points close
together, so the point-location walk from the previously inserted triangle takes a
handful of steps and the triangles it touches are still in cache. We use the Hilbert
curve on a 2**16 x 2**16 grid over the bounding box: the key of a point is its cell's
index along the curve, computed from a small state table one level at a time, and the
keys are sorted by an LSD radix sort (passes of 11 bits), several times faster than a
comparison sort at 1e6 keys. The grid is only as fine as the point count needs.
"""
import numpy as np

from ._config import helper, kernel

HILBERT_BITS = 16  # at most 2**16 cells per side: keys of at most 32 bits
SMALL_SORT = 64  # up to this many keys, radix_argsort_u32 sorts by insertion


def _hilbert_tables():
    """State tables of the Hilbert curve, one level (two bits of key) per lookup.

    The state is the symmetry applied to the remaining lower bits, (swap << 1) | flip
    (the four transforms commute, so composing them is XOR). For a state and the raw
    bits (bx, by) of one level, the table gives the key digit and the next state.
    """
    digit = np.zeros(16, dtype=np.uint32)
    next_state = np.zeros(16, dtype=np.uint32)
    for state in range(4):
        swap, flip = state >> 1, state & 1
        for raw in range(4):
            bx, by = raw >> 1, raw & 1
            if flip:
                bx, by = bx ^ 1, by ^ 1
            if swap:
                bx, by = by, bx
            new_swap, new_flip = swap, flip
            if by == 0:
                if bx == 1:
                    new_flip ^= 1
                new_swap ^= 1
            digit[4 * state + raw] = (3 * bx) ^ by
            next_state[4 * state + raw] = 2 * new_swap + new_flip
    return digit, next_state


_DIGIT, _NEXT_STATE = _hilbert_tables()


@helper
def hilbert_levels(n):
    """Levels of the curve worth computing for n points: about 4 points per finest cell
    would leave ties, so go 3 levels (64 cells per point) deeper than log4(n).
    (Compiled, so that kernels can call it too.)"""
    levels = 3
    while (1 << (2 * (levels - 3))) < n and levels < HILBERT_BITS:
        levels += 1
    return levels


@kernel
def hilbert_keys(points, levels):
    """Hilbert-curve index of each point's cell in a 2**levels grid over the bounding box.

    points: (n, 2) float64, finite; levels <= 16. Returns (n,) uint32 keys < 4**levels.
    """
    n = points.shape[0]
    keys = np.empty(n, dtype=np.uint32)
    if n == 0:
        return keys
    xmin = points[0, 0]
    xmax = xmin
    ymin = points[0, 1]
    ymax = ymin
    for i in range(n):
        x = points[i, 0]
        y = points[i, 1]
        xmin = min(xmin, x)
        xmax = max(xmax, x)
        ymin = min(ymin, y)
        ymax = max(ymax, y)
    side = 1 << levels
    # One scale for both axes keeps the curve's locality isotropic.
    extent = max(xmax - xmin, ymax - ymin)
    scale = (side - 1) / extent if extent > 0.0 else 0.0
    for i in range(n):
        qx = np.uint32((points[i, 0] - xmin) * scale)
        qy = np.uint32((points[i, 1] - ymin) * scale)
        d = np.uint32(0)
        state = np.uint32(0)
        for level in range(levels - 1, -1, -1):
            raw = (((qx >> level) & 1) << 1) | ((qy >> level) & 1)
            j = 4 * state + raw
            d = (d << 2) | _DIGIT[j]
            state = _NEXT_STATE[j]
        keys[i] = d
    return keys


@kernel
def radix_argsort_u32(keys, key_bits):
    """Stable argsort of (n,) uint32 keys below 2**key_bits by LSD radix passes of 11 bits.

    Returns (n,) int64.
    """
    n = keys.shape[0]
    order = np.arange(n)
    if n <= SMALL_SORT:
        # a few dozen keys: insertion sort (each radix pass clears and scans 2048 buckets)
        for i in range(1, n):
            k = order[i]
            j = i - 1
            while j >= 0 and keys[order[j]] > keys[k]:
                order[j + 1] = order[j]
                j -= 1
            order[j + 1] = k
        return order
    scratch = np.empty(n, dtype=np.int64)
    radix_bits = 11
    buckets = 1 << radix_bits
    mask = buckets - 1
    counts = np.empty(buckets, dtype=np.int64)
    for shift in range(0, key_bits, radix_bits):
        counts[:] = 0
        for i in range(n):
            counts[(keys[i] >> shift) & mask] += 1
        total = 0
        for b in range(buckets):
            c = counts[b]
            counts[b] = total
            total += c
        for i in range(n):
            k = order[i]
            b = (keys[k] >> shift) & mask
            scratch[counts[b]] = k
            counts[b] += 1
        order, scratch = scratch, order
    return order


@kernel
def hilbert_order(points, levels):
    """Permutation (n,) int64 that sorts (n, 2) float64 points along the Hilbert curve."""
    return radix_argsort_u32(hilbert_keys(points, levels), 2 * levels)


@kernel
def gather_rows(points, order):
    """points[order] for (n, 2) float64 points: a contiguous copy in the new order."""
    out = np.empty((order.shape[0], 2), dtype=np.float64)
    for i in range(order.shape[0]):
        k = order[i]
        out[i, 0] = points[k, 0]
        out[i, 1] = points[k, 1]
    return out
