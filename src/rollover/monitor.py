"""The streaming rollover monitor: one call a sample, a status back, every status recorded.

Per sample (thesis 4.5, Fig. 4.4, and past it):

1. **sensor health** -- each channel is checked for a missing value (NaN), a value outside
   its physical range and a stuck value (the same reading many samples running); an
   unhealthy reading is left out of the update (the filter skips NaN) and flagged;
2. **estimate** -- an EKF on the full-car model itself, the predictor's own model (23
   states with the gyro biases; longitudinal speed, lateral acceleration, yaw and roll
   rate, four suspension deflections), or on the thesis's separated yaw-roll model;
3. **road bank** -- inertial tilt minus suspension roll, low-passed
   (:class:`rollover.estimation.bank.BankEstimator`), fed back to the EKF and the predictor;
4. **predict** -- the full-car model from the estimate over the horizon, handwheel held,
   coasting (:class:`rollover.prediction.FastPredictor`): time to rollover (TTR), time to
   two-wheel lift and the peak load-transfer ratio;
5. **probability** -- when the nominal prediction comes near lift (peak |LTR| above
   ``MonitorSettings.probability_gate_ltr``), a symmetric sigma-point ensemble over the
   estimate's uncertainty (roll, roll rate, lateral velocity, with floors for model error)
   and the CG height: the probability of rollover within the horizon is the share of
   members that reach the rollover angle. Members are refreshed ``sigma_per_update`` a
   sample (all of them when the gate opens), so the figure is at most a few samples old;
6. **level** -- ``warning`` when the probability reaches ``warning_probability`` and the
   nominal prediction itself reaches the rollover angle;
   ``caution`` when it reaches ``caution_probability`` or the nominal prediction lifts two
   wheels within the horizon; ``none`` otherwise.

The defaults are argued in ``docs/evaluation.md``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, fields

import numpy as np
import pandas as pd

from . import params as P
from .estimation import signals as S
from .estimation.bank import BankEstimator
from .estimation.model_observers import FullCarKalmanObserver, SeparatedKalmanObserver
from .models import full_car as FC
from .models import separated as SEP
from .prediction import FastPredictor, full_state_from_separated
from .vehicle import Vehicle

LEVELS = ("none", "caution", "warning")
NONE, CAUTION, WARNING = 0, 1, 2
SENSORS = tuple(name.removeprefix("meas_") for name in S.MEAS_NAMES)
DEG = math.pi / 180

# physical range of each channel; beyond it a reading is a fault, not a measurement
SENSOR_RANGE = {
    "vx": (-5.0, 80.0),
    "ay": (-40.0, 40.0),
    "yaw_rate": (-8.0, 8.0),
    "roll_rate": (-8.0, 8.0),
    "susp_fl": (-0.3, 0.3),
    "susp_fr": (-0.3, 0.3),
    "susp_rr": (-0.3, 0.3),
    "susp_rl": (-0.3, 0.3),
    "tilt": (-math.pi / 2, math.pi / 2),
    "handwheel": (-4 * math.pi, 4 * math.pi),
}
NEVER_STUCK = ("handwheel",)  # a held handwheel legitimately reads the same value


def heading_velocity(full: np.ndarray) -> tuple[float, float]:
    """Forward and lateral velocity in the heading frame from a full-car state.

    Parameters
    ----------
    full : numpy.ndarray
        Full-car state (road-frame velocities, yaw, road yaw).

    Returns
    -------
    (float, float)
        u, v [m/s].
    """
    rel = full[FC.YAW] - full[FC.ROAD_YAW]
    c, s = math.cos(rel), math.sin(rel)
    vx, vy = full[FC.VX_ROAD], full[FC.VY_ROAD]
    return float(vx * c + vy * s), float(-vx * s + vy * c)


OBSERVERS = ("full", "separated")


def _new_observer(kind: str, vehicle: Vehicle):
    if kind == "full":
        return FullCarKalmanObserver(vehicle)
    return SeparatedKalmanObserver(vehicle, substeps="auto")


def _full_state(obs, p: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The observer's estimate as full-car states."""
    if isinstance(obs, FullCarKalmanObserver):
        return obs.full_state()
    return full_state_from_separated(obs.x, p, z[S.SUSP_FL : S.SUSP_RL + 1])


