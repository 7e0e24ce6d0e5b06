"""Comparing battery summaries across processes.

The same run in another process can load its kernels from numba's cache where this process
compiled them (or the other way round); fast-math code then rounds differently in the last
bits. Equal summaries are compared key by key, floats to a relative 1e-9, or an absolute 1e-9
for figures that are small differences of large ones (the roll estimate's error at the lift,
a few thousandths of a degree out of several degrees: the last bits of the two angles are
1e-11 of it, seen when the runs of a battery fall on the workers differently under load).
"""

from __future__ import annotations

import math


def assert_same_summary(a, b, path: str = "summary") -> None:
    """Assert two summaries (nested dicts and lists of numbers and strings) agree."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and list(a) == list(b), f"{path}: keys differ"
        for key in a:
            assert_same_summary(a[key], b[key], f"{path}.{key}")
    elif isinstance(a, list | tuple):
        assert isinstance(b, list | tuple) and len(a) == len(b), f"{path}: lengths differ"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same_summary(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and not isinstance(a, bool):
        assert isinstance(b, float | int), f"{path}: {a!r} against {b!r}"
        if math.isnan(a):
            assert math.isnan(b), f"{path}: nan against {b!r}"
        else:
            assert math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9), f"{path}: {a!r} against {b!r}"
    else:
        assert a == b, f"{path}: {a!r} against {b!r}"
