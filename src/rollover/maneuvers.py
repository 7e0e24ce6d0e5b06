"""Driver inputs: steering, brake and drive profiles and the standard test maneuvers.

Every maneuver is a :class:`Maneuver`: tables of handwheel angle (positive turning left),
brake and drive torque against time, an optional speed hold and an optional countersteer
switch triggered by roll rate (the NHTSA fishhook). Amplitudes of the standard maneuvers
are multiples of the handwheel angle that gives 0.3 g in a slowly-increasing-steer run
of the same vehicle (:func:`reference_steer_angle`), as in FMVSS 126 and NHTSA's tests.

Angles are radians inside; the CLI converts degrees once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from . import driver as D

DEG = math.pi / 180.0
KMH = 1.0 / 3.6


class ManeuverError(ValueError):
    """A maneuver description is invalid."""


def _table(times, values) -> np.ndarray:
    t = np.asarray(times, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    if t.shape != v.shape or t.ndim != 1 or t.size == 0:
        raise ManeuverError("a profile needs equally many times and values (at least one)")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
        raise ManeuverError("a profile contains NaN or infinite values")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise ManeuverError("profile times must be strictly increasing")
    out = np.vstack([t, v])
    out.setflags(write=False)
    return out


_ZERO = _table([0.0], [0.0])


@dataclass(frozen=True)
class Maneuver:
    """A driver input program.

    Parameters
    ----------
    name : str
        Label used in reports.
    steer : numpy.ndarray
        (2, n) table: time [s], handwheel angle [rad].
    steer_after : numpy.ndarray
        (2, n) table used once the switch fires: time since the switch [s], handwheel [rad].
    brake : numpy.ndarray
        (2, n) table: time [s], total brake torque at the wheels [N m].
    drive : numpy.ndarray
        (2, n) table: time [s], total drive torque [N m].
    speed_hold : bool
        Hold the entry speed with the drive torque (never brakes).
    trigger_rate : float
        Roll rate [rad/s] at or below which the switch fires; NaN for no switch.
    trigger_armed : float
        Earliest time the switch may fire [s].
    trigger_latest : float
        Time the switch fires at the latest [s].
    trigger_sign : float
        Sign applied to the roll rate before comparing (+1 for a first steer to the left).
    duration : float
        Suggested simulation length [s].
    description : str
        Human-readable summary with the amplitudes used.
    """

    name: str
    steer: np.ndarray = field(default_factory=lambda: _ZERO)
    steer_after: np.ndarray = field(default_factory=lambda: _ZERO)
    brake: np.ndarray = field(default_factory=lambda: _ZERO)
    drive: np.ndarray = field(default_factory=lambda: _ZERO)
    speed_hold: bool = False
    trigger_rate: float = math.nan
    trigger_armed: float = 0.0
    trigger_latest: float = math.inf
    trigger_sign: float = 1.0
    duration: float = 10.0
    description: str = ""

    def settings(self, speed: float) -> np.ndarray:
        """The packed settings vector for an entry speed [m/s].

        Parameters
        ----------
        speed : float
            Entry speed, the speed-hold target [m/s].

        Returns
        -------
        numpy.ndarray
        """
        s = np.zeros(D.N_SETTINGS)
        s[D.SPEED_TARGET] = speed
        s[D.SPEED_HOLD] = 1.0 if self.speed_hold else 0.0
        enabled = not math.isnan(self.trigger_rate)
        s[D.TRIGGER_ENABLED] = 1.0 if enabled else 0.0
        s[D.TRIGGER_RATE] = self.trigger_rate if enabled else 0.0
        s[D.TRIGGER_ARMED] = self.trigger_armed
        s[D.TRIGGER_LATEST] = min(self.trigger_latest, D.NEVER)
        s[D.TRIGGER_SIGN] = self.trigger_sign
        return s

    def handwheel(self, t, t_switch: float | None = None) -> np.ndarray:
        """Handwheel angle [rad] at times ``t`` given the switch time.

        Parameters
        ----------
        t : array_like
            Times [s].
        t_switch : float, optional
            Time the switch fired (None if it did not).

        Returns
        -------
        numpy.ndarray
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        ts = D.NEVER if t_switch is None else float(t_switch)
        return np.array([D.handwheel_at(ti, ts, self.steer, self.steer_after) for ti in t])

    def mirrored(self) -> Maneuver:
        """The same maneuver to the other side (handwheel negated).

        Returns
        -------
        Maneuver
        """
        return replace(
            self,
            steer=_table(self.steer[0], -self.steer[1]),
            steer_after=_table(self.steer_after[0], -self.steer_after[1]),
            trigger_sign=-self.trigger_sign,
        )


def _direction_sign(direction: str) -> float:
    if direction not in ("left", "right"):
        raise ManeuverError(f"direction must be 'left' or 'right', got {direction!r}")
    return 1.0 if direction == "left" else -1.0


