"""Tests for the exact-sign predicates in delmesh.kernels.predicates.

The reference for every sign is exact rational arithmetic (fractions.Fraction
applied to the binary64 inputs, which Fraction converts exactly).  The inputs
concentrate on nearly degenerate configurations, where a plain floating-point
determinant is known to get the sign wrong (checked explicitly below, so the
test data is not trivially easy).
"""
import math
import os
import random
import subprocess
import sys
import textwrap
from fractions import Fraction
from itertools import combinations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from delmesh.kernels import _engine
from delmesh.kernels import predicates as P

JIT = _engine.mode() != _engine.INTERPRETED


def py(fn):
    """The interpreted version of a kernel (calling the interpreted versions of others)."""
    return _engine.interpreted(fn)


HYP = settings(
    max_examples=150,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


# ---------------------------------------------------------------------------
# exact references
# ---------------------------------------------------------------------------

def sgn(x):
    return int(x > 0) - int(x < 0)


def orient_ref(ax, ay, bx, by, cx, cy):
    ax, ay, bx, by, cx, cy = map(Fraction, (ax, ay, bx, by, cx, cy))
    return sgn((ax - cx) * (by - cy) - (ay - cy) * (bx - cx))


def incircle_ref(ax, ay, bx, by, cx, cy, dx, dy):
    """Sign of the 4x4 lifted determinant, expanded along the constant column.

    Uses raw (untranslated) coordinates, i.e. a different formula from the
    one in the implementation.
    """
    rows = []
    for x, y in ((ax, ay), (bx, by), (cx, cy), (dx, dy)):
        x, y = Fraction(x), Fraction(y)
        rows.append((x, y, x * x + y * y))

    def det3(r0, r1, r2):
        return (r0[0] * (r1[1] * r2[2] - r1[2] * r2[1])
                - r0[1] * (r1[0] * r2[2] - r1[2] * r2[0])
                + r0[2] * (r1[0] * r2[1] - r1[1] * r2[0]))

    a, b, c, d = rows
    # det [[x y l 1]] for rows a, b, c, d, expanded along the last column
    det4 = -det3(b, c, d) + det3(a, c, d) - det3(a, b, d) + det3(a, b, c)
    # positive for d inside the circle through a CCW triangle a, b, c
    return sgn(det4)


def check_orient(fn, ax, ay, bx, by, cx, cy):
    got = fn(ax, ay, bx, by, cx, cy)
    want = orient_ref(ax, ay, bx, by, cx, cy)
    assert sgn(got) == want, (ax, ay, bx, by, cx, cy, got, want)
    if want == 0:
        assert got == 0.0
    return want


def check_incircle(fn, ax, ay, bx, by, cx, cy, dx, dy):
    got = fn(ax, ay, bx, by, cx, cy, dx, dy)
    want = incircle_ref(ax, ay, bx, by, cx, cy, dx, dy)
    assert sgn(got) == want, (ax, ay, bx, by, cx, cy, dx, dy, got, want)
    if want == 0:
        assert got == 0.0
    return want


def naive_orient(ax, ay, bx, by, cx, cy):
    return (ax - cx) * (by - cy) - (ay - cy) * (bx - cx)


def naive_incircle(ax, ay, bx, by, cx, cy, dx, dy):
    adx, ady, bdx, bdy, cdx, cdy = ax - dx, ay - dy, bx - dx, by - dy, cx - dx, cy - dy
    return ((adx * adx + ady * ady) * (bdx * cdy - cdx * bdy)
            + (bdx * bdx + bdy * bdy) * (cdx * ady - adx * cdy)
            + (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady))


def ulp_steps(x, k):
    """x moved k representable doubles (k may be negative)."""
    direction = math.inf if k > 0 else -math.inf
    for _ in range(abs(k)):
        x = float(np.nextafter(x, direction))
    return x


def nudge(x, k, zero_step):
    """x moved k ulps; a zero moves to k * zero_step instead.

    One ulp of 0.0 is the subnormal 5e-324, which next to ordinary-sized
    coordinates is far outside the dynamic range the exact kernels guarantee.
    """
    if x == 0.0:
        return k * zero_step
    return ulp_steps(x, k)


def circle_points(r):
    """All integer points on the circle x**2 + y**2 == r**2, CCW by angle."""
    pts = []
    for x in range(-r, r + 1):
        y2 = r * r - x * x
        y = math.isqrt(y2)
        if y * y == y2:
            pts.append((x, y))
            if y:
                pts.append((x, -y))
    pts.sort(key=lambda p: math.atan2(p[1], p[0]))
    return pts


# ---------------------------------------------------------------------------
# error-free transformations
# ---------------------------------------------------------------------------

def _random_doubles(rng, n, lo_exp=-250, hi_exp=250):
    out = []
    for _ in range(n):
        m = rng.uniform(-1.0, 1.0)
        out.append(math.ldexp(m, rng.randint(lo_exp, hi_exp)))
    return out


def _sig_bits(x):
    """Number of significant bits of a double (0 for 0.0)."""
    if x == 0.0:
        return 0
    n, d = Fraction(abs(x)).as_integer_ratio()
    while n % 2 == 0:
        n //= 2
    return n.bit_length()


@pytest.mark.parametrize("impl", ["jit", "python"])
def test_error_free_transformations_are_exact(impl):
    get = (lambda f: f) if impl == "jit" else py
    two_sum, two_diff, fast_two_sum = get(P.two_sum), get(P.two_diff), get(P.fast_two_sum)
    two_product, split = get(P.two_product), get(P.split)
    rng = random.Random(1)
    xs = _random_doubles(rng, 600) + [1.0, 3.0, 1e300, -1e-300, 0.1, 2.0**52 + 1.0]
    ys = _random_doubles(rng, 600) + [2.0**-60, -3.0, -1e300, 1e-300, 0.2, -0.5]
    # same-binade pairs, where cancellation is complete
    for i in range(100):
        xs.append(1.0 + i * 2.0**-50)
        ys.append(1.0 + (i + 7) * 2.0**-52)
    for x, y in zip(xs, ys):
        fx, fy = Fraction(x), Fraction(y)
        s, e = two_sum(x, y)
        assert s == x + y and Fraction(s) + Fraction(e) == fx + fy
        d, e = two_diff(x, y)
        assert d == x - y and Fraction(d) + Fraction(e) == fx - fy
        big, small = (x, y) if abs(x) >= abs(y) else (y, x)
        s, e = fast_two_sum(big, small)
        assert Fraction(s) + Fraction(e) == fx + fy
        if abs(x) < 1e290 and abs(y) < 1e290 and 1e-290 < abs(x * y) < 1e290:
            p, e = two_product(x, y)
            assert p == x * y
            assert Fraction(p) + Fraction(e) == fx * fy, (x, y, p, e)
            assert abs(e) <= math.ulp(p) / 2
        if abs(x) < 1e290:
            hi, lo = split(x)
            assert Fraction(hi) + Fraction(lo) == fx
            assert _sig_bits(hi) <= 26 and _sig_bits(lo) <= 26, (x, hi, lo)


def test_two_product_with_full_mantissas_detects_fma_contraction():
    # Products whose error term needs all 106 bits: if the compiler fused any
    # multiply with an add/sub inside split/two_product, the error term or the
    # split halves would be wrong for many of these.
    rng = random.Random(2)
    bad = 0
    for _ in range(2000):
        x = 1.0 + rng.getrandbits(52) * 2.0**-52
        y = (1.0 + rng.getrandbits(52) * 2.0**-52) * rng.choice((1.0, -1.0))
        p, e = P.two_product(x, y)
        bad += Fraction(p) + Fraction(e) != Fraction(x) * Fraction(y)
    assert bad == 0
    # a case with a known nonzero error term: (1 + 2**-52)**2 = 1 + 2**-51 + 2**-104
    p, e = P.two_product(1.0 + 2.0**-52, 1.0 + 2.0**-52)
    assert p == 1.0 + 2.0**-51 and e == 2.0**-104


@pytest.mark.skipif(not JIT, reason="needs the JIT")
def test_no_fused_multiply_add_in_machine_code():
    # Recompile without the on-disk cache (numba cannot inspect cached code)
    # with otherwise identical flags, and look for fused multiply-add
    # instructions (x86 and AArch64 spellings) in the generated assembly.
    import re

    import numba

    from delmesh.kernels._config import JIT_OPTIONS

    opts = dict(JIT_OPTIONS, cache=False)
    _engine.compiled(P.orient2d)  # (numba in use: the kernels' globals are numba's dispatchers)
    cases = [
        (P.split, (1.5,)),
        (P.two_product_presplit, (1.5, 2.5, 2.0, 0.5)),
        (P.two_product, (1.5, 2.5)),
        (P.orient2d, (0.0, 0.0, 1.0, 0.0, 0.0, 1.0)),
        (P.incircle, (0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.2, 0.2)),
        (P.scale_expansion, (np.array([1.0, 2.0**60]), 2, 3.0, np.zeros(4))),
    ]
    fused = re.compile(r"\b(v?fn?m(add|sub)\w*)\b")
    for fn, args in cases:
        fresh = numba.njit(**opts)(fn.py_func)
        fresh(*args)
        for sig, asm in fresh.inspect_asm().items():
            assert re.search(r"\bv?mul", asm), (fn, "no multiply found: bogus asm?")
            hit = fused.search(asm.lower())
            assert hit is None, (fn, sig, hit and hit.group(0))


# ---------------------------------------------------------------------------
# expansion arithmetic
# ---------------------------------------------------------------------------

def _value(e, n):
    return sum((Fraction(v) for v in e[:n]), Fraction(0))


def _check_expansion(e, n):
    """Nonzero components unless n == 1, strictly increasing and non-overlapping."""
    assert n >= 1
    comps = [float(v) for v in e[:n]]
    if n > 1:
        assert all(v != 0.0 for v in comps)
    for lo, hi in zip(comps, comps[1:]):
        # every bit of lo lies below the lowest set bit of hi
        num, den = Fraction(abs(hi)).as_integer_ratio()
        low_bit = Fraction(num & -num, den)
        assert Fraction(abs(lo)) < low_bit, (lo, hi)


def _random_expansion(rng, count, buf_len=64):
    """Build an expansion as the exact sum of random doubles; returns (array, n, value)."""
    e = np.zeros(buf_len)
    tmp = np.zeros(buf_len)
    one = np.zeros(1)
    e[0] = 0.0
    n = 1
    exact = Fraction(0)
    base = rng.randint(-30, 30)
    for _ in range(count):
        v = math.ldexp(rng.uniform(-1, 1), base - rng.randint(0, 120))
        one[0] = v
        exact += Fraction(v)
        n = P.expansion_sum(e, n, one, 1, tmp)
        e[:n] = tmp[:n]
    return e, n, exact


def test_expansion_sum_scale_product_are_exact():
    rng = random.Random(3)
    for _ in range(150):
        e, ne, ve = _random_expansion(rng, rng.randint(1, 6))
        f, nf, vf = _random_expansion(rng, rng.randint(1, 6))
        assert _value(e, ne) == ve
        _check_expansion(e, ne)
        h = np.zeros(ne + nf)
        nh = P.expansion_sum(e, ne, f, nf, h)
        assert _value(h, nh) == ve + vf
        _check_expansion(h, nh)

        b = math.ldexp(rng.uniform(-1, 1), rng.randint(-40, 40))
        h = np.zeros(2 * ne)
        nh = P.scale_expansion(e, ne, b, h)
        assert _value(h, nh) == ve * Fraction(b)
        _check_expansion(h, nh)

        out = np.zeros(2 * ne * nf)
        scratch = np.zeros(2 * ne + 2 * ne * nf)
        nh = P.expansion_product(e, ne, f, nf, out, scratch)
        assert _value(out, nh) == ve * vf
        _check_expansion(out, nh)

        est = P.estimate(out, nh)
        exact = ve * vf
        assert abs(Fraction(est) - exact) <= abs(exact) * Fraction(1, 2**50)
        assert sgn(out[nh - 1]) == sgn(exact)


def test_expansion_zero_elimination():
    e = np.array([1.0, -1.0])       # not an expansion, but tests cancellation
    a = np.array([2.0**-60, 1.0])
    b = np.array([-2.0**-60, -1.0])
    h = np.zeros(4)
    n = P.expansion_sum(a, 2, b, 2, h)
    assert n == 1 and h[0] == 0.0
    n = P.scale_expansion(a, 2, 0.0, h)
    assert n == 1 and h[0] == 0.0
    n = P.scale_expansion(a, 2, 3.0, h)
    assert n == 2 and _value(h, n) == 3 * _value(a, 2)
    assert P.estimate(e, 2) == 0.0


# ---------------------------------------------------------------------------
# orient2d
# ---------------------------------------------------------------------------

def test_orient2d_basic_signs():
    assert P.orient2d(0.0, 0.0, 1.0, 0.0, 0.0, 1.0) > 0
    assert P.orient2d(0.0, 0.0, 0.0, 1.0, 1.0, 0.0) < 0
    assert P.orient2d(0.0, 0.0, 1.0, 1.0, 2.0, 2.0) == 0.0
    assert P.orient2d(0.0, 0.0, 1.0, 0.0, 0.0, 1.0) == pytest.approx(1.0)
    assert P.orient2d(1, 2, 3, 4, 5, 7) == pytest.approx(2.0)   # ints are accepted
    assert math.isnan(P.orient2d(math.nan, 0.0, 1.0, 0.0, 0.0, 1.0))
    assert math.isnan(P.orient2d(math.inf, 0.0, 1.0, 0.0, 0.0, 1.0))


def _kettner_grid(n):
    """Points p near (0.5, 0.5) on a grid of spacing 2**-53, q = (12, 12), r = (24, 24)."""
    u = 2.0**-53
    for i in range(n):
        for j in range(n):
            yield 0.5 + i * u, 0.5 + j * u


def test_orient2d_near_collinear_grid_matches_fraction():
    n = 48 if JIT else 12
    wrong_naive = 0
    zeros = 0
    for px, py_ in _kettner_grid(n):
        for args in ((px, py_, 12.0, 12.0, 24.0, 24.0),
                     (12.0, 12.0, 24.0, 24.0, px, py_),
                     (24.0, 24.0, px, py_, 12.0, 12.0)):
            want = check_orient(P.orient2d, *args)
            zeros += want == 0
            wrong_naive += sgn(naive_orient(*args)) != want
    # the data must be hard: plain floating point fails on a good part of it
    assert wrong_naive > n * n // 4
    assert zeros >= n  # the diagonal i == j is exactly collinear


def test_orient2d_exactly_collinear_and_one_ulp_off():
    rng = random.Random(5)
    count_nonzero = 0
    for _ in range(300):
        s = 2.0 ** rng.randint(-20, 20)
        ax, ay = rng.randint(-1000, 1000) * s, rng.randint(-1000, 1000) * s
        dx, dy = rng.randint(-50, 50) * s, rng.randint(-50, 50) * s
        if dx == 0 and dy == 0:
            continue
        k1, k2 = rng.randint(-9, 9), rng.randint(-9, 9)
        bx, by = ax + k1 * dx, ay + k1 * dy
        cx, cy = ax + k2 * dx, ay + k2 * dy
        assert check_orient(P.orient2d, ax, ay, bx, by, cx, cy) == 0
        for k in (-1, 1):
            for which in range(6):
                args = [ax, ay, bx, by, cx, cy]
                args[which] = nudge(args[which], k, s * 2.0**-200)
                count_nonzero += check_orient(P.orient2d, *args) != 0
    assert count_nonzero > 1000


@pytest.mark.parametrize("scale", [2.0**500, 2.0**-500, 1e150, 1e-150, 1e300, 1e-300])
def test_orient2d_extreme_scales(scale):
    rng = random.Random(int(math.log2(scale)) & 0xFFFF)
    exact_zero_expected = math.log2(scale).is_integer()
    for _ in range(150):
        d = (rng.randint(-40, 40), rng.randint(-40, 40))
        a = (rng.randint(-100, 100), rng.randint(-100, 100))
        k1, k2 = rng.randint(-5, 5), rng.randint(-5, 5)
        pts = [a, (a[0] + k1 * d[0], a[1] + k1 * d[1]), (a[0] + k2 * d[0], a[1] + k2 * d[1])]
        args = [float(v) * scale for p in pts for v in p]
        want = check_orient(P.orient2d, *args)
        if exact_zero_expected:
            assert want == 0
        for k in (-1, 1):
            moved = list(args)
            # nudge a nonzero coordinate (one ulp of 0.0 would be 5e-324,
            # outside the documented dynamic range next to 1e150)
            idx = rng.choice([i for i, v in enumerate(moved) if v != 0.0])
            moved[idx] = ulp_steps(moved[idx], k)
            check_orient(P.orient2d, *moved)


def test_orient2d_mixed_magnitudes_within_documented_range():
    rng = random.Random(6)
    for _ in range(200):
        big = 1e150 * rng.uniform(0.5, 2)
        tiny = 1e-140 * rng.uniform(0.5, 2)
        args = [big, tiny, -big, -tiny, 0.0, 0.0]
        check_orient(P.orient2d, *args)       # exactly collinear through the origin
        assert P.orient2d(*args) == 0.0
        args[5] = tiny * rng.choice((-1, 1))
        check_orient(P.orient2d, *args)
        args[4] = ulp_steps(big, 1)
        check_orient(P.orient2d, *args)


@pytest.mark.parametrize("offset", [1e6, 1e15, -1e15, 2.0**80])
def test_orient2d_large_offsets(offset):
    rng = random.Random(int(abs(offset)) % 1000)
    for _ in range(300):
        # integer lattice points (exact after the offset) on a line
        dx, dy = rng.randint(-7, 7), rng.randint(-7, 7)
        k1, k2 = rng.randint(1, 5), rng.randint(-5, -1)
        a = (offset + rng.randint(-3, 3), offset + rng.randint(-3, 3))
        b = (a[0] + k1 * dx, a[1] + k1 * dy)
        c = (a[0] + k2 * dx, a[1] + k2 * dy)
        args = [a[0], a[1], b[0], b[1], c[0], c[1]]
        want = check_orient(P.orient2d, *args)
        if abs(offset) < 2**52:      # the lattice is exact below 2**53
            assert want == 0
        # points of the unit square moved to the offset (rounded), then nudged
        pts = [(offset + rng.random(), offset + rng.random()) for _ in range(3)]
        args = [v for p in pts for v in p]
        check_orient(P.orient2d, *args)
        moved = list(args)
        idx = rng.randrange(6)
        moved[idx] = ulp_steps(moved[idx], rng.choice((-1, 1)))
        check_orient(P.orient2d, *moved)


def test_orient2d_binary_fraction_grid_many_zeros():
    rng = np.random.default_rng(7)
    vals = rng.integers(-6, 7, size=(4000, 6)) / 4.0 + rng.integers(-2, 3, size=(4000, 1)) * 1024.0
    zeros = 0
    for row in vals:
        zeros += check_orient(P.orient2d, *map(float, row)) == 0
    assert zeros > 100


def test_orient2d_integer_grid_collinear_exactly_zero():
    grid = [(float(x), float(y)) for x in range(5) for y in range(5)]
    zeros = 0
    for a, b, c in combinations(grid, 3):
        want = check_orient(P.orient2d, *a, *b, *c)
        zeros += want == 0
    assert zeros == 152  # collinear triples in a 5 x 5 grid (OEIS A000938)


def test_orient2d_permutation_antisymmetry():
    rng = random.Random(8)
    for _ in range(500):
        ax, ay = rng.uniform(-1, 1), rng.uniform(-1, 1)
        bx, by = rng.uniform(-1, 1), rng.uniform(-1, 1)
        t = rng.uniform(-2, 3)
        cx = ulp_steps(ax + t * (bx - ax), rng.randint(-2, 2))
        cy = ulp_steps(ay + t * (by - ay), rng.randint(-2, 2))
        s = sgn(P.orient2d(ax, ay, bx, by, cx, cy))
        assert sgn(P.orient2d(bx, by, cx, cy, ax, ay)) == s
        assert sgn(P.orient2d(cx, cy, ax, ay, bx, by)) == s
        assert sgn(P.orient2d(bx, by, ax, ay, cx, cy)) == -s
        assert s == orient_ref(ax, ay, bx, by, cx, cy)


def test_orient2d_subnormal_products():
    # Coordinates near 2**-535: the products in the float filter are subnormal,
    # where the relative error model fails; the underflow guard must send
    # these to the exact path.
    rng = random.Random(14)
    s = 2.0**-536
    for _ in range(3000):
        ax, ay, bx, by = (rng.uniform(-1, 1) * s for _ in range(4))
        t = rng.uniform(-2, 3)
        cx = ulp_steps(ax + t * (bx - ax), rng.randint(-1, 1))
        cy = ulp_steps(ay + t * (by - ay), rng.randint(-1, 1))
        check_orient(P.orient2d, ax, ay, bx, by, cx, cy)


def _orient_filter_terms(ax, ay, bx, by, cx, cy):
    left = (ax - cx) * (by - cy)
    right = (ay - cy) * (bx - cx)
    exact = ((Fraction(ax) - Fraction(cx)) * (Fraction(by) - Fraction(cy))
             - (Fraction(ay) - Fraction(cy)) * (Fraction(bx) - Fraction(cx)))
    return left - right, abs(left) + abs(right), exact


def test_orient2d_error_bound_covers_observed_rounding_errors():
    # The static filter constant must bound the actual error of the float
    # determinant.  The data is chosen so that the observed error exceeds
    # 1 * eps * detsum, so an underestimated constant fails here.
    rng = random.Random(15)
    eps = 2.0**-53
    worst = 0.0
    for _ in range(4000):
        ax, ay, bx, by = (rng.uniform(-1, 1) * 2.0 ** rng.randint(0, 3) for _ in range(4))
        t = rng.uniform(-2, 3)
        args = (ax, ay, bx, by, ax + t * (bx - ax), ay + t * (by - ay))
        for perm in (args, args[4:] + args[:4]):
            det, detsum, exact = _orient_filter_terms(*perm)
            if detsum == 0:
                continue
            ratio = abs(Fraction(det) - exact) / Fraction(detsum)
            assert ratio <= Fraction(P.ORIENT2D_ERRBOUND)
            worst = max(worst, float(ratio) / eps)
    assert worst > 1.0


def tame_floats(lo, hi):
    """Floats in [lo, hi] with tiny magnitudes replaced by 0: the exact kernels are exact
    for magnitudes within ~1e290 (orient2d) / 1e134 (incircle) of each other in one call
    (module docstring); a subnormal next to 1.0 is outside that range."""
    return st.floats(min_value=lo, max_value=hi).map(lambda v: 0.0 if abs(v) < 1e-100 else v)


orient_coord = st.floats(min_value=-1e100, max_value=1e100).map(
    lambda v: 0.0 if abs(v) < 1e-100 else v)


@HYP
@given(st.lists(orient_coord, min_size=6, max_size=6))
def test_orient2d_hypothesis_arbitrary(args):
    check_orient(P.orient2d, *args)


@HYP
@given(
    st.lists(tame_floats(-1e3, 1e3), min_size=4, max_size=4),
    tame_floats(-3.0, 4.0),  # a subnormal t put 1e-313 next to 1.0 (out of range)
    st.integers(min_value=-3, max_value=3),
    st.integers(min_value=-3, max_value=3),
    st.sampled_from([1.0, 1e6, 1e15, 2.0**-40, 2.0**400]),
)
def test_orient2d_hypothesis_near_collinear(ab, t, kx, ky, scale):
    ax, ay, bx, by = (v * scale for v in ab)
    cx = ulp_steps(ax + t * (bx - ax), kx)
    cy = ulp_steps(ay + t * (by - ay), ky)
    for args in ((ax, ay, bx, by, cx, cy), (cx, cy, ax, ay, bx, by)):
        check_orient(P.orient2d, *args)


# ---------------------------------------------------------------------------
# incircle
# ---------------------------------------------------------------------------

def test_incircle_basic_signs():
    # unit circle through (1,0), (0,1), (-1,0), CCW
    assert P.incircle(1.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0) > 0
    assert P.incircle(1.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 2.0) < 0
    assert P.incircle(1.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, -1.0) == 0.0
    # clockwise order flips the sign
    assert P.incircle(0.0, 1.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0) < 0
    assert P.incircle(5, 0, 3, 4, 0, 5, -3, 4) == 0.0       # ints are accepted
    assert math.isnan(P.incircle(math.nan, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0))
    assert math.isnan(P.incircle(1.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, -math.inf))


def _rot90(p, centre):
    x, y = p[0] - centre[0], p[1] - centre[1]
    return centre[0] - y, centre[1] + x


@pytest.mark.parametrize("centre", [(0, 0), (7, -3), (10**6, -10**6), (10**15, 10**15)])
def test_incircle_pythagorean_points_and_one_ulp_off(centre):
    rng = random.Random(sum(centre) % 9973)
    base = [(5, 0), (3, 4), (0, 5), (-3, 4)]
    quads = [base]
    q = base
    for _ in range(3):
        q = [_rot90(p, (0, 0)) for p in q]
        quads.append(q)
    pts65 = circle_points(65)
    for _ in range(40):
        quads.append(rng.sample(pts65, 4))
    hard = 0
    for quad in quads:
        pts = [(float(centre[0] + x), float(centre[1] + y)) for x, y in quad]
        args = [v for p in pts for v in p]
        assert check_incircle(P.incircle, *args) == 0
        # every point in the role of d (the translation point)
        for r in range(4):
            rolled = args[2 * r:] + args[:2 * r]
            assert P.incircle(*rolled) == 0.0
        for k in (-1, 1):
            for which in range(8):
                moved = list(args)
                moved[which] = nudge(moved[which], k, 2.0**-100)
                want = check_incircle(P.incircle, *moved)
                assert want != 0
                hard += sgn(naive_incircle(*moved)) != want
    if centre == (10**6, -10**6):
        # ulp(1e6) ~ 1e-10: the perturbed determinant is below the rounding
        # error of plain floating point, which gets some signs wrong
        assert hard > 0


@pytest.mark.parametrize("scale", [2.0**500, 2.0**-500, 2.0**-1000, 1e150, 1e-150, 1e100])
def test_incircle_extreme_scales(scale):
    rng = random.Random(9)
    exact_zero_expected = math.log2(scale).is_integer()
    pts25 = circle_points(25)
    for _ in range(40):
        quad = rng.sample(pts25, 4)
        cx, cy = rng.randint(-30, 30), rng.randint(-30, 30)
        args = [float(v) * scale for x, y in quad for v in (x + cx, y + cy)]
        want = check_incircle(P.incircle, *args)
        if exact_zero_expected:
            assert want == 0
        for k in (-1, 1):
            moved = list(args)
            idx = rng.choice([i for i, v in enumerate(moved) if v != 0.0])
            moved[idx] = ulp_steps(moved[idx], k)
            check_incircle(P.incircle, *moved)


def test_incircle_mixed_magnitudes_within_documented_range():
    rng = random.Random(10)
    for _ in range(100):
        big = 1e60 * rng.uniform(0.5, 2)
        tiny = 1e-60 * rng.uniform(0.5, 2)
        args = [big, 0.0, 0.0, big, -big, 0.0, tiny, rng.choice((-1, 1)) * tiny]
        check_incircle(P.incircle, *args)
        args[6] = 0.0
        args[7] = -big
        check_incircle(P.incircle, *args)   # exactly on the circle
        args[7] = ulp_steps(-big, rng.choice((-1, 1)))
        check_incircle(P.incircle, *args)


@pytest.mark.parametrize("offset", [1e6, 1e15])
def test_incircle_large_offset_rounded_circles(offset):
    rng = random.Random(11)
    for _ in range(150):
        r = rng.uniform(0.1, 10.0)
        angles = [rng.uniform(0, 2 * math.pi) for _ in range(4)]
        angles[:3] = sorted(angles[:3])
        args = []
        for t in angles:
            args += [offset + r * math.cos(t), offset + r * math.sin(t)]
        check_incircle(P.incircle, *args)
        moved = list(args)
        moved[6] = ulp_steps(moved[6], rng.choice((-2, -1, 1, 2)))
        check_incircle(P.incircle, *moved)


def test_incircle_binary_fraction_grid_many_zeros():
    rng = np.random.default_rng(12)
    vals = rng.integers(-4, 5, size=(2500, 8)) / 2.0
    zeros = 0
    for row in vals:
        zeros += check_incircle(P.incircle, *map(float, row)) == 0
    assert zeros > 50


def test_incircle_integer_grid_cocircular_exactly_zero():
    grid = [(float(x), float(y)) for x in range(4) for y in range(4)]
    zeros = 0
    for a, b, c, d in combinations(grid, 4):
        want = check_incircle(P.incircle, *a, *b, *c, *d)
        zeros += want == 0
    # cocircular or collinear quadruples among 16 grid points: each axis-parallel
    # or tilted rectangle/square, isosceles trapezoid, ... plus collinear 4-sets
    assert zeros > 100


def test_incircle_antisymmetry_under_swapping_points():
    rng = random.Random(13)
    pts = circle_points(25)
    for _ in range(300):
        quad = rng.sample(pts, 4)
        off = rng.choice((0.0, 0.5, 1e6 + 0.25))
        args = [float(v) + off for p in quad for v in p]
        idx = rng.choice([i for i, v in enumerate(args) if v != 0.0])
        args[idx] = ulp_steps(args[idx], rng.choice((-1, 1)))
        s = sgn(P.incircle(*args))
        a, b, c, d = args[0:2], args[2:4], args[4:6], args[6:8]
        assert s == incircle_ref(*args)
        assert sgn(P.incircle(*b, *a, *c, *d)) == -s
        assert sgn(P.incircle(*d, *b, *c, *a)) == -s      # d in the role of a
        assert sgn(P.incircle(*b, *c, *d, *a)) == -s      # cyclic shift of 4 = odd


def test_incircle_subnormal_products():
    # Differences near 2**-268: the degree-4 products in the filter are
    # subnormal or zero.
    rng = random.Random(16)
    s = 2.0**-268
    for _ in range(1500):
        cx, cy, r = rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.2, 2)
        args = []
        for _ in range(4):
            t = rng.uniform(0, 2 * math.pi)
            args += [(cx + r * math.cos(t)) * s, (cy + r * math.sin(t)) * s]
        check_incircle(P.incircle, *args)


