"""Magic-formula tire with load-dependent coefficients, thesis (2.31)-(2.35), Tables B.3-B.5.

Pure compiled functions over the packed parameter vector. Conventions (ISO 8855): slip
ratio lambda = (r_e omega - u_w) / max(|r_e omega|, |u_w|, v_long), positive when driving;
slip angle alpha = -atan(v_w / max(|u_w|, v_lat)), positive when the wheel moves to its
right, which makes a positive (leftward) lateral force. The floors ``v_long`` and
``v_lat`` keep both defined at standstill and low speed.
"""

from __future__ import annotations

import math

import numpy as np

from ..runtime import elementary as K
from ..runtime.jit import jit
from . import params as P
from .mf61 import mf61_forces

# Slip denominators never fall below these speeds [m/s]. The longitudinal floor is the
# larger: the wheel-spin mode's eigenvalue is about C_lambda r^2 / (I_wheel v), and with
# 5 m/s it stays inside RK4's stability region at 1 ms steps for loads up to ~10 kN.
LOW_SPEED_LATERAL = 0.5
LOW_SPEED_LONGITUDINAL = 5.0


@jit(inline="always")
def load_poly(p: np.ndarray, slot: int, fz: float) -> float:
    """Coefficient polynomial c0 + c1 Fz + c2 Fz^2 stored at ``slot``."""
    return p[slot] + fz * (p[slot + 1] + fz * p[slot + 2])


@jit(inline="always")
def magic_formula(slip: float, b: float, c: float, d: float, e: float) -> float:
    """Pacejka's magic formula D sin(C atan(B s - E (B s - atan(B s)))), thesis (2.32).

    The print has ``B alpha`` inside the longitudinal formula and ``B beta`` inside the
    lateral one; both are the formula's own slip (docs/errata.md).
    """
    bs = b * slip
    return d * K.sin(c * K.atan(bs - e * (bs - K.atan(bs))))


@jit(inline="always")
def peak_force(p: np.ndarray, block: int, fz: float) -> float:
    """Peak force D(Fz) of a coefficient block, never negative."""
    return max(load_poly(p, block + P.COEF_D, fz), 0.0)


@jit(inline="always")
def block_force(
    p: np.ndarray, block: int, fz: float, slip: float, mu: float, inv_mu: float
) -> tuple[float, float]:
    """Force and peak force D of one coefficient block (lateral, tracking or braking) on a
    road of friction factor ``mu`` (``inv_mu`` = 1 / mu): D scaled by mu and B by 1 / mu,
    the Magic Formula's lambda_mu, so that the slip stiffness B C D stays the tire's own."""
    if fz <= 0.0:
        return 0.0, 0.0
    b = load_poly(p, block + P.COEF_B, fz) * inv_mu
    c = load_poly(p, block + P.COEF_C, fz)
    d = peak_force(p, block, fz) * mu
    e = load_poly(p, block + P.COEF_E, fz)
    return magic_formula(slip, b, c, d, e), d


@jit(inline="always")
def tire_forces(
    p: np.ndarray, fz: float, slip_long: float, slip_lat: float, camber: float
) -> tuple[float, float]:
    """Longitudinal and lateral force in the wheel frame (2.32)-(2.33), the tire's own
    friction (:func:`tire_forces_mu` with mu = 1).

    Parameters are the packed vehicle, the normal load [N], the slip ratio, the slip angle
    [rad] and the camber angle [rad] (wheel top leaning to the left positive). A lifted
    wheel (fz <= 0) makes no force. The driving ("tracking") set of Table B.4 applies for
    positive slip ratio, the braking set for negative. With the friction ellipse enabled,
    the combined force is scaled back onto the ellipse of the two peak forces.
    """
    return tire_forces_mu(p, fz, slip_long, slip_lat, camber, 1.0)


@jit(inline="always")
def tire_forces_mu(
    p: np.ndarray, fz: float, slip_long: float, slip_lat: float, camber: float, mu: float
) -> tuple[float, float]:
    """Longitudinal and lateral force in the wheel frame (2.32)-(2.33) on a road of friction
    factor ``mu`` (``rollover.physics.road``, 1: the tire's own friction).

    As :func:`tire_forces`; the peak D of the lateral and of the longitudinal (tracking and
    braking) sets is multiplied by mu and their stiffness factor B divided by it (the Magic
    Formula's lambda_mu): the slip stiffnesses B C D are unchanged, the grip limit and the
    friction ellipse's peaks move with mu. Camber thrust is a stiffness and stays.
    """
    if fz <= 0.0:
        return 0.0, 0.0
    inv_mu = 1.0 / mu
    long_block = P.TIRE_TRACKING if slip_long >= 0.0 else P.TIRE_BRAKING
    fa, dx = block_force(p, long_block, fz, slip_long, mu, inv_mu)
    fb, dy = block_force(p, P.TIRE_LATERAL, fz, slip_lat, mu, inv_mu)
    # camber thrust (2.33), scaled with load so that it vanishes as the wheel lifts
    fb += p[P.CAMBER_THRUST] * camber * fz / p[P.NOMINAL_LOAD]
    if p[P.FRICTION_ELLIPSE] > 0.5 and dx > 0.0 and dy > 0.0:
        rho2 = (fa / dx) ** 2 + (fb / dy) ** 2
        if rho2 > 1.0:
            scale = 1.0 / math.sqrt(rho2)
            fa *= scale
            fb *= scale
    return fa, fb


