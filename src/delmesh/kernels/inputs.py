"""Scans of input arrays, for the validation in the Python API and the pipeline kernel.

numpy's ``np.isfinite(a).all()`` is two calls and a temporary array: on the small inputs
where the Python side's overhead shows, one compiled loop is several times cheaper.
"""
import math

import numpy as np

from ._config import kernel

# The exact predicates are exact when the nonzero coordinate magnitudes of one input lie
# within ~1e134 of each other (kernels/predicates.py); beyond that products underflow.
EXACT_RANGE = 1e130


@kernel
def all_finite(values, columns):
    """True if the first ``columns`` columns of the 2-d float64 array are finite (no NaN,
    no inf)."""
    for i in range(values.shape[0]):
        for k in range(min(columns, values.shape[1])):
            if not math.isfinite(values[i, k]):
                return False
    return True


@kernel
def magnitude_range(points):
    """(smallest nonzero, largest) absolute coordinate of (n, 2) float64 points
    ((inf, 0) if all are zero)."""
    small = np.inf
    big = 0.0
    for i in range(points.shape[0]):
        for k in range(2):
            a = abs(points[i, k])
            if a > big:
                big = a
            if 0.0 < a < small:
                small = a
    return small, big


@kernel
def in_exact_range(points):
    """False if the (n, 2) float64 points' nonzero magnitudes lie more than EXACT_RANGE
    apart (see magnitude_range)."""
    small, big = magnitude_range(points)
    return not (big > 0.0 and big / small > EXACT_RANGE)
