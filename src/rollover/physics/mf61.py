"""Magic Formula 6.1 tire (Pacejka 2012, section 4.3.2; the MF-Tyre 6.1 equation set).

Pure compiled functions over a packed block of coefficients (:func:`pack_coefficients`
turns a :class:`rollover.vehicle.tir.TirFile` into one; :mod:`rollover.physics.params` places a block for
each axle in the vehicle's parameter vector). The equations as implemented, and what was
left out (turn slip, the speed dependence of friction, the low-speed corrections), are
in docs/tires.md.

Conventions are those of the ``.tir`` file, ISO 8855 / TYDEX W axes: slip ratio kappa
positive when driving, slip angle ``alpha`` with tan(alpha) = v_y / |v_x| (positive when
the contact patch slides to the left, which makes a negative lateral force for the usual
negative PKY1), inclination ``gamma`` positive when the wheel top leans to the right
(rotation about the wheel's forward axis). :func:`rollover.physics.tire.corner_tire_forces`
converts from the thesis's signs.
"""

from __future__ import annotations

import math

import numpy as np

from ..runtime import elementary as K
from ..runtime.jit import jit
from ..vehicle.tir import ALIGNING, LATERAL, LONGITUDINAL, SCALING, TirError, TirFile, check_magic_formula

# -- slots of a packed coefficient block (the .tir names; derived values first) ------------
FNOMIN = 0  # nominal load Fz0 [N]
UNLOADED_RADIUS = 1  # R0 [m]
DPI = 2  # (p - p0) / p0, the inflation-pressure increment
MF52 = 3  # 1: an MF 5.2 file (its lateral camber terms)
PCX1 = 4
PDX1 = 5
PDX2 = 6
PDX3 = 7
PEX1 = 8
PEX2 = 9
PEX3 = 10
PEX4 = 11
PKX1 = 12
PKX2 = 13
PKX3 = 14
PHX1 = 15
PHX2 = 16
PVX1 = 17
PVX2 = 18
PPX1 = 19
PPX2 = 20
PPX3 = 21
PPX4 = 22
RBX1 = 23
RBX2 = 24
RBX3 = 25
RCX1 = 26
REX1 = 27
REX2 = 28
RHX1 = 29
PCY1 = 30
PDY1 = 31
PDY2 = 32
PDY3 = 33
PEY1 = 34
PEY2 = 35
PEY3 = 36
PEY4 = 37
PEY5 = 38
PKY1 = 39
PKY2 = 40
PKY3 = 41
PKY4 = 42
PKY5 = 43
PKY6 = 44
PKY7 = 45
PHY1 = 46
PHY2 = 47
PHY3 = 48
PVY1 = 49
PVY2 = 50
PVY3 = 51
PVY4 = 52
PPY1 = 53
PPY2 = 54
PPY3 = 55
PPY4 = 56
PPY5 = 57
RBY1 = 58
RBY2 = 59
RBY3 = 60
RBY4 = 61
RCY1 = 62
REY1 = 63
REY2 = 64
RHY1 = 65
RHY2 = 66
RVY1 = 67
RVY2 = 68
RVY3 = 69
RVY4 = 70
RVY5 = 71
RVY6 = 72
QBZ1 = 73
QBZ2 = 74
QBZ3 = 75
QBZ4 = 76
QBZ5 = 77
QBZ9 = 78
QBZ10 = 79
QCZ1 = 80
QDZ1 = 81
QDZ2 = 82
QDZ3 = 83
QDZ4 = 84
QDZ6 = 85
QDZ7 = 86
QDZ8 = 87
QDZ9 = 88
QDZ10 = 89
QDZ11 = 90
QEZ1 = 91
QEZ2 = 92
QEZ3 = 93
QEZ4 = 94
QEZ5 = 95
QHZ1 = 96
QHZ2 = 97
QHZ3 = 98
QHZ4 = 99
PPZ1 = 100
PPZ2 = 101
SSZ1 = 102
SSZ2 = 103
SSZ3 = 104
SSZ4 = 105
LFZO = 106
LCX = 107
LMUX = 108
LEX = 109
LKX = 110
LHX = 111
LVX = 112
LCY = 113
LMUY = 114
LEY = 115
LKY = 116
LKYC = 117
LKZC = 118
LHY = 119
LVY = 120
LTR = 121
LRES = 122
LXAL = 123
LYKA = 124
LVYKA = 125
LS = 126

