"""The inlined elementary functions agree with the standard library."""

import math

import numpy as np

from rollover import _kernels as K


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
