"""Linear interpolation in breakpoint tables, clamped at the ends (compiled)."""

from __future__ import annotations

import numpy as np

from ._jit import jit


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
