"""Where the CG-height regression takes the roll from: the roll sources of a log.

The suspension's (:func:`suspension_roll`: the four deflection sensors, the tires' share added;
it holds in transients), the tilt sensor's blended with the roll-rate gyro (:func:`tilt_roll`),
and, for a car without suspension sensors, the kinematic roll of the IMU and the wheel speed
(:func:`observer_roll` over a whole log, :class:`ObserverRollTracker` sample by sample), gated to
quasi-steady cornering (:func:`quasi_steady`); :func:`resolve_roll_source` picks one for a log.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..units import GRAVITY
from ..vehicle.record import Vehicle
from .roll_moment import suspension_roll_gains
from .runner import EstimationError


def tilt_roll(log: pd.DataFrame, time_constant: float = 1.0, tilt_lag: float = 0.3) -> np.ndarray:
    """Roll from the tilt sensor blended with the integrated roll-rate gyro.

    A complementary filter: the gyro carries the roll above 1 / ``time_constant`` and the
    tilt reading the rest. The tilt sensor's first-order lag is modelled (the filter compares
    the reading with its own estimate passed through that lag), so the roll does not trail
    in a transient; an integral term estimates the gyro's bias (critically damped with the
    crossover). It does not depend on the vehicle model or its CG height.

    Parameters
    ----------
    log : pandas.DataFrame
        Normalised log with ``t``, ``meas_tilt`` and ``meas_roll_rate``.
    time_constant : float
        Crossover time constant [s].
    tilt_lag : float
        The tilt sensor's first-order lag [s] (0.3 s in ``rollover.physics.sensors``).

    Returns
    -------
    numpy.ndarray
        Roll [rad] per sample (NaN until the first tilt reading).
    """
    t = log["t"].to_numpy(dtype=float)
    tilt = log["meas_tilt"].to_numpy(dtype=float)
    rate = log["meas_roll_rate"].to_numpy(dtype=float) if "meas_roll_rate" in log else np.zeros(len(t))
    out = np.full(len(t), np.nan)
    x = math.nan  # roll
    m = math.nan  # the roll seen through the tilt sensor's lag
    bias = 0.0
    integral = 4.0 * time_constant**2  # s^2: s^2 + s / tau + 1 / (4 tau^2), critically damped
    for k in range(len(t)):
        dt = t[k] - t[k - 1] if k else 0.0
        if not math.isnan(x):
            if not math.isnan(rate[k]):
                x += (rate[k] - bias) * dt
            if tilt_lag > 0.0:
                m += (x - m) * (1.0 - math.exp(-dt / tilt_lag))
            else:
                m = x
        if not math.isnan(tilt[k]):
            if math.isnan(x):
                x = m = tilt[k]
            else:
                innovation = tilt[k] - m
                bias -= innovation * dt / integral
                c = (1.0 - math.exp(-dt / time_constant)) * innovation
                x += c
                m += c
        out[k] = x
    return out


SUSPENSION_COLUMNS = ("meas_susp_fl", "meas_susp_fr", "meas_susp_rr", "meas_susp_rl")
ROLL_SOURCES = ("auto", "suspension", "observer")

# The observer roll's offsets: the IMU's lateral accelerometer and yaw-rate gyro read a bias (up
# to 0.1 m/s^2 and 1 deg/s in rollover.physics.sensors' defaults: 0.6 deg and, at 60 km/h, 1.7 deg of
# tilt, 15-50 % of a 3.5 deg cornering roll), taken out over the log's straight driving
STRAIGHT_MAX_HANDWHEEL = 3.0 * math.pi / 180.0  # rad: wheel near centre
STRAIGHT_MAX_AY = 0.6  # m/s^2: the accelerometer's bias bound plus its noise, no cornering
STRAIGHT_MAX_YAW_RATE = 2.0 * math.pi / 180.0  # rad/s: twice the gyro's bias bound
STRAIGHT_MIN_SPEED = 3.0  # m/s: moving (at rest the wheel-speed product is zero anyway)
STRAIGHT_MIN_S = 0.5  # s of straight driving before the offsets are taken from it (50 samples)
# what is left of the tilt's offset after that calibration: the biases' random walk since (the
# sensors' default densities, rollover.physics.sensors.DEFAULT_SENSORS: 0.002 m/s^2 and 0.02 deg/s per
# sqrt(s); over a 14 s log at 60 km/h 0.1 deg of tilt RMS) and a straight road's crown or bank
OBSERVER_MAX_GAP = 0.5  # s: a longer gap between samples restarts the observer (MassSettings.max_gap)
STRAIGHT_ROAD_BANK = 0.1 * math.pi / 180.0  # rad: the straight stretch's own bank, unknown
# without straight driving: the sensors' bias bounds (0.1 m/s^2, 1 deg/s at the log's mean speed)
ACCEL_BIAS_BOUND = 0.1  # m/s^2
YAW_RATE_BIAS_BOUND = 1.0 * math.pi / 180.0  # rad/s
# the log's own tilt channel (meas_tilt, an IMU's roll output): its offset, that of the
# accelerometer it is computed from (0.1 m/s^2 over g)
TILT_CHANNEL_BIAS = 0.6 * math.pi / 180.0


def _calibrated_offset_sigma(duration: float, speed: float) -> float:
    """The tilt offset's standard deviation after the straight-driving calibration [rad]: the
    accelerometer's and the yaw gyro's bias walk over the log (RMS over its span, sqrt(T / 2))
    and the straight road's bank."""
    from ..physics.sensors import DEFAULT_SENSORS

    walk = math.sqrt(max(duration, 0.0) / 2.0)
    accel = DEFAULT_SENSORS["ay"].bias_walk * walk
    gyro = DEFAULT_SENSORS["yaw_rate"].bias_walk * walk * speed
    return math.hypot(math.hypot(accel, gyro) / GRAVITY, STRAIGHT_ROAD_BANK)