# -- derived slots: folded from the file's coefficients at load time by derive() ---------------
# (the pressure factors, scaling factors and the nominal load multiplied in once, so that the
# per-call kernel does not repeat them; a block whose file slots are edited must be derived
# again: evaluate() does so itself)
N_FILE = 127  # the file's coefficients occupy slots 0..N_FILE-1
D_FZ0 = 127  # Fz0' = FNOMIN LFZO
D_INV_FZ0 = 128  # 1 / Fz0'
D_LMUX_D = 129  # lambda'_mux at road friction 1 (4.E8)
D_LMUY_D = 130  # lambda'_muy at road friction 1
D_CX = 131  # PCX1 LCX
D_MUX0 = 132  # PDX1 (1 + PPX3 dpi + PPX4 dpi^2)
D_MUX1 = 133  # PDX2 (1 + PPX3 dpi + PPX4 dpi^2)
D_EX0 = 134  # PEX1 LEX
D_EX1 = 135  # PEX2 LEX
D_EX2 = 136  # PEX3 LEX
D_KX0 = 137  # PKX1 (1 + PPX1 dpi + PPX2 dpi^2) LKX
D_KX1 = 138  # PKX2 (1 + PPX1 dpi + PPX2 dpi^2) LKX
D_SHX0 = 139  # PHX1 LHX
D_SHX1 = 140  # PHX2 LHX
D_SVX0 = 141  # PVX1 LVX
D_SVX1 = 142  # PVX2 LVX
D_CY = 143  # PCY1 LCY
D_MUY0 = 144  # PDY1 (1 + PPY3 dpi + PPY4 dpi^2)
D_MUY1 = 145  # PDY2 (1 + PPY3 dpi + PPY4 dpi^2)
D_KYA0 = 146  # PKY1 Fz0' (1 + PPY1 dpi) LKY (MF 5.2: PKY1 Fz0' LKY)
D_KYD2 = 147  # PKY2 (1 + PPY2 dpi) Fz0' (MF 5.2: PKY2 Fz0'), the load divisor of K_y alpha
D_KYD5 = 148  # PKY5 (1 + PPY2 dpi) Fz0' (MF 5.2: 0), its camber part
D_INV_KYD2 = 149  # 1 / D_KYD2
D_KYN = 150  # PKY4 (MF 5.2: 2)
D_KYG0 = 151  # PKY6 (1 + PPY5 dpi) LKYC (MF 5.2: 0)
D_KYG1 = 152  # PKY7 (1 + PPY5 dpi) LKYC (MF 5.2: 0)
D_SHY0 = 153  # PHY1 LHY
D_SHY1 = 154  # PHY2 LHY
D_SHYG = 155  # PHY3 LKYC (MF 5.2's camber shift; 0 for 6.1)
D_SVY0 = 156  # PVY1 LVY
D_SVY1 = 157  # PVY2 LVY
D_SVYG0 = 158  # PVY3 LKYC
D_SVYG1 = 159  # PVY4 LKYC
D_SVYG_SHIFT = 160  # 1 for MF 6.1 (S_Hy carries -S_Vyg / K_ya, (4.E27)), 0 for 5.2
D_EY0 = 161  # PEY1 LEY
D_EY1 = 162  # PEY2 LEY
D_EY5 = 163  # PEY5 (MF 5.2: 0)
D_BXA1 = 164  # RBX1 LXAL
D_BXA3 = 165  # RBX3 LXAL
D_BYK1 = 166  # RBY1 LYKA
D_BYK4 = 167  # RBY4 LYKA
D_RVY = 168  # 1 when the kappa-induced side force S_Vyk is on (RVY1, RVY2 or RVY3 not 0)
D_DVY1 = 169  # RVY1 LVYKA
D_DVY2 = 170  # RVY2 LVYKA
D_DVY3 = 171  # RVY3 LVYKA
N_COEFFICIENTS = 172

