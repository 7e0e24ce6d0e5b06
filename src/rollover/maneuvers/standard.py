"""The standard test maneuvers, as pure builders of a :class:`~rollover.maneuvers.record.Maneuver`.

Every maneuver is a :class:`Maneuver` (defined in :mod:`rollover.maneuvers.record`): tables of
handwheel angle (positive turning left), brake and drive torque against time, an optional
speed hold and an optional countersteer switch triggered by roll rate (the NHTSA fishhook).
The builders here take their amplitudes as arguments; the standards' defaults, multiples of
the handwheel angle that gives 0.3 g in a slowly-increasing-steer run of the same vehicle,
need a simulation and live in :mod:`rollover.standards.procedures` (``reference_steer_angle``,
``build``). A table that asks for more than a steering robot turns is limited by
:mod:`rollover.maneuvers.steering_robot`; a user's own table is :mod:`rollover.maneuvers.user_table`.

Angles are radians inside; the CLI converts degrees once.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..units import DEG, KMH  # noqa: F401 - KMH: rollover.standards.procedures imports it from here
from .record import Maneuver, ManeuverError, profile
from .steering_robot import rate_limited


def _direction_sign(direction: str) -> float:
    if direction not in ("left", "right"):
        raise ManeuverError(f"direction must be 'left' or 'right', got {direction!r}")
    return 1.0 if direction == "left" else -1.0


def _check_positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ManeuverError(f"{name} must be a positive finite number, got {value!r}")


def _check_amplitude(value: float) -> None:
    # zero is straight driving (or a car at rest): a valid request; negative is a sign slip
    if not (math.isfinite(value) and value >= 0):
        raise ManeuverError(
            f"amplitude must be a finite number >= 0 (the direction sets the side), got {value!r}"
        )


_ZERO_RAMP = 1e-3  # s: the length a zero-amplitude ramp keeps, so profile times stay increasing


def _ramp_time(amplitude: float, rate: float) -> float:
    """Time to ramp to ``amplitude`` at ``rate``; a short fixed time when the amplitude is zero."""
    return amplitude / rate if amplitude > 0 else _ZERO_RAMP


def straight(duration: float = 10.0, speed_hold: bool = True) -> Maneuver:
    """Straight ahead, no steering.

    Parameters
    ----------
    duration : float
        Suggested run length [s].
    speed_hold : bool
        Hold the entry speed.

    Returns
    -------
    Maneuver
    """
    return Maneuver("straight", speed_hold=speed_hold, duration=duration, description="straight ahead")


def step_steer(
    amplitude: float,
    start: float = 1.0,
    rate: float = 500 * DEG,
    direction: str = "left",
    duration: float = 8.0,
    speed_hold: bool = False,
) -> Maneuver:
    """Ramp the handwheel to ``amplitude`` at ``rate`` from ``start`` and hold it.

    Parameters
    ----------
    amplitude : float
        Handwheel angle [rad], magnitude.
    start : float
        Start of the ramp [s].
    rate : float
        Handwheel rate [rad/s].
    direction : {"left", "right"}
        Turn direction.
    duration : float
        Suggested run length [s].
    speed_hold : bool
        Hold the entry speed.

    Returns
    -------
    Maneuver
    """
    _check_amplitude(amplitude)
    _check_positive("rate", rate)
    sgn = _direction_sign(direction)
    t1 = start + _ramp_time(amplitude, rate)
    return Maneuver(
        "step",
        steer=profile([0.0, start, t1], [0.0, 0.0, sgn * amplitude])
        if start > 0
        else profile([0.0, t1], [0.0, sgn * amplitude]),
        speed_hold=speed_hold,
        duration=duration,
        description=f"step steer to {amplitude / DEG:.1f} deg {direction} at {start:g} s",
    )


def constant_steer(
    amplitude: float,
    start: float = 1.0,
    direction: str = "left",
    duration: float = 10.0,
    speed_hold: bool = True,
) -> Maneuver:
    """Constant steer: a quick ramp (1 s) to ``amplitude``, then held (Rajamani's test).

    Parameters
    ----------
    amplitude : float
        Handwheel angle [rad].
    start : float
        Start of the ramp [s].
    direction : {"left", "right"}
        Turn direction.
    duration : float
        Suggested run length [s].
    speed_hold : bool
        Hold the entry speed.

    Returns
    -------
    Maneuver
    """
    _check_amplitude(amplitude)
    rate = amplitude / 1.0 if amplitude > 0 else 1.0  # a 1 s ramp (straight ahead at 0)
    m = step_steer(amplitude, start, rate=rate, direction=direction, duration=duration, speed_hold=speed_hold)
    return replace(m, name="constant", description=f"constant steer {amplitude / DEG:.1f} deg {direction}")


def ramp_steer(
    rate: float,
    start: float = 1.0,
    maximum: float = 270 * DEG,
    direction: str = "left",
    duration: float = 10.0,
    speed_hold: bool = True,
) -> Maneuver:
    """Handwheel ramped at a constant rate from ``start`` up to ``maximum``, then held.

    Parameters
    ----------
    rate : float
        Handwheel rate [rad/s].
    start : float
        Start of the ramp [s].
    maximum : float
        Largest handwheel angle [rad].
    direction : {"left", "right"}
        Turn direction.
    duration : float
        Suggested run length [s].
    speed_hold : bool
        Hold the entry speed.

    Returns
    -------
    Maneuver
    """
    _check_positive("rate", rate)
    if not (math.isfinite(maximum) and maximum >= 0):
        raise ManeuverError(f"maximum must be a finite number >= 0, got {maximum!r}")
    sgn = _direction_sign(direction)
    t1 = start + _ramp_time(maximum, rate)
    return Maneuver(
        "ramp",
        steer=profile([0.0, start, t1], [0.0, 0.0, sgn * maximum]),
        speed_hold=speed_hold,
        duration=duration,
        description=f"ramp steer {rate / DEG:.1f} deg/s {direction}",
    )


def swept_steer(
    start: float = 1.0,
    rate: float = 13.5 * DEG,
    maximum: float = 270 * DEG,
    direction: str = "left",
    duration: float = 12.0,
) -> Maneuver:
    """Slowly increasing steer (FMVSS 126 reference test): 13.5 deg/s, speed held.

    Parameters
    ----------
    start : float
        Start of the ramp [s].
    rate : float
        Handwheel rate [rad/s].
    maximum : float
        Largest handwheel angle [rad].
    direction : {"left", "right"}
        Turn direction.
    duration : float
        Suggested run length [s].

    Returns
    -------
    Maneuver
    """
    m = ramp_steer(rate, start, maximum, direction, duration, speed_hold=True)
    return replace(m, name="swept", description=f"slowly increasing steer {rate / DEG:.1f} deg/s {direction}")


def j_turn(
    amplitude: float,
    start: float = 1.0,
    rate: float = 1000 * DEG,
    direction: str = "left",
    duration: float = 6.0,
) -> Maneuver:
    """J-turn: one fast ramp to a large handwheel angle, held; coasting.

    Parameters
    ----------
    amplitude : float
        Handwheel angle [rad] (typically 8 x the 0.3 g reference).
    start : float
        Start of the ramp [s].
    rate : float
        Handwheel rate [rad/s].
    direction : {"left", "right"}
        Turn direction.
    duration : float
        Suggested run length [s].

    Returns
    -------
    Maneuver
    """
    m = step_steer(amplitude, start, rate, direction, duration, speed_hold=False)
    return replace(m, name="j-turn", description=f"J-turn to {amplitude / DEG:.0f} deg {direction}")


def sine_with_dwell(
    amplitude: float,
    start: float = 1.0,
    frequency: float = 0.7,
    dwell: float = 0.5,
    direction: str = "left",
    duration: float = 6.0,
    samples: int = 400,
) -> Maneuver:
    """FMVSS 126 sine with dwell: one sine of ``frequency`` with ``dwell`` at its second peak.

    Parameters
    ----------
    amplitude : float
        Handwheel amplitude [rad] (1.5 to 6.5 x the 0.3 g reference).
    start : float
        Start of steer [s].
    frequency : float
        Sine frequency [Hz].
    dwell : float
        Hold at the second peak [s].
    direction : {"left", "right"}
        Direction of the first half-wave.
    duration : float
        Suggested run length [s].
    samples : int
        Table points over the sine.

    Returns
    -------
    Maneuver
    """
    _check_amplitude(amplitude)
    _check_positive("frequency", frequency)
    if not dwell >= 0:
        raise ManeuverError("dwell must be >= 0")
    sgn = _direction_sign(direction)
    period = 1.0 / frequency
    w = 2.0 * math.pi * frequency
    t_a = np.linspace(0.0, 0.75 * period, samples)
    t_b = np.linspace(0.75 * period, period, samples // 3)
    times = np.concatenate([t_a, t_b + dwell]) + start
    values = sgn * amplitude * np.concatenate([np.sin(w * t_a), np.sin(w * t_b)])
    values[-1] = 0.0  # sin(2 pi) exactly: the handwheel ends centred
    if dwell == 0:
        times, idx = np.unique(times, return_index=True)
        values = values[idx]
    times = np.concatenate([[0.0], times]) if start > 0 else times
    values = np.concatenate([[0.0], values]) if start > 0 else values
    times, values = rate_limited(times, values)  # unchanged up to 270 deg (1190 deg/s)
    return Maneuver(
        "sine-with-dwell",
        steer=profile(times, values),
        duration=duration,
        description=f"sine with dwell, {amplitude / DEG:.0f} deg, {frequency:g} Hz, "
        f"{dwell * 1000:.0f} ms dwell",
    )


def fishhook(
    amplitude: float,
    start: float = 1.0,
    rate: float = 720 * DEG,
    trigger_rate: float = 1.5 * DEG,
    max_dwell: float = 1.0,
    hold: float = 3.0,
    return_time: float = 2.0,
    direction: str = "left",
    duration: float | None = None,
) -> Maneuver:
    """NHTSA fishhook (road-edge recovery) with roll-rate feedback.

    Steer to ``amplitude`` at ``rate``; hold until the roll rate falls to ``trigger_rate``
    (at most ``max_dwell``); countersteer to the same amplitude the other way at ``rate``;
    hold ``hold`` seconds; return to zero over ``return_time``. Coasting.

    Parameters
    ----------
    amplitude : float
        Handwheel amplitude [rad] (6.5 x the 0.3 g reference).
    start : float
        Start of steer [s].
    rate : float
        Handwheel rate [rad/s].
    trigger_rate : float
        Roll rate [rad/s] at which the countersteer starts.
    max_dwell : float
        Longest dwell [s].
    hold : float
        Hold of the countersteer [s].
    return_time : float
        Time to return the handwheel to zero [s].
    direction : {"left", "right"}
        Direction of the first steer.
    duration : float, optional
        Suggested run length [s]; by default long enough for the whole program.

    Returns
    -------
    Maneuver
    """
    _check_amplitude(amplitude)
    _check_positive("rate", rate)
    _check_positive("trigger_rate", trigger_rate)
    sgn = _direction_sign(direction)
    t_peak = start + _ramp_time(amplitude, rate)
    t_cross = 2.0 * _ramp_time(amplitude, rate)
    steer = profile([0.0, start, t_peak], [0.0, 0.0, sgn * amplitude])
    after = profile(
        [0.0, t_cross, t_cross + hold, t_cross + hold + return_time],
        [sgn * amplitude, -sgn * amplitude, -sgn * amplitude, 0.0],
    )
    if duration is None:
        duration = t_peak + max_dwell + t_cross + hold + return_time + 1.0
    return Maneuver(
        "fishhook",
        steer=steer,
        steer_after=after,
        trigger_rate=trigger_rate,
        trigger_armed=t_peak,
        trigger_latest=t_peak + max_dwell,
        trigger_sign=sgn,
        duration=duration,
        description=f"NHTSA fishhook, {amplitude / DEG:.0f} deg at {rate / DEG:.0f} deg/s, first {direction}",
    )


def iso_lane_change_path(width: float) -> tuple[np.ndarray, np.ndarray]:
    """Centreline of the ISO 3888-2 double lane change for a vehicle ``width`` wide.

    Sections 12 / 13.5 / 11 / 12.5 / 12 m; lane widths 1.1 b + 0.25, b + 1, 1.3 b + 0.25;
    the offset lane starts 1 m beyond the first lane's left edge. The transitions are
    cosine blends between lane centres.

    Parameters
    ----------
    width : float
        Vehicle width b [m].

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Distance [m] and lateral offset [m] of the path, every 0.1 m.
    """
    _check_positive("width", width)
    w1, w2 = 1.1 * width + 0.25, width + 1.0
    offset = 0.5 * w1 + 1.0 + 0.5 * w2
    s = np.arange(0.0, 61.0 + 1e-9, 0.1)
    y = np.zeros_like(s)
    up = (s > 12.0) & (s < 25.5)
    y[up] = 0.5 * offset * (1 - np.cos(np.pi * (s[up] - 12.0) / 13.5))
    y[(s >= 25.5) & (s <= 36.5)] = offset
    down = (s > 36.5) & (s < 49.0)
    y[down] = 0.5 * offset * (1 + np.cos(np.pi * (s[down] - 36.5) / 12.5))
    return s, y


def double_lane_change(
    vehicle, speed: float, start: float = 1.0, direction: str = "left", lead: float = 0.25
) -> Maneuver:
    """ISO 3888-2 double lane change as an open-loop steering profile.

    The handwheel follows the curvature of the course's centreline through kinematic
    (Ackermann) steering at the given speed, ``lead`` seconds early to make up for the lag
    of the tires and the yaw response. It is open loop: an understeering vehicle falls short
    of the offset lane, more so at speeds where the course asks more lateral acceleration
    than the tires give (docs/model.md).

    Parameters
    ----------
    vehicle : Vehicle
        Vehicle (width taken as its front track + 0.2 m, wheelbase and ratio).
    speed : float
        Entry speed [m/s], held.
    start : float
        Time the course begins [s].
    direction : {"left", "right"}
        Side of the offset lane.
    lead : float
        Time by which the steering leads the path [s].

    Returns
    -------
    Maneuver
    """
    _check_positive("speed", speed)
    sgn = _direction_sign(direction)
    s, y = iso_lane_change_path(vehicle.body.track_front + 0.2)
    dy = np.gradient(y, s)
    d2y = np.gradient(dy, s)
    curvature = d2y / (1.0 + dy**2) ** 1.5
    hw = sgn * vehicle.steering.ratio * np.arctan(vehicle.wheelbase * curvature)
    times = start + s / speed - lead
    keep = times > 0
    times = np.concatenate([[0.0], times[keep], [times[-1] + 0.5]])
    hw = np.concatenate([[0.0], hw[keep], [0.0]])
    # the course's curvature jumps where a blend starts: a robot's handwheel ramps there
    times, hw = rate_limited(times, hw)
    return Maneuver(
        "double-lane-change",
        steer=profile(times, hw),
        speed_hold=True,
        duration=start + 61.0 / speed + 3.0,
        # no speed in the title: the summary's title adds "at ... km/h" itself
        description="ISO 3888-2 double lane change",
    )


MANEUVER_NAMES = (
    "straight",
    "step",
    "constant",
    "ramp",
    "swept",
    "j-turn",
    "sine-with-dwell",
    "fishhook",
    "double-lane-change",
    "table",
)


def accelerate_brake(
    drive_torque: float = 1500.0,
    brake_torque: float = 2000.0,
    start: float = 1.0,
    drive_time: float = 3.0,
    coast_time: float = 1.0,
    brake_time: float = 2.0,
    cycles: int = 2,
) -> Maneuver:
    """Straight ahead: drive, coast, brake, coast, repeated (excites the mass estimate).

    Parameters
    ----------
    drive_torque : float
        Total drive torque at the wheels while accelerating [N m].
    brake_torque : float
        Total brake torque while braking [N m].
    start : float
        Time of the first drive phase [s].
    drive_time, coast_time, brake_time : float
        Lengths of the phases [s].
    cycles : int
        Number of drive-coast-brake-coast cycles.

    Returns
    -------
    Maneuver
        Drive and brake tables (ramped over 0.2 s), no speed hold, straight handwheel.
    """
    for name, value in (
        ("drive_torque", drive_torque),
        ("brake_torque", brake_torque),
        ("drive_time", drive_time),
        ("coast_time", coast_time),
        ("brake_time", brake_time),
    ):
        _check_positive(name, value)
    if not (isinstance(cycles, int) and cycles >= 1):
        raise ManeuverError(f"cycles must be an integer >= 1, got {cycles!r}")
    ramp = 0.2
    dt_, dv, bt, bv = [0.0], [0.0], [0.0], [0.0]
    t0 = start
    for _ in range(cycles):
        dt_ += [t0, t0 + ramp, t0 + drive_time, t0 + drive_time + ramp]
        dv += [0.0, drive_torque, drive_torque, 0.0]
        b0 = t0 + drive_time + ramp + coast_time
        bt += [b0, b0 + ramp, b0 + brake_time, b0 + brake_time + ramp]
        bv += [0.0, brake_torque, brake_torque, 0.0]
        t0 = b0 + brake_time + ramp + coast_time
    return Maneuver(
        "accelerate-brake",
        drive=profile(dt_, dv),
        brake=profile(bt, bv),
        duration=t0 + 1.0,
        description=f"drive {drive_torque:.0f} N m, brake {brake_torque:.0f} N m, {cycles} cycles",
    )
