"""Exact-sign geometric predicates ``orient2d`` and ``incircle`` (numba kernels).

Both predicates evaluate the sign of a small determinant.  They follow the
scheme of J. R. Shewchuk, "Adaptive Precision Floating-Point Arithmetic and
Fast Robust Geometric Predicates" (Discrete Comput. Geom. 18, 1997): a cheap
floating-point evaluation guarded by a proven error bound, backed by exact
expansion arithmetic when the guard cannot certify the sign.  The code below is
an independent implementation written from the published algorithms.

Filter (fast path)
------------------
The determinant is evaluated in binary64 on coordinates taken *relative to the
last point* (``c`` for orient2d, ``d`` for incircle).  Translation turns the
3x3 (resp. 4x4) determinant into a 2x2 (resp. 3x3) one, and the rounding error
becomes proportional to the "permanent" of the translated matrix (the same sum
of products with every term made non-negative).  For points that are close to
each other but far from the origin the permanent is tiny compared with the
untranslated one, so the filter keeps working at large offsets.

If ``|det| > B`` with ``B = A * permanent + guard`` the sign of ``det`` is the
exact sign and it is returned immediately; this costs a handful of
multiplications.  Otherwise an out-of-line kernel (``_orient2d_exact`` /
``_incircle_exact``) evaluates the determinant exactly.

Error bounds (eps = 2**-53, the unit roundoff of round-to-nearest binary64)
-------------------------------------------------------------------------
We use the model "exact = computed * (1 + t), |t| <= eps" for every operation
(valid for round-to-nearest), and abbreviate g_k = (1 + eps)**k - 1.

orient2d, A = (3 + 16 eps) eps.
    l = fl(acx*bcy), r = fl(acy*bcx), det = fl(l - r), S = |l| + |r|.
    The exact products are X = l (1+t1)(1+t2)(1+t3) (two rounded differences,
    one rounded product) and likewise Y, so |(X - Y) - (l - r)| <= g_3 S.
    The last subtraction cannot change a sign (round-to-nearest is monotone
    and fl(x - y) == 0 only if x == y), so the sign is right whenever
    |l - r| > g_3 S.  We have |l - r| >= |det| / (1+eps), S <= fl(S)(1+eps)
    and the computed bound fl(fl(A fl(S)) + guard) >= A fl(S) / (1+eps)**2.
    Hence |det| > B implies |l - r| > A S / (1+eps)**4, which suffices when
    A >= g_3 (1+eps)**4 = 3 eps + 15 eps**2 + O(eps**3).  (3 + 16 eps) eps
    satisfies this and is exactly representable.

incircle, A = (10 + 96 eps) eps.
    With u = fl(bdx*cdy), v = fl(cdx*bdy), alift = fl(fl(adx*adx) + fl(ady*ady)),
    P_a = fl(alift * fl(u - v)) and m_a = alift (|u| + |v|):
    * the exact lift L differs from alift by at most g_4 alift (difference,
      square, sum of two non-negative terms, counted in the model above);
    * the exact cross term C differs from u - v by at most g_3 (|u| + |v|);
    * so |L C - alift (u - v)| <= m_a (g_4 (1 + g_3) + g_3) = m_a (7 eps + 21 eps**2),
      and |P_a - alift (u - v)| <= g_2 m_a, total (9 eps + 22 eps**2) m_a.
    * det = fl(fl(P_a + P_b) + P_c); the inner sum adds at most
      eps (|P_a| + |P_b|) <= (eps + 2 eps**2)(m_a + m_b); the outer rounding is
      sign-preserving as above.  With M = m_a + m_b + m_c the sign is right when
      |Z| > (10 eps + 24 eps**2) M, Z = fl(P_a + P_b) + P_c.
    * The computed permanent (four roundings of non-negative terms) is
      >= M / (1+eps)**4, two more roundings build B, and |Z| >= |det|/(1+eps),
      so A >= (10 eps + 24 eps**2)(1+eps)**7 = 10 eps + 94 eps**2 + O(eps**3)
      suffices.  (10 + 96 eps) eps does, and is exactly representable.

Underflow guard.  The relative model fails for products that underflow
(absolute error up to eta = 2**-1075; additions never underflow inexactly).
We add ``guard = 2**-1000`` to the orient2d bound and ``2**-1000 (1 + alift +
blift + clift)`` to the incircle bound.  The incircle guard covers the
underflow of a cross product multiplied by a large lift: by AM-GM
|bdx cdy| <= (blift + clift) / 2, so all propagated underflow errors are below
eta (6 (alift + blift + clift) + 5), far less than the guard.  The guard is a
normal number, so the fast path never computes with subnormals.  Overflow
needs no extra code: an infinite or NaN product makes the bound (or det) inf
or NaN, both comparisons fail and the exact kernel takes over.

Exact kernels
-------------
Stage 1 (cheap, no arrays): if all coordinate differences are exact and,
after scaling by one power of two so that the largest is below 2**26
(orient2d) or 2**12 (incircle), all are integers, the plain floating-point
formula evaluates the determinant without any rounding.  This catches the
degenerate cases of integer and coarse binary grids, which are the common
reason for the filter to fail.

Stage 2 scales all coordinates by one power of two (exact; the sign of the
determinant is unchanged, since it is homogeneous) so that the
largest magnitude is just below 2**500 (orient2d) or 2**240 (incircle).  The
coordinate differences are formed exactly with ``two_diff`` as two-component
expansions and the determinant is evaluated with expansion products and sums
with zero elimination.  For inputs whose differences are exact (integer or
coarse binary-fraction coordinates) every difference has a single component
and the expansions stay short.  Exactness holds as long as every intermediate
product neither overflows nor underflows, which the scaling guarantees when
max|coordinate| / q < 2**1030 (orient2d) or < 2**500 (incircle), q being the
largest power of two of which every coordinate is an integer multiple.  Nonzero coordinates whose
magnitudes are within a factor of 1e290 (orient2d) / 1e134 (incircle) of each
other always satisfy this; beyond that the exact kernels may lose exactness
(inputs like (1e300, 1e-300) in the same call).
Non-finite inputs give NaN.

The magnitude returned by the exact kernels is an approximation of the true
determinant (clamped to the finite range, never rounded to zero); only the
sign is guaranteed.

Why fastmath is forbidden
-------------------------
The error-free transformations (two_sum, two_diff, split, two_product) compute
rounding errors as differences such as ``(a + b) - a`` that are zero in real
arithmetic.  Under fastmath LLVM may re-associate them to 0, contract
``c*a - a`` into a fused multiply-add (changing the rounding that Dekker's
split relies on), flush subnormals to zero, or assume no NaN/inf and drop the
comparisons that route overflowing inputs to the exact path.  All kernels are
therefore compiled with the project's ``kernel`` decorator (``fastmath=False``).
Every kernel is also valid plain Python, so the module works with
``NUMBA_DISABLE_JIT=1``.
"""
import math