def _incircle_filter_terms(ax, ay, bx, by, cx, cy, dx, dy):
    adx, ady, bdx, bdy = ax - dx, ay - dy, bx - dx, by - dy
    cdx, cdy = cx - dx, cy - dy
    bdxcdy, cdxbdy = bdx * cdy, cdx * bdy
    cdxady, adxcdy = cdx * ady, adx * cdy
    adxbdy, bdxady = adx * bdy, bdx * ady
    alift = adx * adx + ady * ady
    blift = bdx * bdx + bdy * bdy
    clift = cdx * cdx + cdy * cdy
    det = (alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy)
           + clift * (adxbdy - bdxady))
    permanent = ((abs(bdxcdy) + abs(cdxbdy)) * alift + (abs(cdxady) + abs(adxcdy)) * blift
                 + (abs(adxbdy) + abs(bdxady)) * clift)
    f = [Fraction(v) for v in (ax, ay, bx, by, cx, cy, dx, dy)]
    adx, ady, bdx, bdy = f[0] - f[6], f[1] - f[7], f[2] - f[6], f[3] - f[7]
    cdx, cdy = f[4] - f[6], f[5] - f[7]
    exact = ((adx * adx + ady * ady) * (bdx * cdy - cdx * bdy)
             + (bdx * bdx + bdy * bdy) * (cdx * ady - adx * cdy)
             + (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady))
    return det, permanent, exact


