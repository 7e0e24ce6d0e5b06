"""Run an observer over a whole log (the ``rollover estimate`` command)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pandas as pd

from ..errors import RolloverError
from ..models.roll_plane import RollPlaneParams
from ..registries import Registry
from ..units import GRAVITY
from ..vehicle.record import Vehicle
from . import signals as S
from .cg_height import CgHeightEstimator, RlsSettings
from .complementary import DynamicObserver, GyroIntegrator, KinematicObserver
from .roll_moment import RollMomentError, cached_roll_moment_curve, suspension_roll_gains


class EstimationError(RolloverError, ValueError):
    """The log lacks what the observer needs, or no observer has the name asked for."""


def _kinematic(vehicle: Vehicle, **options):
    return KinematicObserver(**options)


def _dynamic(vehicle: Vehicle, **options):
    return DynamicObserver(RollPlaneParams.from_vehicle(vehicle), **options)


def _integrator(vehicle: Vehicle, **options):
    return GyroIntegrator(**options)


def _model_based(name: str) -> Callable[..., object]:
    def build(vehicle: Vehicle, **options):
        from .model_observers import make_model_observer  # the filters load on first use

        return make_model_observer(name, vehicle, **options)

    return build


OBSERVER_BUILDERS: Registry[Callable[..., object]] = Registry("observer", EstimationError)
"""The observers of ``rollover estimate`` by name: ``build(vehicle, **options) -> observer``."""
OBSERVER_BUILDERS.register("kinematic", _kinematic)
OBSERVER_BUILDERS.register("dynamic", _dynamic)
OBSERVER_BUILDERS.register("integrator", _integrator)
for _name in ("ekf", "iekf", "ukf", "ekf-full", "thesis"):
    OBSERVER_BUILDERS.register(_name, _model_based(_name))
del _name
OBSERVERS = OBSERVER_BUILDERS.names()  # the built-in observers


NEEDS = {
    "kinematic": ("meas_roll_rate", "meas_tilt"),
    "dynamic": ("meas_roll_rate", "meas_ay"),
    "integrator": ("meas_roll_rate",),
    "ekf": ("meas_vx", "meas_ay", "meas_roll_rate", "meas_handwheel"),
    "ukf": ("meas_vx", "meas_ay", "meas_roll_rate", "meas_handwheel"),
    "iekf": ("meas_vx", "meas_ay", "meas_roll_rate", "meas_handwheel"),
    "ekf-full": ("meas_vx", "meas_ay", "meas_roll_rate", "meas_handwheel"),
    "thesis": (
        "meas_vx",
        "meas_ay",
        "meas_susp_fl",
        "meas_susp_fr",
        "meas_susp_rr",
        "meas_susp_rl",
        "meas_handwheel",
    ),
}


def make_observer(name: str, vehicle: Vehicle, **options):
    """Build a named observer for a vehicle.

    Parameters
    ----------
    name : str
        A registered observer (``OBSERVER_BUILDERS``).
    vehicle : Vehicle
        The vehicle (model parameters of the model-based observers).
    **options
        Passed to the observer's constructor.

    Returns
    -------
    object
        An observer with ``step(t, z, bank)``, ``roll`` and ``roll_rate``.
    """
    return OBSERVER_BUILDERS[name](vehicle, **options)


def _bank_series(log: pd.DataFrame, bank: float | None) -> np.ndarray:
    if bank is not None:
        return np.full(len(log), float(bank))
    if "road_bank" in log.columns:
        return log["road_bank"].fillna(0.0).to_numpy(dtype=float)
    return np.zeros(len(log))


def _check_needs(columns, observer: str) -> None:
    if observer not in OBSERVER_BUILDERS:
        raise OBSERVER_BUILDERS.unknown(observer)
    missing = [c for c in NEEDS.get(observer, ()) if c not in columns]
    if missing:
        raise EstimationError(f"observer {observer!r} needs column(s) {', '.join(missing)} in the log")


def _run_chunk(obs, observer: str, log: pd.DataFrame, bank: float | None, last: dict) -> pd.DataFrame:
    """Step ``obs`` over the rows of ``log``; ``last`` carries held values across chunks."""
    z_all = S.measurement_matrix(log)
    banks = _bank_series(log, bank)
    grades = log["road_grade"].fillna(0.0).to_numpy(dtype=float) if "road_grade" in log.columns else None
    with_grade = grades is not None and observer in ("ekf", "iekf", "ukf", "ekf-full", "thesis")
    t = log["t"].to_numpy(dtype=float)
    n = len(t)
    roll = np.empty(n)
    rate = np.empty(n)
    ay = np.empty(n)
    bias = np.empty(n)
    for k in range(n):
        if with_grade:
            obs.step(t[k], z_all[k], banks[k], grades[k])
        else:
            obs.step(t[k], z_all[k], banks[k])
        roll[k] = obs.roll
        rate[k] = obs.roll_rate
        ay[k] = getattr(obs, "lateral_acceleration", z_all[k, S.AY])
        bias[k] = getattr(obs, "gyro_bias", 0.0)
    out = pd.DataFrame(
        {
            "t": t,
            "roll": roll,
            "roll_rate": rate,
            "ay": ay,
            "yaw_rate": z_all[:, S.YAW_RATE],
            "vx": z_all[:, S.VX],
            "gyro_bias": bias,
        }
    )
    # a sensor gap leaves the measured columns NaN: hold the last value and flag it
    for col in ("ay", "yaw_rate", "vx"):
        missing_rows = out[col].isna()
        out[f"{col}_held"] = missing_rows
        out[col] = out[col].ffill().fillna(last.get(col, 0.0))
        last[col] = float(out[col].iloc[-1])
    return out


def estimate(
    log: pd.DataFrame, observer: str, vehicle: Vehicle, bank: float | None = None, **options
) -> pd.DataFrame:
    """Run an observer over a normalised log.

    Parameters
    ----------
    log : pandas.DataFrame
        Normalised log with ``t`` and ``meas_*`` columns.
    observer : str
        A registered observer (``OBSERVER_BUILDERS``).
    vehicle : Vehicle
        The vehicle.
    bank : float, optional
        Known constant road bank [rad]; else the log's ``road_bank`` column, else 0.
    **options
        Observer options.

    Returns
    -------
    pandas.DataFrame
        ``t, roll, roll_rate, ay, yaw_rate, vx`` (SI), ``gyro_bias`` where estimated, and
        ``<column>_held`` flags where a missing sample was held.
    """
    _check_needs(log.columns, observer)
    return _run_chunk(make_observer(observer, vehicle, **options), observer, log, bank, {})


def estimate_stream(chunks, observer: str, vehicle: Vehicle, bank: float | None = None, **options):
    """Run an observer over a log that arrives in chunks (bounded memory).

    Parameters
    ----------
    chunks : iterable of pandas.DataFrame
        Normalised chunks in time order (``rollover.io.logs.iter_log``).
    observer : str
        A registered observer (``OBSERVER_BUILDERS``).
    vehicle : Vehicle
        The vehicle.
    bank : float, optional
        Known constant road bank [rad].
    **options
        Observer options.

    Yields
    ------
    pandas.DataFrame
        The estimates of each chunk, as :func:`estimate` returns them.
    """
    obs = None
    last: dict = {}
    for chunk in chunks:
        if obs is None:
            _check_needs(chunk.columns, observer)
            obs = make_observer(observer, vehicle, **options)
        yield _run_chunk(obs, observer, chunk, bank, last)


ROLL_AXIS_SOURCE = "geometry"


def roll_axis_height(vehicle: Vehicle) -> float:
    """Height of the roll axis above the ground [m], from the vehicle's geometry.

    :meth:`rollover.models.roll_plane.RollPlaneParams.from_vehicle` rolls the full car about
    an axis on the ground (the tire patches), with the weight's arm at the mounts' depth below
    the CG (``gravity_arm``); its h_R is therefore the CG height above that axis.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    float
        0.0 for the full-car model of this package.
    """
    return 0.0


def cg_height_bounds(vehicle: Vehicle) -> tuple[float, float]:
    """The physically possible CG heights above the ground [m].

    Below the wheel centre (the tire radius) no car carries its CG; above the smaller of
    2.5 x the track (an SSF of 0.2, a car that tips over standing) and the vehicle file's CG
    + 1 m (a roof load cannot lift the CG of the whole car by more) it is no estimate either.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    tuple of float
        ``(low, high)``.
    """
    return vehicle.tire.radius, min(2.5 * vehicle.track, vehicle.body.cg_height + 1.0)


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


def loaded_vehicle(vehicle: Vehicle, mass: float) -> Vehicle:
    """The vehicle carrying ``mass - vehicle mass`` as sprung payload at its CG.

    The springs are progressive: a payload compresses them into a stiffer range, raising the
    roll stiffness and the suspension's share of the roll (2-4 % for 300 kg on the thesis car).
    The CG height is left as it is (it is what the estimator is after).

    Parameters
    ----------
    vehicle : Vehicle
        The nominal vehicle.
    mass : float
        The loaded mass [kg].

    Returns
    -------
    Vehicle
        The vehicle itself when the mass is within 1 kg of its own or the springs cannot carry it.
    """
    from ..vehicle.record import VehicleError

    b = vehicle.body
    payload = float(mass) - b.mass
    if not math.isfinite(payload) or abs(payload) < 1.0:
        return vehicle
    try:
        loaded = vehicle.with_changes(body={"mass": b.mass + payload, "sprung_mass": b.sprung_mass + payload})
        loaded.static_compressions  # noqa: B018 (the springs must carry it)
    except (VehicleError, ValueError):
        return vehicle
    return loaded


def effective_roll_damping(vehicle: Vehicle) -> float:
    """The roll damping the body's roll rate sees through the tires [N m s/rad].

    A damper in parallel with the suspension's roll stiffness K_s, in series with the tires'
    K_t, acts at low frequency as C_s / (1 + K_s / K_t)^2: the damper moves with the
    suspension's share of the roll only, and its moment reaches the road through the tires'
    deflection. On the thesis car that is 0.48 of C_s; a regression of the full car's roll
    moment on the roll rate and acceleration finds 0.44-0.53 (docs/estimation.md).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    float
        Sum over the axles of c_axle T^2 / 2 / gain^2.
    """
    b, s = vehicle.body, vehicle.suspension
    gains = suspension_roll_gains(vehicle)
    return (
        s.damping_front * b.track_front**2 / 2 / gains[0] ** 2
        + s.damping_rear * b.track_rear**2 / 2 / gains[1] ** 2
    )


CURVE_MASS_STEP = 10.0  # kg: the full car's roll-moment curve is solved per 10 kg of estimated mass


class _LoadedModels:
    """Roll stiffness, damping and suspension-roll gains at a mass, cached in 5 kg steps; the
    full car's roll-moment curve (:mod:`rollover.estimation.roll_moment`) in 10 kg steps."""

    def __init__(self, vehicle: Vehicle) -> None:
        self.vehicle = vehicle
        self.cache: dict[int, tuple[float, float, float, float]] = {}

    def curve_key(self, mass: float) -> int:
        """The curve's cache key of a mass (the file's mass where it is not finite)."""
        m = mass if math.isfinite(mass) and mass > 0 else self.vehicle.body.mass
        return round(m / CURVE_MASS_STEP)

    def curve(self, key: int):
        """The roll-moment curve of the file's car loaded to ``key`` x 10 kg."""
        return cached_roll_moment_curve(loaded_vehicle(self.vehicle, key * CURVE_MASS_STEP))

    def at(self, mass: float) -> tuple[float, float, float, float]:
        """(roll stiffness, roll damping, front and rear suspension-roll gains) at ``mass``."""
        key = round(mass / 5.0)
        if key not in self.cache:
            v = loaded_vehicle(self.vehicle, key * 5.0)
            self.cache[key] = (
                RollPlaneParams.from_vehicle(v).roll_stiffness,
                effective_roll_damping(v),
                *suspension_roll_gains(v),
            )
        return self.cache[key]


