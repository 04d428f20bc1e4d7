"""Settings that every layer shares: `setting` declares a config field with its meaning, and the checks raise
ValueError naming the setting, the value and what is allowed, and return the value in its canonical type."""

from __future__ import annotations

import dataclasses

import numpy as np

NOT_ADDED = object()  # a setting's `before` when it has been there since the first stores


def setting(default, meaning: str, before=NOT_ADDED):
    """Return a dataclass field for a config setting: its default and what it means (the command line's help). A
    setting added after results were saved gives `before`, the value that reproduces what was made without it:
    at that value it is left out of the saved measurements' keys, so they stay valid (config.key_settings)."""
    return dataclasses.field(default=default, metadata={"help": meaning, "before": before})


def positive_int(name: str, value) -> int:
    """Return `value` as an int if it is a whole number above zero (bool is not)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def non_negative_int(name: str, value) -> int:
    """Return `value` as an int if it is a whole number of zero or more (bool is not): a seed, an index."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"{name} must be a non-negative integer, got {value!r}")
    return int(value)


def number(name: str, value, low: float = -np.inf, high: float = np.inf, *, above: bool = False,
           meaning: str = "a number") -> float:
    """Return `value` as a float if it is a finite number in [low, high] (strictly above `low` if `above`)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not np.isfinite(value) or value < low or value > high or (above and value == low):
        raise ValueError(f"{name} must be {meaning}, got {value!r}")
    return float(value)
