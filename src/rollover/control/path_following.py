"""A path-following driver: preview steering and a speed controller.

The driver is a closed loop for :func:`rollover.sim.simulate.simulate` (``controller=``). Each
control interval it

- projects the CG onto the path (a polyline, :class:`Path`): the lateral error ``e``
  (positive left of the path) and the course error ``psi_e`` (the direction of the CG's
  velocity, which a driver reads from the road's flow, less the path's direction there);
- looks ``lead_time`` ahead (the look-ahead that makes up for its own delay and the
  vehicle's lag): the path's curvature ``kappa_p`` at ``lead_time * speed`` beyond the
  projection, and the errors ``e``, ``psi_e`` predicted there with the vehicle going on at
  its present curvature (yaw rate over speed);
- asks for the curvature ``kappa = kappa_p - (2/d^2) e - (2/d) psi_e`` with the preview
  distance ``d = preview_distance + preview_time * speed``, and turns it into a road-wheel
  angle with the vehicle's understeer: ``delta = atan(L kappa) + K v^2 kappa`` (``K`` the
  understeer gradient [rad/(m/s^2)]);
- delays that demand by the reaction time and passes it through the handwheel's angle and
  rate limits;
- holds the target speed with a PI loop on the speed error whose output is a wheel torque
  demand, given to a :class:`WheelTorque` actuator (drive override, or brakes when the
  demand is negative). A powertrain can later replace the actuator (it takes the same
  torque demand and writes throttle instead).

The feedback gains are those of linearised pure pursuit with the chord ``d``: without the
lead (``lead_time = 0``), on a straight line the error obeys
``e'' + (2/d) e' + (2/d^2) e = 0`` in distance, so from an offset
``e0`` with the course on the line ``e(s) = e0 exp(-s/d) (cos(s/d) + sin(s/d))``. On a circle
of radius R with the exact understeer gradient the steady error is zero; without the lead, when the vehicle
turns only ``g`` times the curvature it is asked (``g < 1`` understeer the law leaves out),
the CG settles a distance D outside, ``g (1/R + 2 D/d^2) = 1/(R + D)``. Both are tested
(tests/test_path_driver.py).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from ..errors import RolloverError
from ..models.full_car import VX_ROAD, VY_ROAD, YAW, YAW_RATE, X, Y
from ..physics import command as C
from ..units import DEG


class PathError(RolloverError, ValueError):
    """A path or driver setting that cannot be followed."""


@dataclass(frozen=True)
class Path:
    """A polyline path in the road plane: points ``x``, ``y`` [m] in driving order.

    Attributes
    ----------
    x, y : numpy.ndarray
        The points [m].
    s : numpy.ndarray
        Distance along the path at each point [m].
    """

    x: np.ndarray
    y: np.ndarray
    s: np.ndarray = field(repr=False)
    _curvature: np.ndarray = field(init=False, repr=False, compare=False)
    _heading: np.ndarray = field(init=False, repr=False, compare=False)

    @classmethod
    def from_points(cls, x, y) -> Path:
        """A path through the points ``(x, y)``.

        Parameters
        ----------
        x, y : array_like
            Coordinates [m], at least two points, no two consecutive points equal.

        Returns
        -------
        Path
        """
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if x.ndim != 1 or x.shape != y.shape or len(x) < 2:
            raise PathError("a path needs two equally long 1-D coordinate arrays of at least 2 points")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise PathError("path coordinates must be finite")
        ds = np.hypot(np.diff(x), np.diff(y))
        if np.any(ds <= 0):
            raise PathError("consecutive path points must differ")
        return cls(x, y, np.concatenate([[0.0], np.cumsum(ds)]))

    @property
    def heading(self) -> np.ndarray:
        """Direction of each segment [rad]."""
        return np.arctan2(np.diff(self.y), np.diff(self.x))

    @property
    def curvature(self) -> np.ndarray:
        """Curvature at each point [1/m]: the turn of the heading over the neighbouring
        half-segments (zero at the ends)."""
        heading = np.unwrap(self.heading)
        ds = np.diff(self.s)
        kappa = np.zeros(len(self.x))
        kappa[1:-1] = np.diff(heading) / (0.5 * (ds[1:] + ds[:-1]))
        return kappa

    def curvature_at(self, s: float) -> float:
        """Curvature at distance ``s`` along the path [1/m] (zero beyond the ends).

        Parameters
        ----------
        s : float
            Distance along the path [m].

        Returns
        -------
        float
        """
        if s <= 0.0 or s >= self.s[-1]:
            return 0.0
        return float(np.interp(s, self.s, self._curvature))

    def __post_init__(self) -> None:
        object.__setattr__(self, "_curvature", self.curvature)
        object.__setattr__(self, "_heading", self.heading)

    @property
    def length(self) -> float:
        """Length of the path [m]."""
        return float(self.s[-1])

    def project(self, px: float, py: float, hint: int = 0, window: int = 200) -> tuple[int, float, float]:
        """The path point nearest to ``(px, py)``.

        Parameters
        ----------
        px, py : float
            The point [m].
        hint : int
            Segment to search around (the last projection); the whole path when the nearest
            point lies at the window's edge.
        window : int
            Segments searched on either side of ``hint``.

        Returns
        -------
        (int, float, float)
            Segment index, distance along the path [m], and the signed lateral offset of the
            point from the path [m], positive to the left of the driving direction.
        """
        n = len(self.x) - 1
        lo, hi = max(0, hint - window), min(n, hint + window)
        k, s, e = self._nearest(px, py, lo, hi)
        if (k == lo and lo > 0) or (k == hi - 1 and hi < n):
            k, s, e = self._nearest(px, py, 0, n)
        return k, s, e

    def _nearest(self, px: float, py: float, lo: int, hi: int) -> tuple[int, float, float]:
        x0, y0 = self.x[lo:hi], self.y[lo:hi]
        dx, dy = self.x[lo + 1 : hi + 1] - x0, self.y[lo + 1 : hi + 1] - y0
        seg2 = dx * dx + dy * dy
        u = np.clip(((px - x0) * dx + (py - y0) * dy) / seg2, 0.0, 1.0)
        qx, qy = x0 + u * dx, y0 + u * dy
        d2 = (px - qx) ** 2 + (py - qy) ** 2
        i = int(np.argmin(d2))
        k = lo + i
        seg = math.sqrt(seg2[i])
        lateral = (dx[i] * (py - y0[i]) - dy[i] * (px - x0[i])) / seg
        return k, float(self.s[k] + u[i] * seg), float(lateral)


def straight_path(length: float, lateral: float = 0.0, spacing: float = 0.5) -> Path:
    """A straight line along x at the lateral offset ``lateral``.

    Parameters
    ----------
    length : float
        Length [m].
    lateral : float
        Its y [m].
    spacing : float
        Point spacing [m].

    Returns
    -------
    Path
    """
    if not (length > 0 and spacing > 0):
        raise PathError("length and spacing must be positive")
    x = np.arange(0.0, length + 0.5 * spacing, spacing)
    return Path.from_points(x, np.full_like(x, lateral))


def circle_path(radius: float, turns: float = 1.5, direction: str = "left", spacing: float = 0.25) -> Path:
    """A circle entered at the origin heading along x, turning ``direction``.

    Parameters
    ----------
    radius : float
        Radius [m].
    turns : float
        Number of laps.
    direction : {"left", "right"}
        Side of the centre.
    spacing : float
        Point spacing along the arc [m].

    Returns
    -------
    Path
    """
    if not (radius > 0 and turns > 0 and spacing > 0):
        raise PathError("radius, turns and spacing must be positive")
    if direction not in ("left", "right"):
        raise PathError(f"direction must be 'left' or 'right', got {direction!r}")
    sign = 1.0 if direction == "left" else -1.0
    theta = np.arange(0.0, 2 * math.pi * turns, spacing / radius)
    return Path.from_points(radius * np.sin(theta), sign * radius * (1.0 - np.cos(theta)))


@dataclass(frozen=True)
class DriverSettings:
    """The driver's gains, limits and delay.

    Attributes
    ----------
    preview_distance : float
        Fixed part of the preview chord [m].
    preview_time : float
        Speed-proportional part of the preview [s].
    lead_time : float or None
        How far ahead the driver looks for the path's curvature and predicts the errors, in
        time at the current speed [s]; None: the reaction delay plus ``lag_factor`` times
        the vehicle's lateral time constant ``m v / (sum of the cornering stiffnesses)``.
    lag_factor : float
        Multiple of the lateral time constant in the automatic lead.
    reaction_delay : float
        Delay between what the driver sees and the handwheel [s].
    max_handwheel : float
        Handwheel angle limit [rad].
    max_handwheel_rate : float
        Handwheel rate limit [rad/s].
    understeer_gradient : float or None
        K [rad/(m/s^2)] in the steering law; None: the vehicle's linear estimate
        (:func:`linear_understeer_gradient`).
    speed_gain : float
        Speed loop proportional gain: demanded acceleration per speed error [1/s].
    speed_integral_gain : float
        Speed loop integral gain [1/s^2].
    """

    preview_distance: float = 4.0
    preview_time: float = 0.4
    lead_time: float | None = None
    lag_factor: float = 1.0
    reaction_delay: float = 0.05
    max_handwheel: float = 720 * DEG
    max_handwheel_rate: float = 1000 * DEG
    understeer_gradient: float | None = None
    speed_gain: float = 1.5
    speed_integral_gain: float = 0.3

    def __post_init__(self) -> None:
        for name in ("preview_time", "lead_time", "lag_factor", "reaction_delay", "understeer_gradient"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value >= 0):
                raise PathError(f"{name} must be a finite number >= 0, got {value!r}")
        for name in ("preview_distance", "max_handwheel", "max_handwheel_rate"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise PathError(f"{name} must be a positive finite number, got {value!r}")
        for name in ("speed_gain", "speed_integral_gain"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise PathError(f"{name} must be a finite number >= 0")


def _axle_stiffness(vehicle) -> tuple[float, float]:
    """Front and rear axle cornering stiffness at the static loads [N/rad] (B C D per tire)."""
    from ..vehicle.record import poly

    fz = vehicle.static_loads
    tire = vehicle.tire

    def stiffness(load: float) -> float:
        return poly(tire.lateral_b, load) * poly(tire.lateral_c, load) * poly(tire.lateral_d, load)

    return stiffness(fz[0]) + stiffness(fz[1]), stiffness(fz[2]) + stiffness(fz[3])


def linear_understeer_gradient(vehicle) -> float:
    """The linear single-track understeer gradient at the static loads [rad/(m/s^2)].

    ``K = m (l2 C_r - l1 C_f) / (L C_f C_r)`` per axle, the cornering stiffness of each tire
    the slope of its magic formula at zero slip (B C D at the static load). It leaves out
    roll steer and load transfer, so the driver's steering gain is close, not exact.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    float
    """
    c_front, c_rear = _axle_stiffness(vehicle)
    l1, l2 = vehicle.body.cg_to_front_axle, vehicle.body.cg_to_rear_axle
    return float(vehicle.body.mass * (l2 * c_rear - l1 * c_front) / ((l1 + l2) * c_front * c_rear))


class WheelTorque:
    """The longitudinal actuator: a total wheel-torque demand [N m] into the command vector.

    A positive demand overrides the drive torque (``DRIVE``), a negative one brakes the
    four wheels with the vehicle's front/rear split. A powertrain with throttle and brake
    hydraulics can take its place: it has to provide the same :meth:`apply`.

    Parameters
    ----------
    brake_front_share : float
        Fraction of the brake torque on the front axle.
    """

    def __init__(self, brake_front_share: float = 0.65) -> None:
        self.brake_front_share = float(brake_front_share)

    def apply(self, command: np.ndarray, torque: float, coast: bool = False) -> None:
        """Write ``torque`` into ``command``.

        Parameters
        ----------
        command : numpy.ndarray
            The ``rollover.physics.command`` vector.
        torque : float
            Total wheel torque demand [N m], negative to brake.
        coast : bool
            Throttle released and no brake (the standards' "coast"), whatever ``torque`` is.
        """
        command[C.DRIVE_ACTIVE] = 1.0
        if coast:
            command[C.DRIVE] = 0.0
            command[C.BRAKE : C.BRAKE + 4] = 0.0
            return
        command[C.DRIVE] = max(torque, 0.0)
        brake = max(-torque, 0.0)
        front, rear = 0.5 * self.brake_front_share * brake, 0.5 * (1 - self.brake_front_share) * brake
        command[C.BRAKE : C.BRAKE + 4] = (front, front, rear, rear)


class PathFollower:
    """The driver: ``PathFollower(vehicle, path, speed)`` is a ``simulate`` controller.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (steering ratio, wheelbase, mass, tire radius).
    path : Path
        The path to follow.
    target_speed : float or callable
        Target speed [m/s], or a function of the distance along the path giving it.
    settings : DriverSettings, optional
        Gains, limits and delay.
    coast_after : float, optional
        Distance along the path [m] past which the driver releases the throttle and does
        not brake (coasting, as the standards' tests ask).
    actuator : WheelTorque, optional
        Where the speed loop's torque demand goes.
    steer_map : (array_like, array_like), optional
        The vehicle's steady-state steering the driver knows: lateral accelerations [m/s^2]
        (increasing, from 0) and the road-wheel angle beyond Ackermann each needs [rad]
        (e.g. from ISO 4138 runs). It replaces the linear ``K v^2 kappa`` term, mirrored
        for negative accelerations and held beyond the table's end.

    Attributes
    ----------
    log : dict of lists
        Per control call: ``t``, ``s`` [m], ``lateral_error`` [m], ``handwheel`` [rad]
        (applied), ``wheel_torque`` [N m] (demanded).
    """

    def __init__(
        self,
        vehicle,
        path: Path,
        target_speed,
        settings: DriverSettings | None = None,
        coast_after: float | None = None,
        actuator: WheelTorque | None = None,
        steer_map: tuple | None = None,
    ) -> None:
        self.vehicle = vehicle
        self.path = path
        self.settings = settings or DriverSettings()
        self.target_speed = target_speed if callable(target_speed) else (lambda s, v=float(target_speed): v)
        self.coast_after = math.inf if coast_after is None else float(coast_after)
        self.actuator = actuator or WheelTorque(vehicle.drivetrain.brake_front_share)
        k = self.settings.understeer_gradient
        self.understeer_gradient = linear_understeer_gradient(vehicle) if k is None else k
        self.steer_map = None
        if steer_map is not None:
            ay, excess = (np.asarray(v, dtype=float) for v in steer_map)
            if ay.ndim != 1 or ay.shape != excess.shape or len(ay) < 2 or np.any(np.diff(ay) <= 0):
                raise PathError("steer_map needs two equally long arrays, accelerations increasing")
            self.steer_map = (ay, excess)
        self._lateral_time_per_speed = vehicle.body.mass / sum(_axle_stiffness(vehicle))  # s / (m/s)
        self._hint = 0
        self._integral = 0.0
        self._handwheel = 0.0
        self._t_last: float | None = None
        self._queue: deque[tuple[float, float]] = deque()
        self.log: dict[str, list[float]] = {
            k: [] for k in ("t", "s", "lateral_error", "handwheel", "wheel_torque")
        }

    def steering_demand(
        self, px: float, py: float, course: float, speed: float, vehicle_curvature: float = 0.0
    ) -> tuple[float, float, float]:
        """The handwheel angle the preview law asks for at this instant (before delay and limits).

        Parameters
        ----------
        px, py : float
            CG position [m].
        course : float
            Direction of the CG's velocity [rad].
        speed : float
            CG speed [m/s].
        vehicle_curvature : float
            Curvature of the CG's path now, yaw rate over speed [1/m].

        Returns
        -------
        (float, float, float)
            Handwheel [rad], distance along the path [m], lateral error [m].
        """
        st = self.settings
        path = self.path
        k, s, lateral = path.project(px, py, self._hint)
        self._hint = k
        d = st.preview_distance + st.preview_time * speed
        course_error = math.remainder(course - path._heading[k], 2 * math.pi)
        # the errors predicted lead_time ahead, the vehicle going on at its present curvature
        lead = st.lead_time
        if lead is None:
            lead = st.reaction_delay + st.lag_factor * self._lateral_time_per_speed * speed
        ahead = lead * speed
        path_curvature = path.curvature_at(s)
        bend = vehicle_curvature - path_curvature
        lateral_ahead = lateral + ahead * course_error + 0.5 * ahead * ahead * bend
        course_ahead = course_error + ahead * bend
        curvature = path.curvature_at(s + ahead) - 2.0 * lateral_ahead / d**2 - 2.0 * course_ahead / d
        wheelbase = self.vehicle.wheelbase
        lateral_acceleration = speed * speed * curvature
        if self.steer_map is None:
            excess = self.understeer_gradient * lateral_acceleration
        else:
            excess = math.copysign(
                float(np.interp(abs(lateral_acceleration), *self.steer_map)), lateral_acceleration
            )
        road_wheel = math.atan(wheelbase * curvature) + excess
        return road_wheel * self.vehicle.steering.ratio, s, lateral

    def __call__(self, t: float, state: np.ndarray, outputs: np.ndarray, command: np.ndarray) -> None:
        """One control step: read the state, write steering and wheel torque into ``command``.

        Parameters
        ----------
        t : float
            Time [s].
        state : numpy.ndarray
            The full-car state (``rollover.models.full_car.STATE_NAMES``).
        outputs : numpy.ndarray
            The model's outputs (unused; the driver sees the road, not the sensors).
        command : numpy.ndarray
            The command vector to write.
        """
        st = self.settings
        vx, vy = state[VX_ROAD], state[VY_ROAD]
        speed = math.hypot(vx, vy)
        course = math.atan2(vy, vx) if speed > 0.5 else state[YAW]
        kappa = state[YAW_RATE] / speed if speed > 0.5 else 0.0
        demand, s, lateral = self.steering_demand(state[X], state[Y], course, speed, kappa)
        # reaction delay: act on what was seen reaction_delay ago
        self._queue.append((t, demand))
        while len(self._queue) > 1 and self._queue[1][0] <= t - st.reaction_delay + 1e-9:
            self._queue.popleft()
        delayed = self._queue[0][1] if self._queue[0][0] <= t - st.reaction_delay + 1e-9 else 0.0
        dt = 0.0 if self._t_last is None else t - self._t_last
        self._t_last = t
        step = st.max_handwheel_rate * dt
        target = min(max(delayed, -st.max_handwheel), st.max_handwheel)
        self._handwheel += min(max(target - self._handwheel, -step), step)
        command[C.STEER_ACTIVE] = 1.0
        command[C.HANDWHEEL] = self._handwheel
        # speed loop: PI on the speed error, as a wheel torque
        coast = s >= self.coast_after
        error = self.target_speed(s) - speed
        if not coast:
            self._integral += error * dt
        accel = st.speed_gain * error + st.speed_integral_gain * self._integral
        torque = accel * self.vehicle.body.mass * self.vehicle.tire.radius
        self.actuator.apply(command, torque, coast)
        for key, value in zip(
            self.log, (t, s, lateral, self._handwheel, 0.0 if coast else torque), strict=True
        ):
            self.log[key].append(float(value))