def suspension_near_stops(log: pd.DataFrame, vehicle: Vehicle, share: float) -> np.ndarray:
    """Whether any suspension deflection reading uses more than ``share`` of its travel.

    Parameters
    ----------
    log : pandas.DataFrame
        Normalised log; without the ``meas_susp_*`` columns nothing is near the stops.
    vehicle : Vehicle
        The vehicle (bump and rebound travel beyond static).
    share : float
        Share of the travel [-].

    Returns
    -------
    numpy.ndarray
        Boolean per sample.
    """
    n = len(log)
    near = np.zeros(n, dtype=bool)
    s = vehicle.suspension
    for corner in ("fl", "fr", "rr", "rl"):
        col = f"meas_susp_{corner}"
        if col in log.columns:
            d = log[col].to_numpy(dtype=float)
            near |= (d > share * s.bump_travel) | (d < -share * s.rebound_travel)
    return near


def _road_lateral_acceleration(a_body: np.ndarray, roll: np.ndarray, banks: np.ndarray) -> np.ndarray:
    """The body accelerometer's gravity share removed: the road-plane lateral acceleration [m/s^2]
    (NaN where the reading or the roll is missing)."""
    with np.errstate(invalid="ignore"):
        return (np.asarray(a_body, dtype=float) - GRAVITY * np.cos(banks) * np.sin(roll)) / np.cos(roll)


