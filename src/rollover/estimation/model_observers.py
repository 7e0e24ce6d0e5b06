"""Model-based observers on the separated yaw-roll model (thesis 4.3-4.4).

- ``ekf``, ``iekf``, ``ukf``: one filter on the 15 separated-model states plus the biases of
  the roll-rate and yaw-rate gyros (17 states), measuring longitudinal speed, lateral
  acceleration, both gyros and the suspension deflections of the two sides.
- ``thesis``: the switching observer of thesis 4.2-4.4: a yaw-model EKF on longitudinal speed
  and lateral acceleration and a roll-model EKF on the suspension deflections, run one after
  the other every sample as in the switching scheme; the yaw filter uses the roll filter's
  latest roll states, the roll filter the yaw filter's fresh lateral force and yaw rate.

The handwheel angle is a measured input; drive and brake torques are unknown (zero in the
model, covered by process noise on the wheel speeds); road bank and grade are known inputs
(the log's ``road_bank`` and ``road_grade`` columns, or constants).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..integration.records import model_options
from ..maneuvers.record import N_SETTINGS, NEVER
from ..models import separated as SEP
from ..physics import params as P
from ..physics.road import Road
from ..runtime.jit import jit
from ..units import DEG
from ..vehicle.record import Vehicle
from . import filters as F
from . import kernels as K
from . import signals as S
from .kernels import N_FILTER, N_SUB, ROLL_BIAS, filter_arguments, observer_rhs_arguments

# -- cached entry points: no function-typed arguments, so numba can cache them ----------------
# (a kernel that takes a function as an argument is keyed by that function object and
# recompiles in every process)


@jit
def kalman_step_full(kind, x, cov, z, q, r, dt, args, iterations, alpha, beta, kappa, sigmas):
    """One predict + update of the 17-state filter; kind 0 = (iterated) EKF, 1 = UKF."""
    if kind == 1:
        repaired = F.ukf_predict(K.fx_full, x, cov, q, dt, args, alpha, beta, kappa, sigmas)
        F.ukf_update(K.hx_full, x, cov, z, r, args, alpha, beta, kappa, sigmas)
    else:
        repaired = F.ekf_predict(K.fx_full, x, cov, q, dt, args)
        F.ekf_update(K.hx_full, x, cov, z, r, args, iterations)
    return repaired


@jit
def kalman_step_full_car(x, cov, z, q, r, dt, args):
    """One EKF predict + update of the 23-state full-car filter."""
    repaired = F.ekf_predict(K.fx_full_car, x, cov, q, dt, args)
    F.ekf_update(K.hx_full_car, x, cov, z, r, args, 1)
    return repaired


@jit
def thesis_step(full, cov_yaw, cov_roll, z_yaw, z_roll, q_yaw, q_roll, r_yaw, r_roll, dt, yaw, roll):
    """One sample of the switching observer: yaw filter, then roll filter. Returns repairs.

    ``yaw`` and ``roll`` are the two groups' :class:`~rollover.estimation.kernels.FilterArgs`,
    whose ``full`` is ``full`` itself (the yaw filter's update reaches the roll filter).
    """
    x_yaw = full[: SEP.N_YAW].copy()
    repaired = int(F.ekf_predict(K.fx_group, x_yaw, cov_yaw, q_yaw, dt, yaw))
    F.ekf_update(K.hx_yaw, x_yaw, cov_yaw, z_yaw, r_yaw, yaw, 1)
    full[: SEP.N_YAW] = x_yaw
    x_roll = full[SEP.N_YAW :].copy()
    repaired += int(F.ekf_predict(K.fx_group, x_roll, cov_roll, q_roll, dt, roll))
    F.ekf_update(K.hx_roll, x_roll, cov_roll, z_roll, r_roll, roll, 1)
    full[SEP.N_YAW :] = x_roll
    return repaired


def _side_deflections(z: np.ndarray) -> tuple[float, float]:
    left = (
        np.nanmean([z[S.SUSP_FL], z[S.SUSP_RL]])
        if np.isfinite([z[S.SUSP_FL], z[S.SUSP_RL]]).any()
        else np.nan
    )
    right = (
        np.nanmean([z[S.SUSP_FR], z[S.SUSP_RR]])
        if np.isfinite([z[S.SUSP_FR], z[S.SUSP_RR]]).any()
        else np.nan
    )
    return float(left), float(right)


class _ModelObserverBase:
    """Inputs and bookkeeping shared by the model observers."""

    def __init__(self, vehicle: Vehicle, speed: float | None, free_rolling: bool = False):
        self.vehicle = vehicle
        self.p = P.pack(vehicle)
        self.options = model_options(free_rolling=free_rolling)
        self.settings = np.zeros(N_SETTINGS)
        self.switch = np.array([NEVER])
        self.steer = np.zeros((2, 1))
        self.t_last: float | None = None
        self.initial_speed = speed
        self.bank = 0.0
        self.grade = 0.0
        self.road = Road.flat().table()
        self.lateral_acceleration = 0.0
        self.repairs = 0

    def _inputs(self, t, z, bank, grade=0.0):
        first = self.t_last is None
        dt = 0.0 if first else t - self.t_last
        if not first and not dt > 0:
            raise InputError(f"time must increase: {t} after {self.t_last}")
        self.t_last = t
        if not math.isnan(z[S.HANDWHEEL]):
            self.steer[1, 0] = z[S.HANDWHEEL]
        if bank != self.bank or grade != self.grade:
            self.bank, self.grade = bank, grade
            self.road = Road.constant(bank=bank, grade=grade).table()
        if not math.isnan(z[S.AY]):
            self.lateral_acceleration = z[S.AY]
        return first, min(dt, 0.5)

    def _rhs_args(self):
        return observer_rhs_arguments(self.p, self.road, self.steer, self.settings, self.switch, self.options)

    def _initial_full(self, z):
        speed = self.initial_speed
        if speed is None:
            speed = z[S.VX] if np.isfinite(z[S.VX]) else 0.0
        return SEP.initial_state(self.vehicle, float(speed), self.p)


def _q_full(dt: float) -> np.ndarray:
    q = np.array(
        [
            1e-4,
            0.3**2,
            1e-4,
            0.3**2,
            1e-6,
            0.2**2,
            1e-8,
            20.0**2,
            20.0**2,
            1e-7,
            0.05**2,
            1e-7,
            0.3**2,
            0.01**2,
            0.01**2,
            (0.05 * DEG) ** 2,
            (0.05 * DEG) ** 2,
        ]
    )
    return np.diag(q * dt)


R_FULL = np.diag([0.1**2, 0.05**2, (0.2 * DEG) ** 2, (0.2 * DEG) ** 2, 0.5e-3**2 / 2, 0.5e-3**2 / 2])


class SeparatedKalmanObserver(_ModelObserverBase):
    """EKF, iterated EKF or UKF on the separated model with gyro biases (17 states).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    kind : {"ekf", "iekf", "ukf"}
        The filter.
    speed : float, optional
        Initial speed [m/s]; by default the first speed measurement.
    iterations : int
        Relinearisations of the iterated EKF.
    alpha, beta, kappa : float
        UKF sigma-point parameters.
    substeps : int or "auto", optional
        RK4 sub-steps of the model a sample, 4 by default. ``"auto"`` (the monitor's setting)
        takes fewer where the wheel-spin mode allows: 1 above 15 m/s, 2 above 8 m/s.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        kind: str = "ekf",
        speed: float | None = None,
        iterations: int = 3,
        alpha: float = 0.5,
        beta: float = 2.0,
        kappa: float = 0.0,
        substeps: int | str | None = None,
    ):
        super().__init__(vehicle, speed)
        if substeps not in (None, "auto") and not (isinstance(substeps, int) and 1 <= substeps <= 50):
            raise InputError(f"substeps must be an integer in 1..50, 'auto' or None, got {substeps!r}")
        if kind not in ("ekf", "iekf", "ukf"):
            raise InputError(f"kind must be ekf, iekf or ukf, got {kind!r}")
        self.kind = kind
        self.name = kind
        self.iterations = iterations if kind == "iekf" else 1
        self.alpha, self.beta, self.kappa = alpha, beta, kappa
        self.x = np.zeros(N_FILTER)
        self.cov = np.diag(
            [
                1e-2,
                1.0,
                1e-2,
                1.0,
                1e-6,
                0.01,
                1e-4,
                10.0,
                10.0,
                1e-4,
                1e-2,
                (2 * DEG) ** 2,
                (5 * DEG) ** 2,
                1e-4,
                1e-4,
                (1.5 * DEG) ** 2,
                (1.5 * DEG) ** 2,
            ]
        )
        self.sigmas = np.zeros((2 * N_FILTER + 1, N_FILTER))
        self.substeps = substeps
        # noise as attributes, so that a caller can set them by name (rollover.monitor.observer)
        self.q_rate = np.diag(_q_full(1.0)).copy()  # process noise per second, diagonal
        self.r = R_FULL.copy()

    def step(self, t: float, z: np.ndarray, bank: float = 0.0, grade: float = 0.0) -> None:
        """Take one sample.

        Parameters
        ----------
        t : float
            Time [s].
        z : numpy.ndarray
            Measurement vector (``signals.MEAS_NAMES`` order).
        bank : float
            Known road bank [rad].
        grade : float
            Known road grade [rad].
        """
        first, dt = self._inputs(t, z, bank, grade)
        if first:
            self.x[: SEP.N_STATES] = self._initial_full(z)
        zz = np.array([z[S.VX], z[S.AY], z[S.YAW_RATE], z[S.ROLL_RATE], *_side_deflections(z)])
        if dt > 0:
            self.options = self.options._replace(substeps=self._substeps_now())
            args = filter_arguments(self._rhs_args())
            kind = 1 if self.kind == "ukf" else 0
            self.repairs += kalman_step_full(
                kind,
                self.x,
                self.cov,
                zz,
                np.diag(self.q_rate * dt),
                self.r,
                dt,
                args,
                self.iterations,
                self.alpha,
                self.beta,
                self.kappa,
                self.sigmas,
            )

    def _substeps_now(self) -> int:
        if self.substeps == "auto":
            speed = abs(self.x[SEP.VX_ROAD])
            return 1 if speed > 15.0 else 2 if speed > 8.0 else N_SUB
        return N_SUB if self.substeps is None else self.substeps

    @property
    def roll(self) -> float:
        """Roll relative to the road [rad]."""
        return float(self.x[SEP.ROLL])

    @property
    def roll_rate(self) -> float:
        """Roll rate [rad/s]."""
        return float(self.x[SEP.ROLL_RATE])

    @property
    def gyro_bias(self) -> float:
        """Roll-rate gyro bias estimate [rad/s]."""
        return float(self.x[ROLL_BIAS])

    @property
    def roll_std(self) -> float:
        """Standard deviation of the roll estimate [rad]."""
        return float(math.sqrt(self.cov[SEP.ROLL, SEP.ROLL]))


class ThesisSwitchingObserver(_ModelObserverBase):
    """The thesis's switching observer: a yaw-model EKF and a roll-model EKF, alternately.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    speed : float, optional
        Initial speed [m/s]; by default the first speed measurement.
    """

    name = "thesis"

    def __init__(self, vehicle: Vehicle, speed: float | None = None):
        super().__init__(vehicle, speed)
        self.full = np.zeros(SEP.N_STATES)
        self.cov_yaw = np.diag([1e-2, 1.0, 1e-2, 1.0, 1e-6, 0.01, 1e-4, 10.0, 10.0])
        self.cov_roll = np.diag([1e-4, 1e-2, (2 * DEG) ** 2, (5 * DEG) ** 2, 1e-4, 1e-4])
        q = _q_full(1.0)
        self.q_yaw = q[: SEP.N_YAW, : SEP.N_YAW]
        self.q_roll = q[SEP.N_YAW : SEP.N_STATES, SEP.N_YAW : SEP.N_STATES]
        self.r_yaw = np.diag([0.1**2, 0.05**2])
        self.r_roll = np.diag([0.5e-3**2 / 2, 0.5e-3**2 / 2])

    def step(self, t: float, z: np.ndarray, bank: float = 0.0, grade: float = 0.0) -> None:
        """Take one sample: the yaw filter, then the roll filter with the fresh yaw states.

        Parameters
        ----------
        t : float
            Time [s].
        z : numpy.ndarray
            Measurement vector (``signals.MEAS_NAMES`` order).
        bank : float
            Known road bank [rad].
        grade : float
            Known road grade [rad].
        """
        first, dt = self._inputs(t, z, bank, grade)
        if first:
            self.full[:] = self._initial_full(z)
        if dt <= 0:
            return
        rhs = self._rhs_args()
        # yaw model filter (4.1) on speed and lateral acceleration with the roll states frozen,
        # then the roll model filter (4.2) on the suspension deflections with the fresh yaw states
        self.repairs += thesis_step(
            self.full,
            self.cov_yaw,
            self.cov_roll,
            np.array([z[S.VX], z[S.AY]]),
            np.array(_side_deflections(z)),
            self.q_yaw * dt,
            self.q_roll * dt,
            self.r_yaw,
            self.r_roll,
            dt,
            filter_arguments(rhs, self.full, K.YAW_ROWS),
            filter_arguments(rhs, self.full, K.ROLL_ROWS),
        )

    @property
    def roll(self) -> float:
        """Roll relative to the road [rad]."""
        return float(self.full[SEP.ROLL])

    @property
    def roll_rate(self) -> float:
        """Roll rate [rad/s]."""
        return float(self.full[SEP.ROLL_RATE])

    @property
    def roll_std(self) -> float:
        """Standard deviation of the roll estimate [rad]."""
        return float(math.sqrt(self.cov_roll[SEP.ROLL - SEP.N_YAW, SEP.ROLL - SEP.N_YAW]))


class FullCarKalmanObserver(_ModelObserverBase):
    """EKF on the full-car model itself (23 states: the 21 full-car states, gyro biases).

    The monitor's observer: the estimate is the predictor's initial state as it is, in the
    predictor's own model, so no state is lost or guessed in between. The wheels are held
    at free rolling (the coasting predictor's setting), which lets the model advance a
    100 Hz sample in one 10 ms RK4 step; the speed measurement is the heading speed.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    speed : float, optional
        Initial speed [m/s]; by default the first speed measurement.
    max_step : float
        Longest RK4 sub-step of the model [s].
    """

    name = "ekf-full"

    def __init__(self, vehicle: Vehicle, speed: float | None = None, max_step: float = 0.01):
        from ..models import full_car as FC

        if not (math.isfinite(max_step) and 1e-4 <= max_step <= 0.05):
            raise InputError(f"max_step must be in [0.1, 50] ms, got {max_step!r}")
        super().__init__(vehicle, speed, free_rolling=True)
        self.max_step = max_step
        self.x = np.zeros(K.N_FC_FILTER)
        d2 = DEG**2
        self.cov = np.diag(
            [
                1e-2,
                1.0,
                1e-2,
                1.0,
                1e-4,
                1e-2,
                1e-6,
                0.01,
                (1 * DEG) ** 2,
                1e-3,
                (2 * DEG) ** 2,
                (5 * DEG) ** 2,
            ]
            + [1e-4]
            + [1.0] * 4
            + [1e-4] * 4
            + [1.5**2 * d2, 1.5**2 * d2]
        )
        q = [1e-4, 0.3**2, 1e-4, 0.3**2, 1e-7, 0.05**2, 1e-6, 0.2**2, 1e-7, 0.3**2, 1e-7, 0.3**2, 1e-8]
        q += [1e-4] * 4 + [0.01**2] * 4 + [(0.05 * DEG) ** 2] * 2
        self.q_rate = np.array(q)
        self.r = np.diag([0.1**2, 0.05**2, (0.2 * DEG) ** 2, (0.2 * DEG) ** 2] + [0.5e-3**2] * 4)
        self._fc = FC

    def step(self, t: float, z: np.ndarray, bank: float = 0.0, grade: float = 0.0) -> None:
        """Take one sample.

        Parameters
        ----------
        t : float
            Time [s].
        z : numpy.ndarray
            Measurement vector (``signals.MEAS_NAMES`` order).
        bank : float
            Road bank [rad] (known or estimated).
        grade : float
            Road grade [rad].
        """
        FC = self._fc
        first, dt = self._inputs(t, z, bank, grade)
        if first:
            speed = self.initial_speed
            if speed is None:
                speed = z[S.VX] if np.isfinite(z[S.VX]) else 0.0
            self.x[: FC.N_STATES] = FC.initial_state(self.vehicle, float(speed), self.p)
            return
        self.options = self.options._replace(substeps=max(1, math.ceil(dt / self.max_step - 1e-9)))
        args = filter_arguments(self._rhs_args())
        zz = np.array([z[S.VX], z[S.AY], z[S.YAW_RATE], z[S.ROLL_RATE], *z[S.SUSP_FL : S.SUSP_RL + 1]])
        self.repairs += kalman_step_full_car(
            self.x, self.cov, zz, np.diag(self.q_rate * dt), self.r, dt, args
        )

    def full_state(self) -> np.ndarray:
        """The 21 full-car states of the estimate.

        Returns
        -------
        numpy.ndarray
        """
        return self.x[: self._fc.N_STATES].copy()

    @property
    def roll(self) -> float:
        """Roll relative to the road [rad]."""
        return float(self.x[self._fc.ROLL])

    @property
    def roll_rate(self) -> float:
        """Roll rate [rad/s]."""
        return float(self.x[self._fc.ROLL_RATE])

    @property
    def gyro_bias(self) -> float:
        """Roll-rate gyro bias estimate [rad/s]."""
        return float(self.x[K.FC_ROLL_BIAS])

    @property
    def roll_std(self) -> float:
        """Standard deviation of the roll estimate [rad]."""
        return float(math.sqrt(self.cov[self._fc.ROLL, self._fc.ROLL]))


def make_model_observer(name: str, vehicle: Vehicle, **options):
    """Build ``ekf``, ``iekf``, ``ukf``, ``ekf-full`` or ``thesis`` for a vehicle.

    Parameters
    ----------
    name : str
        Observer name.
    vehicle : Vehicle
        The vehicle.
    **options
        Constructor options.

    Returns
    -------
    object
    """
    if name == "thesis":
        return ThesisSwitchingObserver(vehicle, **options)
    if name == "ekf-full":
        return FullCarKalmanObserver(vehicle, **options)
    return SeparatedKalmanObserver(vehicle, kind=name, **options)