# coefficients a file may omit: scaling factors default to 1, PKY4 to 2 (the MF 5.2 form
# sin(2 atan(.))), every other coefficient to 0
_DEFAULTS = {**{name: 1.0 for name in SCALING}, "PKY4": 2.0}
EPS = 1e-6  # the epsilon of the stiffness-factor and shift denominators (4.E16, 4.E26)
_A_MU = 10.0  # A_mu of the degressive friction factor (4.E8)
_HALF_PI = 0.5 * math.pi
_atan = K.atan
_sin = K.sin


@jit(inline="always")
def _cos(y: float) -> float:
    """cos(y) for |y| <= 3 pi / 2 through the inlined sine."""
    return _sin(_HALF_PI - abs(y))


@jit(inline="always")
def _sign(x: float) -> float:
    return 1.0 if x >= 0.0 else -1.0


@jit(inline="always")
def _with_eps(x: float) -> float:
    """x moved away from zero by EPS, keeping its sign (the denominators of (4.E16), (4.E26))."""
    return x + (EPS if x >= 0.0 else -EPS)


@jit(inline="always")
def _mf(b: float, c: float, e: float, x: float) -> float:
    """The magic formula's angle C atan(B x - E (B x - atan(B x))); E = 0 drops the inner atan."""
    bx = b * x
    if e == 0.0:
        return c * _atan(bx)
    return c * _atan(bx - e * (bx - _atan(bx)))


@jit(inline="always")
def _weight(b: float, c: float, e: float, x: float) -> float:
    """cos(C atan(B x - E (B x - atan(B x)))), the combined-slip weighting of (4.E51)/(4.E59).

    Exact shortcuts for the common coefficient choices: E = 0 drops the inner atan, and
    with C = 1 as well cos(atan(B x)) = 1 / sqrt(1 + (B x)^2).
    """
    if e == 0.0 and c == 1.0:
        bx = b * x
        return 1.0 / math.sqrt(1.0 + bx * bx)
    return _cos(_mf(b, c, e, x))


# Small-argument series (the combined-slip normalisers G_xa0, G_ya0 take the small shifts
# S_Hxa, S_Hyk; the exp of K_xk takes PKX3 dfz): truncated Taylor series with relative errors
# below 1e-16 inside their bounds, no division and no branch on the argument's region.
_SMALL_ATAN = 0.1  # |u|^16 / 17 < 6e-18
_SMALL_COS = 0.2  # |a|^12 / 12! < 9e-18
_SMALL_SIN = 0.5  # |y|^14 / 15! < 5e-17 (the inclination, the slip angle)
_SMALL_EXP = 0.5  # |x|^15 / 15! < 3e-17


@jit(inline="always")
def _atan_small(u: float) -> float:
    """atan(u) for |u| < _SMALL_ATAN: u - u^3/3 + ... - u^15/15."""
    z = u * u
    return u + u * z * (
        -1.0 / 3.0
        + z
        * (1.0 / 5.0 + z * (-1.0 / 7.0 + z * (1.0 / 9.0 + z * (-1.0 / 11.0 + z * (1.0 / 13.0 - z / 15.0)))))
    )


@jit(inline="always")
def _cos_small(a: float) -> float:
    """cos(a) for |a| < _SMALL_COS: 1 - a^2/2 + ... - a^10/10!."""
    z = a * a
    return 1.0 + z * (-0.5 + z * (1.0 / 24.0 + z * (-1.0 / 720.0 + z * (1.0 / 40320.0 - z / 3628800.0))))


@jit(inline="always")
def _sin_small(y: float) -> float:
    """sin(y) for |y| < _SMALL_SIN: y - y^3/3! + ... + y^13/13!."""
    z = y * y
    return y + y * z * (
        -1.0 / 6.0
        + z
        * (
            1.0 / 120.0
            + z * (-1.0 / 5040.0 + z * (1.0 / 362880.0 + z * (-1.0 / 39916800.0 + z / 6227020800.0)))
        )
    )