def estimate_cg_height(
    log: pd.DataFrame,
    vehicle: Vehicle,
    settings: RlsSettings | None = None,
    roll_source: str = "suspension",
    bank: float | None = None,
    mass: float | np.ndarray | None = None,
    roll_moment: str = "full-car",
) -> pd.DataFrame:
    """CG height above the ground over a log: a roll observer feeding the RLS of Rajamani V.

    Parameters
    ----------
    log : pandas.DataFrame
        Normalised log.
    vehicle : Vehicle
        The vehicle (m, k, c, l_s, I_xx of its roll-plane equivalent).
    settings : RlsSettings, optional
        RLS settings; the physical bounds default to :func:`cg_height_bounds`; without
        settings the prior is the vehicle file's CG height with a sigma of 10 cm.
    roll_source : str
        Where the roll comes from: ``suspension`` (:func:`suspension_roll`, the default: it
        holds in transients), ``observer`` (:func:`observer_roll`: the IMU and the wheel speed,
        for a car without suspension sensors), ``auto`` (:func:`resolve_roll_source`: the
        suspension where the log has the four deflections, else the observer), ``tilt``
        (:func:`tilt_roll` on the log's ``meas_tilt``: model-free, but the tilt sensor reads the
        sideslip's rate and the estimate runs 15-25 % low in a sine with dwell),
        any observer of :func:`estimate` (``kinematic`` ...), or ``truth`` for a log's
        ``roll`` column.
    bank : float, optional
        Known road bank [rad].
    mass : float or numpy.ndarray, optional
        The vehicle's mass [kg], fixed or per sample (from :func:`rollover.estimation.mass.estimate_mass`);
        default the vehicle file's. The roll moment is m a_y h: a payload the estimator is not told
        about reads as a CG raised by the payload's share of the mass. The roll inertia moves with
        the mass and the estimate as a payload would
        (:func:`rollover.estimation.cg_height.loaded_roll_inertia`).
    roll_moment : str
        The regression's restoring moment: ``full-car`` (default) takes the file's full car at the
        estimated mass, solved once per vehicle and 10 kg of mass
        (:func:`rollover.estimation.roll_moment.roll_moment_curve`: the rolled track, the lateral
        forces' arm at the ground, the body's rise, the springs' secant rate), as a secant roll
        stiffness per sample, and with the ``suspension`` roll source maps the reading to the
        body roll through it; ``linear`` keeps the roll-plane equivalent's k sin(phi), which reads
        the height high by about 0.08 % per deg^2 of roll on the thesis sedan.

    Returns
    -------
    pandas.DataFrame
        ``t, cg_height`` (above the ground, NaN-free), ``cg_height_sigma``,
        ``cg_height_above_roll_axis``, ``roll_axis_height``, ``ssf`` (track / (2 cg_height)),
        ``excited`` (the sample updated the estimate), ``valid`` (the estimate lies within
        the physical bounds), ``updating`` (as ``excited``) and the ``forgetting`` factor
        used. ``attrs["roll_axis_source"]`` is ``"geometry"``; ``attrs["roll_source"]`` the roll
        source taken, ``attrs["roll_source_detail"]`` how, ``attrs["roll_offset_sigma"]`` the
        standard deviation of the roll's offset [rad] (the observer's, 0 otherwise) and
        ``attrs["roll_rms"]`` the RMS roll of the updating samples [rad].
    """
    import dataclasses

    if roll_moment not in ("full-car", "linear"):
        raise EstimationError(f"roll_moment must be 'full-car' or 'linear', got {roll_moment!r}")
    params = RollPlaneParams.from_vehicle(vehicle)
    axis = roll_axis_height(vehicle)
    t = log["t"].to_numpy(dtype=float)
    n = len(t)
    masses = np.full(n, vehicle.body.mass)
    if mass is not None:
        masses = np.broadcast_to(np.asarray(mass, dtype=float), (n,))
    models = _LoadedModels(vehicle)
    loaded = np.array([models.at(m) if math.isfinite(m) else models.at(vehicle.body.mass) for m in masses])
    stiffness, damping, gain_front, gain_rear = loaded.T
    low, high = cg_height_bounds(vehicle)
    if settings is None:
        # the file's CG is known to about +-10 cm (passengers, a roof load): the prior's sigma
        settings = RlsSettings(prior=vehicle.body.cg_height - axis, prior_covariance=0.1**2)
    if settings.min_height == 0.0 and math.isinf(settings.max_height):
        settings = dataclasses.replace(settings, min_height=max(low - axis, 0.0), max_height=high - axis)
    rls = CgHeightEstimator(params, settings)
    z_all = S.measurement_matrix(log)
    roll_offset, roll_how = 0.0, ""
    if roll_source in ("auto", "observer"):
        roll_source = resolve_roll_source(log.columns, roll_source)
    if roll_source == "observer":
        roll, roll_offset, roll_how = observer_roll(log, _bank_series(log, bank))
    elif roll_source == "truth":
        if "roll" not in log.columns:
            raise EstimationError("roll_source 'truth' needs a 'roll' column")
        roll = log["roll"].to_numpy(dtype=float)
    elif roll_source == "suspension":
        resolve_roll_source(log.columns, "suspension")  # refuses a log without the four columns
        roll_how = "the four suspension deflections"
        roll = suspension_roll(log, vehicle, gains=(gain_front, gain_rear))
    elif roll_source == "tilt":
        if "meas_tilt" not in log.columns:
            raise EstimationError("roll_source 'tilt' needs a 'meas_tilt' column")
        roll = tilt_roll(log)
    else:
        roll = estimate(log, roll_source, vehicle, bank=bank)["roll"].to_numpy()
    banks = _bank_series(log, bank)
    on_stops = suspension_near_stops(log, vehicle, settings.max_travel_share)
    if roll_moment == "full-car":
        keys = np.array([models.curve_key(m) for m in masses])
        stiffness = np.array(stiffness, dtype=float)
        body_roll = np.array(roll, dtype=float)
        for key in np.unique(keys):
            rows = keys == key
            try:
                curve = models.curve(int(key))
            except RollMomentError:
                continue  # no equilibrium solved (a car that lifts a wheel standing): the linear k
            if roll_source == "suspension":
                body_roll[rows] = curve.true_roll(roll[rows])  # the reading's own nonlinearity
            a_rows = _road_lateral_acceleration(z_all[rows, S.AY], body_roll[rows], banks[rows])
            stiffness[rows] = curve.secant_stiffness(
                body_roll[rows], a_rows, z_all[rows, S.YAW_RATE], GRAVITY
            )
        roll = body_roll
    a_all = _road_lateral_acceleration(z_all[:, S.AY], roll, banks)
    a_all[on_stops] = math.nan  # outside the linear regime: no update
    if roll_source == "observer":
        a_all[~quasi_steady(log)] = math.nan  # the tilt reads the sideslip's rate in transients
    h = np.empty(n)
    sigma = np.empty(n)
    lam = np.empty(n)
    excited = np.zeros(n, dtype=bool)
    for k in range(n):
        h[k] = rls.step(
            t[k],
            roll[k],
            z_all[k, S.ROLL_RATE],
            a_all[k],
            mass=masses[k],
            roll_stiffness=stiffness[k],
            roll_damping=damping[k],
        )
        sigma[k] = rls.sigma
        lam[k] = rls.forgetting_used
        excited[k] = rls.excited
    above = h + axis
    out = pd.DataFrame(
        {
            "t": t,
            "cg_height": above,
            "cg_height_sigma": sigma,
            "cg_height_above_roll_axis": h,
            "roll_axis_height": np.full(n, axis),
            "ssf": vehicle.track / (2.0 * above),
            "excited": excited,
            "valid": (above >= low) & (above <= high),
            "updating": excited,
            "forgetting": lam,
        }
    )
    out.attrs["roll_axis_source"] = ROLL_AXIS_SOURCE
    out.attrs["rejected"] = rls.rejected
    out.attrs["roll_source"] = roll_source
    out.attrs["roll_source_detail"] = roll_how
    out.attrs["roll_offset_sigma"] = roll_offset
    out.attrs["roll_rms"] = float(np.sqrt(np.mean(np.square(roll[excited])))) if excited.any() else math.nan
    return out