from ._config import helper, inlined_helper, stack_empty

__all__ = [
    "orient2d",
    "incircle",
    "two_sum",
    "fast_two_sum",
    "two_diff",
    "split",
    "two_product",
    "two_product_presplit",
    "expansion_sum",
    "scale_expansion",
    "expansion_product",
    "negate_expansion",
    "estimate",
    "ORIENT2D_ERRBOUND",
    "INCIRCLE_ERRBOUND",
]

EPS = 2.0 ** -53
"""Unit roundoff of binary64 with round-to-nearest."""

SPLITTER = 2.0 ** 27 + 1.0
"""Dekker's splitting constant for 53-bit significands: 2**ceil(53/2) + 1."""

ORIENT2D_ERRBOUND = (3.0 + 16.0 * EPS) * EPS
INCIRCLE_ERRBOUND = (10.0 + 96.0 * EPS) * EPS

# Absolute slack covering products that underflow (see module docstring).
_UNDERFLOW_GUARD = 2.0 ** -1000

# Exponent targets for the power-of-two rescaling in the exact kernels: the
# largest |coordinate| is brought into [2**(T-1), 2**T).
#  orient2d: differences < 2**501, products < 2**1002, sums < 2**1004, and the
#            split multiplies values < 2**502 by 2**27: no overflow.
#  incircle: differences < 2**241, lifts and cross terms < 2**484 (split of
#            these stays < 2**512), lift * cross < 2**969, three terms < 2**971.
_ORIENT_TOP_EXP = 500
_INCIRCLE_TOP_EXP = 240