def resolve_roll_source(columns, roll_source: str = "auto") -> str:
    """The CG regression's roll source for a log: ``suspension`` or ``observer``.

    Parameters
    ----------
    columns : iterable of str
        The log's columns.
    roll_source : str
        ``auto`` (the four suspension deflections where the log has them, else the observer),
        ``suspension`` or ``observer`` (:func:`observer_roll`: the IMU and the wheel speed).

    Returns
    -------
    str
        ``suspension`` or ``observer``.

    Raises
    ------
    EstimationError
        An unknown source, or a log lacking the columns the source needs (named).
    """
    cols = set(columns)
    if roll_source not in ROLL_SOURCES:
        raise EstimationError(f"roll source must be one of {', '.join(ROLL_SOURCES)}, got {roll_source!r}")
    has_suspension = set(SUSPENSION_COLUMNS) <= cols
    if roll_source == "auto":
        roll_source = "suspension" if has_suspension else "observer"
    if roll_source == "suspension" and not has_suspension:
        missing = [c for c in SUSPENSION_COLUMNS if c not in cols]
        raise EstimationError(
            f"roll source 'suspension' needs the four meas_susp_* columns; the log lacks {', '.join(missing)}"
            " (--roll-source observer takes the roll from the IMU and the wheel speed)"
        )
    if roll_source == "observer":
        need = ["meas_roll_rate"] + ([] if "meas_tilt" in cols else ["meas_ay", "meas_vx", "meas_yaw_rate"])
        missing = [c for c in need if c not in cols]
        if missing:
            raise EstimationError(
                f"roll source 'observer' needs the log's {', '.join(missing)} (the roll-rate gyro and the "
                "tilt: meas_tilt, or the lateral accelerometer, the wheel speed and the yaw-rate gyro)"
            )
    return roll_source


# the observer's roll holds in quasi-steady cornering only: the tilt reads the roll plus the
# sideslip's rate over g, which in a lane change at 0.5 Hz is as large as the roll (2 deg RMS of
# error on a 2.8 deg roll, whatever the instantaneous gate); the yaw rate steady for a second
# (its filtered derivative below 0.1 rad/s^2) passes 80-90 % of a steady turn's samples and none of a
# lane change's (tools/validation/cg_coverage.py --maneuver lane-change)
OBSERVER_MAX_YAW_ACCELERATION = 0.1  # rad/s^2
OBSERVER_STEADY_S = 1.0  # s the yaw rate must have been steady
OBSERVER_YAW_FILTER_S = 0.3  # s: time constant of the yaw rate's low-pass before the derivative