def _uncertain_covariance(obs) -> np.ndarray:
    """Covariance of (roll, roll rate, road-frame lateral velocity) of the estimate."""
    m = FC if isinstance(obs, FullCarKalmanObserver) else SEP
    slots = (m.ROLL, m.ROLL_RATE, m.VY_ROAD)
    return obs.cov[np.ix_(slots, slots)].copy()


class MonitorError(ValueError):
    """Invalid monitor settings or input."""


@dataclass(frozen=True)
class MonitorSettings:
    """Settings of :class:`RolloverMonitor`.

    Parameters
    ----------
    horizon : float
        Prediction horizon [s].
    dt : float
        Predictor step [s].
    method : {"heun", "rk4"}
        Predictor integration method.
    model : {"full", "yaw-roll"}
        Predictor model: the full car (ours) or the integrated yaw-roll model (the thesis's).
    observer : {"full", "separated"}
        The EKF on the full-car model (the predictor's own model) or on the separated
        yaw-roll model of thesis 4.1.
    caution_probability : float
        Probability of rollover that raises a caution.
    warning_probability : float
        Probability of rollover that raises a warning.
    probability_gate_ltr : float
        Peak predicted |LTR| above which the ensemble runs; below it the probability is 0.
    sigma_per_update : int
        Ensemble members refreshed a sample.
    cg_height_std : float
        Standard deviation of the CG height in the ensemble [m].
    roll_std_floor, roll_rate_std_floor, lateral_velocity_std_floor : float
        Floors on the estimate's standard deviations in the ensemble (model error) [rad,
        rad/s, m/s].
    steer_extrapolation : float
        The predicted handwheel continues at its current rate this long [s], then holds;
        0 holds the angle (the thesis's predictor).
    bank : str or float
        ``"estimate"`` (online estimate), ``"none"`` (flat, the thesis's Case IV) or a known
        bank [rad].
    bank_time_constant : float
        Low-pass time constant of the bank estimate [s].
    cg_height_online : bool
        Feed the online CG-height estimate (Rajamani RLS) to the predictor.
    stuck_samples : int
        Identical consecutive readings that mark a sensor stuck.
    max_gap : float
        Sample gap [s] above which the observer restarts from the measurements.
    record : int
        Statuses kept in the black box, the most recent ones (100 000: about 17 minutes at
        100 Hz in about 50 MB); 0 keeps none. ``drain()`` empties it for writing in chunks,
        as ``rollover run`` does, so a long log needs no more.
    """

    horizon: float = 2.0
    dt: float = 0.01
    method: str = "heun"
    model: str = "full"
    observer: str = "full"
    caution_probability: float = 0.25
    warning_probability: float = 0.5
    probability_gate_ltr: float = 0.7
    sigma_per_update: int = 2
    cg_height_std: float = 0.03
    roll_std_floor: float = 0.5 * DEG
    roll_rate_std_floor: float = 2.0 * DEG
    lateral_velocity_std_floor: float = 0.1
    steer_extrapolation: float = 0.0
    bank: str | float = "estimate"
    bank_time_constant: float = 1.0
    cg_height_online: bool = False
    stuck_samples: int = 50
    max_gap: float = 0.5
    record: int = 100_000

    def __post_init__(self):
        def positive(name, hi=math.inf):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0 < v <= hi):
                raise MonitorError(f"{name} must be in (0, {hi:g}], got {v!r}")

        positive("horizon", 30.0)
        positive("dt", 0.05)
        positive("cg_height_std", 1.0)
        positive("roll_std_floor", 0.5)
        positive("roll_rate_std_floor", 1.0)
        positive("lateral_velocity_std_floor", 5.0)
        positive("bank_time_constant", 100.0)
        positive("max_gap", 60.0)
        if not (
            isinstance(self.steer_extrapolation, (int, float))
            and 0 <= self.steer_extrapolation <= self.horizon
        ):
            raise MonitorError(
                f"steer_extrapolation must be in [0, horizon], got {self.steer_extrapolation!r}"
            )
        for name in ("caution_probability", "warning_probability", "probability_gate_ltr"):
            positive(name, 1.0)
        if self.caution_probability > self.warning_probability:
            raise MonitorError("caution_probability must not exceed warning_probability")
        if self.method not in ("heun", "rk4"):
            raise MonitorError(f"method must be heun or rk4, got {self.method!r}")
        if self.observer not in OBSERVERS:
            raise MonitorError(f"observer must be one of {', '.join(OBSERVERS)}, got {self.observer!r}")
        if self.model not in ("full", "yaw-roll"):
            raise MonitorError(f"model must be full or yaw-roll, got {self.model!r}")
        if not (isinstance(self.sigma_per_update, int) and 1 <= self.sigma_per_update <= 8):
            raise MonitorError(f"sigma_per_update must be an integer in 1..8, got {self.sigma_per_update!r}")
        if not (isinstance(self.stuck_samples, int) and self.stuck_samples >= 2):
            raise MonitorError(f"stuck_samples must be an integer >= 2, got {self.stuck_samples!r}")
        if not (isinstance(self.record, int) and self.record >= 0):
            raise MonitorError(f"record must be a non-negative integer, got {self.record!r}")
        if isinstance(self.bank, str):
            if self.bank not in ("estimate", "none"):
                raise MonitorError(f"bank must be 'estimate', 'none' or an angle in rad, got {self.bank!r}")
        elif not (isinstance(self.bank, (int, float)) and math.isfinite(self.bank) and abs(self.bank) < 1.0):
            raise MonitorError(f"bank must be 'estimate', 'none' or an angle below 1 rad, got {self.bank!r}")

    @classmethod
    def from_dict(cls, data: Mapping) -> MonitorSettings:
        """Settings from a mapping (a TOML table), naming unknown keys.

        Parameters
        ----------
        data : Mapping
            Field name to value.

        Returns
        -------
        MonitorSettings
        """
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise MonitorError(
                f"unknown monitor setting(s): {', '.join(unknown)}; known: {', '.join(sorted(known))}"
            )
        return cls(**dict(data))


