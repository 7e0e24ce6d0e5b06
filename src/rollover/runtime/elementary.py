"""Inlined elementary functions for the tire hot path.

The magic formula costs three transcendental calls a force and the full-car model makes
eight forces per right-hand side, four times a step: libm calls were two thirds of the
model's cost. These are branch-reduced rational/polynomial forms that LLVM inlines:

- ``atan``: the Cephes reduction (|x| <= tan(pi/8) after at most two identities) and its
  degree 4/5 rational approximation; relative error below 2e-16.
- ``sin``: reduction to [-pi/2, pi/2] by sin(y) = sin(pi - y), then the odd Taylor
  polynomial to degree 19; absolute error below 1e-15 on [-pi, pi]. Valid for |y| <= pi
  (the magic formula's argument C atan(.) stays below C pi/2 with C < 2); beyond that it
  falls back to ``math.sin``.

tests/test_kernels.py checks both against the standard library on dense grids.
"""

from __future__ import annotations

import math

from .jit import jit

_T3P8 = 2.41421356237309504880  # tan(3 pi / 8)
_TP8 = 0.66  # Cephes switches at 0.66 rather than tan(pi/8)
_MOREBITS = 6.123233995736765886130e-17  # pi/2 - float(pi/2)

_P0, _P1, _P2, _P3, _P4 = (
    -8.750608600031904122785e-01,
    -1.615753718733365076637e01,
    -7.500855792314704667340e01,
    -1.228866684490136173410e02,
    -6.485021904942025371773e01,
)
_Q0, _Q1, _Q2, _Q3, _Q4 = (
    2.485846490142306297962e01,
    1.650270098316988542046e02,
    4.328810604912902668951e02,
    4.853903996359136964868e02,
    1.945506571482613964425e02,
)


@jit(inline="always")
def atan(x: float) -> float:
    """Arc tangent, accurate to about one unit in the last place."""
    sign = 1.0
    if x < 0.0:
        sign = -1.0
        x = -x
    if x > _T3P8:
        y = 0.5 * math.pi
        flag = 1.0
        x = -1.0 / x
    elif x > _TP8:
        y = 0.25 * math.pi
        flag = 0.5
        x = (x - 1.0) / (x + 1.0)
    else:
        y = 0.0
        flag = 0.0
    z = x * x
    num = (((_P0 * z + _P1) * z + _P2) * z + _P3) * z + _P4
    den = ((((z + _Q0) * z + _Q1) * z + _Q2) * z + _Q3) * z + _Q4
    z = z * num / den
    z = x * z + x
    z += flag * _MOREBITS
    return sign * (y + z)


_S3 = -1.0 / 6.0
_S5 = 1.0 / 120.0
_S7 = -1.0 / 5040.0
_S9 = 1.0 / 362880.0
_S11 = -1.0 / 39916800.0
_S13 = 1.0 / 6227020800.0
_S15 = -1.0 / 1307674368000.0
_S17 = 1.0 / 355687428096000.0
_S19 = -1.0 / 121645100408832000.0


@jit(inline="always")
def sin(y: float) -> float:
    """Sine for |y| <= pi (falls back to math.sin beyond)."""
    if y > math.pi or y < -math.pi:
        return math.sin(y)
    if y > 0.5 * math.pi:
        y = math.pi - y
    elif y < -0.5 * math.pi:
        y = -math.pi - y
    z = y * y
    poly = (
        ((((((_S19 * z + _S17) * z + _S15) * z + _S13) * z + _S11) * z + _S9) * z + _S7) * z + _S5
    ) * z + _S3
    return y + y * z * poly
