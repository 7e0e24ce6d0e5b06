"""The full car's quasi-static roll moment, the CG-height regression's restoring side.

Rajamani's roll-plane equivalent balances k sin(phi) against m a_y h cos(phi) + m g h_g sin(phi).
The thesis's full car (``rollover.models.full_car``) balances, in a steady turn,

    m a_y (h + z(phi)) = R(phi),   R = -sum_i y_i(phi) F_z,i,

with y_i = cos(phi) y_i0 + sin(phi) h_m the contact patch's lateral position about the CG (the
patches follow the suspension mounts, h_m below the CG) and z the CG's rise. Against the
equivalent it differs by four terms, each a few tenths of a per cent at 5 deg of roll on the
thesis sedan (docs/estimation.md, "What is left"):

- the load transfer acts over the rolled track, cos(phi) T (the equivalent: T);
- the lateral tire forces act at the ground, h below the CG whatever the roll (the equivalent's
  arm h cos(phi) is a pendulum about a roll centre);
- the body rises in a turn (the progressive springs: the compressed side stiffens, the extended
  one softens, the sum of the loads stays the weight), lengthening the lateral forces' arm by z;
- the springs' secant rate falls with the roll as the body rises into their softer range.

:func:`roll_moment_curve` solves the full car's vertical equilibrium at a set of roll angles
(springs against tires at each corner, the sum of the loads the weight, no pitch moment) by
evaluating the model's own right-hand side: the springs, stops, anti-roll bars, tires and
their lift-off are the file's, not a copy of them. No lateral force is needed: in the model the
vertical loads depend on the geometry only, and the lateral forces balance the moment they
leave. The curve is that of the vehicle the estimator is told about (the nominal file at the
estimated mass), never of the truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..errors import RolloverError
from ..integration.records import model_options
from ..models import full_car as FC
from ..physics import params as P
from ..vehicle.record import Vehicle

# the unknowns of the vertical equilibrium at a given roll
Q_HEAVE, Q_PITCH = 0, 1
Q_SPRING = 2  # 4 slots, the spring compressions H_1..H_4
N_Q = 6
CURVE_MAX_ROLL = math.radians(12.0)  # beyond it the suspension is on its stops (no update)
CURVE_STEP = math.radians(0.25)


class RollMomentError(RolloverError, ValueError):
    """The full car's vertical equilibrium could not be solved at some roll."""