@dataclass(frozen=True)
class MonitorStatus:
    """What the monitor knows after one sample.

    Attributes
    ----------
    t : float
        Time [s].
    roll, roll_rate : float
        Estimated roll relative to the road [rad] and roll rate [rad/s].
    lateral_acceleration : float
        Lateral acceleration used [m/s^2] (the last healthy reading).
    ltr : float
        Load-transfer ratio of the current estimate.
    ttr : float
        Predicted time to rollover [s]; inf when none within the horizon.
    time_to_lift : float
        Predicted time to two-wheel lift [s]; inf when none within the horizon.
    peak_ltr : float
        Peak predicted |LTR| over the horizon.
    probability : float
        Probability of rollover within the horizon.
    level : str
        ``none``, ``caution`` or ``warning``.
    bank : float
        Road bank used [rad].
    cg_height : float
        CG height used by the predictor [m].
    healthy : tuple of bool
        Health of each sensor channel, in ``SENSORS`` order.
    dropout : bool
        The sample came after a gap longer than ``max_gap`` (the observer restarted).
    """

    t: float
    roll: float
    roll_rate: float
    lateral_acceleration: float
    ltr: float
    ttr: float
    time_to_lift: float
    peak_ltr: float
    probability: float
    level: str
    bank: float
    cg_height: float
    healthy: tuple
    dropout: bool

    @property
    def unhealthy(self) -> list[str]:
        """Names of the channels flagged unhealthy."""
        return [name for name, ok in zip(SENSORS, self.healthy, strict=True) if not ok]


class SensorHealth:
    """Per-channel checks: missing, out of range, stuck.

    Parameters
    ----------
    stuck_samples : int
        Identical consecutive readings that mark a channel stuck.
    """

    def __init__(self, stuck_samples: int = 50):
        self.stuck_samples = stuck_samples
        self.last = np.full(S.N_MEAS, np.nan)
        self.repeats = np.zeros(S.N_MEAS, dtype=np.int64)
        self.lo = np.array([SENSOR_RANGE[s][0] for s in SENSORS])
        self.hi = np.array([SENSOR_RANGE[s][1] for s in SENSORS])
        self.may_stick = np.array([s not in NEVER_STUCK for s in SENSORS])

    def check(self, z: np.ndarray) -> np.ndarray:
        """Healthy flags for one measurement vector (``MEAS_NAMES`` order).

        Parameters
        ----------
        z : numpy.ndarray
            The readings.

        Returns
        -------
        numpy.ndarray
            Booleans, True for a healthy reading.
        """
        same = z == self.last
        self.repeats = np.where(same, self.repeats + 1, 0)
        self.last = z.copy()
        finite = np.isfinite(z)
        with np.errstate(invalid="ignore"):
            in_range = (z >= self.lo) & (z <= self.hi)
        stuck = self.may_stick & (self.repeats >= self.stuck_samples - 1)
        return finite & in_range & ~stuck