def test_incircle_error_bound_covers_observed_rounding_errors():
    # As for orient2d: the observed error on this data exceeds 2 * eps * permanent.
    rng = random.Random(17)
    eps = 2.0**-53
    worst = 0.0
    for _ in range(2500):
        cx, cy, r = rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0.5, 3)
        args = []
        for _ in range(4):
            t = rng.uniform(0, 2 * math.pi)
            args += [cx + r * math.cos(t), cy + r * math.sin(t)]
        det, permanent, exact = _incircle_filter_terms(*args)
        if permanent == 0:
            continue
        ratio = abs(Fraction(det) - exact) / Fraction(permanent)
        assert ratio <= Fraction(P.INCIRCLE_ERRBOUND)
        worst = max(worst, float(ratio) / eps)
    assert worst > 2.0


incircle_coord = st.floats(min_value=-1e60, max_value=1e60).map(
    lambda v: 0.0 if abs(v) < 1e-60 else v)


@HYP
@given(st.lists(incircle_coord, min_size=8, max_size=8))
def test_incircle_hypothesis_arbitrary(args):
    check_incircle(P.incircle, *args)


@HYP
@given(
    tame_floats(-1e3, 1e3),
    tame_floats(-1e3, 1e3),
    st.floats(min_value=1e-3, max_value=1e3),
    st.lists(tame_floats(0.0, 2 * math.pi), min_size=4, max_size=4),
    st.integers(min_value=-3, max_value=3),
    st.integers(min_value=-3, max_value=3),
    st.sampled_from([1.0, 1e6, 1e15, 2.0**-30, 2.0**200]),
)
def test_incircle_hypothesis_near_cocircular(cx, cy, r, angles, kx, ky, scale):
    args = []
    for t in angles:
        args += [(cx + r * math.cos(t)) * scale, (cy + r * math.sin(t)) * scale]
    args[6] = nudge(args[6], kx, 2.0**-100 * scale)
    args[7] = nudge(args[7], ky, 2.0**-100 * scale)
    check_incircle(P.incircle, *args)