@jit(inline="always")
def _exp(x: float) -> float:
    """exp(x), by its Taylor series to x^14 for |x| <= _SMALL_EXP (the library's beyond)."""
    if abs(x) > _SMALL_EXP:
        return math.exp(x)
    p = 1.0 / 87178291200.0  # 1 / 14!, then Horner down to 1
    p = p * x + 1.0 / 6227020800.0
    p = p * x + 1.0 / 479001600.0
    p = p * x + 1.0 / 39916800.0
    p = p * x + 1.0 / 3628800.0
    p = p * x + 1.0 / 362880.0
    p = p * x + 1.0 / 40320.0
    p = p * x + 1.0 / 5040.0
    p = p * x + 1.0 / 720.0
    p = p * x + 1.0 / 120.0
    p = p * x + 1.0 / 24.0
    p = p * x + 1.0 / 6.0
    p = p * x + 0.5
    p = p * x + 1.0
    return p * x + 1.0


@jit(inline="always")
def _weight_of_shift(b: float, c: float, e: float, x: float) -> float:
    """_weight for the small argument of a normaliser (the shift alone): by the series when
    B x, the curvature's argument and the angle are small, as _weight otherwise."""
    u = b * x
    if abs(u) < _SMALL_ATAN:
        y = u - e * (u - _atan_small(u))
        if abs(y) < _SMALL_ATAN:
            a = c * _atan_small(y)
            if abs(a) < _SMALL_COS:
                return _cos_small(a)
    return _weight(b, c, e, x)


@jit(inline="always")
def _sin_n_atan(n: float, x: float) -> float:
    """sin(n atan(x)); for n = 2 (MF 5.2's form, common in 6.1 files) exactly 2 x / (1 + x^2)."""
    if n == 2.0:
        return 2.0 * x / (1.0 + x * x)
    return _sin(n * _atan(x))