def _measurement_vector(measurements, inputs) -> np.ndarray:
    if isinstance(measurements, Mapping):
        z = np.full(S.N_MEAS, np.nan)
        for key, value in measurements.items():
            name = key if key.startswith("meas_") else f"meas_{key}"
            if name not in S.MEAS_NAMES:
                raise MonitorError(f"unknown measurement {key!r}; known: {', '.join(SENSORS)}")
            z[S.MEAS_NAMES.index(name)] = np.nan if value is None else float(value)
    else:
        z = np.array(measurements, dtype=float).reshape(-1)
        if z.shape[0] != S.N_MEAS:
            raise MonitorError(
                f"a measurement vector has {S.N_MEAS} entries ({', '.join(SENSORS)}), got {z.shape[0]}"
            )
    if inputs:
        for key, value in inputs.items():
            if key != "handwheel":
                raise MonitorError(f"unknown input {key!r}; the monitor takes 'handwheel' [rad]")
            z[S.HANDWHEEL] = float(value)
    return z


class RolloverMonitor:
    """Streaming rollover monitor with a black box.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    settings : MonitorSettings, optional
        Thresholds and options.

    Examples
    --------
    >>> from rollover import load_vehicle
    >>> monitor = RolloverMonitor(load_vehicle("thesis"))
    >>> status = monitor.update(0.0, {"vx": 25.0, "ay": 0.0, "yaw_rate": 0.0, "roll_rate": 0.0})
    >>> status.level
    'none'
    """

    def __init__(self, vehicle: Vehicle, settings: MonitorSettings | None = None):
        self.vehicle = vehicle
        self.settings = settings or MonitorSettings()
        s = self.settings
        self.p = P.pack(vehicle)
        self.observer = _new_observer(s.observer, vehicle)
        self.bank_estimator = BankEstimator(s.bank_time_constant, max_roll_rate=0.05)
        self.health = SensorHealth(s.stuck_samples)
        self.cg_estimator = None
        if s.cg_height_online:
            from .estimation.cg_height import CgHeightEstimator, RlsSettings
            from .models.roll_plane import RollPlaneParams

            rp = RollPlaneParams.from_vehicle(vehicle)
            self._h_roll_plane = rp.cg_height
            self.cg_estimator = CgHeightEstimator(rp, RlsSettings(prior=rp.cg_height))
        self.cg_height = vehicle.body.cg_height
        self._build_predictors(self.cg_height)
        self.handwheel = 0.0
        self.handwheel_rate = 0.0
        self._handwheel_t: float | None = None
        self.t_last: float | None = None
        self.records: deque = deque(maxlen=s.record if s.record > 0 else 1)
        self.n_members = 8
        self.member_rolls = np.zeros(self.n_members, dtype=bool)
        self.member_fresh = False
        self.next_member = 0
        self.fan: dict | None = None
        self._steady_t: float | None = None
        self._vy_last = self._r_last = self._vy_dot = self._yaw_accel = 0.0
        self._status: MonitorStatus | None = None

    # -- setup --------------------------------------------------------------------------------
    def _build_predictors(self, cg_height: float) -> None:
        s = self.settings
        critical = self.vehicle.critical_roll
        args = {
            "horizon": s.horizon,
            "dt": s.dt,
            "method": s.method,
            "model": s.model,
            "rollover_roll": critical,
        }

        def at(h):
            v = (
                self.vehicle
                if h == self.vehicle.body.cg_height
                else self.vehicle.with_changes(body={"cg_height": h})
            )
            return FastPredictor(v, **args)

        self.predictor = at(cg_height)
        # the state members run on their own predictor, so that the nominal trajectory
        # stays in ``self.predictor`` after the sample (the fan figure, the evaluation)
        self.predictor_members = at(cg_height)
        self.predictor_high = at(cg_height + 2.0 * s.cg_height_std)  # sqrt(n) sigma, n = 4
        self.predictor_low = at(max(cg_height - 2.0 * s.cg_height_std, 0.2))
        self.cg_height = cg_height

    @property
    def status(self) -> MonitorStatus | None:
        """The latest status (None before the first sample)."""
        return self._status

    # -- one sample ---------------------------------------------------------------------------
    def update(self, t: float, measurements, inputs: Mapping | None = None) -> MonitorStatus:
        """Take one sample and return the status.

        Parameters
        ----------
        t : float
            Time [s]; must increase from sample to sample.
        measurements : Mapping or array_like
            Readings by name (``vx``, ``ay``, ``yaw_rate``, ``roll_rate``, ``susp_fl`` ...
            ``tilt``, ``handwheel``; ``meas_`` prefixes accepted; missing = NaN) or a vector
            in ``rollover.estimation.signals.MEAS_NAMES`` order.
        inputs : Mapping, optional
            Driver inputs known to the system: ``handwheel`` [rad] (overrides the reading).

        Returns
        -------
        MonitorStatus
        """
        if not math.isfinite(t):
            raise MonitorError(f"time must be finite, got {t!r}")
        if self.t_last is not None and not t > self.t_last:
            raise MonitorError(f"time must increase: {t!r} after {self.t_last!r}")
        s = self.settings
        z = _measurement_vector(measurements, inputs)
        healthy = self.health.check(z)
        z_used = np.where(healthy, z, np.nan)
        dropout = self.t_last is not None and t - self.t_last > s.max_gap
        if dropout:  # restart the observer from the measurements, keep the bank and CG
            self.observer = _new_observer(s.observer, self.vehicle)
        self.t_last = t
        if healthy[S.HANDWHEEL]:
            if self._handwheel_t is not None and t > self._handwheel_t:
                rate = (float(z[S.HANDWHEEL]) - self.handwheel) / (t - self._handwheel_t)
                self.handwheel_rate += min((t - self._handwheel_t) / 0.03, 1.0) * (rate - self.handwheel_rate)
            self.handwheel = float(z[S.HANDWHEEL])
            self._handwheel_t = t
        elif self._handwheel_t is not None and t - self._handwheel_t > 0.1:
            self.handwheel_rate = 0.0  # no fresh handwheel reading: hold the angle
        z_used[S.HANDWHEEL] = self.handwheel

        bank = self._bank(t, z_used)
        obs = self.observer
        obs.step(t, z_used, bank)
        if not (np.all(np.isfinite(obs.x)) and np.all(np.isfinite(obs.cov))):
            # never let a non-finite estimate through: restart and flag the sample
            self.observer = obs = _new_observer(s.observer, self.vehicle)
            obs.step(t, z_used, bank)
            dropout = True
        if self.cg_estimator is not None:
            self._update_cg(t, obs, z_used)

        x_full = _full_state(obs, self.p, z_used)
        pred = self.predictor
        ttr, t_lift, peak_ltr = pred.predict(x_full, *self._inputs(bank))
        ltr_now = float(pred.ltr[0])
        probability = self._probability(obs, x_full, bank, peak_ltr)
        level = NONE
        if probability >= s.warning_probability and math.isfinite(ttr):
            level = WARNING
        elif probability >= s.caution_probability or math.isfinite(t_lift):
            level = CAUTION
        if level == WARNING and self.fan is None:
            self.fan = self._fan(t, obs, x_full, bank)
        status = MonitorStatus(
            t=float(t),
            roll=obs.roll,
            roll_rate=obs.roll_rate,
            lateral_acceleration=float(obs.lateral_acceleration),
            ltr=ltr_now,
            ttr=ttr,
            time_to_lift=t_lift,
            peak_ltr=peak_ltr,
            probability=probability,
            level=LEVELS[level],
            bank=bank,
            cg_height=self.cg_height,
            healthy=tuple(bool(h) for h in healthy),
            dropout=bool(dropout),
        )
        if s.record > 0:
            self.records.append(status)
        self._status = status
        return status

    def _bank(self, t: float, z: np.ndarray) -> float:
        s = self.settings
        if s.bank == "none":
            return 0.0
        if not isinstance(s.bank, str):
            return float(s.bank)
        obs = self.observer
        if obs.t_last is None:
            return self.bank_estimator.bank
        # the accelerometer's tilt with the gyro's own yaw rate (the EKF's would have
        # absorbed the bank into its gyro-bias state) and the EKF's speed;
        # updated only at quasi-steady state, where the sideslip acceleration that the tilt
        # cannot tell from gravity is small (yaw and sideslip accelerations low-passed over 0.2 s)
        full = _full_state(obs, self.p, z)
        u, vy = heading_velocity(full)
        r = float(full[FC.YAW_RATE])
        dt = t - self._steady_t if self._steady_t is not None else 0.0
        if dt > 0:
            w = min(dt / 0.2, 1.0)
            self._vy_dot += w * ((vy - self._vy_last) / dt - self._vy_dot)
            self._yaw_accel += w * ((r - self._r_last) / dt - self._yaw_accel)
        self._steady_t, self._vy_last, self._r_last = t, vy, r
        steady = abs(self._vy_dot) < 0.3 and abs(self._yaw_accel) < 0.03 and abs(obs.roll_rate) < 0.03
        if not steady:
            return self.bank_estimator.bank
        yaw_rate = z[S.YAW_RATE] if math.isfinite(z[S.YAW_RATE]) else r
        tilt = BankEstimator.tilt(z[S.AY], u, yaw_rate)
        if not math.isfinite(tilt):
            return self.bank_estimator.bank
        return self.bank_estimator.step(t, tilt, obs.roll, obs.roll_rate)

    def _update_cg(self, t: float, obs, z: np.ndarray) -> None:
        ay = obs.lateral_acceleration
        h_rp = self.cg_estimator.step(t, obs.roll, obs.roll_rate, ay)
        if self.cg_estimator.updates < 50:
            return
        h = self.vehicle.body.cg_height + (h_rp - self._h_roll_plane)
        h = min(max(h, 0.2), 2.5)
        if abs(h - self.cg_height) > 0.01:
            self._build_predictors(h)

    def _inputs(self, bank: float) -> tuple[float, float, float, float]:
        return self.handwheel, bank, self.handwheel_rate, self.settings.steer_extrapolation

    # -- the ensemble -------------------------------------------------------------------------
    def _members(self, obs, x_full: np.ndarray) -> list[tuple[FastPredictor, np.ndarray]]:
        """The 8 symmetric sigma points: +-2 sigma along the (roll, roll rate, lateral
        velocity) covariance's Cholesky columns and the CG height (n = 4, equal weights)."""
        s = self.settings
        cov = _uncertain_covariance(obs)
        floors = (s.roll_std_floor, s.roll_rate_std_floor, s.lateral_velocity_std_floor)
        for i, f in enumerate(floors):
            cov[i, i] += f * f
        try:
            chol = np.linalg.cholesky(cov)
        except np.linalg.LinAlgError:
            chol = np.diag(np.sqrt(np.maximum(np.diag(cov), 0.0)))
        rel_yaw = x_full[FC.YAW] - x_full[FC.ROAD_YAW]
        across = (-math.sin(rel_yaw), math.cos(rel_yaw))  # the heading frame's y in road axes
        members = []
        for j in range(3):
            for sign in (1.0, -1.0):
                x = x_full.copy()
                x[FC.ROLL] += sign * 2.0 * chol[0, j]
                x[FC.ROLL_RATE] += sign * 2.0 * chol[1, j]
                x[FC.VX_ROAD] += sign * 2.0 * chol[2, j] * across[0]
                x[FC.VY_ROAD] += sign * 2.0 * chol[2, j] * across[1]
                members.append((self.predictor_members, x))
        members.append((self.predictor_high, x_full))
        members.append((self.predictor_low, x_full))
        return members

    def _probability(self, obs, x_full: np.ndarray, bank: float, peak_ltr: float) -> float:
        s = self.settings
        if peak_ltr < s.probability_gate_ltr:
            self.member_fresh = False
            self.member_rolls[:] = False
            return 0.0
        members = self._members(obs, x_full)
        if not self.member_fresh:  # the gate just opened: run every member once
            todo = range(self.n_members)
            self.member_fresh = True
        else:
            todo = [(self.next_member + k) % self.n_members for k in range(s.sigma_per_update)]
            self.next_member = (self.next_member + s.sigma_per_update) % self.n_members
        for i in todo:
            pred, x = members[i]
            ttr, _, _ = pred.predict(x, *self._inputs(bank))
            self.member_rolls[i] = math.isfinite(ttr)
        return float(np.mean(self.member_rolls))

    def _fan(self, t: float, obs, x_full: np.ndarray, bank: float) -> dict:
        """Every member's predicted roll at the first warning (for the fan figure)."""
        nominal = self.predictor  # holds this sample's nominal prediction
        fan = {
            "t0": float(t),
            "nominal": (nominal.t.copy(), nominal.roll[: nominal.rows].copy()),
            "members": [],
        }
        for pred, x in self._members(obs, x_full):
            pred.predict(x, *self._inputs(bank))
            fan["members"].append((pred.t.copy(), pred.roll[: pred.rows].copy()))
        return fan

    # -- black box ----------------------------------------------------------------------------
    def black_box(self) -> pd.DataFrame:
        """The recorded statuses as a table (``status_table`` columns).

        Returns
        -------
        pandas.DataFrame
        """
        return status_table(self.records)

    def drain(self) -> pd.DataFrame:
        """The recorded statuses as a table, emptying the black box (for chunked writing).

        Returns
        -------
        pandas.DataFrame
        """
        out = status_table(self.records)
        self.records.clear()
        return out