class RollErrorTally:
    """Running RMS and peak of the roll estimate's error against a log's truth column.

    Chunks add up: the figures over a chunked log equal those over the whole log.
    """

    def __init__(self) -> None:
        self.samples = 0
        self.squared = 0.0
        self.peak = 0.0

    def add(self, estimate_roll: np.ndarray, truth_roll: np.ndarray) -> None:
        """Count a chunk's samples where both estimate and truth are finite.

        Parameters
        ----------
        estimate_roll : numpy.ndarray
            Estimated roll [rad].
        truth_roll : numpy.ndarray
            True roll [rad], the same samples.
        """
        err = np.asarray(estimate_roll, dtype=float) - np.asarray(truth_roll, dtype=float)
        good = np.isfinite(err)
        self.squared += float(np.sum(err[good] ** 2))
        self.peak = max(self.peak, float(np.max(np.abs(err[good]), initial=0.0)))
        self.samples += int(good.sum())

    def summary(self) -> dict:
        """RMS and peak error [deg]; empty when no sample had a truth.

        Returns
        -------
        dict
            ``rms_roll_error_deg`` and ``peak_roll_error_deg``.
        """
        if not self.samples:
            return {}
        return {
            "rms_roll_error_deg": math.degrees(math.sqrt(self.squared / self.samples)),
            "peak_roll_error_deg": math.degrees(self.peak),
        }


