"""Scans of input arrays, for the validation in the Python API.

numpy's ``np.isfinite(a).all()`` is two calls and a temporary array: on the small inputs
where the Python side's overhead shows, one compiled loop is several times cheaper.
"""
import math

import numpy as np

from ._config import kernel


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