def status_table(statuses: Iterable[MonitorStatus]) -> pd.DataFrame:
    """Statuses as a table: ``t, roll, roll_rate, ay, ltr, ttr, time_to_lift, peak_ltr,
    probability, level, bank, cg_height, dropout`` and one ``ok_<sensor>`` column a channel.

    Angles are in radians; ``ttr`` and ``time_to_lift`` are inf when nothing is predicted
    within the horizon.

    Parameters
    ----------
    statuses : iterable of MonitorStatus
        The statuses.

    Returns
    -------
    pandas.DataFrame
    """
    rows = [asdict(s) for s in statuses]
    columns = [f.name for f in fields(MonitorStatus) if f.name != "healthy"]
    if not rows:
        df = pd.DataFrame({c: pd.Series(dtype=object if c == "level" else float) for c in columns})
        for name in SENSORS:
            df[f"ok_{name}"] = pd.Series(dtype=bool)
        return df.rename(columns={"lateral_acceleration": "ay"})
    df = pd.DataFrame(rows, columns=[*columns, "healthy"])
    healthy = np.array([r["healthy"] for r in rows], dtype=bool)
    df = df.drop(columns="healthy")
    for i, name in enumerate(SENSORS):
        df[f"ok_{name}"] = healthy[:, i]
    return df.rename(columns={"lateral_acceleration": "ay"})


