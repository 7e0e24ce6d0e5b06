"""Rajamani's Lyapunov check of the roll dynamics, eqs. (19)-(24), corrected.

Without lateral acceleration the roll-plane model (15) is

    phi'' = -a sin(phi) - b phi' cos(phi)                                   (19)

with ``a = (k l_s^2 / 2 - m g h) / (I_xx + m h_R^2)`` and ``b = (c l_s^2 / 2) / (I_xx + m h_R^2)``
(h the gravity arm, h_R as printed). For ``V = p1 phi^2 + p2 phi'^2 + 2 p3 phi phi'`` (20),
positive definite when ``p1 p2 > p3^2`` (21), the derivative along (19) is (23):

    V' = C phi phi' - A phi'^2 - B phi^2
    C = 2 p1 - 2 b p3 cos(phi) - 2 p2 a sin(phi)/phi
    A = 2 p2 cos(phi) - 2 p3,      B = 2 a p3 sin(phi)/phi.

At a given roll angle V' is a quadratic form in (phi, phi'), negative definite exactly when
``A > 0``, ``B > 0`` and ``|C| < 2 sqrt(A B)``. The printed (24) drops the factor 2 and the
absolute value, and the text asks for ``p3 > p2 cos(phi)`` where ``A > 0`` needs
``p3 < p2 cos(phi)`` (errata R6). Where these hold for every |phi| <= phi_m, V decreases in
that strip, and the sublevel set ``V < phi_m^2 (p1 - p3^2 / p2)`` (the largest inside the strip)
is a certified region of attraction.

:func:`search` finds (p1, p2 = 1, p3) for a strip: for each p3 in (0, cos phi_m) the
admissible p1 form an interval, one inequality for each roll angle on a grid.
:func:`certified_range` finds the widest strip that has a certificate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..models.roll_plane import RollPlaneParams
from ..units import GRAVITY


@dataclass(frozen=True)
class RollCoefficients:
    """Coefficients of (19).

    Attributes
    ----------
    a : float
        Net restoring stiffness over inertia [1/s^2]; the model is unstable when a <= 0.
    b : float
        Damping over inertia [1/s].
    """

    a: float
    b: float

    @classmethod
    def from_roll_plane(cls, rp: RollPlaneParams) -> RollCoefficients:
        """From the roll-plane parameters, with their gravity arm.

        Parameters
        ----------
        rp : RollPlaneParams
            Roll-plane model.

        Returns
        -------
        RollCoefficients
        """
        inertia = rp.roll_inertia + rp.mass * rp.cg_height**2
        a = (0.5 * rp.stiffness * rp.spring_spacing**2 - rp.mass * GRAVITY * rp.weight_arm) / inertia
        b = 0.5 * rp.damping * rp.spring_spacing**2 / inertia
        return cls(a, b)


@dataclass(frozen=True)
class Certificate:
    """A Lyapunov function valid over a roll strip.

    Attributes
    ----------
    p1, p2, p3 : float
        Coefficients of V (20).
    strip : float
        Half-width of the roll strip where V' < 0 [rad].
    region : float
        Largest |phi| at phi' = 0 inside the certified region of attraction [rad].
    """

    p1: float
    p2: float
    p3: float
    strip: float
    region: float


def sides(coef: RollCoefficients, p1: float, p2: float, p3: float, phi: np.ndarray) -> dict:
    """Both sides of the corrected (24) and of the printed form, over roll angles.

    Parameters
    ----------
    coef : RollCoefficients
        Coefficients a, b.
    p1, p2, p3 : float
        Lyapunov coefficients.
    phi : numpy.ndarray
        Roll angles [rad] (non-zero).

    Returns
    -------
    dict
        ``C`` (the bracket of (24)), ``A``, ``B``, ``rhs`` = 2 sqrt(A B) (corrected, NaN where
        A or B < 0) and ``rhs_printed`` = sqrt(A) sqrt(B).
    """
    phi = np.asarray(phi, dtype=float)
    sinc = np.sinc(phi / math.pi)  # sin(phi)/phi, 1 at 0
    c = 2 * p1 - 2 * coef.b * p3 * np.cos(phi) - 2 * p2 * coef.a * sinc
    a_ = 2 * p2 * np.cos(phi) - 2 * p3
    b_ = 2 * coef.a * p3 * sinc
    with np.errstate(invalid="ignore"):
        rhs = np.where((a_ > 0) & (b_ > 0), 2 * np.sqrt(np.maximum(a_ * b_, 0.0)), np.nan)
        printed = np.where((a_ > 0) & (b_ > 0), np.sqrt(np.maximum(a_ * b_, 0.0)), np.nan)
    return {"C": c, "A": a_, "B": b_, "rhs": rhs, "rhs_printed": printed}


def _p1_band(coef: RollCoefficients, p3: float, phi: np.ndarray) -> tuple[float, float] | None:
    """The open interval of p1 (p2 = 1) that satisfies the corrected (24) at every phi, or None."""
    sinc = np.sinc(phi / math.pi)
    a_ = 2 * np.cos(phi) - 2 * p3
    b_ = 2 * coef.a * p3 * sinc
    if np.any(a_ <= 0) or np.any(b_ <= 0):
        return None
    half = np.sqrt(a_ * b_)  # |C| < 2 sqrt(AB)  <=>  |p1 - m| < sqrt(AB)
    mid = coef.b * p3 * np.cos(phi) + coef.a * sinc
    lo = max(float(np.max(mid - half)), p3**2)
    hi = float(np.min(mid + half))
    return (lo, hi) if lo < hi else None


def _p1_in_band(coef: RollCoefficients, p1: float, p3: float, phi: np.ndarray) -> bool:
    band = _p1_band(coef, p3, phi)
    return band is not None and band[0] < p1 < band[1]


def search(coef: RollCoefficients, strip: float, n_phi: int = 200, n_p3: int = 400) -> Certificate | None:
    """A certificate (p1, 1, p3) with V' < 0 for every |phi| <= strip, or None.

    Parameters
    ----------
    coef : RollCoefficients
        Coefficients a, b.
    strip : float
        Half-width of the roll strip [rad], below pi/2.
    n_phi : int
        Roll angles checked on (0, strip].
    n_p3 : int
        Candidates for p3.

    Returns
    -------
    Certificate or None
    """
    if not (0 < strip < math.pi / 2):
        raise InputError(f"strip must be in (0, pi/2), got {strip!r}")
    if coef.a <= 0 or coef.b < 0:
        return None  # no restoring moment: the upright equilibrium is not stable
    phi = np.linspace(strip / n_phi, strip, n_phi)
    # the band [lo, hi] is found on the coarse grid; a candidate is kept only if it also holds
    # on a grid 16 times finer, so a certificate never fails between the coarse points
    fine = np.linspace(strip / (16 * n_phi), strip, 16 * n_phi)
    best = None
    for p3 in np.linspace(0, math.cos(strip), n_p3 + 2)[1:-1]:
        band = _p1_band(coef, float(p3), phi)
        if band is None:
            continue
        p1 = 0.5 * (band[0] + band[1])
        if not _p1_in_band(coef, p1, float(p3), fine):
            continue
        region = strip * math.sqrt(max(1.0 - p3**2 / p1, 0.0))
        if best is None or region > best.region:
            best = Certificate(p1, 1.0, float(p3), strip, region)
    return best


def certified_range(coef: RollCoefficients, max_strip: float = 1.5, steps: int = 60) -> Certificate | None:
    """The certificate of the widest region of attraction over strips up to ``max_strip``.

    Parameters
    ----------
    coef : RollCoefficients
        Coefficients a, b.
    max_strip : float
        Widest strip tried [rad] (below pi/2).
    steps : int
        Strips tried.

    Returns
    -------
    Certificate or None
        None when no strip has a certificate.
    """
    best = None
    for strip in np.linspace(max_strip / steps, max_strip, steps):
        cert = search(coef, float(strip))
        if cert is not None and (best is None or cert.region > best.region):
            best = cert
    return best