def quasi_steady(log: pd.DataFrame) -> np.ndarray:
    """Whether each sample ends a second of steady yaw rate (the observer roll's gate).

    Parameters
    ----------
    log : pandas.DataFrame
        Normalised log with ``t`` and ``meas_yaw_rate``.

    Returns
    -------
    numpy.ndarray
        Boolean per sample: the low-passed yaw rate's derivative has stayed below
        :data:`OBSERVER_MAX_YAW_ACCELERATION` for :data:`OBSERVER_STEADY_S` (a missing reading
        or a gap restarts the count).
    """
    t = log["t"].to_numpy(dtype=float)
    r = _column(log, "meas_yaw_rate")
    out = np.zeros(len(t), dtype=bool)
    filtered, previous, held = math.nan, math.nan, 0.0
    for k in range(len(t)):
        dt = t[k] - t[k - 1] if k else math.nan
        if not (math.isfinite(r[k]) and math.isfinite(filtered) and dt <= OBSERVER_MAX_GAP):
            filtered, previous, held = r[k], math.nan, 0.0  # a (re)start
            continue
        filtered += (r[k] - filtered) * (1.0 - math.exp(-dt / OBSERVER_YAW_FILTER_S))
        if math.isfinite(previous) and abs(filtered - previous) / dt < OBSERVER_MAX_YAW_ACCELERATION:
            held += dt
        else:
            held = 0.0
        previous = filtered
        out[k] = held >= OBSERVER_STEADY_S
    return out


def _column(log: pd.DataFrame, name: str) -> np.ndarray:
    """A log column as floats, NaN where the log lacks it."""
    return log[name].to_numpy(dtype=float) if name in log.columns else np.full(len(log), np.nan)


def observer_roll(log: pd.DataFrame, bank=None) -> tuple[np.ndarray, float, str]:
    """Roll from the IMU and the wheel speed alone: the kinematic observer, model-free.

    The tilt is built from the lateral accelerometer, the wheel speed and the yaw-rate gyro,
    asin((a_y - v r) / g), which in a turn is the roll plus the sideslip's rate over g (Rajamani
    (4)); a log without them takes its ``meas_tilt`` channel. Its offset (the accelerometer's and
    the gyro's biases, or the tilt channel's) is taken out as its median over the log's straight
    driving, when there are :data:`STRAIGHT_MIN_S` or more of it. The tilt is then blended with
    the roll-rate gyro (:func:`tilt_roll`, the gyro's bias estimated). The model-based observers
    (the monitor's EKF) are not used: their roll is their model's, that of the file's CG height,
    and the regression would read the file back (a car 10 cm higher read 0.697 m against 0.800 m,
    docs/estimation.md).

    Parameters
    ----------
    log : pandas.DataFrame
        Normalised log with ``meas_roll_rate`` and ``meas_ay``, ``meas_vx``, ``meas_yaw_rate``
        (or ``meas_tilt``); ``meas_handwheel`` helps find the straight driving.
    bank : float or numpy.ndarray, optional
        The road bank [rad] per sample (or fixed): the tilt reads the roll plus the bank; the
        roll returned is relative to the road, as the suspension's. Default 0.

    Returns
    -------
    tuple
        The roll [rad] per sample, the standard deviation of its offset [rad] (what the
        calibration leaves, or the sensors' bias bounds without straight driving) and how the
        tilt was found, for the summary.
    """
    t = log["t"].to_numpy(dtype=float)
    ay, vx, r, hw = (_column(log, c) for c in ("meas_ay", "meas_vx", "meas_yaw_rate", "meas_handwheel"))
    computed = {"meas_ay", "meas_vx", "meas_yaw_rate"} <= set(log.columns)
    with np.errstate(invalid="ignore"):
        straight = (
            (np.abs(np.nan_to_num(hw)) < STRAIGHT_MAX_HANDWHEEL)
            & (np.abs(np.nan_to_num(ay)) < STRAIGHT_MAX_AY)
            & (np.abs(np.nan_to_num(r)) < STRAIGHT_MAX_YAW_RATE)
            & (np.nan_to_num(vx, nan=STRAIGHT_MIN_SPEED + 1.0) > STRAIGHT_MIN_SPEED)
        )
    dt = np.diff(t, prepend=t[0]) if len(t) else t
    straight_s = float(dt[straight].sum())
    calibrate = straight_s >= STRAIGHT_MIN_S
    banks = np.broadcast_to(np.asarray(0.0 if bank is None else bank, dtype=float), (len(t),))
    if computed:
        if calibrate:
            # the accelerometer's offset over the straight driving, the known bank's share removed
            ay = ay - float(np.nanmedian(ay[straight] - GRAVITY * np.sin(banks[straight])))
            r = r - float(np.nanmedian(r[straight]))
        with np.errstate(invalid="ignore"):
            tilt = np.arcsin(np.clip((ay - vx * r) / GRAVITY, -1.0, 1.0)) - banks
        lag, what = 0.0, "the accelerometer less the wheel speed times the yaw rate"
        speed = float(np.nanmean(np.abs(vx))) if np.isfinite(vx).any() else 0.0
        bound = math.asin(min((ACCEL_BIAS_BOUND + speed * YAW_RATE_BIAS_BOUND) / GRAVITY, 1.0))
    else:
        tilt = log["meas_tilt"].to_numpy(dtype=float) - banks
        if calibrate:
            tilt = tilt - float(np.nanmedian(tilt[straight]))
        lag, what, bound = 0.3, "the log's tilt channel", TILT_CHANNEL_BIAS
    if calibrate:
        speed = float(np.nanmean(np.abs(vx))) if np.isfinite(vx).any() else 0.0
        bias = _calibrated_offset_sigma(float(t[-1] - t[0]), speed)
        how = f"{what}, offsets from {straight_s:.1f} s of straight driving"
    else:
        bias, how = bound, f"{what}, offsets not calibrated (under {STRAIGHT_MIN_S:g} s of straight driving)"
    frame = pd.DataFrame({"t": t, "meas_tilt": tilt, "meas_roll_rate": _column(log, "meas_roll_rate")})
    # a gap in the log (a stop, a new trip) restarts the blend: integrating the gyro over it
    # would throw the roll and the gyro-bias estimate off for seconds
    edges = [0, *(np.flatnonzero(np.diff(t) > OBSERVER_MAX_GAP) + 1), len(t)]
    roll = np.concatenate(
        [
            tilt_roll(frame.iloc[a:b].reset_index(drop=True), tilt_lag=lag)
            for a, b in zip(edges[:-1], edges[1:], strict=True)
        ]
    )
    return roll, bias, how