def _check_positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ManeuverError(f"{name} must be a positive finite number, got {value!r}")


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
    _check_positive("amplitude", amplitude)
    _check_positive("rate", rate)
    sgn = _direction_sign(direction)
    t1 = start + amplitude / rate
    return Maneuver(
        "step",
        steer=_table([0.0, start, t1], [0.0, 0.0, sgn * amplitude])
        if start > 0
        else _table([0.0, t1], [0.0, sgn * amplitude]),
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
    m = step_steer(
        amplitude, start, rate=amplitude / 1.0, direction=direction, duration=duration, speed_hold=speed_hold
    )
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
    _check_positive("maximum", maximum)
    sgn = _direction_sign(direction)
    t1 = start + maximum / rate
    return Maneuver(
        "ramp",
        steer=_table([0.0, start, t1], [0.0, 0.0, sgn * maximum]),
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
    _check_positive("amplitude", amplitude)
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
    return Maneuver(
        "sine-with-dwell",
        steer=_table(times, values),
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
    _check_positive("amplitude", amplitude)
    _check_positive("rate", rate)
    _check_positive("trigger_rate", trigger_rate)
    sgn = _direction_sign(direction)
    t_peak = start + amplitude / rate
    t_cross = 2.0 * amplitude / rate
    steer = _table([0.0, start, t_peak], [0.0, 0.0, sgn * amplitude])
    after = _table(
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
    return Maneuver(
        "double-lane-change",
        steer=_table(times, hw),
        speed_hold=True,
        duration=start + 61.0 / speed + 3.0,
        description=f"ISO 3888-2 double lane change at {speed / KMH:.0f} km/h",
    )


def from_csv(path: str | Path, steering_ratio: float | None = None) -> Maneuver:
    """A user table: column ``t`` (or ``time``) and one of ``handwheel`` [rad],
    ``handwheel_deg``, ``steer`` (road wheel, rad) or ``steer_deg``; optional
    ``brake_torque`` and ``drive_torque`` [N m].

    Parameters
    ----------
    path : str or Path
        CSV file.
    steering_ratio : float, optional
        Needed when the table gives road-wheel angles.

    Returns
    -------
    Maneuver
    """
    try:
        df = pd.read_csv(path)
    except Exception as exc:  # pandas raises many types for a malformed file
        raise ManeuverError(f"{path}: cannot read CSV: {exc}") from exc
    tcol = "t" if "t" in df else "time" if "time" in df else None
    if tcol is None:
        raise ManeuverError(f"{path}: needs a 't' or 'time' column; found {', '.join(df.columns)}")
    t = pd.to_numeric(df[tcol], errors="coerce").to_numpy(float)
    if "handwheel" in df:
        hw = pd.to_numeric(df["handwheel"], errors="coerce").to_numpy(float)
    elif "handwheel_deg" in df:
        hw = pd.to_numeric(df["handwheel_deg"], errors="coerce").to_numpy(float) * DEG
    elif "steer" in df or "steer_deg" in df:
        if steering_ratio is None:
            raise ManeuverError(f"{path}: road-wheel 'steer' needs the vehicle's steering ratio")
        col = "steer" if "steer" in df else "steer_deg"
        hw = pd.to_numeric(df[col], errors="coerce").to_numpy(float) * steering_ratio
        if col == "steer_deg":
            hw *= DEG
    else:
        raise ManeuverError(f"{path}: needs a handwheel, handwheel_deg, steer or steer_deg column")
    bad = ~(np.isfinite(t) & np.isfinite(hw))
    if bad.any():
        raise ManeuverError(
            f"{path}: {bad.sum()} row(s) with missing or non-numeric values "
            f"(first at row {int(np.argmax(bad)) + 2})"
        )
    if np.any(np.diff(t) <= 0):
        raise ManeuverError(
            f"{path}: time must be strictly increasing (row {int(np.argmax(np.diff(t) <= 0)) + 3})"
        )
    kwargs = {}
    for col, key in (("brake_torque", "brake"), ("drive_torque", "drive")):
        if col in df:
            vals = pd.to_numeric(df[col], errors="coerce").to_numpy(float)
            if not np.all(np.isfinite(vals)):
                raise ManeuverError(f"{path}: column {col} has missing or non-numeric values")
            kwargs[key] = _table(t, vals)
    return Maneuver(
        "table", steer=_table(t, hw), duration=float(t[-1]), description=f"table {Path(path).name}", **kwargs
    )


# -- the 0.3 g reference angle --------------------------------------------------------------

REFERENCE_SPEED = 80 * KMH
REFERENCE_ACCEL = 0.3 * 9.81


def reference_steer_angle(
    vehicle, speed: float = REFERENCE_SPEED, rate: float = 13.5 * DEG, dt: float = 1e-3
) -> float:
    """Handwheel angle giving 0.3 g, from slowly-increasing-steer runs (FMVSS 126).

    Runs the swept steer (13.5 deg/s) at ``speed`` to the left and to the right, fits a line
    to handwheel angle against lateral acceleration between 0.1 g and 0.375 g, takes the
    angle at 0.3 g and averages the two sides. As in the standard, the response lags the
    ramp, so the angle is somewhat larger than the steady-state angle for 0.3 g.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    speed : float
        Test speed [m/s].
    rate : float
        Handwheel rate of the ramp [rad/s].
    dt : float
        Integration step [s].

    Returns
    -------
    float
        The reference handwheel angle A [rad], positive.
    """
    return _reference_cached(vehicle.to_toml(), float(speed), float(rate), float(dt))


@lru_cache(maxsize=64)
def _reference_cached(toml_text: str, speed: float, rate: float, dt: float) -> float:
    import tomllib

    from .simulate import simulate
    from .vehicle import vehicle_from_dict

    vehicle = vehicle_from_dict(tomllib.loads(toml_text))
    angles = []
    for direction in ("left", "right"):
        # ramp long enough to pass 0.375 g with margin for an understeering vehicle
        duration = 0.5 + min(max(8.0, 1.5 / rate), 600.0)
        m = swept_steer(start=0.5, rate=rate, direction=direction, maximum=rate * (duration - 0.5))
        res = simulate(vehicle, m, speed=speed, duration=duration, dt=dt, record_every=10)
        df = res.table
        ay = np.abs(df["ay"].to_numpy())
        hw = np.abs(df["handwheel"].to_numpy())
        sel = (ay >= 0.1 * 9.81) & (ay <= 0.375 * 9.81) & (df["t"].to_numpy() > 0.5)
        if sel.sum() < 5:
            raise ManeuverError(
                f"{vehicle.name}: the slowly increasing steer never reached 0.375 g; no reference angle"
            )
        slope, intercept = np.polyfit(ay[sel], hw[sel], 1)
        angles.append(slope * REFERENCE_ACCEL + intercept)
    return float(np.mean(angles))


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


def build(
    name: str,
    vehicle,
    speed: float,
    *,
    amplitude: float | None = None,
    direction: str = "left",
    start: float = 1.0,
    rate: float | None = None,
    table: str | None = None,
) -> Maneuver:
    """Build a named maneuver with the defaults of its standard.

    Parameters
    ----------
    name : str
        One of ``MANEUVER_NAMES``.
    vehicle : Vehicle
        The vehicle (for the 0.3 g reference angle, ratio and width).
    speed : float
        Entry speed [m/s].
    amplitude : float, optional
        Handwheel amplitude [rad]; default a multiple of the 0.3 g reference angle A:
        6.5 A fishhook, 8 A J-turn, 5 A sine with dwell, 1 A step and constant.
    direction : {"left", "right"}
        Direction of the first steer.
    start : float
        Start of steer [s].
    rate : float, optional
        Handwheel rate [rad/s] for ramp/step/J-turn/fishhook/swept.
    table : str, optional
        CSV path for ``table``.

    Returns
    -------
    Maneuver
    """
    defaults = {"fishhook": 6.5, "j-turn": 8.0, "sine-with-dwell": 5.0, "step": 1.0, "constant": 1.0}

    def amp() -> float:
        if amplitude is not None:
            return amplitude
        return defaults[name] * reference_steer_angle(vehicle)

    if name == "straight":
        return straight()
    if name == "step":
        return step_steer(amp(), start, **({"rate": rate} if rate else {}), direction=direction)
    if name == "constant":
        return constant_steer(amp(), start, direction=direction)
    if name == "ramp":
        return ramp_steer(
            rate or 50 * DEG, start, direction=direction, **({"maximum": amplitude} if amplitude else {})
        )
    if name == "swept":
        return swept_steer(
            start, rate or 13.5 * DEG, direction=direction, **({"maximum": amplitude} if amplitude else {})
        )
    if name == "j-turn":
        return j_turn(amp(), start, **({"rate": rate} if rate else {}), direction=direction)
    if name == "sine-with-dwell":
        return sine_with_dwell(amp(), start, direction=direction)
    if name == "fishhook":
        return fishhook(amp(), start, **({"rate": rate} if rate else {}), direction=direction)
    if name == "double-lane-change":
        return double_lane_change(vehicle, speed, start, direction=direction)
    if name == "table":
        if table is None:
            raise ManeuverError("maneuver 'table' needs a CSV file (--table FILE)")
        return from_csv(table, vehicle.steering.ratio)
    raise ManeuverError(f"unknown maneuver {name!r}; known: {', '.join(MANEUVER_NAMES)}")