@jit(inline="always")
def corner_tire_forces(
    p: np.ndarray, front: bool, fz: float, slip_long: float, slip_lat: float, camber: float, mu: float
) -> tuple[float, float]:
    """Wheel-frame forces of a front or rear tire, whichever model its axle has.

    The thesis tire (:func:`tire_forces_mu`) or the axle's Magic Formula 6.1 block
    (:func:`rollover.physics.mf61.mf61_forces`, aligning torque not computed), with the same
    arguments and signs: slip ratio, slip angle positive when the wheel moves to its
    right, camber positive with the wheel top leaning left. The MF block takes ISO slip
    angle and inclination, the negatives of these.
    """
    if p[P.TIRE_MODEL_FRONT if front else P.TIRE_MODEL_REAR] > 0.5:
        fx, fy, _ = mf61_forces(
            p, P.MF_FRONT if front else P.MF_REAR, fz, slip_long, -slip_lat, -camber, mu, False
        )
        return fx, fy
    return tire_forces_mu(p, fz, slip_long, slip_lat, camber, mu)


@jit(inline="always")
def slip_ratio(wheel_speed: float, effective_radius: float, u_wheel: float) -> float:
    """Longitudinal slip ratio, thesis (2.34), regularised at low speed."""
    vr = effective_radius * wheel_speed
    den = max(abs(vr), abs(u_wheel), LOW_SPEED_LONGITUDINAL)
    return (vr - u_wheel) / den


@jit(inline="always")
def slip_angle(u_wheel: float, v_wheel: float) -> float:
    """Slip angle from the wheel-plane velocity components, thesis (2.35)."""
    return -K.atan(v_wheel / max(abs(u_wheel), LOW_SPEED_LATERAL))


@jit(inline="always")
def effective_radius(p: np.ndarray, fz: float) -> float:
    """Effective rolling radius r - Fz / K_vertical, thesis (2.31)."""
    return p[P.TIRE_RADIUS] - max(fz, 0.0) / p[P.TIRE_VERTICAL_STIFFNESS]


def lateral_curve(vehicle, fz: float, slip_angles, friction: float = 1.0) -> np.ndarray:
    """Pure lateral force over slip angles at one load (for plots and checks).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle whose tire to evaluate.
    fz : float
        Normal load [N].
    slip_angles : array_like
        Slip angles [rad].
    friction : float
        Road friction factor mu (1: the tire's own friction).

    Returns
    -------
    numpy.ndarray
        Lateral force [N] at each slip angle, camber zero, no longitudinal slip.
    """
    p = P.pack(vehicle)
    mu = float(friction)
    return np.array(
        [tire_forces_mu(p, float(fz), 0.0, float(a), 0.0, mu)[1] for a in np.atleast_1d(slip_angles)]
    )


def longitudinal_curve(vehicle, fz: float, slip_ratios, friction: float = 1.0) -> np.ndarray:
    """Pure longitudinal force over slip ratios at one load (for plots and checks).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle whose tire to evaluate.
    fz : float
        Normal load [N].
    slip_ratios : array_like
        Slip ratios (negative braking: the braking set, positive: the tracking set).
    friction : float
        Road friction factor mu (1: the tire's own friction).

    Returns
    -------
    numpy.ndarray
        Longitudinal force [N] at each slip ratio, camber and slip angle zero.
    """
    p = P.pack(vehicle)
    mu = float(friction)
    return np.array(
        [tire_forces_mu(p, float(fz), float(s), 0.0, 0.0, mu)[0] for s in np.atleast_1d(slip_ratios)]
    )


def cornering_stiffness(vehicle, fz: float) -> float:
    """Cornering stiffness dFy/dalpha at zero slip, B C D of the lateral set [N/rad].

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle whose tire to evaluate.
    fz : float
        Normal load [N].

    Returns
    -------
    float
    """
    p = P.pack(vehicle)
    b = load_poly(p, P.TIRE_LATERAL + P.COEF_B, fz)
    c = load_poly(p, P.TIRE_LATERAL + P.COEF_C, fz)
    return b * c * peak_force(p, P.TIRE_LATERAL, fz)