def replay(log: pd.DataFrame, vehicle: Vehicle, settings: MonitorSettings | None = None) -> pd.DataFrame:
    """Run a fresh monitor over a whole (normalised) log and return its black box.

    Deterministic: the same log, vehicle and settings give the same table.

    Parameters
    ----------
    log : pandas.DataFrame
        Log with ``t`` and ``meas_*`` columns (``rollover.logs.normalise``).
    vehicle : Vehicle
        The vehicle.
    settings : MonitorSettings, optional
        Monitor settings.

    Returns
    -------
    pandas.DataFrame
        One row a sample (:func:`status_table`).
    """
    monitor = RolloverMonitor(vehicle, settings)
    run_over(monitor, log)
    return monitor.black_box()


def run_over(monitor: RolloverMonitor, log: pd.DataFrame) -> None:
    """Feed every row of ``log`` to ``monitor``.

    Parameters
    ----------
    monitor : RolloverMonitor
        The monitor (its black box receives the statuses).
    log : pandas.DataFrame
        Log with ``t`` and ``meas_*`` columns.
    """
    if "t" not in log.columns:
        raise MonitorError("the log has no 't' column")
    z_all = S.measurement_matrix(log)
    for t, z in zip(log["t"].to_numpy(dtype=float), z_all, strict=True):
        monitor.update(float(t), z)