@HYP
@given(
    st.lists(st.integers(min_value=0, max_value=11), min_size=4, max_size=4, unique=True),
    st.integers(min_value=-10**9, max_value=10**9),
    st.integers(min_value=-10**9, max_value=10**9),
    st.integers(min_value=-400, max_value=400),
    st.integers(min_value=-1, max_value=1),
)
def test_incircle_hypothesis_exact_circles(idx, ox, oy, e, k):
    pts = circle_points(5)       # 12 points
    scale = 2.0**e
    args = []
    for i in idx:
        args += [float(pts[i][0] + ox) * scale, float(pts[i][1] + oy) * scale]
    want = check_incircle(P.incircle, *args)
    assert want == 0
    args[7] = nudge(args[7], k, 2.0**-100 * scale)
    check_incircle(P.incircle, *args)


# ---------------------------------------------------------------------------
# the two stages of the exact kernels, separately
# ---------------------------------------------------------------------------

def test_expansion_stage_alone_on_degenerate_and_nearly_degenerate_input():
    # _orient2d_expansion / _incircle_expansion are stage 2 without the
    # small-integer shortcut, so integer input exercises them too.
    grid = [(float(x), float(y)) for x in range(4) for y in range(4)]
    for a, b, c in combinations(grid, 3):
        check_orient(P._orient2d_expansion, *a, *b, *c)
    for a, b, c, d in list(combinations(grid, 4))[::3]:
        check_incircle(P._incircle_expansion, *a, *b, *c, *d)
    for px, py_ in _kettner_grid(10):
        check_orient(P._orient2d_expansion, px, py_, 12.0, 12.0, 24.0, 24.0)
    rng = random.Random(18)
    pts = circle_points(65)
    for off in (0.0, 1e15, 0.375):
        for _ in range(30):
            quad = rng.sample(pts, 4)
            args = [float(v) + off for p in quad for v in p]
            assert check_incircle(P._incircle_expansion, *args) == 0
            args[3] = nudge(args[3], rng.choice((-1, 1)), 2.0**-100)
            assert check_incircle(P._incircle_expansion, *args) != 0