@dataclass(frozen=True)
class RollMomentCurve:
    """The full car's restoring roll moment and heave against the roll, and what the
    suspension-deflection sensors read there.

    Parameters
    ----------
    roll : numpy.ndarray
        Body roll relative to the road [rad], increasing, symmetric about 0.
    suspension_roll : numpy.ndarray
        What :func:`rollover.estimation.roll_sources.suspension_roll` reads at each roll [rad].
    moment : numpy.ndarray
        R = -sum_i y_i F_z,i [N m]: the suspensions' and tires' moment about the CG less the
        weight's shift with the mounts; in a steady turn it equals m a_y (h + z).
    heave : numpy.ndarray
        The CG's rise z above its static height [m].
    weight : float
        m g [N].
    gravity_arm : float
        The mounts' depth below the CG h_m [m] (the roll-plane equivalent's gravity arm).
    spin_inertia : float
        I_z - I_y [kg m^2]: the body's yaw rate r, tilted by the roll, adds the Euler term
        (I_z - I_y) r^2 sin(phi) cos(phi) to the restoring side (0.1 % of the moment at 0.6 g and
        60 km/h on the thesis sedan).
    """

    roll: np.ndarray
    suspension_roll: np.ndarray
    moment: np.ndarray
    heave: np.ndarray
    weight: float
    gravity_arm: float
    spin_inertia: float = 0.0

    def true_roll(self, reading: np.ndarray | float) -> np.ndarray:
        """The body roll at a suspension-deflection roll reading.

        Parameters
        ----------
        reading : numpy.ndarray or float
            :func:`rollover.estimation.roll_sources.suspension_roll` [rad].

        Returns
        -------
        numpy.ndarray
            Roll [rad]; beyond the curve's range the reading scaled by the last point's ratio.
        """
        return _interp_odd(np.asarray(reading, dtype=float), self.suspension_roll, self.roll)

    def moment_at(self, roll: np.ndarray | float) -> np.ndarray:
        """The restoring moment R at a roll.

        Parameters
        ----------
        roll : numpy.ndarray or float
            Body roll [rad].

        Returns
        -------
        numpy.ndarray
            R [N m]; beyond the curve's range along its end's secant through zero.
        """
        return _interp_odd(np.asarray(roll, dtype=float), self.roll, self.moment)

    def heave_at(self, roll: np.ndarray | float) -> np.ndarray:
        """The CG's rise at a roll.

        Parameters
        ----------
        roll : numpy.ndarray or float
            Body roll [rad].

        Returns
        -------
        numpy.ndarray
            z [m]; beyond the curve's range its end value.
        """
        return np.interp(
            np.abs(np.asarray(roll, dtype=float)), self.roll[self.roll >= 0], self.heave[self.roll >= 0]
        )

    def secant_stiffness(
        self,
        roll: np.ndarray | float,
        lateral_acceleration: np.ndarray | float,
        yaw_rate: np.ndarray | float = 0.0,
        gravity: float = 9.81,
    ) -> np.ndarray:
        """The roll stiffness that makes the roll-plane regression the full car's balance.

        The regression of :func:`rollover.estimation.cg_height.rls_step` with the gravity arm h_m
        reads k sin(phi) - m g h_m sin(phi) = m a_y h cos(phi). The full car's steady balance is
        m a_y h = R(phi) - m a_y z(phi) + (I_z - I_y) r^2 sin(phi) cos(phi); the stiffness returned
        is k = [cos(phi) (R - m a_y z + (I_z - I_y) r^2 sin(phi) cos(phi)) + m g h_m sin(phi)] / sin(phi),
        with which the regression's h is the full car's static CG height. At zero roll it is the
        curve's slope.

        Parameters
        ----------
        roll : numpy.ndarray or float
            Body roll [rad].
        lateral_acceleration : numpy.ndarray or float
            a_y in the road plane [m/s^2] (the jacking term; NaN counts as zero).
        yaw_rate : numpy.ndarray or float
            r [rad/s] (NaN counts as zero).
        gravity : float
            g [m/s^2] of the regression.

        Returns
        -------
        numpy.ndarray
            k [N m/rad], per sample.
        """
        phi = np.asarray(roll, dtype=float)
        a = np.nan_to_num(np.asarray(lateral_acceleration, dtype=float))
        spin = self.spin_inertia * np.nan_to_num(np.asarray(yaw_rate, dtype=float)) ** 2
        mass = self.weight / gravity
        moment = self.moment_at(phi)
        z = self.heave_at(phi)
        s, c = np.sin(phi), np.cos(phi)
        small = np.abs(s) < 1e-6
        safe = np.where(small, 1.0, s)
        k = (c * (moment - mass * a * z + spin * s * c) + self.weight * self.gravity_arm * s) / safe
        slope = (
            self.weight * self.gravity_arm
            + spin
            + float(np.interp(0.0, self.roll, np.gradient(self.moment, self.roll)))
        )
        return np.where(small, slope, k)