# Small-integer stage: if all coordinate differences are exact and, after one
# power-of-two scaling that brings the largest below 2**K, are all integers,
# the plain floating-point formula is exact:
#  orient2d, K = 26: products < 2**52, their difference < 2**53;
#  incircle, K = 12: squares and cross products < 2**24, lifts and cross
#            terms < 2**25, lift * cross < 2**50, the sum of three < 2**52.
_ORIENT_INT_BITS = 26
_INCIRCLE_INT_BITS = 12
# (x + 1.5 * 2**52) - 1.5 * 2**52 rounds any |x| < 2**51 to an integer.
_ROUND_TO_INTEGER = 1.5 * 2.0 ** 52

_MAX_FINITE = 1.7976931348623157e308
_MIN_SUBNORMAL = 5e-324

# Proven maximum lengths (zero elimination can only shorten expansions):
#   a coordinate difference: 2 components;
#   product of two 2-expansions: 2 * 2 * 2 = 8;  sum of two such: 16;
#   incircle term lift(16) * cross(16): 2 * 16 * 16 = 512;
#   incircle total: 512 * 3 = 1536.
# expansion_product(e, f) needs 2*len(e) + 2*len(e)*len(f) scratch.
_DIFF_LEN = 2
_PAIR_PRODUCT_LEN = 8
_PAIR_PRODUCT_SCRATCH = 2 * 2 + 8
_ORIENT_DET_LEN = 16
_ORIENT_WORK = 4 * _DIFF_LEN + 2 * _PAIR_PRODUCT_LEN + _ORIENT_DET_LEN + _PAIR_PRODUCT_SCRATCH

_CROSS_LEN = 16
_LIFT_LEN = 16
_TERM_LEN = 2 * _CROSS_LEN * _LIFT_LEN          # 512
_TERM_SCRATCH_PRODUCT = 2 * _CROSS_LEN + _TERM_LEN  # 544
_TERM_SCRATCH = 4 * _PAIR_PRODUCT_LEN + _CROSS_LEN + _LIFT_LEN + _TERM_SCRATCH_PRODUCT
_INCIRCLE_TOTAL_LEN = 3 * _TERM_LEN             # 1536
_INCIRCLE_PARTIAL_LEN = 2 * _TERM_LEN           # 1024
_INCIRCLE_WORK = (6 * _DIFF_LEN + _TERM_LEN + _INCIRCLE_TOTAL_LEN
                  + _INCIRCLE_PARTIAL_LEN + _TERM_SCRATCH)


# ---------------------------------------------------------------------------
# Error-free transformations
# ---------------------------------------------------------------------------

@helper
def fast_two_sum(a, b):
    """Return ``(s, err)`` with ``s = fl(a + b)`` and ``s + err == a + b`` exactly.

    Precondition: ``|a| >= |b|`` (or ``a == 0``).  Three flops.
    """
    s = a + b
    b_kept = s - a          # the part of b that made it into s (exact)
    return s, b - b_kept


@helper
def two_sum(a, b):
    """Return ``(s, err)`` with ``s = fl(a + b)`` and ``s + err == a + b`` exactly.

    No precondition on the magnitudes (Knuth's branch-free version, six flops).
    ``err`` is zero or smaller than half an ulp of ``s``.
    """
    s = a + b
    b_kept = s - a
    a_kept = s - b_kept
    return s, (a - a_kept) + (b - b_kept)


@helper
def two_diff(a, b):
    """Return ``(d, err)`` with ``d = fl(a - b)`` and ``d + err == a - b`` exactly."""
    d = a - b
    b_kept = a - d          # approximately b, as recovered from d
    a_kept = d + b_kept
    return d, (a - a_kept) + (b_kept - b)


