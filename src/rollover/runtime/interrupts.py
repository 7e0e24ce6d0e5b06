"""Ctrl-C that never crashes the interpreter, and worker processes that leave it to the parent.

Python runs a signal's handler at the next bytecode, wherever that is. When a compiled (numba)
function returns arrays, numba's boxing calls a Python function
(``numba.core.serialize._numba_unpickle``, for the array's Python type) and hands its result to
``NRT_adapt_ndarray_to_python`` without a NULL check. A KeyboardInterrupt raised there, which
is where a Ctrl-C that arrived while a long kernel ran is delivered, segfaulted the
interpreter (exit 139), or surfaced as ``SystemError: ... returned a result with an exception
set``, or was lost. A KeyboardInterrupt raised inside a finalizer (``__del__``, as llvmlite's
during a compile) is printed as "Exception ignored" and dropped.

:func:`safe_interrupts` installs a SIGINT handler that holds a Ctrl-C landing in either place
and delivers it again a few milliseconds later, once Python is back in code that can unwind;
anywhere else it raises KeyboardInterrupt at once, as Python's own handler does. The command
line runs every command inside it; :func:`rollover.sim.simulate.simulate` does too, for library
callers. :func:`ignore_interrupts` is the initializer of worker processes: the parent stops
them and exits 130, so no worker prints a traceback.

This module imports no numba: the compiled code's cache fingerprint (:mod:`rollover.runtime.jit`)
does not move when it changes.
"""

from __future__ import annotations

import _thread
import contextlib
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator

_REDELIVER_S = 0.005
_MAX_DEPTH = 400
_redelivery: threading.Thread | None = None


def _unsafe_frame(frame) -> bool:
    """True inside numba's boxing callback or a finalizer, where an exception cannot unwind."""
    depth = 0
    while frame is not None and depth < _MAX_DEPTH:
        code = frame.f_code
        if code.co_name == "__del__":
            return True
        if code.co_name == "_numba_unpickle" and str(frame.f_globals.get("__name__", "")).startswith("numba"):
            return True
        frame = frame.f_back
        depth += 1
    return False


def _redeliver() -> None:
    # the main thread may be back inside a kernel (holding the GIL): this runs once it is not
    time.sleep(_REDELIVER_S)
    _thread.interrupt_main(signal.SIGINT)


def _safe_sigint(signum, frame) -> None:
    """SIGINT: KeyboardInterrupt, except inside numba's boxing or a finalizer (held, then
    delivered again a few milliseconds later)."""
    global _redelivery
    if _unsafe_frame(frame):
        if _redelivery is None or not _redelivery.is_alive():
            _redelivery = threading.Thread(target=_redeliver, name="rollover-sigint", daemon=True)
            _redelivery.start()
        return
    raise KeyboardInterrupt


def installed() -> bool:
    """True while this module's SIGINT handler is the process's.

    Returns
    -------
    bool
    """
    try:
        return signal.getsignal(signal.SIGINT) is _safe_sigint
    except ValueError:  # pragma: no cover - a platform without SIGINT
        return False


@contextlib.contextmanager
def safe_interrupts() -> Iterator[None]:
    """Make Ctrl-C safe around compiled code for the duration of the block.

    Inside the block SIGINT raises KeyboardInterrupt only where Python can unwind, a few
    milliseconds late at worst (see the module docstring for why). Only the main thread
    installs the handler, and only over Python's default one: a caller's own handler is left
    alone, and nested blocks cost nothing.

    Yields
    ------
    None
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    try:
        current = signal.getsignal(signal.SIGINT)
    except ValueError:  # pragma: no cover - a platform without SIGINT
        yield
        return
    if current is not signal.default_int_handler:
        yield
        return
    signal.signal(signal.SIGINT, _safe_sigint)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, current)


def ignore_interrupts() -> None:
    """Ignore SIGINT in this process: the initializer of worker processes.

    A terminal's Ctrl-C reaches the whole process group; the parent stops its workers and
    exits 130 with one line, so a worker must neither raise nor print a traceback. A worker
    started inside :func:`blocked_interrupts` has SIGINT blocked until here: a Ctrl-C that
    arrived while it started is pending, and ignoring it first discards it.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


@contextlib.contextmanager
def blocked_interrupts() -> Iterator[None]:
    """Block SIGINT in this thread for the block (a Ctrl-C waits, then arrives at its end).

    Processes started inside the block inherit the blocked signal (the mask survives fork and
    exec), so a worker cannot be interrupted before :func:`ignore_interrupts` runs in it.
    Threads started inside it keep SIGINT blocked, which is what a pool's helper threads want.

    Yields
    ------
    None
    """
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - not POSIX
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _quit_starting(signum, frame) -> None:
    # nothing is written while the command line imports its libraries: leave at once
    try:
        os.write(2, b"interrupted\n")
    finally:
        os._exit(130)


def _command_line() -> bool:
    """True in the ``rollover`` command (its script, or ``python -m rollover[.cli]``)."""
    argv = getattr(sys, "orig_argv", None) or sys.argv
    if sys.argv and os.path.basename(sys.argv[0]) == "rollover":
        return True
    if "-m" in argv[:-1]:
        return argv[argv.index("-m") + 1] in ("rollover", "rollover.cli")
    return False


def guard_startup() -> None:
    """In the command line only: a Ctrl-C while it imports its libraries (a second or more)
    prints ``interrupted`` and exits 130 instead of a traceback from deep inside an import.

    The command group hands SIGINT back to Python (:func:`startup_done`) before a command
    runs; a library import (not the command) changes nothing.
    """
    if not _command_line() or threading.current_thread() is not threading.main_thread():
        return
    try:
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.signal(signal.SIGINT, _quit_starting)
    except (ValueError, OSError):  # pragma: no cover - no signals here
        pass


def startup_done() -> None:
    """Give SIGINT back to Python's own handler once the command line has imported."""
    try:
        if signal.getsignal(signal.SIGINT) is _quit_starting:
            signal.signal(signal.SIGINT, signal.default_int_handler)
    except (ValueError, OSError):  # pragma: no cover - no signals here
        pass
