"""Electronic stability control (ESC): yaw rate and side slip held by braking one wheel.

:class:`Esc` is a controller of the closed loop (``step(t, sample, status)``); it reads the
speed, lateral acceleration, yaw rate, handwheel and suspension sensors (and the monitor's
roll and bank estimates when a monitor runs), never the truth, and it needs no prediction.
Each sample:

0. **Speed.** The speed reading is the mean of the four wheel speeds; the truth has no ABS, so
   a braked wheel can lock and the mean then under-reads by up to a quarter. Where the turn's
   kinematic speed ``a_y / r`` (gravity's share of ``a_y`` out, ``|r|`` above
   ``kinematic_speed_yaw_rate``, low-passed) is higher, it stands in, never above the last
   estimate (in a spin ``a_y / r`` is below the speed and the reading stands).
1. **Reference yaw rate.** The steady state of the linear bicycle model of the vehicle it is
   given (the nominal one: :mod:`.bicycle`), ``r_ss = v delta / (L + K v^2)``, with
   ``delta`` the handwheel over the steering ratio and K the understeer gradient; bounded by
   the grip, ``|r_ss| <= mu g / v``, where ``mu = max(nominal_friction, peak |a_y| / g)``:
   the grip the settings assume, raised by the largest lateral acceleration the car has
   shown (low-passed over ``error_filter``, decaying over ``grip_memory``). The reference
   ``r_ref`` follows ``r_ss`` through a first-order lag of the bicycle model's own
   low-frequency delay at the speed (:func:`.bicycle.yaw_rate_lag`): a car that follows the
   steer at its own pace makes no error.
2. **Side slip.** The lateral velocity is integrated from the kinematics,
   ``dv_y/dt = a_y - g sin(phi) - r v``: the accelerometer reads the tires' force, gravity's
   component from the body's tilt phi taken out (phi: the monitor's roll plus its bank
   estimate when a monitor runs, else the roll the suspension sensors show,
   ``(right - left compression) / track``); and it is pulled toward the bicycle model's
   ``v beta_b`` (``beta_b = b r / v - m a a_y / (L C_r)``: a car whose rear tires grip) with
   the time constant ``side_slip_leak``, which bounds the drift from the sensors' biases. The
   estimate is ``beta = v_y / v``; its excess over ``beta_b`` beyond ``side_slip_limit`` is
   what counts.
3. **Engaging.** The ESC engages when the filtered yaw-rate error ``e = r - r_ref`` exceeds
   the band ``yaw_rate_threshold + yaw_rate_threshold_share |r_ref| + delay_uncertainty
   |dr_ref/dt|``, or the side slip its limit. An error in the sense of the rotation (the car
   yaws faster than asked) engages only while the side slip grows in the spin's sense faster
   than ``slip_rate_gate`` (``-(a_y / v - r) sign(r)``: the yaw rate beyond what the lateral
   acceleration holds), or beyond ``ungated_error_factor`` times the band: a car braked in a
   curve tightens its line on a stable slip (tuck-in), a car that spins does not. It stays
   engaged until the error is below ``exit_fraction`` of the band and the slip within its
   limit. Below ``speed_floor`` it does nothing (and forgets).
4. **Yaw moment.** ``M = -(I_z / response_time) (e_x + derivative_time de/dt - s / side_slip_time)``,
   with ``e_x`` the error beyond the exit band (so the request fades out as the error comes
   in) and ``s`` the slip excess (positive M: to the left).
5. **One wheel.** Oversteer (``|r| > |r_ref|`` with the same sign, a yaw rate against the
   reference's, or the slip over its limit) brakes the **outer front** wheel: the front wheel
   on the side whose brake gives M's sign, which is the outer side of the car's rotation.
   Understeer (``|r| < |r_ref|``, the same sign) brakes the **inner rear** wheel, on the side
   of the turn's centre; a moment away from the turn asks nothing there. The torque gives the
   moment through the wheel's lever: ``F_x = M / (track / 2)``, ``T = F_x r_wheel``, at most
   ``max_torque`` and (``friction_cap``) at most what the tire can take, ``mu F_z r_wheel``.
   While it corrects an oversteer the engine torque is capped at ``engine_limit``.

A sample with a missing reading (a dropout) repeats the last request and leaves the states.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..monitor.status import MonitorStatus
from ..units import GRAVITY
from ..vehicle.record import Vehicle
from .bicycle import BicycleModel
from .esc_settings import EscSettings
from .request import FL, FR, RELEASED, RL, RR, ControlRequest

NEEDED = ("meas_vx", "meas_ay", "meas_yaw_rate", "meas_handwheel")
SUSPENSION = ("meas_susp_fl", "meas_susp_fr", "meas_susp_rr", "meas_susp_rl")


def yaw_moment_wheel(moment: float, oversteer: bool, turn: float) -> int | None:
    """The wheel whose brake gives a yaw moment, by the textbook rule.

    Parameters
    ----------
    moment : float
        The yaw moment asked for [N m], positive to the left (ISO 8855).
    oversteer : bool
        Oversteer (or excess side slip): the front wheel on the side whose brake gives the
        moment (a left wheel for a positive moment): the outer front of the car's rotation.
        Otherwise understeer: the rear wheel on the side of the turn's centre (the inner
        rear), and only when that wheel's brake gives the moment's sign.
    turn : float
        The intended turn's sign (the reference yaw rate's), for the understeer case.

    Returns
    -------
    int or None
        The wheel index (``FL``, ``FR``, ``RR``, ``RL``), None when no wheel's brake serves.
    """
    if moment == 0.0:
        return None
    left = moment > 0.0  # braking a left wheel yaws the car to the left
    if oversteer:
        return FL if left else FR
    if turn == 0.0 or (turn > 0.0) != left:
        return None
    return RL if left else RR


def brake_torque_for_moment(moment: float, track: float, wheel_radius: float) -> float:
    """Brake torque on one wheel that gives a yaw moment: T = |M| r_wheel / (track / 2) [N m].

    Parameters
    ----------
    moment : float
        Yaw moment [N m].
    track : float
        Track of the braked wheel's axle [m].
    wheel_radius : float
        Loaded wheel radius [m].

    Returns
    -------
    float
        Non-negative.
    """
    return abs(moment) * wheel_radius / (0.5 * track)


class Esc:
    """Electronic stability control (see the module): brakes one wheel to hold the yaw rate
    and the side slip.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle the ESC believes in (its bicycle model, loads and CG height): the nominal
        one, not the truth.
    settings : EscSettings, optional
        Thresholds, gains and time constants; the defaults by default.

    Attributes
    ----------
    engaged : bool
        Whether the ESC is intervening.
    mode : str
        ``"oversteer"``, ``"understeer"`` or ``"none"``.
    yaw_rate_reference : float
        The reference yaw rate of the last sample [rad/s].
    side_slip : float
        The side-slip estimate of the last sample [rad].
    speed : float
        The speed estimate of the last sample [m/s].
    band : float
        The engaging band of the yaw-rate error of the last sample [rad/s].
    """

    name = "esc"
    needs_monitor = False
    esc_fitted = True

    def __init__(self, vehicle: Vehicle, settings: EscSettings | None = None):
        self.settings = EscSettings() if settings is None else settings
        self.model = BicycleModel.of(vehicle)
        b = vehicle.body
        self.static_loads = np.asarray(vehicle.static_loads, dtype=float)
        self.cg_height = float(b.cg_height)
        self.mass = float(b.mass)
        self.reset()

    def reset(self) -> None:
        """Forget the states (at the start and below the speed floor)."""
        self.engaged = False
        self.mode = "none"
        self.yaw_rate_reference = 0.0
        self.side_slip = 0.0
        self._t: float | None = None
        self._error = 0.0
        self._error_rate = 0.0
        self._lateral_velocity = 0.0
        self._ay_filtered = 0.0
        self._slip_rate = 0.0
        self._grip_shown = 0.0
        self._last = RELEASED
        self._started = False
        self.speed = math.nan
        self.band = math.nan
        self._kinematic_speed = math.nan

    def _tilt(self, sample: Mapping[str, float], status: MonitorStatus | None) -> float:
        """The body's tilt from gravity's vertical [rad], positive right side down."""
        if status is not None and math.isfinite(status.roll):
            bank = status.bank if math.isfinite(status.bank) else 0.0
            return status.roll + bank
        susp = [sample.get(k, math.nan) for k in SUSPENSION]
        if not all(math.isfinite(s) for s in susp):
            return 0.0
        fl, fr, rr, rl = susp
        track = 0.5 * (self.model.track_front + self.model.track_rear)
        return 0.5 * ((fr + rr) - (fl + rl)) / track  # the right side compressed: rolled right

    def step(self, t: float, sample: Mapping[str, float], status: MonitorStatus | None) -> ControlRequest:
        """One sample's request (see the module).

        Parameters
        ----------
        t : float
            Time [s].
        sample : Mapping
            Sensor readings (``meas_*``).
        status : MonitorStatus or None
            The monitor's status (its roll and bank estimates are used when given).

        Returns
        -------
        ControlRequest
        """
        values = [sample.get(k, math.nan) for k in NEEDED]
        if not all(math.isfinite(x) for x in values):
            return self._last  # a dropout: hold
        reading, ay, r, handwheel = values
        s, m = self.settings, self.model
        dt = 0.01 if self._t is None else max(t - self._t, 0.0)
        self._t = t
        tilt = self._tilt(sample, status)
        ay_kinematic = ay - GRAVITY * math.sin(tilt)  # gravity's share of the reading out
        v = self._speed(reading, ay_kinematic, r, dt)
        if v < s.speed_floor:
            self.reset()
            self._t = t
            return RELEASED
        # -- the grip shown and the reference --------------------------------------------------
        alpha = 1.0 - math.exp(-dt / s.error_filter) if s.error_filter > 0 else 1.0
        self._ay_filtered += alpha * (ay - self._ay_filtered)
        self._grip_shown = max(
            abs(self._ay_filtered) / GRAVITY, self._grip_shown * math.exp(-dt / s.grip_memory)
        )
        friction = max(s.nominal_friction, self._grip_shown)
        bound = friction * GRAVITY / v
        steady = float(np.clip(m.yaw_rate_reference(v, handwheel), -bound, bound))
        lag = float(m.yaw_rate_lag(v))
        if not self._started:
            self.yaw_rate_reference = steady
            self._error = r - steady
            self._lateral_velocity = v * float(m.side_slip(v, r, ay))
            self._started = True
        else:
            follow = 1.0 - math.exp(-dt / lag) if lag > 0 else 1.0
            self.yaw_rate_reference += follow * (steady - self.yaw_rate_reference)
        r_ref = self.yaw_rate_reference
        reference_rate = (steady - r_ref) / lag if lag > 0 else 0.0  # the lag's own derivative
        previous = self._error
        self._error += alpha * (r - r_ref - self._error)
        error = self._error
        self._error_rate = (error - previous) / dt if dt > 0 else 0.0
        excess = self._side_slip_excess(v, r, ay, ay_kinematic, alpha, dt)
        # -- engage, hold, release ------------------------------------------------------------
        # sensors, the linear model's error in proportion, and the car's own delay where the
        # reference moves fast (a steering reversal)
        band = (
            s.yaw_rate_threshold
            + s.yaw_rate_threshold_share * abs(r_ref)
            + s.delay_uncertainty * abs(reference_rate)
        )
        self.band = band
        release = s.exit_fraction * band
        beyond_reference = error * r > 0.0 and abs(r) > abs(r_ref)  # rotating faster than asked
        spinning = -self._slip_rate * math.copysign(1.0, r) > s.slip_rate_gate
        yaw_error = abs(error) > band and (
            not beyond_reference or spinning or abs(error) > s.ungated_error_factor * band
        )
        if yaw_error or excess != 0.0:
            self.engaged = True
        elif self.engaged and abs(error) < release:
            self.engaged = False
        if not self.engaged:
            self.mode = "none"
            self._last = RELEASED
            return RELEASED
        understeer = excess == 0.0 and r_ref != 0.0 and r * r_ref > 0.0 and abs(r) < abs(r_ref)
        self.mode = "understeer" if understeer else "oversteer"
        beyond = math.copysign(max(abs(error) - release, 0.0), error)
        moment = -(m.yaw_inertia / s.response_time) * (
            beyond + s.derivative_time * self._error_rate - excess / s.side_slip_time
        )
        brake = self._brake_torques(moment, understeer, r_ref, friction, ay)
        limit = s.engine_limit if not understeer else RELEASED.engine_limit
        self._last = ControlRequest(brake, limit)
        return self._last

    def _side_slip_excess(
        self, v: float, r: float, ay: float, ay_kinematic: float, alpha: float, dt: float
    ) -> float:
        """Update the side-slip estimate; its deviation from the model's beyond the limit [rad]
        (0 within it)."""
        s, m = self.settings, self.model
        beta_model = float(m.side_slip(v, r, ay))
        # the kinematic slip rate: the yaw rate beyond what the lateral acceleration holds
        self._slip_rate += alpha * ((ay_kinematic / v - r) - self._slip_rate)
        leak = (self._lateral_velocity - v * beta_model) / s.side_slip_leak
        self._lateral_velocity += (ay_kinematic - r * v - leak) * dt
        self.side_slip = self._lateral_velocity / v
        deviation = self.side_slip - beta_model
        return math.copysign(max(abs(deviation) - s.side_slip_limit, 0.0), deviation)

    def _brake_torques(self, moment: float, understeer: bool, r_ref: float, friction: float, ay: float):
        """The four wheel-brake torques [N m] that make the yaw moment: on the one wheel that
        does, capped by the actuator and, with ``friction_cap``, by the wheel's grip."""
        s, m = self.settings, self.model
        wheel = yaw_moment_wheel(moment, not understeer, r_ref)
        brake = np.zeros(4)
        if wheel is not None:
            front = wheel in (FL, FR)
            track = m.track_front if front else m.track_rear
            torque = min(brake_torque_for_moment(moment, track, m.wheel_radius), s.max_torque)
            if s.friction_cap:
                torque = min(torque, friction * self._wheel_load(wheel, ay) * m.wheel_radius)
            brake[wheel] = torque
        return brake

    def _speed(self, reading: float, ay_kinematic: float, r: float, dt: float) -> float:
        """The speed estimate [m/s]: the wheel-speed reading, or the turn's kinematic speed
        where that is higher (a locked wheel: the mean of four wheel speeds under-reads by up to
        a quarter), never rising above the last estimate on the kinematics alone."""
        s = self.settings
        turning = abs(r) >= s.kinematic_speed_yaw_rate and ay_kinematic * r > 0.0
        if turning:
            kinematic = ay_kinematic / r
            if math.isfinite(self._kinematic_speed):
                alpha = 1.0 - math.exp(-dt / s.kinematic_speed_filter)
                self._kinematic_speed += alpha * (kinematic - self._kinematic_speed)
            else:
                self._kinematic_speed = kinematic
        else:
            self._kinematic_speed = math.nan
        speed = reading
        if math.isfinite(self._kinematic_speed) and math.isfinite(self.speed):
            speed = max(reading, min(self._kinematic_speed, self.speed))
        self.speed = speed
        return speed

    def _wheel_load(self, wheel: int, ay: float) -> float:
        """A wheel's normal load [N]: static plus the lateral load transfer of ``ay`` on its axle."""
        m = self.model
        front = wheel in (FL, FR)
        share = m.cg_to_rear_axle / m.wheelbase if front else m.cg_to_front_axle / m.wheelbase
        track = m.track_front if front else m.track_rear
        moved = self.mass * ay * self.cg_height * share / track  # toward the right for ay > 0
        right = wheel in (FR, RR)
        load = self.static_loads[wheel] + (moved if right else -moved)
        return max(load, 0.0)