@helper
def split(a):
    """Dekker's split: ``(hi, lo)`` with ``hi + lo == a``, each at most 26 bits.

    Uses ``SPLITTER = 2**27 + 1``.  Valid while ``|a| * SPLITTER`` does not
    overflow.  ``hi`` is ``a`` rounded to 26 significant bits and ``lo`` (which
    may have the opposite sign) also fits in 26 bits, so every product of two
    halves of two split numbers is exact.
    """
    scaled = SPLITTER * a
    high = scaled - (scaled - a)
    return high, a - high


@helper
def two_product_presplit(a, b, b_hi, b_lo):
    """``two_product(a, b)`` when ``(b_hi, b_lo) == split(b)`` is already known."""
    p = a * b
    a_hi, a_lo = split(a)
    # Each partial product below is exact (26 x 26 bits); subtracting them from
    # p one at a time peels off the rounding error of p without further error.
    rest = p - a_hi * b_hi
    rest = rest - a_lo * b_hi
    rest = rest - a_hi * b_lo
    return p, a_lo * b_lo - rest


@helper
def two_product(a, b):
    """Return ``(p, err)`` with ``p = fl(a * b)`` and ``p + err == a * b`` exactly.

    Dekker's algorithm (no fused multiply-add needed).  Exact unless the
    product or ``SPLITTER * a`` overflows, or ``a * b`` is not a multiple of
    2**-1074 (underflow).
    """
    b_hi, b_lo = split(b)
    return two_product_presplit(a, b, b_hi, b_lo)


# ---------------------------------------------------------------------------
# Expansion arithmetic.  An expansion is a prefix ``e[:n]`` of a float64 array
# whose components are non-overlapping and sorted by increasing magnitude; its
# value is the exact sum of the components.  All routines eliminate zero
# components, but always return at least one component (a lone 0.0 stands for
# zero), so the most significant component e[n-1] carries the sign.
# ---------------------------------------------------------------------------

@helper
def expansion_sum(e, elen, f, flen, out):
    """Exact sum of expansions ``e[:elen]`` and ``f[:flen]`` into ``out``.

    Returns the number of components written (at most ``elen + flen``).
    Merges the components of both inputs by increasing magnitude and runs a
    carry ``q`` through them with ``two_sum``, emitting each nonzero rounding
    error (Shewchuk's fast expansion sum with zero elimination; needs IEEE
    round-to-nearest-even, which binary64 hardware and Python provide).
    ``out`` must not alias ``e`` or ``f``.
    """
    i = 0
    j = 0
    # first (smallest) component becomes the initial carry
    if j >= flen or (i < elen and abs(e[i]) <= abs(f[j])):
        q = e[i]
        i += 1
    else:
        q = f[j]
        j += 1
    n = 0
    first = True
    while i < elen or j < flen:
        if j >= flen or (i < elen and abs(e[i]) <= abs(f[j])):
            g = e[i]
            i += 1
        else:
            g = f[j]
            j += 1
        if first:
            # |g| >= |q| by the merge order, so the cheap version is exact
            q, err = fast_two_sum(g, q)
            first = False
        else:
            q, err = two_sum(q, g)
        if err != 0.0:
            out[n] = err
            n += 1
    if q != 0.0 or n == 0:
        out[n] = q
        n += 1
    return n


@helper
def scale_expansion(e, elen, b, out):
    """Exact product of expansion ``e[:elen]`` and the double ``b`` into ``out``.

    Returns the number of components written (at most ``2 * elen``).  Each
    component is multiplied exactly with ``two_product``; the high parts are
    chained through ``two_sum`` / ``fast_two_sum`` so that the output is again a
    non-overlapping expansion.  ``out`` must not alias ``e``.
    """
    b_hi, b_lo = split(b)
    q, err = two_product_presplit(e[0], b, b_hi, b_lo)
    n = 0
    if err != 0.0:
        out[n] = err
        n += 1
    for i in range(1, elen):
        p_hi, p_lo = two_product_presplit(e[i], b, b_hi, b_lo)
        s, err = two_sum(q, p_lo)
        if err != 0.0:
            out[n] = err
            n += 1
        q, err = fast_two_sum(p_hi, s)
        if err != 0.0:
            out[n] = err
            n += 1
    if q != 0.0 or n == 0:
        out[n] = q
        n += 1
    return n


