"""The linear single-track (bicycle) model the stability controller takes its references from.

Two axles, each with the cornering stiffness of its two tires at the static loads (the slope
of the tire's lateral force at zero slip, ``rollover.physics.tire.cornering_stiffness``), no roll, no
load transfer. Its steady state at forward speed v and road-wheel angle delta:

- yaw rate ``r = v delta / (L + K v^2)``, with the understeer gradient
  ``K = (m / L) (b / C_f - a / C_r)`` [rad/(m/s^2)] (a, b: the CG to the front and rear axle,
  L = a + b; C_f, C_r: the axles' cornering stiffnesses);
- side slip at the CG from the rear axle's kinematics: the rear slip angle is
  ``alpha_r = b r / v - beta``, and the rear axle carries ``a / L`` of the lateral force,
  ``C_r alpha_r = m a_y a / L``, so ``beta = b r / v - m a a_y / (L C_r)``.

Its transient, from the handwheel to the yaw rate, is a second-order lag with a zero; at low
frequency it delays the steady state by :func:`yaw_rate_lag` (the phase slope at zero
frequency), which is what the controller's reference lags by: a yaw rate that follows the
steer at its own pace is no yaw-rate error.

The functions take NumPy arrays as well as floats.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..physics.tire import cornering_stiffness
from ..vehicle.record import Vehicle


def understeer_gradient(mass, cg_to_front_axle, cg_to_rear_axle, cornering_front, cornering_rear):
    """The linear understeer gradient K = (m / L) (b / C_f - a / C_r) [rad/(m/s^2)].

    Parameters
    ----------
    mass : float or numpy.ndarray
        Vehicle mass m [kg].
    cg_to_front_axle, cg_to_rear_axle : float or numpy.ndarray
        a and b [m].
    cornering_front, cornering_rear : float or numpy.ndarray
        Cornering stiffness of each axle (both tires) C_f, C_r [N/rad].

    Returns
    -------
    float or numpy.ndarray
        Positive: understeer; zero: neutral steer.
    """
    wheelbase = cg_to_front_axle + cg_to_rear_axle
    return mass / wheelbase * (cg_to_rear_axle / cornering_front - cg_to_front_axle / cornering_rear)


def yaw_rate_reference(speed, road_wheel_angle, wheelbase, understeer):
    """Steady-state yaw rate of the bicycle model, r = v delta / (L + K v^2) [rad/s].

    Parameters
    ----------
    speed : float or numpy.ndarray
        Forward speed v [m/s].
    road_wheel_angle : float or numpy.ndarray
        Mean front road-wheel angle delta [rad] (handwheel over the steering ratio).
    wheelbase : float
        L [m].
    understeer : float
        Understeer gradient K [rad/(m/s^2)].

    Returns
    -------
    float or numpy.ndarray
    """
    return speed * road_wheel_angle / (wheelbase + understeer * speed * speed)


def side_slip_reference(
    speed, yaw_rate, lateral_acceleration, mass, cg_to_front_axle, cg_to_rear_axle, cornering_rear
):
    """Side slip at the CG of the bicycle model from the rear axle, beta = b r / v - m a a_y / (L C_r) [rad].

    Parameters
    ----------
    speed : float or numpy.ndarray
        Forward speed v [m/s] (positive).
    yaw_rate : float or numpy.ndarray
        Yaw rate r [rad/s].
    lateral_acceleration : float or numpy.ndarray
        Lateral acceleration a_y [m/s^2]: the tires' lateral force over the mass (what a lateral
        accelerometer reads, gravity's component from the body's tilt included).
    mass : float
        m [kg].
    cg_to_front_axle, cg_to_rear_axle : float
        a and b [m].
    cornering_rear : float
        C_r [N/rad].

    Returns
    -------
    float or numpy.ndarray
        Positive when the CG's velocity points left of the heading (ISO 8855).
    """
    wheelbase = cg_to_front_axle + cg_to_rear_axle
    rear_slip = mass * cg_to_front_axle * lateral_acceleration / (wheelbase * cornering_rear)
    return cg_to_rear_axle * yaw_rate / speed - rear_slip


def yaw_rate_lag(
    speed, mass, yaw_inertia, cg_to_front_axle, cg_to_rear_axle, cornering_front, cornering_rear
):
    """The bicycle model's delay of the yaw rate behind its steady state at low frequency [s].

    With states (beta, r), ``x' = A x + B delta``, the transfer function to the yaw rate is
    ``(n0 + n1 s) / (d0 + d1 s + s^2)``; its phase at a low frequency w is
    ``-w (d1 / d0 - n1 / n0)``: a pure delay of ``d1 / d0 - n1 / n0``, with ``d1 = -trace A``,
    ``d0 = det A``, ``n1 = B_r``, ``n0 = A_r,beta B_beta - A_beta,beta B_r``.

    Parameters
    ----------
    speed : float or numpy.ndarray
        Forward speed [m/s] (positive).
    mass, yaw_inertia : float
        m [kg] and I_z [kg m^2].
    cg_to_front_axle, cg_to_rear_axle : float
        a and b [m].
    cornering_front, cornering_rear : float
        C_f and C_r [N/rad].

    Returns
    -------
    float or numpy.ndarray
        The delay [s], never below zero.
    """
    a, b, cf, cr, m, iz = (
        cg_to_front_axle,
        cg_to_rear_axle,
        cornering_front,
        cornering_rear,
        mass,
        yaw_inertia,
    )
    v = speed
    a11 = -(cf + cr) / (m * v)
    a12 = -1.0 - (cf * a - cr * b) / (m * v * v)
    a21 = -(cf * a - cr * b) / iz
    a22 = -(cf * a * a + cr * b * b) / (iz * v)
    b1, b2 = cf / (m * v), cf * a / iz
    d0 = a11 * a22 - a12 * a21
    d1 = -(a11 + a22)
    n0 = a21 * b1 - a11 * b2
    return np.maximum(d1 / d0 - b2 / n0, 0.0)


@dataclass(frozen=True)
class BicycleModel:
    """A vehicle's linear single-track model (the controller's reference).

    Parameters
    ----------
    mass : float
        m [kg].
    yaw_inertia : float
        I_z [kg m^2].
    cg_to_front_axle, cg_to_rear_axle : float
        a and b [m].
    cornering_front, cornering_rear : float
        C_f and C_r, both tires of the axle, at the static loads [N/rad].
    steering_ratio : float
        Handwheel angle over the mean front road-wheel angle.
    track_front, track_rear : float
        Track widths [m].
    wheel_radius : float
        Loaded radius of the tires at the front and rear static loads, averaged [m]: the
        lever of a brake torque on the road.
    """

    mass: float
    yaw_inertia: float
    cg_to_front_axle: float
    cg_to_rear_axle: float
    cornering_front: float
    cornering_rear: float
    steering_ratio: float
    track_front: float
    track_rear: float
    wheel_radius: float

    @classmethod
    def of(cls, vehicle: Vehicle) -> BicycleModel:
        """The bicycle model of a vehicle at its static loads.

        Parameters
        ----------
        vehicle : Vehicle
            The vehicle (the one the controller believes in: the nominal one).

        Returns
        -------
        BicycleModel
        """
        b = vehicle.body
        fl, _, rr, _ = vehicle.static_loads
        radius = vehicle.tire.radius - 0.5 * (fl + rr) / vehicle.tire.vertical_stiffness
        return cls(
            mass=b.mass,
            yaw_inertia=b.yaw_inertia,
            cg_to_front_axle=b.cg_to_front_axle,
            cg_to_rear_axle=b.cg_to_rear_axle,
            cornering_front=2.0 * float(cornering_stiffness(vehicle, fl)),
            cornering_rear=2.0 * float(cornering_stiffness(vehicle, rr)),
            steering_ratio=float(vehicle.steering.ratio),
            track_front=b.track_front,
            track_rear=b.track_rear,
            wheel_radius=float(radius),
        )

    @property
    def wheelbase(self) -> float:
        """L = a + b [m]."""
        return self.cg_to_front_axle + self.cg_to_rear_axle

    @property
    def understeer_gradient(self) -> float:
        """K [rad/(m/s^2)] (:func:`understeer_gradient`)."""
        return float(
            understeer_gradient(
                self.mass,
                self.cg_to_front_axle,
                self.cg_to_rear_axle,
                self.cornering_front,
                self.cornering_rear,
            )
        )

    def yaw_rate_reference(self, speed, handwheel):
        """Steady-state yaw rate for a handwheel angle (:func:`yaw_rate_reference`) [rad/s].

        Parameters
        ----------
        speed : float or numpy.ndarray
            Forward speed [m/s].
        handwheel : float or numpy.ndarray
            Handwheel angle [rad].

        Returns
        -------
        float or numpy.ndarray
        """
        return yaw_rate_reference(
            speed, handwheel / self.steering_ratio, self.wheelbase, self.understeer_gradient
        )

    def side_slip(self, speed, yaw_rate, lateral_acceleration):
        """Side slip of the bicycle model at a yaw rate and lateral acceleration [rad]
        (:func:`side_slip_reference`).

        Parameters
        ----------
        speed : float or numpy.ndarray
            Forward speed [m/s].
        yaw_rate : float or numpy.ndarray
            Yaw rate [rad/s].
        lateral_acceleration : float or numpy.ndarray
            Lateral acceleration [m/s^2].

        Returns
        -------
        float or numpy.ndarray
        """
        return side_slip_reference(
            speed,
            yaw_rate,
            lateral_acceleration,
            self.mass,
            self.cg_to_front_axle,
            self.cg_to_rear_axle,
            self.cornering_rear,
        )

    def yaw_rate_lag(self, speed):
        """Low-frequency delay of the yaw rate behind its steady state (:func:`yaw_rate_lag`) [s].

        Parameters
        ----------
        speed : float or numpy.ndarray
            Forward speed [m/s].

        Returns
        -------
        float or numpy.ndarray
        """
        return yaw_rate_lag(
            speed,
            self.mass,
            self.yaw_inertia,
            self.cg_to_front_axle,
            self.cg_to_rear_axle,
            self.cornering_front,
            self.cornering_rear,
        )
