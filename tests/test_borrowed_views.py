"""The borrowed views of ``rollover.runtime.jit`` neither leak nor free twice.

``borrowed`` hands compiled loops views of arrays whose meminfo is null (no reference count a
call); ``keep_alive`` keeps the owners alive through the loop. A wrong count would show as a
leak (NRT allocations that outlive the call, or Python reference counts that grow) or as a
double free (counts that shrink, or a crash). Both are checked on toy kernels and on the real
run loop through ``rollover.simulate``.
"""

from __future__ import annotations

import gc
import sys

import numpy as np
import pytest
from numba import njit
from numba.core.runtime import _nrt_python as nrt

from rollover.runtime.jit import borrowed, keep_alive


@njit(cache=False)
def _dot(views) -> float:
    a, (b, scale) = views
    total = 0.0
    for i in range(a.size):
        total += a[i] * b[i]
    return total * scale


@njit(cache=False)
def _loop(a, b, n):
    owners = (a, (b, 2.0))
    views = borrowed(owners)
    total = 0.0
    for _ in range(n):
        total += _dot(views)
    keep_alive(owners)
    return total


@njit(cache=False)
def _loop_own(n, size):
    # owners allocated inside the compiled code: freed once when the call ends
    a = np.ones(size)
    b = np.full(size, 0.5)
    owners = (a, (b, 1.0))
    views = borrowed(owners)
    total = 0.0
    for _ in range(n):
        total += _dot(views)
    keep_alive(owners)
    return total


@pytest.fixture
def nrt_stats():
    """NRT allocation statistics on for the test; the live count (allocations - frees)."""
    was = nrt.memsys_stats_enabled()
    nrt.memsys_enable_stats()

    def live() -> int:
        gc.collect()
        return nrt.memsys_get_stats_alloc() - nrt.memsys_get_stats_free()

    yield live
    if not was:
        nrt.memsys_disable_stats()


@njit(cache=False)
def _allocate(size):
    return np.ones(size)


def test_the_statistics_see_an_allocation_that_outlives_its_call(nrt_stats):
    # the control: without it a live count that never moves would pass every test below
    start = nrt_stats()
    kept = _allocate(10)
    assert nrt_stats() == start + 1
    del kept
    assert nrt_stats() == start


def test_borrowed_views_keep_python_reference_counts(nrt_stats):
    a = np.arange(100.0)
    b = np.ones(100)
    expected = 2.0 * float(a @ b)
    assert _loop(a, b, 3) == pytest.approx(3 * expected)  # compiled and right
    before = (sys.getrefcount(a), sys.getrefcount(b))
    for _ in range(200):
        _loop(a, b, 50)
    # an incref without its decref would grow these; a decref too many would shrink them
    assert (sys.getrefcount(a), sys.getrefcount(b)) == before


def test_borrowed_views_of_compiled_owners_are_freed_once(nrt_stats):
    assert _loop_own(2, 10) == pytest.approx(2 * 5.0)
    start = nrt_stats()
    for _ in range(200):
        _loop_own(20, 1000)
    assert nrt_stats() == start  # two arrays a call allocated, and both freed, once


def test_the_run_loop_leaves_no_allocation_behind(nrt_stats):
    from rollover import load_vehicle, simulate
    from rollover.maneuvers import standard as maneuvers

    vehicle = load_vehicle("thesis")
    man = maneuvers.j_turn(3.0, start=0.2)

    def run():
        res = simulate(vehicle, man, 20.0, duration=0.6)
        assert np.isfinite(res.table["roll"].to_numpy()).all()
        del res

    run()  # compile, and fill any cache the first call keeps
    start = nrt_stats()
    for _ in range(5):
        run()
    # the outputs the loop allocated are freed with the result; nothing borrowed outlives it
    assert nrt_stats() == start
