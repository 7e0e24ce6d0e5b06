"""The inlined elementary functions agree with the standard library."""

import math
from pathlib import Path

import numpy as np

from rollover.runtime import elementary as K


def test_atan_matches_libm_to_rounding():
    xs = np.concatenate(
        [np.linspace(-60, 60, 120001), np.logspace(-12, 12, 2001), -np.logspace(-12, 12, 2001)]
    )
    for x in xs:
        ref = math.atan(x)
        assert abs(K.atan(x) - ref) <= 4e-16 * max(abs(ref), 1e-300)
    assert K.atan(0.0) == 0.0
    assert K.atan(math.inf) == math.pi / 2


def test_sin_matches_libm_on_its_range_and_falls_back_beyond():
    for y in np.linspace(-math.pi, math.pi, 100001):
        assert abs(K.sin(y) - math.sin(y)) <= 1e-15
    for y in (4.0, -7.5, 100.0):
        assert K.sin(y) == math.sin(y)


def test_kernel_caches_are_stamped_with_every_compiled_module(tmp_path):
    """A cached runner must not keep an edited model's old code (numba stamps a cache with its
    own file's mtime only): our caches carry one fingerprint of all compiled modules."""
    from numba.core import caching

    from rollover.models import full_car
    from rollover.runtime import jit as _jit

    (tmp_path / "runtime").mkdir()
    (tmp_path / "runtime" / "jit.py").write_text("# decorator\n")
    (tmp_path / "model.py").write_text("from .runtime.jit import jit\n")
    (tmp_path / "cli.py").write_text("print('no kernels here')\n")
    before = _jit.compiled_sources_fingerprint(tmp_path)
    (tmp_path / "cli.py").write_text("print('still none')\n")
    assert _jit.compiled_sources_fingerprint(tmp_path) == before  # no compiled code: no recompile
    (tmp_path / "model.py").write_text("from .runtime.jit import jit\nX = 1\n")
    assert _jit.compiled_sources_fingerprint(tmp_path) != before
    impl = caching.CompileResultCacheImpl(full_car.full_car_rhs.py_func)
    assert impl.locator.get_source_stamp() == _jit._FINGERPRINT  # (fixed at import)
    # a folder a fingerprint: an index written before a module moved is never unpickled
    assert Path(impl.locator.get_cache_path()).name == f"rollover-{_jit._FINGERPRINT[:16]}"