# Not inlined: a call per tire costs nanoseconds, while inlining the whole formula at each of
# the four corners of every model that carries it took the cold compile of the full car
# from 39 s to 87 s of CPU and its memory from 0.4 to 1.4 GB (python benchmarks/compile.py).
@jit
def mf61_forces(
    c: np.ndarray,
    o: int,
    fz: float,
    kappa: float,
    alpha: float,
    gamma: float,
    mu: float,
    with_moment: bool,
) -> tuple[float, float, float]:
    """Combined-slip forces and aligning torque of the MF 6.1 tire, (4.E1)-(4.E78).

    ``c[o:o + N_COEFFICIENTS]`` is the packed block (:func:`pack_coefficients`, its derived
    slots filled); ``fz`` the normal load [N]; ``kappa`` the slip ratio; ``alpha`` the slip
    angle [rad] and ``gamma`` the inclination [rad], both ISO (module docstring); ``mu`` the
    road friction factor, multiplying LMUX and LMUY. Returns (Fx, Fy, Mz) in the wheel's
    ISO axes; Mz is computed only ``with_moment`` (0 otherwise). A lifted tire (fz <= 0)
    makes no force.
    """
    if fz <= 0.0:
        return 0.0, 0.0, 0.0
    # every coefficient is read here and the helpers take numbers only: an array handed to an
    # inlined helper costs a reference-count call on each evaluation
    fz0 = c[o + D_FZ0]
    dfz = fz * c[o + D_INV_FZ0] - 1.0
    gs = _sin_small(gamma) if abs(gamma) < _SMALL_SIN else _sin(gamma)  # gamma* (4.E4)
    gs2 = gs * gs
    sa = _sin_small(alpha) if abs(alpha) < _SMALL_SIN else _sin(alpha)
    ta = sa / math.sqrt(1.0 - sa * sa)  # alpha* = tan(alpha) (4.E3), forward running, |alpha| < pi/2
    if mu == 1.0:
        lmux = c[o + LMUX]
        lmuy = c[o + LMUY]
        lmux_d = c[o + D_LMUX_D]
        lmuy_d = c[o + D_LMUY_D]
    else:
        lmux = c[o + LMUX] * mu  # lambda_mu* with the road's friction
        lmuy = c[o + LMUY] * mu
        lmux_d = _A_MU * lmux / (1.0 + (_A_MU - 1.0) * lmux)  # lambda_mu' (4.E8)
        lmuy_d = _A_MU * lmuy / (1.0 + (_A_MU - 1.0) * lmuy)

    # -- pure longitudinal slip (4.E9)-(4.E18) ------------------------------------------------
    kx = kappa + (c[o + D_SHX0] + c[o + D_SHX1] * dfz)
    cx = c[o + D_CX]
    dx = (c[o + D_MUX0] + c[o + D_MUX1] * dfz) * (1.0 - c[o + PDX3] * gamma * gamma) * lmux * fz
    ex = (c[o + D_EX0] + (c[o + D_EX1] + c[o + D_EX2] * dfz) * dfz) * (1.0 - c[o + PEX4] * _sign(kx))
    ex = min(ex, 1.0)
    kxk = fz * (c[o + D_KX0] + c[o + D_KX1] * dfz)
    pkx3 = c[o + PKX3]
    if pkx3 != 0.0:
        kxk *= _exp(pkx3 * dfz)
    bx = kxk / (cx * dx + EPS)
    svx = fz * (c[o + D_SVX0] + c[o + D_SVX1] * dfz) * lmux_d
    fx0 = dx * _sin(_mf(bx, cx, ex, kx)) + svx

    # -- pure lateral slip (4.E19)-(4.E30) ----------------------------------------------------
    cy = c[o + D_CY]
    muy = (c[o + D_MUY0] + c[o + D_MUY1] * dfz) * (1.0 - c[o + PDY3] * gs2) * lmuy
    kyd5 = c[o + D_KYD5]
    if kyd5 == 0.0:
        load = fz * c[o + D_INV_KYD2]
    else:
        load = fz / (c[o + D_KYD2] + kyd5 * gs2)
    kyn = c[o + D_KYN]
    kya = c[o + D_KYA0] * (1.0 - c[o + PKY3] * abs(gs)) * _sin_n_atan(kyn, load)
    kya_e = _with_eps(kya)
    kyg0 = fz * (c[o + D_KYG0] + c[o + D_KYG1] * dfz)
    svyg = fz * (c[o + D_SVYG0] + c[o + D_SVYG1] * dfz) * gs * lmuy_d
    svy_flat = fz * (c[o + D_SVY0] + c[o + D_SVY1] * dfz) * lmuy_d
    svy = svy_flat + svyg
    shy_flat = c[o + D_SHY0] + c[o + D_SHY1] * dfz
    shy = shy_flat + c[o + D_SHYG] * gs + (kyg0 * gs - c[o + D_SVYG_SHIFT] * svyg) / kya_e
    ay = ta + shy
    dy = muy * fz
    ey0 = c[o + D_EY0] + c[o + D_EY1] * dfz
    pey3 = c[o + PEY3]
    ey = min(ey0 * (1.0 + c[o + D_EY5] * gs2 - (pey3 + c[o + PEY4] * gs) * _sign(ay)), 1.0)
    by = kya / _with_eps(cy * dy)
    fy0 = dy * _sin(_mf(by, cy, ey, ay)) + svy

    # -- combined slip: longitudinal (4.E50)-(4.E57) --------------------------------------------
    shxa = c[o + RHX1]
    rbx2k = c[o + RBX2] * kappa
    bxa = (c[o + D_BXA1] + c[o + D_BXA3] * gs2) / math.sqrt(1.0 + rbx2k * rbx2k)
    cxa = c[o + RCX1]
    exa = min(c[o + REX1] + c[o + REX2] * dfz, 1.0)
    gxa = _weight(bxa, cxa, exa, ta + shxa)
    if shxa != 0.0:
        gxa /= _weight_of_shift(bxa, cxa, exa, shxa)
    fx = gxa * fx0

    # -- combined slip: lateral (4.E58)-(4.E67) -------------------------------------------------
    shyk = c[o + RHY1] + c[o + RHY2] * dfz
    rby2a = c[o + RBY2] * (ta - c[o + RBY3])
    byk = (c[o + D_BYK1] + c[o + D_BYK4] * gs2) / math.sqrt(1.0 + rby2a * rby2a)
    cyk = c[o + RCY1]
    eyk = min(c[o + REY1] + c[o + REY2] * dfz, 1.0)
    gyk = _weight(byk, cyk, eyk, kappa + shyk)
    if shyk != 0.0:
        gyk /= _weight_of_shift(byk, cyk, eyk, shyk)
    fy = gyk * fy0
    if c[o + D_RVY] != 0.0:
        rvy4a = c[o + RVY4] * ta
        dvyk = (
            muy
            * fz
            * (c[o + D_DVY1] + c[o + D_DVY2] * dfz + c[o + D_DVY3] * gs)
            / math.sqrt(1.0 + rvy4a * rvy4a)
        )
        fy += dvyk * _sin(c[o + RVY5] * _atan(c[o + RVY6] * kappa))
    if not with_moment:
        return fx, fy, 0.0
    if gamma != 0.0:
        # F'y of (4.E74): the combined side force without its kappa-induced shift, taken at
        # zero camber as MF-Tyre's solver does (docs/tires.md)
        muy_flat = (c[o + D_MUY0] + c[o + D_MUY1] * dfz) * lmuy
        kya_flat = c[o + D_KYA0] * _sin_n_atan(kyn, fz * c[o + D_INV_KYD2])
        ay_flat = ta + shy_flat
        dy_flat = muy_flat * fz
        ey_flat = min(ey0 * (1.0 - pey3 * _sign(ay_flat)), 1.0)
        by_flat = kya_flat / _with_eps(cy * dy_flat)
        fy_prime = gyk * (dy_flat * _sin(_mf(by_flat, cy, ey_flat, ay_flat)) + svy_flat)
    else:
        fy_prime = gyk * fy0

    # -- aligning torque (4.E31)-(4.E49), combined (4.E71)-(4.E78) -------------------------------
    r0 = c[o + UNLOADED_RADIUS]
    dpi = c[o + DPI]
    cos_a = 1.0 / math.sqrt(1.0 + ta * ta)  # cos'(alpha) = V_cx / V_c
    sht = c[o + QHZ1] + c[o + QHZ2] * dfz + (c[o + QHZ3] + c[o + QHZ4] * dfz) * gs
    shf = shy + svy / kya_e
    at = ta + sht
    ar = ta + shf
    lky = c[o + LKY]
    lmuy_safe = lmuy if lmuy != 0.0 else EPS
    bt = (
        (c[o + QBZ1] + c[o + QBZ2] * dfz + c[o + QBZ3] * dfz * dfz)
        * (1.0 + c[o + QBZ4] * gs + c[o + QBZ5] * abs(gs))
        * lky
        / lmuy_safe
    )
    ct = c[o + QCZ1]
    # the trail's load normalisation uses the file's FNOMIN, not F'z0 = FNOMIN LFZO: MF-Tyre's
    # solver (as MFeval reproduces it, t multiplied by LFZO); Pacejka's (4.E43) has F'z0
    trail_load = fz * (r0 / c[o + FNOMIN])
    dt0 = trail_load * (c[o + QDZ1] + c[o + QDZ2] * dfz) * (1.0 - c[o + PPZ1] * dpi) * c[o + LTR]
    dt = dt0 * (1.0 + c[o + QDZ3] * abs(gs) + c[o + QDZ4] * gs2)
    et = (c[o + QEZ1] + c[o + QEZ2] * dfz + c[o + QEZ3] * dfz * dfz) * (
        1.0 + (c[o + QEZ4] + c[o + QEZ5] * gs) * (2.0 / math.pi) * math.atan(bt * ct * at)
    )
    et = min(et, 1.0)
    br = c[o + QBZ9] * lky / lmuy_safe + c[o + QBZ10] * by * cy
    dr = (
        fz
        * r0
        * (
            (c[o + QDZ6] + c[o + QDZ7] * dfz) * c[o + LRES]
            + (
                (c[o + QDZ8] + c[o + QDZ9] * dfz) * (1.0 + c[o + PPZ2] * dpi)
                + (c[o + QDZ10] + c[o + QDZ11] * dfz) * abs(gs)
            )
            * gs
            * c[o + LKZC]
        )
        * lmuy
        * cos_a
    )
    # combined: equivalent slip angles (4.E77), (4.E78)
    ratio = kxk / kya_e
    k2 = (ratio * kappa) ** 2
    # the equivalent angles as MF-Tyre's solver forms them: atan of the combined tangent
    at_eq = math.atan(math.sqrt(math.tan(at) ** 2 + k2)) * _sign(at)
    ar_eq = math.atan(math.sqrt(math.tan(ar) ** 2 + k2)) * _sign(ar)
    t = dt * math.cos(_mf(bt, ct, et, at_eq)) * cos_a
    mzr = dr * math.cos(math.atan(br * ar_eq))
    s = r0 * (c[o + SSZ1] + c[o + SSZ2] * (fy / fz0) + (c[o + SSZ3] + c[o + SSZ4] * dfz) * gs) * c[o + LS]
    mz = -t * fy_prime + mzr + s * fx
    return fx, fy, mz