def estimate_to_file(
    chunks, observer: str, vehicle: Vehicle, out, bank: float | None = None, progress=None, **options
) -> dict:
    """Run an observer over a chunked log, write the estimates and summarise the roll error.

    Parameters
    ----------
    chunks : iterable of pandas.DataFrame
        Normalised chunks in time order (``rollover.io.logs.iter_log``).
    observer : str
        A registered observer (``OBSERVER_BUILDERS``).
    vehicle : Vehicle
        The vehicle.
    out : str or Path
        Estimates file (``.csv`` or ``.parquet``), written chunk by chunk.
    bank : float, optional
        Known constant road bank [rad].
    progress : callable, optional
        Called with the number of samples done after each chunk.
    **options
        Observer options.

    Returns
    -------
    dict
        ``observer``, ``samples``, ``out`` and, when the log has a ``roll`` column, the RMS
        and peak roll error [deg] against it.
    """
    from ..io.tables import TableWriter

    truth: list = []

    def keep_truth(stream):
        for chunk in stream:
            truth.append(chunk["roll"].to_numpy() if "roll" in chunk.columns else None)
            yield chunk

    tally = RollErrorTally()
    rows = 0
    with TableWriter(out) as writer:
        for est in estimate_stream(keep_truth(chunks), observer, vehicle, bank=bank, **options):
            writer.write(est)
            rows += len(est)
            ref = truth.pop(0)
            if ref is not None:
                tally.add(est["roll"].to_numpy(), ref)
            if progress is not None:
                progress(rows)
    return {"observer": observer, "samples": rows, "out": str(out), **tally.summary()}


