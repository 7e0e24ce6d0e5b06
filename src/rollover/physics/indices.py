"""Rollover indices: load-transfer ratio and Rajamani's rollover index, stability factors.

Rajamani et al. (2011):

- (1) load-transfer ratio R = (F_zR - F_zL) / (F_zR + F_zL), +-1 at two-wheel lift;
- (2) R = 2 h_R (a_y cos(phi) + g sin(phi)) / (l_w g), from roll angle and lateral acceleration;
- (3) R_approx = 2 h_R a_y / (l_w g), without the roll angle.

Signs follow the project's: a left turn (positive a_y) loads the right wheels (positive R) and
rolls the body right side down (positive phi).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..units import GRAVITY


def load_transfer_ratio(fz_left, fz_right):
    """Load-transfer ratio from the normal loads of the two sides, Rajamani (1).

    Parameters
    ----------
    fz_left, fz_right : float or array_like
        Total normal load of the left and right tires [N].

    Returns
    -------
    float or numpy.ndarray
        (F_zR - F_zL) / (F_zR + F_zL); 0 where both loads are zero.
    """
    left = np.asarray(fz_left, dtype=float)
    right = np.asarray(fz_right, dtype=float)
    total = left + right
    with np.errstate(invalid="ignore", divide="ignore"):
        ltr = np.where(total > 0, (right - left) / np.where(total > 0, total, 1.0), 0.0)
    return float(ltr) if ltr.ndim == 0 else ltr


def rollover_index(lateral_acceleration, roll, cg_height: float, track: float):
    """Rajamani's rollover index from lateral acceleration and roll angle, eq. (2).

    Parameters
    ----------
    lateral_acceleration : float or array_like
        a_y, measured on the unsprung mass (road plane) [m/s^2].
    roll : float or array_like
        Roll angle [rad].
    cg_height : float
        h_R, CG height above the roll axis [m].
    track : float
        l_w [m].

    Returns
    -------
    float or numpy.ndarray
    """
    _check_geometry(cg_height, track)
    a = np.asarray(lateral_acceleration, dtype=float)
    phi = np.asarray(roll, dtype=float)
    r = 2.0 * cg_height * (a * np.cos(phi) + GRAVITY * np.sin(phi)) / (track * GRAVITY)
    return float(r) if r.ndim == 0 else r


def rollover_index_approx(lateral_acceleration, cg_height: float, track: float):
    """The rollover index without roll angle, Rajamani eq. (3).

    Parameters
    ----------
    lateral_acceleration : float or array_like
        a_y [m/s^2].
    cg_height : float
        h_R [m].
    track : float
        l_w [m].

    Returns
    -------
    float or numpy.ndarray
    """
    _check_geometry(cg_height, track)
    r = 2.0 * cg_height * np.asarray(lateral_acceleration, dtype=float) / (track * GRAVITY)
    return float(r) if r.ndim == 0 else r


def static_stability_factor(track: float, cg_height: float) -> float:
    """SSF = T / (2 h): the lateral acceleration in g at which a rigid vehicle tips.

    Parameters
    ----------
    track : float
        Track width T [m].
    cg_height : float
        CG height h [m].

    Returns
    -------
    float
    """
    _check_geometry(cg_height, track)
    return track / (2.0 * cg_height)


def critical_roll(track: float, cg_height: float) -> float:
    """Static tip angle atan(T / 2h) [rad], the default rollover threshold.

    Parameters
    ----------
    track : float
        Track width T [m].
    cg_height : float
        CG height h [m].

    Returns
    -------
    float
    """
    return math.atan(static_stability_factor(track, cg_height))


def time_to_threshold(t, signal, threshold: float) -> float:
    """First time |signal| reaches ``threshold``, linearly interpolated; inf if it never does.

    Parameters
    ----------
    t : array_like
        Increasing times [s] (relative to now for a prediction).
    signal : array_like
        The signal (roll angle, LTR ...).
    threshold : float
        Positive threshold.

    Returns
    -------
    float
        The crossing time, ``t[0]`` if already past, inf if never within ``t``.
    """
    t = np.asarray(t, dtype=float)
    s = np.abs(np.asarray(signal, dtype=float))
    if t.shape != s.shape or t.ndim != 1 or t.size == 0:
        raise ValueError("t and signal must be 1-d arrays of equal length")
    if not threshold > 0:
        raise InputError(f"threshold must be positive, got {threshold!r}")
    hit = np.flatnonzero(s >= threshold)
    if hit.size == 0:
        return math.inf
    i = int(hit[0])
    if i == 0:
        return float(t[0])
    s0, s1 = s[i - 1], s[i]
    return float(t[i - 1] + (threshold - s0) / (s1 - s0) * (t[i] - t[i - 1]))


def _check_geometry(cg_height: float, track: float) -> None:
    if not (math.isfinite(cg_height) and cg_height > 0):
        raise InputError(f"cg_height must be positive, got {cg_height!r}")
    if not (math.isfinite(track) and track > 0):
        raise InputError(f"track must be positive, got {track!r}")