def derive(block: np.ndarray) -> np.ndarray:
    """Fill the derived slots of a coefficient block from its file slots, in place.

    Parameters
    ----------
    block : numpy.ndarray
        A block of length ``N_COEFFICIENTS`` whose slots below ``N_FILE`` hold the file's
        coefficients (as :func:`pack_coefficients` writes them).

    Returns
    -------
    numpy.ndarray
        ``block`` itself, its slots from ``N_FILE`` on recomputed.
    """
    b = block
    dpi = b[DPI]
    mf52 = b[MF52] > 0.5
    fz0 = b[FNOMIN] * b[LFZO]
    b[D_FZ0] = fz0
    b[D_INV_FZ0] = 1.0 / fz0
    b[D_LMUX_D] = _A_MU * b[LMUX] / (1.0 + (_A_MU - 1.0) * b[LMUX])
    b[D_LMUY_D] = _A_MU * b[LMUY] / (1.0 + (_A_MU - 1.0) * b[LMUY])
    b[D_CX] = b[PCX1] * b[LCX]
    friction_x = 1.0 + b[PPX3] * dpi + b[PPX4] * dpi * dpi
    b[D_MUX0] = b[PDX1] * friction_x
    b[D_MUX1] = b[PDX2] * friction_x
    b[D_EX0] = b[PEX1] * b[LEX]
    b[D_EX1] = b[PEX2] * b[LEX]
    b[D_EX2] = b[PEX3] * b[LEX]
    stiffness_x = (1.0 + b[PPX1] * dpi + b[PPX2] * dpi * dpi) * b[LKX]
    b[D_KX0] = b[PKX1] * stiffness_x
    b[D_KX1] = b[PKX2] * stiffness_x
    b[D_SHX0] = b[PHX1] * b[LHX]
    b[D_SHX1] = b[PHX2] * b[LHX]
    b[D_SVX0] = b[PVX1] * b[LVX]
    b[D_SVX1] = b[PVX2] * b[LVX]
    b[D_CY] = b[PCY1] * b[LCY]
    friction_y = 1.0 + b[PPY3] * dpi + b[PPY4] * dpi * dpi
    b[D_MUY0] = b[PDY1] * friction_y
    b[D_MUY1] = b[PDY2] * friction_y
    if mf52:
        b[D_KYA0] = b[PKY1] * fz0 * b[LKY]
        b[D_KYD2] = b[PKY2] * fz0
        b[D_KYD5] = 0.0
        b[D_KYN] = 2.0
        b[D_KYG0] = b[D_KYG1] = 0.0
        b[D_SHYG] = b[PHY3] * b[LKYC]
        b[D_SVYG_SHIFT] = 0.0
        b[D_EY5] = 0.0
    else:
        b[D_KYA0] = b[PKY1] * fz0 * (1.0 + b[PPY1] * dpi) * b[LKY]
        b[D_KYD2] = b[PKY2] * (1.0 + b[PPY2] * dpi) * fz0
        b[D_KYD5] = b[PKY5] * (1.0 + b[PPY2] * dpi) * fz0
        b[D_KYN] = b[PKY4]
        b[D_KYG0] = b[PKY6] * (1.0 + b[PPY5] * dpi) * b[LKYC]
        b[D_KYG1] = b[PKY7] * (1.0 + b[PPY5] * dpi) * b[LKYC]
        b[D_SHYG] = 0.0
        b[D_SVYG_SHIFT] = 1.0
        b[D_EY5] = b[PEY5]
    b[D_INV_KYD2] = 1.0 / b[D_KYD2]
    b[D_SHY0] = b[PHY1] * b[LHY]
    b[D_SHY1] = b[PHY2] * b[LHY]
    b[D_SVY0] = b[PVY1] * b[LVY]
    b[D_SVY1] = b[PVY2] * b[LVY]
    b[D_SVYG0] = b[PVY3] * b[LKYC]
    b[D_SVYG1] = b[PVY4] * b[LKYC]
    b[D_EY0] = b[PEY1] * b[LEY]
    b[D_EY1] = b[PEY2] * b[LEY]
    b[D_BXA1] = b[RBX1] * b[LXAL]
    b[D_BXA3] = b[RBX3] * b[LXAL]
    b[D_BYK1] = b[RBY1] * b[LYKA]
    b[D_BYK4] = b[RBY4] * b[LYKA]
    b[D_RVY] = 1.0 if (b[RVY1] != 0.0 or b[RVY2] != 0.0 or b[RVY3] != 0.0) else 0.0
    b[D_DVY1] = b[RVY1] * b[LVYKA]
    b[D_DVY2] = b[RVY2] * b[LVYKA]
    b[D_DVY3] = b[RVY3] * b[LVYKA]
    return b


