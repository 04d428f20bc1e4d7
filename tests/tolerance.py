"""Comparing committed numbers with recomputed ones: equal within the stated tolerance, since numpy's SIMD paths
(AVX-512 or not) differ from CPU to CPU in the last bits (`quadlearn.reporting.artifacts.TOLERANCE`). A trial
simulated again on another path than the one that saved it agrees only within TRIAL_TOLERANCE: its contacts amplify
the last bits of its controls. Determinism on one machine is tested bit for bit elsewhere."""

import io
import math

import numpy as np
import pandas as pd

from quadlearn.reporting.artifacts import ABSOLUTE, TOLERANCE

# Relative: a ten-second trial simulated again on another SIMD path. 64 of chapter 5's saved re-scoring trials replayed
# on a machine without AVX-512: 75% within 1e-9 of the saved distance, the largest 1.2% apart, their mean 0.004%.
TRIAL_TOLERANCE = 0.05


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


def close_trials(again, saved) -> bool:
    """Return whether trials' scores simulated again agree with the saved ones within TRIAL_TOLERANCE each."""
    return len(again) == len(saved) and all(math.isclose(a, b, rel_tol=TRIAL_TOLERANCE) for a, b in zip(again, saved))
