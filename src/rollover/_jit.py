"""One place for the numba settings of every compiled function.

``cache=True`` keeps compiled machine code between runs (the test suite and the CLI start
fast after the first run). The fast-math flags allow reassociation and contraction but not
``nnan``/``ninf``: the simulators check for non-finite states and must see them.
"""

from __future__ import annotations

import numba

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}


def jit(func=None, **kwargs):
    """``numba.njit`` with the project's cache and fast-math settings.

    Parameters
    ----------
    func : callable, optional
        The function to compile (when used as a bare decorator).
    **kwargs
        Further ``numba.njit`` options.

    Returns
    -------
    callable
        The compiled dispatcher, or a decorator when ``func`` is None.
    """
    opts = {"cache": True, "fastmath": FASTMATH, "error_model": "numpy", **kwargs}
    if func is None:
        return numba.njit(**opts)
    return numba.njit(**opts)(func)