def pack_coefficients(tire: TirFile, pressure: float | None = None) -> np.ndarray:
    """The packed coefficient block of a tire property file.

    Parameters
    ----------
    tire : TirFile
        The parsed file (its FNOMIN and UNLOADED_RADIUS are required).
    pressure : float, optional
        Inflation pressure [Pa]; the file's INFLPRES when omitted. Without NOMPRES in the
        file the pressure terms are off (dp_i = 0).

    Returns
    -------
    numpy.ndarray
        Float64 array of length ``N_COEFFICIENTS``; absent coefficients are 0, absent
        scaling factors 1.

    Raises
    ------
    TirError
        If FNOMIN or UNLOADED_RADIUS is missing or not positive, the file is not an MF 5.2
        or 6.x file, or the lateral or longitudinal peak coefficient is missing.
    """
    check_magic_formula(tire)
    fittyp = tire.fittyp
    block = np.zeros(N_COEFFICIENTS)
    block[FNOMIN] = tire.value("FNOMIN")
    block[UNLOADED_RADIUS] = tire.value("UNLOADED_RADIUS")
    nominal = tire.value("NOMPRES", 0.0)
    inflation = tire.value("INFLPRES", nominal) if pressure is None else float(pressure)
    if nominal > 0.0:
        if not inflation > 0.0:
            raise TirError(f"{tire.source}: inflation pressure must be positive, got {inflation:g} Pa")
        block[DPI] = (inflation - nominal) / nominal
    block[MF52] = 1.0 if fittyp in (5, 6, 21) else 0.0  # FITTYP 0 (absent): read as MF 6.1
    for name in (*LONGITUDINAL, *LATERAL, *ALIGNING, *SCALING):
        block[globals()[name]] = tire.value(name, _DEFAULTS.get(name, 0.0))
    return derive(block)


