"""Linear interpolation in breakpoint tables, clamped at the ends (compiled), and the
linearly interpolated time a sampled signal first reaches zero."""

from __future__ import annotations

import numpy as np

from .jit import jit


@jit(inline="always")
def table_at(table: np.ndarray, x: float) -> float:
    """Value of a (2, n) table [keys; values] at ``x``, constant beyond the ends."""
    keys = table[0]
    n = keys.shape[0]
    if n == 1 or x <= keys[0]:
        return table[1, 0]
    if x >= keys[n - 1]:
        return table[1, n - 1]
    i = np.searchsorted(keys, x) - 1
    w = (x - keys[i]) / (keys[i + 1] - keys[i])
    return table[1, i] + w * (table[1, i + 1] - table[1, i])


def crossing_time(t: np.ndarray, f: np.ndarray) -> float | None:
    """First time ``f`` goes from > 0 to <= 0, linearly interpolated; None if never.

    Parameters
    ----------
    t : numpy.ndarray
        Increasing times [s].
    f : numpy.ndarray
        Values at those times.

    Returns
    -------
    float or None
        The crossing time [s]; ``t[0]`` when ``f`` starts at or below zero.
    """
    idx = np.flatnonzero(f <= 0.0)
    if idx.size == 0:
        return None
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    f0, f1 = f[i - 1], f[i]
    w = f0 / (f0 - f1) if f0 != f1 else 1.0
    return float(t[i - 1] + w * (t[i] - t[i - 1]))