@helper
def negate_expansion(e, elen):
    """Negate ``e[:elen]`` in place (exact)."""
    for i in range(elen):
        e[i] = -e[i]


@helper
def expansion_product(e, elen, f, flen, out, scratch):
    """Exact product of two expansions into ``out``; returns its length.

    ``out`` needs room for ``2 * elen * flen`` components and ``scratch`` for
    ``2 * elen + 2 * elen * flen``.  Neither may alias the inputs.  Computed as
    the sum over the components of ``f`` of ``scale_expansion(e, f_j)``.
    """
    n = scale_expansion(e, elen, f[0], out)
    if flen == 1:
        return n
    part = scratch[: 2 * elen]
    acc = scratch[2 * elen:]
    for j in range(1, flen):
        m = scale_expansion(e, elen, f[j], part)
        n = expansion_sum(out, n, part, m, acc)
        for k in range(n):
            out[k] = acc[k]
    return n


@helper
def estimate(e, elen):
    """Floating-point approximation of the value of expansion ``e[:elen]``.

    Sums the components from the smallest up (result within a few ulps of the
    exact value).  Callers that need the exact sign should read the most
    significant component ``e[elen - 1]`` instead.
    """
    total = 0.0
    for i in range(elen):
        total += e[i]
    return total


# ---------------------------------------------------------------------------
# Internal helpers of the exact kernels
# ---------------------------------------------------------------------------

@helper
def _load_difference(a, b, out):
    """Write ``a - b`` exactly into ``out`` as an expansion; return its length."""
    d, err = two_diff(a, b)
    if err != 0.0:
        out[0] = err
        out[1] = d
        return 2
    out[0] = d
    return 1


@helper
def _rescale_shift(big, top_exp):
    """Power-of-two exponent that brings ``big`` (> 0) into [2**(top-1), 2**top)."""
    return top_exp - math.frexp(big)[1]


@helper
def _rescaled(value, exp_shift):
    """``value * 2**exp_shift`` clamped to the finite range, never rounded to 0."""
    if value == 0.0:
        return 0.0
    mant, expo = math.frexp(value)
    expo += exp_shift
    if expo > 1024:
        return math.copysign(_MAX_FINITE, value)
    if expo < -1073:
        return math.copysign(_MIN_SUBNORMAL, value)
    return math.ldexp(mant, expo)


@helper
def _signed_result(h, hlen, exp_shift):
    """Approximate value of expansion ``h`` times ``2**exp_shift``, exact sign.

    The result is clamped to the finite range and never rounds to zero unless
    the expansion is exactly zero.
    """
    head = h[hlen - 1]
    if head == 0.0:
        return 0.0
    approx = estimate(h, hlen)
    if approx == 0.0 or (approx > 0.0) != (head > 0.0):
        approx = head
    return _rescaled(approx, exp_shift)


@helper
def _as_small_integer(x, factor):
    """Return ``(ok, x * factor)``; ok if the product is an exact integer.

    ``factor`` is a normal power of two and ``|x * factor| < 2**51``.  A nonzero
    ``x`` that underflows to zero is rejected.
    """
    y = x * factor
    ok = ((y + _ROUND_TO_INTEGER) - _ROUND_TO_INTEGER == y) and ((y == 0.0) == (x == 0.0))
    return ok, y


@helper
def _orient2d_small_integer(acx, acy, bcx, bcy):
    """Exact orient2d from exact differences when they are scaled integers.

    Returns ``(ok, det)``.  When ok, det has the exact sign and, unless it
    leaves the normal range (see ``_rescaled``), the exact value.
    """
    big = max(abs(acx), abs(acy), abs(bcx), abs(bcy))
    if big == 0.0:
        return True, 0.0
    shift = _ORIENT_INT_BITS - math.frexp(big)[1]
    if shift > 1000:
        return False, 0.0
    factor = math.ldexp(1.0, shift)
    ok1, x1 = _as_small_integer(acx, factor)
    ok2, y1 = _as_small_integer(acy, factor)
    ok3, x2 = _as_small_integer(bcx, factor)
    ok4, y2 = _as_small_integer(bcy, factor)
    if not (ok1 and ok2 and ok3 and ok4):
        return False, 0.0
    return True, _rescaled(x1 * y2 - y1 * x2, -2 * shift)