class ObserverRollTracker:
    """:func:`observer_roll` and :func:`quasi_steady` sample by sample (the monitor's online CG height).

    The same tilt from the accelerometer, the wheel speed and the yaw-rate gyro, blended with the
    roll-rate gyro as :func:`tilt_roll` does (no lag), and the same steadiness gate; the offsets are
    the running means of the accelerometer and the yaw gyro over the straight driving so far
    (:func:`observer_roll` takes the whole log's medians), and the roll is not offered until
    :data:`STRAIGHT_MIN_S` of it have been seen.
    """

    def __init__(self) -> None:
        self.t_first: float | None = None
        self.t_last: float | None = None
        self.straight_s = 0.0
        self._sums = [0.0, 0.0, 0.0, 0]  # ay, yaw rate, speed over the straight samples; their count
        self._roll = math.nan
        self._bias = 0.0
        self._filtered = math.nan
        self._previous = math.nan
        self._held = 0.0
        self.roll = math.nan
        self.steady = False

    @property
    def ready(self) -> bool:
        """Whether the offsets are calibrated and the yaw rate has been steady for a second."""
        return self.straight_s >= STRAIGHT_MIN_S and self.steady and math.isfinite(self.roll)

    @property
    def offset_sigma(self) -> float:
        """The roll offset's standard deviation [rad] after the calibration so far."""
        n = self._sums[3]
        speed = self._sums[2] / n if n else 0.0
        span = 0.0 if self.t_first is None or self.t_last is None else self.t_last - self.t_first
        return _calibrated_offset_sigma(span, speed)

    def step(
        self,
        t: float,
        ay: float,
        vx: float,
        yaw_rate: float,
        roll_rate: float,
        handwheel: float = math.nan,
        bank: float = 0.0,
    ) -> float:
        """Take one sample; the roll relative to the road [rad] (NaN until the first tilt).

        Parameters
        ----------
        t : float
            Time [s].
        ay, vx, yaw_rate, roll_rate : float
            The accelerometer [m/s^2], the wheel speed [m/s], the yaw-rate and roll-rate gyros
            [rad/s] (NaN: missing).
        handwheel : float
            The handwheel angle [rad] (NaN: not known, taken as centred).
        bank : float
            The road bank [rad].

        Returns
        -------
        float
        """
        dt = math.nan if self.t_last is None else t - self.t_last
        if self.t_first is None:
            self.t_first = t
        self.t_last = t
        restart = not dt <= OBSERVER_MAX_GAP  # the first sample, a gap or a time not after the last
        hw = 0.0 if not math.isfinite(handwheel) else handwheel
        if (
            math.isfinite(ay)
            and math.isfinite(yaw_rate)
            and math.isfinite(vx)
            and abs(hw) < STRAIGHT_MAX_HANDWHEEL
            and abs(ay) < STRAIGHT_MAX_AY
            and abs(yaw_rate) < STRAIGHT_MAX_YAW_RATE
            and vx > STRAIGHT_MIN_SPEED
        ):
            self._sums[0] += ay - GRAVITY * math.sin(bank)
            self._sums[1] += yaw_rate
            self._sums[2] += vx
            self._sums[3] += 1
            if not restart:
                self.straight_s += dt
        n = self._sums[3]
        off_ay, off_r = (self._sums[0] / n, self._sums[1] / n) if n else (0.0, 0.0)
        tilt = math.nan
        if math.isfinite(ay) and math.isfinite(vx) and math.isfinite(yaw_rate):
            tilt = math.asin(max(min((ay - off_ay - vx * (yaw_rate - off_r)) / GRAVITY, 1.0), -1.0)) - bank
        # the blend of tilt_roll (crossover 1 s, the gyro's bias critically damped), restarted on a gap
        if restart:
            self._roll, self._bias = math.nan, 0.0
        elif math.isfinite(self._roll) and math.isfinite(roll_rate):
            self._roll += (roll_rate - self._bias) * dt
        if math.isfinite(tilt):
            if not math.isfinite(self._roll):
                self._roll = tilt
            else:
                innovation = tilt - self._roll
                self._bias -= innovation * dt / 4.0  # 4 tau^2, tau = 1 s
                self._roll += (1.0 - math.exp(-dt)) * innovation
        self.roll = self._roll
        # the steadiness gate of quasi_steady
        if restart or not (math.isfinite(yaw_rate) and math.isfinite(self._filtered)):
            self._filtered, self._previous, self._held = yaw_rate, math.nan, 0.0
        else:
            self._filtered += (yaw_rate - self._filtered) * (1.0 - math.exp(-dt / OBSERVER_YAW_FILTER_S))
            steady = math.isfinite(self._previous) and abs(self._filtered - self._previous) / dt < (
                OBSERVER_MAX_YAW_ACCELERATION
            )
            self._held = self._held + dt if steady else 0.0
            self._previous = self._filtered
        self.steady = self._held >= OBSERVER_STEADY_S
        return self.roll


