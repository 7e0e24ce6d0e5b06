"""One place for the numba settings of every compiled function.

``cache=True`` keeps compiled machine code between runs (the test suite and the CLI start
fast after the first run). The fast-math flags allow reassociation and contraction but not
``nnan``/``ninf``: the simulators check for non-finite states and must see them.
"""

from __future__ import annotations

import numba

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
# Model right-hand sides may assume finite values as well: the runners that call them
# are compiled with FASTMATH (no nnan/ninf) and check every new state for NaN and inf.
FASTMATH_MODEL = True


def jit(func=None, *, model: bool = False, **kwargs):
    """``numba.njit`` with the project's cache and fast-math settings.

    Parameters
    ----------
    func : callable, optional
        The function to compile (when used as a bare decorator).
    model : bool
        Compile with full fast-math (a model kernel whose caller checks finiteness).
    **kwargs
        Further ``numba.njit`` options.

    Returns
    -------
    callable
        The compiled dispatcher, or a decorator when ``func`` is None.
    """
    opts = {
        "cache": True,
        "fastmath": FASTMATH_MODEL if model else FASTMATH,
        "error_model": "numpy",
        **kwargs,
    }
    if func is None:
        return numba.njit(**opts)
    return numba.njit(**opts)(func)