@jit(cache=True)
def _evaluate(block, fz, kappa, alpha, gamma, mu, out):
    for i in range(fz.shape[0]):
        fx, fy, mz = mf61_forces(block, 0, fz[i], kappa[i], alpha[i], gamma[i], mu, True)
        out[i, 0] = fx
        out[i, 1] = fy
        out[i, 2] = mz


def evaluate(block: np.ndarray, fz, kappa, alpha, gamma=0.0, friction: float = 1.0) -> np.ndarray:
    """Fx, Fy and Mz of a packed tire over arrays of conditions (ISO signs, for checks and plots).

    Parameters
    ----------
    block : numpy.ndarray
        A packed coefficient block (:func:`pack_coefficients`).
    fz : array_like
        Normal loads [N].
    kappa : array_like
        Slip ratios.
    alpha : array_like
        Slip angles [rad], ISO.
    gamma : array_like
        Inclination angles [rad], ISO.
    friction : float
        Road friction factor (multiplies LMUX and LMUY).

    Returns
    -------
    numpy.ndarray
        Shape (n, 3): Fx [N], Fy [N], Mz [N m] for the broadcast inputs.
    """
    fz, kappa, alpha, gamma = (
        np.ascontiguousarray(a, dtype=float).ravel() for a in np.broadcast_arrays(fz, kappa, alpha, gamma)
    )
    out = np.empty((fz.shape[0], 3))
    block = derive(np.array(block, dtype=float))  # a copy, its derived slots from its file slots
    _evaluate(block, fz, kappa, alpha, gamma, float(friction), out)
    return out