@helper
def _orient2d_exact(ax, ay, bx, by, cx, cy):
    """Exact-sign orient2d, the slow path of ``orient2d``.

    Stage 1 handles exact, small-integer (after power-of-two scaling)
    differences with plain floating point; stage 2 uses expansions.
    """
    if not (math.isfinite(ax) and math.isfinite(ay) and math.isfinite(bx)
            and math.isfinite(by) and math.isfinite(cx) and math.isfinite(cy)):
        return math.nan

    # Stage 1: exact differences that are (scaled) small integers.
    acx0, t1 = two_diff(ax, cx)
    acy0, t2 = two_diff(ay, cy)
    bcx0, t3 = two_diff(bx, cx)
    bcy0, t4 = two_diff(by, cy)
    if t1 == 0.0 and t2 == 0.0 and t3 == 0.0 and t4 == 0.0:
        ok, det = _orient2d_small_integer(acx0, acy0, bcx0, bcy0)
        if ok:
            return det
    # Stage 2: expansion arithmetic.
    return _orient2d_expansion(ax, ay, bx, by, cx, cy)


@helper
def _orient2d_expansion(ax, ay, bx, by, cx, cy):
    """orient2d by expansion arithmetic on rescaled coordinates (finite input)."""
    big = max(abs(ax), abs(ay), abs(bx), abs(by), abs(cx), abs(cy))
    if big == 0.0:
        return 0.0
    shift = _rescale_shift(big, _ORIENT_TOP_EXP)
    ax = math.ldexp(ax, shift)
    ay = math.ldexp(ay, shift)
    bx = math.ldexp(bx, shift)
    by = math.ldexp(by, shift)
    cx = math.ldexp(cx, shift)
    cy = math.ldexp(cy, shift)

    work = stack_empty(_ORIENT_WORK)  # scratch on the stack: no allocation, no refcounts
    acx = work[0:2]
    acy = work[2:4]
    bcx = work[4:6]
    bcy = work[6:8]
    left = work[8:16]
    right = work[16:24]
    det = work[24:40]
    scratch = work[40:]

    n_acx = _load_difference(ax, cx, acx)
    n_acy = _load_difference(ay, cy, acy)
    n_bcx = _load_difference(bx, cx, bcx)
    n_bcy = _load_difference(by, cy, bcy)

    n_left = expansion_product(acx, n_acx, bcy, n_bcy, left, scratch)
    n_right = expansion_product(acy, n_acy, bcx, n_bcx, right, scratch)
    negate_expansion(right, n_right)
    n_det = expansion_sum(left, n_left, right, n_right, det)
    return _signed_result(det, n_det, -2 * shift)


@helper
def orient2d(ax, ay, bx, by, cx, cy):
    """Orientation of the triangle (a, b, c), with exact sign.

    Returns a positive value if a, b, c are in counterclockwise order, a
    negative value if clockwise, and exactly 0.0 if they are collinear.  The
    magnitude approximates twice the signed area.  NaN for non-finite input.
    """
    ax = float(ax)
    ay = float(ay)
    bx = float(bx)
    by = float(by)
    cx = float(cx)
    cy = float(cy)
    left = (ax - cx) * (by - cy)
    right = (ay - cy) * (bx - cx)
    det = left - right
    bound = ORIENT2D_ERRBOUND * (abs(left) + abs(right)) + _UNDERFLOW_GUARD
    if det > bound or -det > bound:
        return det
    return _orient2d_exact(ax, ay, bx, by, cx, cy)