def cg_height_summary(estimates: pd.DataFrame, vehicle: Vehicle) -> dict:
    """The final CG-height estimate against the vehicle file's.

    Parameters
    ----------
    estimates : pandas.DataFrame
        From :func:`estimate_cg_height`.
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    dict
        ``final_cg_height_m`` (above the ground), ``final_cg_height_sigma_m``,
        ``static_stability_factor`` (of the final estimate), ``roll_axis_source``,
        ``roll_axis_height_m``, ``updates`` (samples that updated the RLS), ``informative_s``
        (their total duration), ``informative`` (any update), ``rejected`` (updates refused
        as physically impossible) and ``vehicle_cg_height_m``.
    """
    t = estimates["t"].to_numpy(dtype=float)
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0] if len(t) > 1 else 0.0))
    excited = estimates["excited"].to_numpy(dtype=bool)
    return {
        "final_cg_height_m": float(estimates["cg_height"].iloc[-1]),
        "final_cg_height_sigma_m": float(estimates["cg_height_sigma"].iloc[-1]),
        "static_stability_factor": float(estimates["ssf"].iloc[-1]),
        "roll_axis_source": estimates.attrs.get("roll_axis_source", ROLL_AXIS_SOURCE),
        "roll_axis_height_m": float(estimates["roll_axis_height"].iloc[-1]),
        "updates": int(excited.sum()),
        "informative_s": float(dt[excited].sum()),
        "informative": bool(excited.any()),
        "rejected": int(estimates.attrs.get("rejected", 0)),
        "vehicle_cg_height_m": vehicle.body.cg_height,
    }
