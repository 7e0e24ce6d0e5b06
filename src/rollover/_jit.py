"""One place for the numba settings of every compiled function.

``cache=True`` keeps compiled machine code between runs (the test suite and the CLI start
fast after the first run). The fast-math flags allow reassociation and contraction but not
``nnan``/``ninf``: the simulators check for non-finite states and must see them.

numba checks a cached kernel against the modification time of its own source file only, so
a cached runner kept calling the *old* right-hand side after an edit of the model's module
(a stale cache, silently wrong). Our kernels' caches are therefore stamped with one
fingerprint of every package module that holds compiled code: an edit of any of them
recompiles them all, an edit elsewhere (the CLI, the monitor's Python) recompiles nothing.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numba
from numba.core import caching

_PACKAGE = Path(__file__).resolve().parent


def compiled_sources_fingerprint(root: Path = _PACKAGE) -> str:
    """SHA-1 over the modules below ``root`` that compile code with this decorator.

    Parameters
    ----------
    root : pathlib.Path
        Package directory (this package by default).

    Returns
    -------
    str
    """
    digest = hashlib.sha1()
    for path in sorted(root.rglob("*.py")):
        text = path.read_bytes()
        if path.name == "_jit.py" or b"_jit import" in text:
            digest.update(path.relative_to(root).as_posix().encode())
            digest.update(text)
    return digest.hexdigest()


_FINGERPRINT = compiled_sources_fingerprint()
_InTree = getattr(caching, "InTreeCacheLocator", None) or getattr(caching, "_InTreeCacheLocator", None)
_Impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)

if _InTree is not None and _Impl is not None and hasattr(_Impl, "_locator_classes"):

    class _PackageStampedLocator(_InTree):
        """The in-tree (``__pycache__``) locator, stamped with the package fingerprint."""

        def get_source_stamp(self):
            return _FINGERPRINT

        @classmethod
        def from_function(cls, py_func, py_file):
            if numba.config.CACHE_DIR or not Path(py_file).resolve().is_relative_to(_PACKAGE):
                return None  # the user's own cache directory, or not our code: numba's rules
            return super().from_function(py_func, py_file)

    if _PackageStampedLocator not in _Impl._locator_classes:
        _Impl._locator_classes.insert(0, _PackageStampedLocator)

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