def test_small_integer_stage_values_are_exact():
    # Stage 1 claims that the plain float formula is exact for differences
    # that are integers below 2**26 (orient2d) / 2**12 (incircle).  Check the
    # value itself, at the extremes of that range and beyond it.
    rng = random.Random(20)

    def orient_exact_value(a, b, c, d):
        return Fraction(a) * Fraction(d) - Fraction(b) * Fraction(c)

    def incircle_exact_value(x1, y1, x2, y2, x3, y3):
        x1, y1, x2, y2, x3, y3 = map(Fraction, (x1, y1, x2, y2, x3, y3))
        return ((x1 * x1 + y1 * y1) * (x2 * y3 - x3 * y2)
                + (x2 * x2 + y2 * y2) * (x3 * y1 - x1 * y3)
                + (x3 * x3 + y3 * y3) * (x1 * y2 - x2 * y1))

    lim_o, lim_i = 2**26 - 1, 2**12 - 1
    cases_o = [[lim_o, -lim_o, lim_o, lim_o], [lim_o, lim_o - 2, -lim_o + 4, lim_o]]
    cases_i = [[lim_i, -lim_i, -lim_i, lim_i, lim_i, lim_i],
               [lim_i, lim_i - 1, -lim_i, lim_i - 3, lim_i - 2, -lim_i]]
    for _ in range(300):
        cases_o.append([rng.choice((1, -1)) * rng.randint(lim_o - 1000, lim_o) for _ in range(4)])
        cases_i.append([rng.choice((1, -1)) * rng.randint(lim_i - 50, lim_i) for _ in range(6)])
    for scale in (1.0, 2.0**-30, 2.0**200):   # results stay representable
        for vals in cases_o:
            vals = [v * scale for v in vals]
            ok, det = P._orient2d_small_integer(*vals)
            assert ok and Fraction(det) == orient_exact_value(*vals)
        for vals in cases_i:
            vals = [v * scale for v in vals]
            ok, det = P._incircle_small_integer(*vals)
            assert ok and Fraction(det) == incircle_exact_value(*vals)
    # beyond the range: either rejected or still exact
    for _ in range(300):
        vals = [float(rng.randint(-2**29, 2**29)) for _ in range(4)]
        ok, det = P._orient2d_small_integer(*vals)
        assert not ok or Fraction(det) == orient_exact_value(*vals)
        vals = [float(rng.randint(-2**15, 2**15)) for _ in range(6)]
        ok, det = P._incircle_small_integer(*vals)
        assert not ok or Fraction(det) == incircle_exact_value(*vals)
    # non-integers (at the largest magnitude's scale) are rejected ...
    assert not P._orient2d_small_integer(2.0**25, 0.5, 1.0, 3.0)[0]
    assert not P._incircle_small_integer(2.0**11, 0.5, 1.0, 3.0, 1.0, 1.0)[0]
    # ... also when the scaling makes them underflow to zero
    # (true det -2**900; flushing 2**-100 to zero would give exactly 0)
    assert not P._orient2d_small_integer(2.0**1000, 2.0**-100, 2.0**1000, 0.0)[0]
    assert not P._incircle_small_integer(2.0**1000, 2.0**-100, 2.0**1000, 0.0,
                                         0.0, 2.0**1000)[0]
    assert P._orient2d_small_integer(0.0, 0.0, 0.0, 0.0) == (True, 0.0)