@helper
def _lift_times_cross(px, npx, py, npy, qx, nqx, qy, nqy, rx, nrx, ry, nry,
                      out, scratch):
    """Exact ``(px**2 + py**2) * (qx*ry - rx*qy)`` for difference expansions.

    Writes the product into ``out`` (room for 512) and returns its length;
    ``scratch`` needs ``_TERM_SCRATCH`` entries.
    """
    t1 = scratch[0:8]
    t2 = scratch[8:16]
    s1 = scratch[16:24]
    s2 = scratch[24:32]
    cross = scratch[32:48]
    lift = scratch[48:64]
    prod_scratch = scratch[64:]

    n1 = expansion_product(qx, nqx, ry, nry, t1, prod_scratch)
    n2 = expansion_product(rx, nrx, qy, nqy, t2, prod_scratch)
    negate_expansion(t2, n2)
    n_cross = expansion_sum(t1, n1, t2, n2, cross)

    n1 = expansion_product(px, npx, px, npx, s1, prod_scratch)
    n2 = expansion_product(py, npy, py, npy, s2, prod_scratch)
    n_lift = expansion_sum(s1, n1, s2, n2, lift)

    return expansion_product(cross, n_cross, lift, n_lift, out, prod_scratch)


@helper
def _incircle_small_integer(adx, ady, bdx, bdy, cdx, cdy):
    """Exact incircle from exact differences when they are scaled integers.

    Returns ``(ok, det)`` as ``_orient2d_small_integer`` does.
    """
    big = max(abs(adx), abs(ady), abs(bdx), abs(bdy), abs(cdx), abs(cdy))
    if big == 0.0:
        return True, 0.0
    shift = _INCIRCLE_INT_BITS - math.frexp(big)[1]
    if shift > 1000:
        return False, 0.0
    factor = math.ldexp(1.0, shift)
    ok1, x1 = _as_small_integer(adx, factor)
    ok2, y1 = _as_small_integer(ady, factor)
    ok3, x2 = _as_small_integer(bdx, factor)
    ok4, y2 = _as_small_integer(bdy, factor)
    ok5, x3 = _as_small_integer(cdx, factor)
    ok6, y3 = _as_small_integer(cdy, factor)
    if not (ok1 and ok2 and ok3 and ok4 and ok5 and ok6):
        return False, 0.0
    det = ((x1 * x1 + y1 * y1) * (x2 * y3 - x3 * y2)
           + (x2 * x2 + y2 * y2) * (x3 * y1 - x1 * y3)
           + (x3 * x3 + y3 * y3) * (x1 * y2 - x2 * y1))
    return True, _rescaled(det, -4 * shift)


@helper
def _incircle_exact(ax, ay, bx, by, cx, cy, dx, dy):
    """Exact-sign incircle, the slow path of ``incircle``.

    Stage 1 handles exact, small-integer (after power-of-two scaling)
    differences with plain floating point; stage 2 uses expansions.
    """
    if not (math.isfinite(ax) and math.isfinite(ay) and math.isfinite(bx)
            and math.isfinite(by) and math.isfinite(cx) and math.isfinite(cy)
            and math.isfinite(dx) and math.isfinite(dy)):
        return math.nan

    # Stage 1: exact differences that are (scaled) small integers.
    adx0, t1 = two_diff(ax, dx)
    ady0, t2 = two_diff(ay, dy)
    bdx0, t3 = two_diff(bx, dx)
    bdy0, t4 = two_diff(by, dy)
    cdx0, t5 = two_diff(cx, dx)
    cdy0, t6 = two_diff(cy, dy)
    if (t1 == 0.0 and t2 == 0.0 and t3 == 0.0 and t4 == 0.0
            and t5 == 0.0 and t6 == 0.0):
        ok, det = _incircle_small_integer(adx0, ady0, bdx0, bdy0, cdx0, cdy0)
        if ok:
            return det
    # Stage 2: expansion arithmetic.
    return _incircle_expansion(ax, ay, bx, by, cx, cy, dx, dy)


