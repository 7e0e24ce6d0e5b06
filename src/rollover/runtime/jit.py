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
import warnings
from pathlib import Path

import numba
from numba import types
from numba.core import caching, cgutils
from numba.extending import intrinsic

_PACKAGE = Path(__file__).resolve().parents[1]  # the package root


def compiled_sources_fingerprint(root: Path = _PACKAGE) -> str:
    """SHA-1 over the modules below ``root`` that compile code with this decorator.

    ``runtime/slots.py`` is included: the kernels fold the slot numbers it computes in as
    constants.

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
        rel = path.relative_to(root).as_posix()
        inside = rel.startswith("runtime/") and b"from .jit import" in text
        if rel in ("runtime/jit.py", "runtime/slots.py") or b"runtime.jit import" in text or inside:
            digest.update(path.relative_to(root).as_posix().encode())
            digest.update(text)
    return digest.hexdigest()


_FINGERPRINT = compiled_sources_fingerprint()
_InTree = getattr(caching, "InTreeCacheLocator", None) or getattr(caching, "_InTreeCacheLocator", None)
_Impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)

if _InTree is not None and _Impl is not None and hasattr(_Impl, "_locator_classes"):

    class _Stamped:
        """Our caches: stamped with the package fingerprint, in a folder named by it.

        The folder matters as much as the stamp: numba unpickles a cache index before it
        compares the stamp, and an index written before a module moved names classes by their
        old module path (``rollover.inputs.RhsArgs``), so reading it raises instead of
        recompiling. A fingerprint's folder is never read by another fingerprint.
        """

        def __init__(self, py_func, py_file):
            super().__init__(py_func, py_file)
            self._cache_path = str(Path(self._cache_path) / f"rollover-{_FINGERPRINT[:16]}")

        def get_source_stamp(self):
            return _FINGERPRINT

        @classmethod
        def from_function(cls, py_func, py_file):
            if numba.config.CACHE_DIR or not Path(py_file).resolve().is_relative_to(_PACKAGE):
                return None  # the user's own cache directory, or not our code: numba's rules
            return super().from_function(py_func, py_file)

    class _PackageStampedLocator(_Stamped, _InTree):
        """The in-tree (``__pycache__``) locator, stamped with the package fingerprint."""

    _locators = [_PackageStampedLocator]
    _UserWide = getattr(caching, "UserWideCacheLocator", None) or getattr(
        caching, "_UserWideCacheLocator", None
    )
    if _UserWide is not None:

        class _PackageStampedUserWide(_Stamped, _UserWide):
            """numba's per-user cache (a read-only package), stamped likewise."""

        _locators.append(_PackageStampedUserWide)
    for _k, _locator in enumerate(_locators):
        if _locator not in _Impl._locator_classes:
            _Impl._locator_classes.insert(_k, _locator)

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
        return lambda f: _compiled(f, opts)
    return _compiled(func, opts)


def _compiled(func, opts: dict):
    """``numba.njit(**opts)(func)``, in memory only where no cache folder can be written.

    numba looks for a writable cache folder when the function is decorated: the package's
    ``__pycache__``, ``NUMBA_CACHE_DIR``, the per-user cache (``~/.cache/numba``). Where none
    is (a read-only install and a read-only home) it raises ``RuntimeError: cannot cache
    function ...: no locator available``, and the package could not even be imported; here
    it warns once and compiles without a cache (every process compiles again).
    """
    try:
        return numba.njit(**opts)(func)
    except RuntimeError as exc:
        if not opts.get("cache") or "no locator available" not in str(exc):
            raise
        _warn_no_cache()
        return numba.njit(**{**opts, "cache": False})(func)


_warned_no_cache = False


def _warn_no_cache() -> None:
    global _warned_no_cache
    if not _warned_no_cache:
        _warned_no_cache = True
        warnings.warn(
            "rollover: no writable numba cache folder (the package's __pycache__, NUMBA_CACHE_DIR, "
            "~/.cache/numba): every process compiles the kernels again; set NUMBA_CACHE_DIR to a "
            "writable folder",
            RuntimeWarning,
            stacklevel=4,  # the module whose function is decorated
        )


# -- borrowed views: no reference counting on the hot path ------------------------------------
# numba counts references to every array a compiled function receives or makes, and each count
# is an atomic (lock-prefixed) increment or decrement: the full-car right-hand side takes 14
# arrays (its RhsArgs holds 11), so a call made some 50 of them, about half of the time of a
# 5 ms exponential step on this machine (docs/scale.md). A run loop hands its right-hand side
# borrowed views instead: the same arrays without their meminfo, whose counts are skipped (a
# null test). The owner must outlive the view: the loop keeps its own arrays alive with
# keep_alive, its arguments are its caller's.


def _borrow(context, builder, ty, value):
    """The LLVM value of ``value`` (numba type ``ty``) with every array's meminfo and parent
    set to null; other members are returned as new references (the intrinsic's contract)."""
    if isinstance(ty, types.Array):
        ary = context.make_array(ty)(context, builder, value=value)
        ary.meminfo = cgutils.get_null_value(ary.meminfo.type)
        ary.parent = cgutils.get_null_value(ary.parent.type)
        return ary._getvalue()
    if isinstance(ty, types.BaseTuple):
        out = value
        for i, member in enumerate(ty.types):
            item = _borrow(context, builder, member, builder.extract_value(value, i))
            out = builder.insert_value(out, item, i)
        return out
    context.nrt.incref(builder, ty, value)
    return value


@intrinsic
def borrowed(typingctx, value):
    """A view of ``value`` (an array, or a tuple or named tuple of arrays and scalars, nested
    or not) whose arrays carry no reference count: passing it to a compiled function costs no
    atomic increments. Compiled code only; never return the view to Python, and keep its
    owner alive while it is used (:func:`keep_alive`).

    Parameters
    ----------
    typingctx : numba typing context
        Supplied by numba.
    value : numba type
        The type of the value to view.

    Returns
    -------
    tuple
        The signature and code generator (numba's intrinsic protocol).
    """

    def codegen(context, builder, signature, args):
        return _borrow(context, builder, signature.args[0], args[0])

    return value(value), codegen


@intrinsic
def keep_alive(typingctx, value):
    """Does nothing but use ``value``: numba releases a variable after its last use, so a call
    after a loop keeps the owners of the loop's borrowed views alive through it.

    Parameters
    ----------
    typingctx : numba typing context
        Supplied by numba.
    value : numba type
        The type of the value (a tuple of the owners).

    Returns
    -------
    tuple
        The signature and code generator (numba's intrinsic protocol).
    """

    def codegen(context, builder, signature, args):
        return context.get_dummy_value()

    return types.none(value), codegen
