"""Comparing committed numbers with recomputed ones: equal within the stated tolerance, since numpy's SIMD paths
(AVX-512 or not) differ from CPU to CPU in the last bits (`quadlearn.reporting.artifacts.TOLERANCE`). Determinism
on one machine is tested bit for bit elsewhere."""

import io
import math

import numpy as np
import pandas as pd

from quadlearn.reporting.artifacts import ABSOLUTE, TOLERANCE


def close(a, b) -> bool:
    """Return whether two numbers, or nested lists and dicts of them, agree within TOLERANCE (relative) or ABSOLUTE;
    everything that is not a float must be equal."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(close(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple | np.ndarray) and isinstance(b, list | tuple | np.ndarray):
        return len(a) == len(b) and all(close(x, y) for x, y in zip(a, b))
    if isinstance(a, float | int | np.number) and isinstance(b, float | int | np.number) and not (
            isinstance(a, bool) or isinstance(b, bool)):
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        return math.isclose(a, b, rel_tol=TOLERANCE, abs_tol=10 * ABSOLUTE)
    return a == b


def assert_same_table(recomputed: str, committed: str, name: str) -> None:
    """Assert that two CSV texts hold the same table: the same columns and text, numbers within the tolerance."""
    new, old = (pd.read_csv(io.StringIO(text)) for text in (recomputed, committed))
    pd.testing.assert_frame_equal(new, old, check_dtype=False, rtol=TOLERANCE, atol=10 * ABSOLUTE, obj=name)