@helper
def _incircle_expansion(ax, ay, bx, by, cx, cy, dx, dy):
    """incircle by expansion arithmetic on rescaled coordinates (finite input)."""
    big = max(abs(ax), abs(ay), abs(bx), abs(by),
              abs(cx), abs(cy), abs(dx), abs(dy))
    if big == 0.0:
        return 0.0
    shift = _rescale_shift(big, _INCIRCLE_TOP_EXP)
    ax = math.ldexp(ax, shift)
    ay = math.ldexp(ay, shift)
    bx = math.ldexp(bx, shift)
    by = math.ldexp(by, shift)
    cx = math.ldexp(cx, shift)
    cy = math.ldexp(cy, shift)
    dx = math.ldexp(dx, shift)
    dy = math.ldexp(dy, shift)

    work = stack_empty(_INCIRCLE_WORK)  # scratch on the stack: no allocation, no refcounts
    adx = work[0:2]
    ady = work[2:4]
    bdx = work[4:6]
    bdy = work[6:8]
    cdx = work[8:10]
    cdy = work[10:12]
    o = 12
    term = work[o:o + _TERM_LEN]
    o += _TERM_LEN
    total = work[o:o + _INCIRCLE_TOTAL_LEN]
    o += _INCIRCLE_TOTAL_LEN
    partial = work[o:o + _INCIRCLE_PARTIAL_LEN]
    o += _INCIRCLE_PARTIAL_LEN
    scratch = work[o:]

    n_adx = _load_difference(ax, dx, adx)
    n_ady = _load_difference(ay, dy, ady)
    n_bdx = _load_difference(bx, dx, bdx)
    n_bdy = _load_difference(by, dy, bdy)
    n_cdx = _load_difference(cx, dx, cdx)
    n_cdy = _load_difference(cy, dy, cdy)

    # det = alift (bdx cdy - cdx bdy) + blift (cdx ady - adx cdy)
    #     + clift (adx bdy - bdx ady)
    n_total = _lift_times_cross(adx, n_adx, ady, n_ady, bdx, n_bdx, bdy, n_bdy,
                                cdx, n_cdx, cdy, n_cdy, total, scratch)
    n_term = _lift_times_cross(bdx, n_bdx, bdy, n_bdy, cdx, n_cdx, cdy, n_cdy,
                               adx, n_adx, ady, n_ady, term, scratch)
    n_partial = expansion_sum(total, n_total, term, n_term, partial)
    n_term = _lift_times_cross(cdx, n_cdx, cdy, n_cdy, adx, n_adx, ady, n_ady,
                               bdx, n_bdx, bdy, n_bdy, term, scratch)
    n_total = expansion_sum(partial, n_partial, term, n_term, total)
    return _signed_result(total, n_total, -4 * shift)


@inlined_helper
def incircle(ax, ay, bx, by, cx, cy, dx, dy):
    """In-circle test of d against the circle through a, b, c, with exact sign.

    Returns a positive value if d lies strictly inside the circle through
    a, b, c when a, b, c are in counterclockwise order (the sign flips when
    they are clockwise), a negative value if outside, and exactly 0.0 if the
    four points are cocircular (or a, b, c are collinear and d on their line).
    NaN for non-finite input.
    """
    ax = float(ax)
    ay = float(ay)
    bx = float(bx)
    by = float(by)
    cx = float(cx)
    cy = float(cy)
    dx = float(dx)
    dy = float(dy)
    adx = ax - dx
    ady = ay - dy
    bdx = bx - dx
    bdy = by - dy
    cdx = cx - dx
    cdy = cy - dy

    bdxcdy = bdx * cdy
    cdxbdy = cdx * bdy
    alift = adx * adx + ady * ady

    cdxady = cdx * ady
    adxcdy = adx * cdy
    blift = bdx * bdx + bdy * bdy

    adxbdy = adx * bdy
    bdxady = bdx * ady
    clift = cdx * cdx + cdy * cdy

    det = (alift * (bdxcdy - cdxbdy)
           + blift * (cdxady - adxcdy)
           + clift * (adxbdy - bdxady))
    permanent = ((abs(bdxcdy) + abs(cdxbdy)) * alift
                 + (abs(cdxady) + abs(adxcdy)) * blift
                 + (abs(adxbdy) + abs(bdxady)) * clift)
    bound = (INCIRCLE_ERRBOUND * permanent
             + _UNDERFLOW_GUARD * (1.0 + (alift + blift + clift)))
    if det > bound or -det > bound:
        return det
    return _incircle_exact(ax, ay, bx, by, cx, cy, dx, dy)