def _interp_odd(x: np.ndarray, xp: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """Interpolate an odd curve; beyond its ends, extend along the end's secant through 0."""
    lo, hi = xp[0], xp[-1]
    out = np.interp(x, xp, fp)
    out = np.where(x > hi, fp[-1] / hi * x, out)
    return np.where(x < lo, fp[0] / lo * x, out)


def _equilibrium_residual(x: np.ndarray, q: np.ndarray, args, aux: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """Springs against tires (4), the loads against the weight, the loads' pitch moment [N]."""
    p = args.p
    x[FC.Z] = q[Q_HEAVE]
    x[FC.PITCH] = q[Q_PITCH]
    x[FC.SPRING : FC.SPRING + 4] = q[Q_SPRING : Q_SPRING + 4]
    FC.full_car_rhs(0.0, x, args, aux, dx)
    res = np.empty(N_Q)
    for i in range(4):
        damping = p[P.DAMPING_FRONT] if i < 2 else p[P.DAMPING_REAR]
        res[Q_SPRING + i] = dx[FC.SPRING + i] * damping
    fz = aux[FC.AUX_FZ : FC.AUX_FZ + 4]
    res[Q_HEAVE] = dx[FC.VZ] * p[P.SPRUNG_MASS]
    # no longitudinal force: the loads' moment about the pitch axis vanishes
    sp, cp = math.sin(x[FC.PITCH]), math.cos(x[FC.PITCH])
    sf, cf = math.sin(x[FC.ROLL]), math.cos(x[FC.ROLL])
    hm = p[P.MOUNT_BELOW_CG]
    pitch_moment = 0.0
    for i in range(4):
        xi, yi = _corner_xy(p, i)
        pitch_moment += (cp * xi + sp * sf * yi - sp * cf * hm) * fz[i]
    res[Q_PITCH] = pitch_moment / (p[P.CG_TO_FRONT] + p[P.CG_TO_REAR])
    return res


def _corner_xy(p: np.ndarray, i: int) -> tuple[float, float]:
    """Body-frame x, y of corner i (wheels 1-4: FL, FR, RR, RL), as the full car's."""
    x, y = FC.corner_geometry(p, i)[:2]
    return float(x), float(y)


def _solve(x, q, args, aux, dx, tol=1e-6, iterations=30) -> np.ndarray:
    """Newton on the equilibrium with a finite-difference Jacobian."""
    for _ in range(iterations):
        r = _equilibrium_residual(x, q, args, aux, dx)
        if np.max(np.abs(r)) < tol:
            return q
        jac = np.empty((N_Q, N_Q))
        for j in range(N_Q):
            step = 1e-7
            qj = q.copy()
            qj[j] += step
            jac[:, j] = (_equilibrium_residual(x, qj, args, aux, dx) - r) / step
        q = q - np.linalg.solve(jac, r)
    r = _equilibrium_residual(x, q, args, aux, dx)
    if np.max(np.abs(r)) > 1e-3:
        raise RollMomentError(f"no vertical equilibrium at a roll of {math.degrees(x[FC.ROLL]):.2f} deg")
    return q


def suspension_roll_gains(vehicle: Vehicle) -> tuple[float, float]:
    """Body roll per suspension roll, front and rear: 1 + K_susp / K_tire per axle.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (springs' local rate at its static load, bars, tire stiffness).

    Returns
    -------
    tuple of float
        ``(front, rear)``.
    """
    from ..physics.mismatch import axle_roll_stiffness

    sf, bf, sr, br = axle_roll_stiffness(vehicle)
    kt = vehicle.tire.vertical_stiffness
    b = vehicle.body
    return (
        1.0 + (sf + bf) / (0.5 * kt * b.track_front**2),
        1.0 + (sr + br) / (0.5 * kt * b.track_rear**2),
    )


def roll_moment_curve(
    vehicle: Vehicle, max_roll: float = CURVE_MAX_ROLL, step: float = CURVE_STEP, gains=None
) -> RollMomentCurve:
    """The full car's restoring roll moment R(phi) and heave z(phi), solved once per vehicle.

    At each roll the heave, the pitch and the four spring compressions are found that leave
    every spring in balance with its tire (the full car's ``dx[SPRING]`` = 0), the sum of the
    tire loads equal to the weight and no pitch moment of the loads; then R = -sum y_i F_z,i.
    Continuation from the static state in ``step`` increments to ``max_roll`` each way, ending
    where a wheel lifts (about 0.1 s a vehicle; :func:`cached_roll_moment_curve` keeps them).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle the estimator is told about (the nominal file, loaded to an estimated mass).
    max_roll : float
        Largest roll of the curve [rad].
    step : float
        Roll increment [rad].
    gains : tuple of float, optional
        The suspension-roll gains of the reading (:func:`suspension_roll_gains`
        of ``vehicle`` by default).

    Returns
    -------
    RollMomentCurve

    Raises
    ------
    RollMomentError
        When the equilibrium cannot be solved below 3 deg of roll (beyond it the curve ends
        at the last solved roll), or the suspension reading is not monotonic in the roll.
    """
    if not (math.isfinite(max_roll) and 0 < max_roll < math.radians(45.0)):
        raise RollMomentError(f"max_roll must be in (0, 45 deg), got {max_roll!r}")
    if not (math.isfinite(step) and 0 < step <= max_roll):
        raise RollMomentError(f"step must be in (0, max_roll], got {step!r}")
    if gains is None:
        gains = suspension_roll_gains(vehicle)
    p = P.pack(vehicle)
    args = _equilibrium_args(p)
    b = vehicle.body
    n = int(round(max_roll / step))
    half = {}
    for sign in (1.0, -1.0):
        x = FC.initial_state(vehicle, 10.0, p)
        aux = np.zeros(FC.N_AUX)
        dx = np.zeros(FC.N_STATES)
        q = np.zeros(N_Q)
        q[Q_SPRING : Q_SPRING + 4] = p[P.STATIC_COMPRESSION : P.STATIC_COMPRESSION + 4]
        rows = []
        for k in range(n + 1):
            x[FC.ROLL] = sign * k * step
            try:
                q = _solve(x, q, args, aux, dx)
            except (RollMomentError, np.linalg.LinAlgError):
                if k * step < math.radians(3.0):
                    raise
                break
            _equilibrium_residual(x, q, args, aux, dx)
            if np.min(aux[FC.AUX_FZ : FC.AUX_FZ + 4]) <= 0.0:
                break  # a wheel has lifted: the curve ends (the regression has no regime beyond)
            sf, cf = math.sin(x[FC.ROLL]), math.cos(x[FC.ROLL])
            moment = 0.0
            for i in range(4):
                yi = _corner_xy(p, i)[1]
                moment -= (cf * yi + sf * b.mount_below_cg) * aux[FC.AUX_FZ + i]
            defl = aux[FC.AUX_SUSP_DEFL : FC.AUX_SUSP_DEFL + 4]
            # FL, FR, RR, RL; compression positive, a roll to the right compresses the left
            front = -math.asin(max(min((defl[0] - defl[1]) / b.track_front, 1.0), -1.0)) * gains[0]
            rear = -math.asin(max(min((defl[3] - defl[2]) / b.track_rear, 1.0), -1.0)) * gains[1]
            rows.append((x[FC.ROLL], 0.5 * (front + rear), moment, q[Q_HEAVE]))
        half[sign] = rows
    rows = half[-1.0][:0:-1] + half[1.0]
    roll, reading, moment, heave = (np.array(c) for c in zip(*rows, strict=True))
    for a in (roll, reading, moment, heave):
        a.setflags(write=False)
    if not np.all(np.diff(reading) > 0):
        raise RollMomentError("the suspension-roll reading is not monotonic in the roll")
    return RollMomentCurve(
        roll,
        reading,
        moment,
        heave,
        b.mass * p[P.GRAVITY_SLOT],
        b.mount_below_cg,
        b.yaw_inertia - b.pitch_inertia,
    )


def _equilibrium_args(p: np.ndarray):
    """The full car's right-hand-side record for the equilibrium: flat road, no steer, wheels
    free rolling (the tires' forces do not enter the vertical balance)."""
    from ..maneuvers.record import N_SETTINGS, NEVER
    from ..physics.road import Road
    from .kernels import observer_rhs_arguments

    return observer_rhs_arguments(
        p,
        Road.flat().table(),
        np.zeros((2, 1)),
        np.zeros(N_SETTINGS),
        np.array([NEVER]),
        model_options(free_rolling=True),
    )


@lru_cache(maxsize=256)
def _cached(vehicle: Vehicle, gains: tuple[float, float]) -> RollMomentCurve:
    return roll_moment_curve(vehicle, gains=gains)


def cached_roll_moment_curve(vehicle: Vehicle, gains: tuple[float, float] | None = None) -> RollMomentCurve:
    """:func:`roll_moment_curve` with the default grid, computed once per vehicle and gains.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (hashable: a frozen dataclass).
    gains : tuple of float, optional
        The suspension-roll gains of the reading.

    Returns
    -------
    RollMomentCurve
    """
    g = suspension_roll_gains(vehicle) if gains is None else gains
    return _cached(vehicle, (float(g[0]), float(g[1])))
