"""The monitor's state observers behind one protocol, and their noise by state name.

The monitor needs of an observer only what :class:`Observer` lists: ``step`` a sample, the
roll and roll rate, the estimate as full-car states (the predictor's initial state) and the
covariance of the states the ensemble spreads. Each observer kind is an adapter over an
estimator of :mod:`rollover.estimation.model_observers` plus one entry in
``OBSERVER_KINDS``; adding one is a class here (or anywhere) and :func:`register_observer`.

Process noise Q, measurement noise R and the initial covariance P0 are given as
``{name: sigma}`` mappings keyed by the filter's state names (``state_names``) and
measurement names (``measurement_names``), so that their order cannot drift from the state
layout. A name left out keeps the estimator's own default (:func:`default_noise` lists
them); an unknown name raises with the known ones listed. Units: P0 sigmas in the state's
unit (m, m/s, rad, rad/s), R sigmas in the measurement's, Q sigmas in the state's unit per
square-root second (the filter takes ``Q = diag(sigma^2) dt``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..estimation import kernels as K
from ..estimation import signals as S
from ..estimation.model_observers import FullCarKalmanObserver, SeparatedKalmanObserver
from ..integration.solvers import all_finite
from ..models import full_car as FC
from ..models import separated as SEP
from ..registries import Registry
from ..sim.prediction import full_state_from_separated
from ..vehicle.record import Vehicle
from .status import MonitorError

NOISE_KINDS = ("process", "measurement", "initial")


@runtime_checkable
class Observer(Protocol):
    """What the monitor needs of a state observer.

    Attributes
    ----------
    name : str
        The observer kind (``MonitorSettings.observer``).
    state_names, measurement_names : tuple of str
        The filter's states and measurements, in their slot order (the keys of the noise
        mappings).
    t_last : float or None
        Time of the last sample taken [s] (None before the first).
    lateral_acceleration : float
        The last healthy lateral-acceleration reading [m/s^2].
    roll, roll_rate : float
        Roll relative to the road [rad] and roll rate [rad/s].
    finite : bool
        Whether the estimate and its covariance are all finite.
    """

    name: str
    state_names: tuple[str, ...]
    measurement_names: tuple[str, ...]

    @property
    def t_last(self) -> float | None: ...

    @property
    def lateral_acceleration(self) -> float: ...

    @property
    def roll(self) -> float: ...

    @property
    def roll_rate(self) -> float: ...

    @property
    def finite(self) -> bool: ...

    def step(self, t: float, z: np.ndarray, bank: float) -> None:
        """Take one sample.

        Parameters
        ----------
        t : float
            Time [s].
        z : numpy.ndarray
            Measurement vector (``signals.MEAS_NAMES`` order, NaN where unhealthy).
        bank : float
            Road bank [rad].
        """

    def full_state(self, z: np.ndarray | None = None) -> np.ndarray:
        """The estimate as the 21 full-car states.

        Parameters
        ----------
        z : numpy.ndarray, optional
            This sample's measurements (an observer that does not estimate a full-car state
            takes the rest from them); by default the last stepped.

        Returns
        -------
        numpy.ndarray
        """

    def roll_covariance(self) -> np.ndarray:
        """Covariance of (roll, roll rate, road-frame lateral velocity) of the estimate.

        Returns
        -------
        numpy.ndarray
            3 x 3, a copy.
        """


def _filter_names(model_names: tuple[str, ...], n: int, roll_bias: int, yaw_bias: int) -> tuple[str, ...]:
    """The filter's state names: the model's, then the gyro biases in their slots."""
    names: list[str | None] = [*model_names, *([None] * (n - len(model_names)))]
    names[roll_bias], names[yaw_bias] = "roll_rate_bias", "yaw_rate_bias"
    if None in names or len(names) != n:  # pragma: no cover - a layout change
        raise AssertionError("the filter's state layout changed: update the names")
    return tuple(names)


FULL_CAR_STATES = _filter_names(FC.STATE_NAMES, K.N_FC_FILTER, K.FC_ROLL_BIAS, K.FC_YAW_BIAS)
# the full-car filter's measurement vector (FullCarKalmanObserver.step builds it in this order)
FULL_CAR_MEASUREMENTS = ("vx", "ay", "yaw_rate", "roll_rate", "susp_fl", "susp_fr", "susp_rr", "susp_rl")
SEPARATED_STATES = _filter_names(SEP.STATE_NAMES, K.N_FILTER, K.ROLL_BIAS, K.YAW_BIAS)
# the separated filter's: the suspension deflections averaged a side
SEPARATED_MEASUREMENTS = ("vx", "ay", "yaw_rate", "roll_rate", "susp_left", "susp_right")
assert len(FULL_CAR_MEASUREMENTS) == K.N_FC_MEAS


def _set_sigmas(target: np.ndarray, names: tuple[str, ...], sigmas: Mapping[str, float], diagonal: bool):
    for name, sigma in sigmas.items():
        i = names.index(name)
        if diagonal:
            target[i, i] = float(sigma) ** 2
        else:
            target[i] = float(sigma) ** 2


class _KalmanAdapter:
    """What both EKF adapters share: the inner estimator's noise set by name, its readings,
    and the covariance the ensemble spreads (slots ``_slots`` of the inner state)."""

    name: str
    state_names: tuple[str, ...]
    measurement_names: tuple[str, ...]
    _slots: tuple[int, int, int]

    def _set_noise(
        self,
        process: Mapping[str, float] | None,
        measurement: Mapping[str, float] | None,
        initial: Mapping[str, float] | None,
    ) -> None:
        if initial:
            _set_sigmas(self.inner.cov, self.state_names, initial, diagonal=True)
        if process:
            _set_sigmas(self.inner.q_rate, self.state_names, process, diagonal=False)
        if measurement:
            _set_sigmas(self.inner.r, self.measurement_names, measurement, diagonal=True)

    @property
    def t_last(self) -> float | None:
        """Time of the last sample [s]."""
        return self.inner.t_last

    @property
    def lateral_acceleration(self) -> float:
        """The last healthy lateral-acceleration reading [m/s^2]."""
        return self.inner.lateral_acceleration

    @property
    def roll(self) -> float:
        """Roll relative to the road [rad]."""
        return self.inner.roll

    @property
    def roll_rate(self) -> float:
        """Roll rate [rad/s]."""
        return self.inner.roll_rate

    @property
    def finite(self) -> bool:
        """Whether the estimate and its covariance are finite."""
        inner = self.inner  # a compiled bit test: the numpy reductions cost more than the test
        return all_finite(np.ascontiguousarray(inner.x).ravel()) and all_finite(
            np.ascontiguousarray(inner.cov).ravel()
        )

    def step(self, t: float, z: np.ndarray, bank: float) -> None:
        """Take one sample.

        Parameters
        ----------
        t : float
            Time [s].
        z : numpy.ndarray
            Measurement vector (``signals.MEAS_NAMES`` order).
        bank : float
            Road bank [rad].
        """
        self.inner.step(t, z, bank)

    def roll_covariance(self) -> np.ndarray:
        """Covariance of (roll, roll rate, road-frame lateral velocity).

        Returns
        -------
        numpy.ndarray
        """
        return self.inner.cov[np.ix_(self._slots, self._slots)].copy()


class FullCarObserver(_KalmanAdapter):
    """The EKF on the full-car model (the predictor's own model, 23 states with the gyro
    biases): :class:`rollover.estimation.model_observers.FullCarKalmanObserver`.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    p : numpy.ndarray
        Packed full-car parameters (unused: the estimate is already full-car states).
    process, measurement, initial : Mapping, optional
        Q, R and P0 sigmas by state or measurement name, over the estimator's defaults.
    """

    name = "full"
    state_names = FULL_CAR_STATES
    measurement_names = FULL_CAR_MEASUREMENTS
    _slots = (FC.ROLL, FC.ROLL_RATE, FC.VY_ROAD)

    def __init__(
        self,
        vehicle: Vehicle,
        p: np.ndarray,
        process: Mapping[str, float] | None = None,
        measurement: Mapping[str, float] | None = None,
        initial: Mapping[str, float] | None = None,
    ):
        self.inner = FullCarKalmanObserver(vehicle)
        self._set_noise(process, measurement, initial)

    def full_state(self, z: np.ndarray | None = None) -> np.ndarray:
        """The 21 full-car states of the estimate.

        Parameters
        ----------
        z : numpy.ndarray, optional
            Unused (the filter's own states are full-car states).

        Returns
        -------
        numpy.ndarray
        """
        return self.inner.full_state()


class SeparatedObserver(_KalmanAdapter):
    """The EKF on the separated yaw-roll model of thesis 4.1 (17 states with the gyro
    biases): :class:`rollover.estimation.model_observers.SeparatedKalmanObserver`, sub-steps
    ``"auto"``. Its full-car state takes pitch zero and the springs from the readings.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    p : numpy.ndarray
        Packed full-car parameters (for the full-car state).
    process, measurement, initial : Mapping, optional
        Q, R and P0 sigmas by state or measurement name, over the estimator's defaults.
    """

    name = "separated"
    state_names = SEPARATED_STATES
    measurement_names = SEPARATED_MEASUREMENTS
    _slots = (SEP.ROLL, SEP.ROLL_RATE, SEP.VY_ROAD)

    def __init__(
        self,
        vehicle: Vehicle,
        p: np.ndarray,
        process: Mapping[str, float] | None = None,
        measurement: Mapping[str, float] | None = None,
        initial: Mapping[str, float] | None = None,
    ):
        self.inner = SeparatedKalmanObserver(vehicle, substeps="auto")
        self.p = p
        self._z: np.ndarray | None = None
        self._set_noise(process, measurement, initial)

    def step(self, t: float, z: np.ndarray, bank: float) -> None:
        """Take one sample (kept for the full-car state's springs).

        Parameters
        ----------
        t : float
            Time [s].
        z : numpy.ndarray
            Measurement vector (``signals.MEAS_NAMES`` order).
        bank : float
            Road bank [rad].
        """
        super().step(t, z, bank)
        self._z = z

    def full_state(self, z: np.ndarray | None = None) -> np.ndarray:
        """The estimate as full-car states, the springs from the suspension readings.

        Parameters
        ----------
        z : numpy.ndarray, optional
            This sample's measurements; by default the last stepped (none: springs static).

        Returns
        -------
        numpy.ndarray
        """
        z = self._z if z is None else z
        corners = None if z is None else z[S.SUSP_FL : S.SUSP_RL + 1]
        return full_state_from_separated(self.inner.x, self.p, corners)


@dataclass(frozen=True)
class ObserverKind:
    """One entry of the observer registry.

    Parameters
    ----------
    name : str
        The ``MonitorSettings.observer`` value.
    build : callable
        ``build(vehicle, p, process, measurement, initial) -> Observer``.
    state_names, measurement_names : tuple of str
        The filter's states and measurements (the noise mappings' keys).
    settable : tuple of str
        Which of ``process``, ``measurement``, ``initial`` may be given.
    """

    name: str
    build: Callable[..., Observer]
    state_names: tuple[str, ...]
    measurement_names: tuple[str, ...]
    settable: tuple[str, ...] = NOISE_KINDS


OBSERVER_KINDS: Registry[ObserverKind] = Registry("observer")


def register_observer(kind: ObserverKind) -> None:
    """Add (or replace) an observer kind in the registry.

    Parameters
    ----------
    kind : ObserverKind
        The entry.
    """
    OBSERVER_KINDS.register(kind.name, kind, replace=True)


register_observer(ObserverKind("full", FullCarObserver, FULL_CAR_STATES, FULL_CAR_MEASUREMENTS))
register_observer(ObserverKind("separated", SeparatedObserver, SEPARATED_STATES, SEPARATED_MEASUREMENTS))
OBSERVERS = OBSERVER_KINDS.names()  # the built-in kinds


def check_noise(observer: str, noise: Mapping[str, Mapping[str, float]], field: str = "noise") -> None:
    """Refuse noise mappings that do not fit an observer kind, naming the field at fault.

    Parameters
    ----------
    observer : str
        Observer kind.
    noise : Mapping
        ``process``, ``measurement`` and ``initial`` mappings of name to sigma.
    field : str
        The settings field, for the messages.
    """
    kind = OBSERVER_KINDS[observer]
    for which, sigmas in noise.items():
        if not sigmas:
            continue
        where = f"{field}.{which}"
        if which not in kind.settable:
            raise MonitorError(
                f"{where}: the {observer} observer fixes its {which} noise;"
                f" settable: {', '.join(kind.settable)}"
            )
        names = kind.measurement_names if which == "measurement" else kind.state_names
        what = "measurement" if which == "measurement" else "state"
        for name, sigma in sigmas.items():
            if name not in names:
                raise MonitorError(
                    f"{where}: unknown {what} {name!r} of the {observer} observer; known: {', '.join(names)}"
                )
            ok = isinstance(sigma, (int, float)) and not isinstance(sigma, bool) and math.isfinite(sigma)
            # a zero measurement sigma would make the innovation covariance singular
            if not ok or sigma < 0 or (which == "measurement" and sigma == 0):
                bound = "> 0" if which == "measurement" else ">= 0"
                raise MonitorError(f"{where}.{name} must be a finite sigma {bound}, got {sigma!r}")


def make_observer(
    observer: str, vehicle: Vehicle, p: np.ndarray, noise: Mapping[str, Mapping[str, float]] | None = None
) -> Observer:
    """A fresh observer of a registered kind.

    Parameters
    ----------
    observer : str
        Observer kind (``OBSERVER_KINDS``).
    vehicle : Vehicle
        The vehicle.
    p : numpy.ndarray
        Packed full-car parameters.
    noise : Mapping, optional
        ``process``, ``measurement`` and ``initial`` sigma mappings over the defaults.

    Returns
    -------
    Observer
    """
    noise = noise or {}
    return OBSERVER_KINDS[observer].build(vehicle, p, **{k: noise.get(k) or None for k in NOISE_KINDS})


def default_noise(observer: str, vehicle: Vehicle) -> dict[str, dict[str, float]]:
    """The estimator's own Q, R and P0 sigmas by name (what a name left out keeps).

    Parameters
    ----------
    observer : str
        Observer kind.
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    dict
        ``process``, ``measurement`` and ``initial``: name to sigma; only the settable ones.
    """
    from ..physics import params as P

    obs = make_observer(observer, vehicle, P.pack(vehicle))
    inner = getattr(obs, "inner", None)
    out: dict[str, dict[str, float]] = {}
    kind = OBSERVER_KINDS[observer]
    arrays = {
        "process": getattr(inner, "q_rate", None),
        "measurement": None if getattr(inner, "r", None) is None else np.diag(inner.r),
        "initial": None if getattr(inner, "cov", None) is None else np.diag(inner.cov),
    }
    for which in kind.settable:
        values = arrays[which]
        if values is None:
            continue
        names = kind.measurement_names if which == "measurement" else kind.state_names
        out[which] = {name: math.sqrt(float(v)) for name, v in zip(names, values, strict=True)}
    return out