def test_wide_integer_spans_skip_the_small_integer_stage():
    # differences beyond 2**12 (incircle) / 2**26 (orient2d) that are odd
    # integers cannot be handled by stage 1; stage 2 must still give exact 0
    rng = random.Random(19)
    pts = circle_points(5525)
    assert len(pts) > 100
    for _ in range(60):
        quad = rng.sample(pts, 4)
        args = [float(v) for p in quad for v in p]
        assert check_incircle(P.incircle, *args) == 0
        idx = rng.randrange(8)
        args[idx] = nudge(args[idx], rng.choice((-1, 1)), 2.0**-40)
        assert check_incircle(P.incircle, *args) != 0
    for _ in range(200):
        d = (rng.randrange(1, 2**27, 2), rng.randrange(1, 2**27, 2))
        a = (rng.randrange(-2**30, 2**30), rng.randrange(-2**30, 2**30))
        args = [float(a[0]), float(a[1]), float(a[0] + d[0]), float(a[1] + d[1]),
                float(a[0] - 3 * d[0]), float(a[1] - 3 * d[1])]
        assert check_orient(P.orient2d, *args) == 0
        args[5] = ulp_steps(args[5], rng.choice((-1, 1)))
        check_orient(P.orient2d, *args)


# ---------------------------------------------------------------------------
# the interpreted engine (NUMBA_DISABLE_JIT=1 chooses it, as DELMESH_ENGINE=interpreted)
# ---------------------------------------------------------------------------