def suspension_roll(log: pd.DataFrame, vehicle: Vehicle, gains=None) -> np.ndarray:
    """Body roll from the four suspension-deflection sensors, the tires' share added.

    Each axle's suspension roll is asin((left - right) / track) (compression positive, a
    roll to the right compresses the left); the tires, in series, deflect under the same
    roll moment, adding K_susp / K_tire of it (springs' local rate and bars against the
    tires' vertical stiffness, from the vehicle file). Unlike the tilt sensor it does not read
    the sideslip's rate, so it holds in transients; it is the roll relative to the road.

    Parameters
    ----------
    log : pandas.DataFrame
        Normalised log with ``meas_susp_fl``, ``meas_susp_fr``, ``meas_susp_rr``, ``meas_susp_rl``.
    vehicle : Vehicle
        The vehicle (tracks, roll stiffness of springs and bars, tire stiffness).
    gains : tuple of numpy.ndarray or float, optional
        Front and rear body roll per suspension roll (per sample, for a changing load);
        default :func:`rollover.estimation.roll_moment.suspension_roll_gains` of the vehicle.

    Returns
    -------
    numpy.ndarray
        Roll [rad] per sample (NaN where a reading is missing).
    """
    b = vehicle.body
    if gains is None:
        gains = suspension_roll_gains(vehicle)
    rolls = []
    for (left, right), track, gain in (
        (("fl", "fr"), b.track_front, gains[0]),
        (("rl", "rr"), b.track_rear, gains[1]),
    ):
        dl = log[f"meas_susp_{left}"].to_numpy(dtype=float)
        dr = log[f"meas_susp_{right}"].to_numpy(dtype=float)
        rolls.append(-np.arcsin(np.clip((dl - dr) / track, -1.0, 1.0)) * gain)
    return 0.5 * (rolls[0] + rolls[1])