def test_pure_python_versions_small_subset():
    orient_py = py(P.orient2d)
    incircle_py = py(P.incircle)
    orient_exact_py = py(P._orient2d_exact)
    incircle_exact_py = py(P._incircle_exact)
    for px, py_ in _kettner_grid(6):
        for fn in (orient_py, orient_exact_py):
            check_orient(fn, px, py_, 12.0, 12.0, 24.0, 24.0)
    pts = [(5.0, 0.0), (3.0, 4.0), (0.0, 5.0), (-3.0, 4.0)]
    args = [v + 1e15 for p in pts for v in p]
    for fn in (incircle_py, incircle_exact_py):
        assert check_incircle(fn, *args) == 0
        for k in (-1, 1):
            moved = list(args)
            moved[7] = ulp_steps(moved[7], k)
            check_incircle(fn, *moved)
        big = [v * 2.0**500 for p in pts for v in p]
        assert check_incircle(fn, *big) == 0
    assert check_orient(orient_exact_py, 1e-300, 1e-300, 2e-300, 2e-300, 0.0, 0.0) == 0


_NOJIT_SCRIPT = textwrap.dedent("""
    import math
    from fractions import Fraction as F
    import sys
    from delmesh.kernels import predicates as P
    u = 2.0 ** -53
    for i in range(6):
        for j in range(6):
            a = (0.5 + i * u, 0.5 + j * u)
            got = P.orient2d(a[0], a[1], 12.0, 12.0, 24.0, 24.0)
            ref = (F(a[0]) - 24) * (F(12) - 24) - (F(a[1]) - 24) * (F(12) - 24)
            assert (got > 0) - (got < 0) == (ref > 0) - (ref < 0), (i, j, got)
    c = 1e15
    args = [5 + c, c, 3 + c, 4 + c, c, 5 + c, -3 + c, 4 + c]
    assert P.incircle(*args) == 0.0
    args[7] = math.nextafter(args[7], math.inf)
    assert P.incircle(*args) < 0
    args[7] = math.nextafter(math.nextafter(args[7], -math.inf), -math.inf)
    assert P.incircle(*args) > 0
    assert "numba" not in sys.modules  # (interpreted: numba is not even imported)
    print("ok")
""")


def test_runs_with_numba_disabled():
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    res = subprocess.run([sys.executable, "-c", _NOJIT_SCRIPT], env=env,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "ok"
