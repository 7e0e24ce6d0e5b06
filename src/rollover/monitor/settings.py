"""The monitor's settings: thresholds, options and every heuristic, one validated record.

Each heuristic the monitor applies is a field here, with its unit, and its default is the
value the monitor has always used. The top-level fields are the ones a user tunes; the
nested records (``bank_estimate``, ``handwheel``, ``driver_model``, ``reachable``,
``cg_height_estimate``, ``health``, ``noise``) hold the estimator internals. All of it loads from a TOML table
(:meth:`MonitorSettings.from_dict`, nested records as sub-tables) and writes back
(:meth:`MonitorSettings.to_dict`)::

    [monitor]
    horizon = 2.0
    [monitor.bank_estimate]
    steady_roll_rate = 0.03
    [monitor.health.ranges]
    vx = [-5.0, 80.0]
    [monitor.noise.measurement]
    ay = 0.05
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator, Mapping
from dataclasses import MISSING, dataclass, field, fields
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Field, ValidationInfo, create_model, field_validator, model_validator

from ..config import ConfigModel, validate
from ..physics import road as road_module
from ..vehicle.record import Vehicle
from .health import NEVER_STUCK, SENSOR_RANGE
from .observer import NOISE_KINDS, OBSERVER_KINDS, check_noise
from .status import SENSORS, MonitorError


class Table(Mapping):
    """A read-only, hashable mapping (a settings record stays frozen and hashable).

    Parameters
    ----------
    data : Mapping, optional
        The entries.
    """

    def __init__(self, data: Mapping | None = None):
        self._data = dict(data or {})

    def __getitem__(self, key):
        return self._data[key]

    def __iter__(self) -> Iterator:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __hash__(self) -> int:
        return hash(tuple(sorted(self._data.items())))

    def __repr__(self) -> str:
        return repr(self._data)


def _in(lo: float, hi: float, lo_closed: bool = False) -> Any:
    """A number in (lo, hi] ([lo, hi] if lo_closed)."""
    return Field(ge=lo, le=hi) if lo_closed else Field(gt=lo, le=hi)


def _check(schema: type[ConfigModel], record: Any, table: str) -> None:
    """Validate a record's fields (as the TOML table they are written as) against its schema."""
    data = {name: _plain(getattr(record, name)) for name in schema.model_fields}
    validate(schema, data, "", MonitorError, table)


@functools.cache
def _defaults(cls: type) -> dict[str, Any]:
    """A record's default fields as a TOML table."""
    return {
        f.name: _plain(f.default if f.default is not MISSING else f.default_factory()) for f in fields(cls)
    }


def _record_from(cls: type, schema: type[ConfigModel], table: str, data: Any) -> Any:
    """A record from a record or a table; unknown keys named first, absent keys at their defaults."""
    if isinstance(data, cls):
        return data
    if isinstance(data, Mapping):
        # checked whole first: an unknown key would otherwise be a TypeError of the record
        validate(schema, {**_defaults(cls), **_plain(data)}, "", MonitorError, table)
        return cls(**dict(data))
    return validate(schema, data, "", MonitorError, table)  # not a table: its error


def _plain(value):
    """A TOML-writable copy: records and tables as dicts, tuples as lists."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if hasattr(value, "__dataclass_fields__"):
        return {f.name: _plain(getattr(value, f.name)) for f in fields(value)}
    return value


@dataclass(frozen=True)
class BankSettings:
    """The online road-bank estimate (``MonitorSettings.bank_estimate``).

    The estimate is updated only at quasi-steady state: low-passed sideslip and yaw
    accelerations and the roll rate all below their limits.

    Parameters
    ----------
    max_roll_rate : float
        Roll rate above which the estimator holds [rad/s]
        (:class:`rollover.estimation.bank.BankEstimator`).
    limit : float
        Bound on the estimate [rad].
    max_step : float
        Longest time the estimate's low-pass advances in one sample [s].
    steady_time_constant : float
        Low-pass time constant of the sideslip and yaw accelerations [s].
    steady_lateral_acceleration : float
        Largest low-passed sideslip acceleration dv/dt at steady state [m/s^2].
    steady_yaw_acceleration : float
        Largest low-passed yaw acceleration at steady state [rad/s^2].
    steady_roll_rate : float
        Largest estimated roll rate at steady state [rad/s].
    """

    max_roll_rate: float = 0.05
    limit: float = math.radians(45)
    max_step: float = 0.05
    steady_time_constant: float = 0.2
    steady_lateral_acceleration: float = 0.3
    steady_yaw_acceleration: float = 0.03
    steady_roll_rate: float = 0.03

    def __post_init__(self) -> None:
        _check(_BankSchema, self, "monitor.bank_estimate")


class _BankSchema(ConfigModel):
    """The schema of :class:`BankSettings` (``[monitor.bank_estimate]``)."""

    max_roll_rate: float = _in(0.0, 1.0)
    limit: float = _in(0.0, math.pi / 2)
    max_step: float = _in(0.0, 1.0)
    steady_time_constant: float = _in(0.0, 10.0)
    steady_lateral_acceleration: float = _in(0.0, 10.0)
    steady_yaw_acceleration: float = _in(0.0, 10.0)
    steady_roll_rate: float = _in(0.0, 1.0)


@dataclass(frozen=True)
class HandwheelSettings:
    """The handwheel rate the predictor may extrapolate (``MonitorSettings.handwheel``).

    Parameters
    ----------
    rate_time_constant : float
        Low-pass time constant of the handwheel rate [s].
    hold_after : float
        With no healthy handwheel reading this long, the rate drops to 0 [s].
    """

    rate_time_constant: float = 0.03
    hold_after: float = 0.1

    def __post_init__(self) -> None:
        _check(_HandwheelSchema, self, "monitor.handwheel")


class _HandwheelSchema(ConfigModel):
    """The schema of :class:`HandwheelSettings` (``[monitor.handwheel]``)."""

    rate_time_constant: float = _in(0.0, 1.0)
    hold_after: float = _in(0.0, 10.0)


@dataclass(frozen=True)
class DriverModelSettings:
    """The driver model that weights the handwheel continuations (``MonitorSettings.driver_model``).

    See :mod:`rollover.monitor.driver_model` for the model.

    Parameters
    ----------
    fast_rate : float
        Handwheel rate above which the driver is steering fast [rad/s] (230 deg/s: a lane
        change at 0.6 g stays near it, an evasive steer is well above).
    large_steer : float
        A fast episode that moves the handwheel this far is a large steer [rad].
    memory : float
        Time constant of the reversal and return weights after the large steer [s].
    reverse_weight : float
        Weight of the reversal right after a large steer.
    centre_weight : float
        Weight of the return to centre right after a large steer.
    reversal_dwell : float
        The reversal starts this long after the large steer ended [s].
    min_rate : float
        Slowest rate a continuation steers at [rad/s].
    min_weight : float
        A continuation with less weight is merged into holding (not predicted).
    same_angle : float
        A continuation that moves the handwheel less than this is merged into holding [rad].
    """

    fast_rate: float = 4.0
    large_steer: float = 0.5
    memory: float = 1.0
    reverse_weight: float = 0.5
    centre_weight: float = 0.2
    reversal_dwell: float = 0.25
    min_rate: float = 4.0
    min_weight: float = 0.02
    same_angle: float = math.radians(1.0)

    def __post_init__(self) -> None:
        _check(_DriverModelSchema, self, "monitor.driver_model")


class _DriverModelSchema(ConfigModel):
    """The schema of :class:`DriverModelSettings` (``[monitor.driver_model]``)."""

    fast_rate: float = _in(0.0, 100.0)
    large_steer: float = _in(0.0, 20.0)
    memory: float = _in(0.0, 60.0)
    reverse_weight: float = _in(0.0, 1.0, lo_closed=True)
    centre_weight: float = _in(0.0, 1.0, lo_closed=True)
    reversal_dwell: float = _in(0.0, 10.0, lo_closed=True)
    min_rate: float = _in(0.0, 100.0)
    min_weight: float = _in(0.0, 1.0, lo_closed=True)
    same_angle: float = _in(0.0, 1.0, lo_closed=True)

    @model_validator(mode="after")
    def _weights_share_one(self) -> _DriverModelSchema:
        # the reversal and the return share the weight the hold gives up
        if self.reverse_weight + self.centre_weight > 1.0:
            raise ValueError("reverse_weight + centre_weight must not exceed 1")
        return self


@dataclass(frozen=True)
class ReachableSettings:
    """The reachable-set bound for ``caution`` (``MonitorSettings.reachable``).

    See :mod:`rollover.monitor.reachable`.

    Parameters
    ----------
    horizon : float
        The bound looks this far ahead; a lift within it raises a caution [s] (0.25 s: on
        the tuning set a longer look raised the nuisance rate, tools/analysis/tune_monitor.py).
    rate : float
        Handwheel rate bound [rad/s] (720 deg/s, the NHTSA steering robot's; the largest
        rate seen if higher).
    angle : str or float
        Angle bound: ``"seen"`` (the largest |handwheel| seen in the run) or an angle [rad].
    angle_limit : float
        The steering's own limit [rad] (about 1.5 turns lock to centre).
    switch_times : tuple of float
        Reversal times of the bang-bang family [s] (each in both directions, plus never).
    per_update : int
        Members refreshed a sample (all of them when the gate opens).
    gate_ltr : float
        Nominal peak |LTR| above which the bound is searched; below it the bound is the
        held-input prediction's own lift.
    """

    horizon: float = 0.25
    rate: float = math.radians(720.0)
    angle: str | float = "seen"
    angle_limit: float = math.radians(540.0)
    switch_times: tuple = (0.2, 0.4, 0.6)
    per_update: int = 2
    gate_ltr: float = 0.6

    def __post_init__(self) -> None:
        _check(_ReachableSchema, self, "monitor.reachable")
        object.__setattr__(self, "switch_times", tuple(float(x) for x in self.switch_times))


class _ReachableSchema(ConfigModel):
    """The schema of :class:`ReachableSettings` (``[monitor.reachable]``)."""

    horizon: float = _in(0.0, 30.0)
    rate: float = _in(0.0, 100.0)
    angle: Annotated[
        Literal["seen"] | Annotated[float, Field(gt=0.0, le=20.0)],
        Field(json_schema_extra={"allowed": "'seen' or an angle in (0, 20] rad"}),
    ]
    angle_limit: float = _in(0.0, 20.0)
    switch_times: list[Annotated[float, Field(ge=0.0)]] = Field(
        json_schema_extra={"allowed": "a list of times >= 0 s"}
    )
    per_update: int = Field(ge=1, le=64)
    gate_ltr: float = _in(0.0, 1.0, lo_closed=True)


@dataclass(frozen=True)
class CgHeightSettings:
    """CG heights the predictors take (``MonitorSettings.cg_height_estimate``).

    Parameters
    ----------
    min_updates : int
        Recursive-least-squares updates before the online estimate is used.
    min_height, max_height : float
        Bounds on the CG height the predictors take [m]: the online estimate's clamp, and
        ``min_height`` the floor of the ensemble's low-CG member.
    rebuild_step : float
        Change of the online estimate that rebuilds the predictors [m].
    mount_margin : float
        A CG height the predictors take stays at least this far above the vehicle's
        ``body.mount_below_cg`` [m] (a lower CG is no valid vehicle); this floor rules
        where it is above ``min_height``.
    combine : bool
        Read the regression's output as what it identifies, the product
        h (m / m_file) (k_file / k) of the CG height, the mass and the roll stiffness, and
        combine it with the priors of all three (a Bayesian update in log space,
        :func:`rollover.monitor.cg_height.combine`): the predictors take the posterior CG
        height and its sigma, and the posterior mass and roll stiffness. Off: the output is
        taken as the CG height (the file's mass and stiffness).
    roll_stiffness_std : float
        Prior relative standard deviation of the roll stiffness the combination takes
        (a tolerance of +-20 % uniform is 11.5 %) [-].
    payload_height : float
        Height above the CG at which a payload sits, coupling the mass prior to the CG
        height's (a roof load, about 0.6 m above an SUV's CG) [m].
    model_std : float
        Relative standard deviation of what else moves the regression's output (roll
        inertia, damping, tires, IMU tilt) besides the product [-].
    pitch : bool
        With ``combine``, also take the CG height the pitch under braking and acceleration
        gives (:class:`rollover.estimation.pitch.PitchCgHeight`: the springs' front-rear load
        transfer against the wheel-speed derivative, m h without the roll stiffness), which
        separates the CG height from the roll stiffness. Needs the four suspension
        deflections and the wheel speed.
    pitch_model_std : float
        Relative standard deviation of what else moves the pitch regression's output
        (dampers, the pitch mode, wheel slip) [-].
    member_std_floor : float
        The least spread of the ensemble's CG members once the estimate is in [m]: the
        posterior sigma, but never below this (the default: the file's tolerance,
        ``MonitorSettings.cg_height_std``). The CG members also stand in for what the estimate
        does not learn (tires, dampers, friction); 0 lets them narrow to the posterior sigma.
    mass : bool
        With ``combine``, also take the mass from the drive and brake torques (the monitor's
        ``drive_torque`` and ``brake_torque`` inputs) against the wheel-speed derivative
        (:class:`rollover.estimation.mass.MassTracker`), which splits the pitch's m h into the
        mass and the CG height. Without the torques it does nothing.
    mass_min_updates : int
        Mass-regression updates (samples of straight acceleration or braking) before its
        estimate is combined.
    margin_sigmas : float
        Decide conservatively, report calibrated: the alert levels are decided by predictors
        (the nominal, the ensemble, the reachable set) at the posterior CG height plus this
        many posterior sigmas, so that an alert errs early by what the estimate does not
        know, as a high vehicle file does, but by a margin that shrinks as the estimate
        learns; the reported probabilities of lift and rollover come from a second ensemble
        at the posterior mean, so they stay calibrated (and may then lie below the alert
        thresholds while an alert is on). The status's ``ttr``, ``time_to_lift`` and
        ``peak_ltr`` and ``RolloverMonitor.predictor`` are the deciding (upper-quantile) ones.
        0 decides and reports at the mean. The default, 1.645, is the one-sided 95 % quantile. The estimate
        handed on (``RolloverMonitor.cg_height_prior``) stays the posterior's.
    """

    min_updates: int = 50
    min_height: float = 0.2
    max_height: float = 2.5
    rebuild_step: float = 0.01
    mount_margin: float = 0.01
    combine: bool = True
    roll_stiffness_std: float = 0.115
    payload_height: float = 0.6
    model_std: float = 0.03
    pitch: bool = True
    pitch_model_std: float = 0.02
    member_std_floor: float = 0.05
    mass: bool = True
    mass_min_updates: int = 50
    margin_sigmas: float = 1.645

    def __post_init__(self) -> None:
        _check(_CgHeightSchema, self, "monitor.cg_height_estimate")

    def floor(self, vehicle: Vehicle) -> float:
        """The lowest CG height a predictor of this vehicle takes [m].

        Parameters
        ----------
        vehicle : Vehicle
            The vehicle (its suspension mounts).

        Returns
        -------
        float
        """
        return max(self.min_height, vehicle.body.mount_below_cg + self.mount_margin)


class _CgHeightSchema(ConfigModel):
    """The schema of :class:`CgHeightSettings` (``[monitor.cg_height_estimate]``)."""

    min_updates: int = Field(ge=1)
    min_height: float = _in(0.0, 5.0)
    max_height: float = _in(0.0, 5.0)
    rebuild_step: float = _in(0.0, 1.0)
    mount_margin: float = _in(0.0, 1.0)
    combine: bool
    roll_stiffness_std: float = _in(0.0, 0.5, lo_closed=True)
    payload_height: float = _in(0.0, 2.0, lo_closed=True)
    model_std: float = _in(0.0, 0.5, lo_closed=True)
    pitch: bool
    pitch_model_std: float = _in(0.0, 0.5, lo_closed=True)
    member_std_floor: float = _in(0.0, 0.5, lo_closed=True)
    mass: bool
    mass_min_updates: int = Field(ge=1)
    margin_sigmas: float = _in(0.0, 5.0, lo_closed=True)

    @field_validator("max_height")
    @classmethod
    def _above_min(cls, value: float, info: ValidationInfo) -> float:
        low = info.data.get("min_height")
        if low is not None and value <= low:
            raise ValueError(f"must exceed min_height, got {value!r} <= {low!r}")
        return value


@dataclass(frozen=True)
class HealthSettings:
    """Sensor health checks (``MonitorSettings.health``; ``stuck_samples`` is top-level).

    Parameters
    ----------
    ranges : Mapping
        Channel (``SENSORS``) to its physical (low, high) range in SI units (m/s, m/s^2,
        rad/s, m, rad); a reading outside is a fault. A channel left out keeps its default
        (``rollover.monitor.health.SENSOR_RANGE``).
    never_stuck : tuple of str
        Channels never flagged stuck (a held handwheel reads the same value).
    """

    ranges: Mapping = field(default_factory=lambda: Table(SENSOR_RANGE))
    never_stuck: tuple = NEVER_STUCK

    def __post_init__(self) -> None:
        _check(_HealthSchema, self, "monitor.health")
        # a channel left out keeps its default range
        merged = dict(SENSOR_RANGE)
        merged.update({name: (float(lo), float(hi)) for name, (lo, hi) in self.ranges.items()})
        object.__setattr__(self, "ranges", Table(merged))
        object.__setattr__(self, "never_stuck", tuple(self.never_stuck))


def _ordered(span: list[float]) -> list[float]:
    if not span[0] < span[1]:
        raise ValueError(f"must be [low, high] with low below high, got {span!r}")
    return span


# a channel's physical range: two finite numbers, low below high
_Span = Annotated[list[float], Field(min_length=2, max_length=2), AfterValidator(_ordered)]

# one optional key per channel: an unknown channel is an unknown key
_RangesSchema = create_model(
    "_RangesSchema",
    __base__=ConfigModel,
    __doc__="The schema of ``[monitor.health.ranges]``: channel = [low, high].",
    **{
        name: (_Span | None, Field(None, json_schema_extra={"allowed": "[low, high], two finite numbers"}))
        for name in SENSORS
    },
)


class _HealthSchema(ConfigModel):
    """The schema of :class:`HealthSettings` (``[monitor.health]``)."""

    ranges: _RangesSchema  # type: ignore[valid-type]
    never_stuck: list[Literal[SENSORS]] = Field(  # type: ignore[valid-type]
        json_schema_extra={"allowed": f"a list of channel names ({', '.join(SENSORS)})"}
    )


@dataclass(frozen=True)
class NoiseSettings:
    """The observer's Q, R and P0 as ``{name: sigma}`` (``MonitorSettings.noise``).

    Keys are the observer's state names (``process``, ``initial``) and measurement names
    (``measurement``): ``rollover.monitor.observer.FULL_CAR_STATES`` and
    ``FULL_CAR_MEASUREMENTS`` for the full-car EKF. A name left out keeps the estimator's
    default (``rollover.monitor.observer.default_noise``); an unknown name is refused with
    the known ones listed.

    Parameters
    ----------
    process : Mapping
        Process-noise sigma by state [state unit / sqrt(s)]; Q = diag(sigma^2) dt.
    measurement : Mapping
        Measurement-noise sigma by measurement [its unit: m/s, m/s^2, rad/s, m].
    initial : Mapping
        Initial standard deviation by state [state unit: m, m/s, rad, rad/s].
    """

    process: Mapping = field(default_factory=Table)
    measurement: Mapping = field(default_factory=Table)
    initial: Mapping = field(default_factory=Table)

    def __post_init__(self) -> None:
        # the names and sigmas depend on the observer: MonitorSettings checks them
        _check(_NoiseSchema, self, "monitor.noise")
        for which in NOISE_KINDS:
            object.__setattr__(self, which, Table(getattr(self, which)))

    def as_dict(self) -> dict[str, Mapping]:
        """The three mappings by kind.

        Returns
        -------
        dict
        """
        return {which: getattr(self, which) for which in NOISE_KINDS}


# a noise table's names and sigmas are the observer's: check_noise checks them
_Sigmas = Annotated[dict[str, Any], Field(json_schema_extra={"allowed": "a table of name = sigma"})]


class _NoiseSchema(ConfigModel):
    """The schema of :class:`NoiseSettings` (``[monitor.noise]``)."""

    process: _Sigmas
    measurement: _Sigmas
    initial: _Sigmas


NESTED = {
    "bank_estimate": BankSettings,
    "handwheel": HandwheelSettings,
    "driver_model": DriverModelSettings,
    "reachable": ReachableSettings,
    "cg_height_estimate": CgHeightSettings,
    "health": HealthSettings,
    "noise": NoiseSettings,
}


def _probability() -> Any:
    return _in(0.0, 1.0)


# a nested record in the [monitor] table: its own schema checks it
_Nested = Annotated[dict[str, Any], Field(json_schema_extra={"allowed": "a table"})]


class _MonitorSchema(ConfigModel):
    """The schema of :class:`MonitorSettings` (``[monitor]``; the nested tables: theirs)."""

    horizon: float = _in(0.0, 30.0)
    dt: float = _in(0.0, 0.05)
    method: Literal["heun", "rk4"]
    model: Literal["full", "yaw-roll"]
    observer: str = Field(json_schema_extra={"allowed": "an observer kind"})
    caution_probability: float = _probability()
    warning_probability: float = _probability()
    probability_gate_ltr: float = _probability()
    sigma_per_update: int = Field(ge=1, le=64)
    cg_height_std: float = _in(0.0, 1.0)
    mass_std: float = _in(0.0, 0.5, lo_closed=True)
    roll_stiffness_std: float = _in(0.0, 0.5, lo_closed=True)
    friction_std: float = _in(0.0, 0.5, lo_closed=True)
    roll_std_floor: float = _in(0.0, 0.5, lo_closed=True)
    roll_rate_std_floor: float = _in(0.0, 1.0, lo_closed=True)
    lateral_velocity_std_floor: float = _in(0.0, 5.0, lo_closed=True)
    continuations: bool
    reachable_caution: bool
    steer_extrapolation: float = Field(ge=0.0, json_schema_extra={"allowed": "a number in [0, horizon]"})
    bank: Annotated[
        Literal["estimate", "none"] | Annotated[float, Field(gt=-1.0, lt=1.0)],
        Field(json_schema_extra={"allowed": "'estimate', 'none' or an angle below 1 rad"}),
    ]
    bank_time_constant: float = _in(0.0, 100.0)
    cg_height_online: bool
    stuck_samples: int = Field(ge=2)
    max_gap: float = _in(0.0, 60.0)
    record: int = Field(ge=0)
    # the latch: 0 is allowed (off), a negative time is a slip
    alert_hold: float = _in(0.0, 60.0, lo_closed=True)
    alert_lift_margin: float = _in(0.0, 60.0, lo_closed=True)
    # a margin of half the load transfer would call a lift at |LTR| 0.5: a slip
    lift_margin: float = _in(0.0, 0.5, lo_closed=True)
    grip_estimate: bool
    bank_estimate: _Nested
    handwheel: _Nested
    driver_model: _Nested
    reachable: _Nested
    cg_height_estimate: _Nested
    health: _Nested
    noise: _Nested

    @field_validator("observer")
    @classmethod
    def _registered(cls, value: str) -> str:
        # the registry, not a fixed list: a test or a plug-in may add a kind
        if value not in OBSERVER_KINDS:
            raise ValueError(f"must be one of {', '.join(OBSERVER_KINDS)}, got {value!r}")
        return value

    @field_validator("steer_extrapolation")
    @classmethod
    def _within_horizon(cls, value: float, info: ValidationInfo) -> float:
        horizon = info.data.get("horizon")
        if horizon is not None and value > horizon:
            raise ValueError(f"must be a number in [0, horizon], got {value!r}")
        return value


# each nested record's schema
_SCHEMAS: dict[type, type[ConfigModel]] = {
    BankSettings: _BankSchema,
    HandwheelSettings: _HandwheelSchema,
    DriverModelSettings: _DriverModelSchema,
    ReachableSettings: _ReachableSchema,
    CgHeightSettings: _CgHeightSchema,
    HealthSettings: _HealthSchema,
    NoiseSettings: _NoiseSchema,
}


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
        yaw-roll model of thesis 4.1 (any kind registered in
        ``rollover.monitor.observer.OBSERVER_KINDS``).
    caution_probability : float
        Probability of two-wheel lift within the horizon that raises a caution (a different
        quantity from the warning's: it may exceed ``warning_probability``).
    warning_probability : float
        Probability of rollover within the horizon that raises a warning.
    probability_gate_ltr : float
        Peak predicted |LTR| (over the nominal continuations) above which the ensemble
        runs; below it both probabilities are 0.
    sigma_per_update : int
        Ensemble (member, continuation) pairs refreshed a sample (all when the gate opens).
    cg_height_std : float
        Prior standard deviation of the CG height [m]: a roof load of 10 % of the mass
        0.6 m above the CG lifts it 5.5 cm, and the CG itself is known to a few cm.
    mass_std : float
        Prior relative standard deviation of the mass (payload; +-10 % uniform is 5.8 %).
    roll_stiffness_std : float
        Prior relative standard deviation of the roll stiffness (worn springs and bushes,
        other bars: +-20 % uniform is 11.5 %); 0 (the default) leaves the axis out: on the
        tuning set 0.1 widened the spread (sqrt(6) sigma points) and lowered both the
        rollover detection and the nuisance figures (tools/analysis/tune_monitor.py).
    friction_std : float
        Prior standard deviation of the road friction factor (1 = nominal): 0.09, the spread
        of a factor anywhere between 0.8 (worn, wet) and 1.1 (0.3 / sqrt(12)). Its members
        set the predictor's road friction row (``rollover.physics.road.ROAD_FRICTION``).
    roll_std_floor, roll_rate_std_floor, lateral_velocity_std_floor : float
        Floors added to the estimate's standard deviations in the ensemble [rad, rad/s,
        m/s]; 0 by default: the spread is the EKF's covariance and the parameter priors.
    continuations : bool
        Weight the driver model's handwheel continuations (hold, return, reversal) into the
        probabilities; off: the handwheel is held (the thesis's predictor).
    reachable_caution : bool
        Raise a caution when the reachable-set bound lifts within ``reachable.horizon``.
    steer_extrapolation : float
        The predicted handwheel continues at its current rate this long [s], then holds;
        0 holds the angle (the thesis's predictor).
    bank : str or float
        ``"estimate"`` (online estimate), ``"none"`` (flat, the thesis's Case IV) or a known
        bank [rad].
    bank_time_constant : float
        Low-pass time constant of the bank estimate [s].
    cg_height_online : bool
        Feed the online CG-height estimate (the log estimator's RLS on the suspension roll,
        combined with the pitch and, given the torques, the mass; docs/estimation.md) and its
        sigma to the predictors and the ensemble's CG members (``cg_height_estimate``). On by
        default: on the mismatch battery after a lead-in it beats the fixed vehicle file
        (docs/estimation.md); until its estimate is in, the predictors take the file's CG.
    stuck_samples : int
        Identical consecutive readings that mark a sensor stuck.
    max_gap : float
        Sample gap [s] above which the observer restarts from the measurements.
    record : int
        Statuses kept in the black box, the most recent ones (100 000: about 17 minutes at
        100 Hz in about 50 MB); 0 keeps none. ``drain()`` empties it for writing in chunks,
        as ``rollover run`` does, so a long log needs no more.
    alert_hold : float
        Latch [s]: once raised, an alert holds until its raw condition has been clear this
        long, or until the lift its last raw sample predicted has passed by
        ``alert_lift_margin``, whichever is later; a higher tier escalates at once
        (``MonitorStatus.raw_level`` keeps the unlatched level). 0.5 s, argued in
        docs/evaluation.md: a steering reversal (a fishhook's, an evasive lane change's)
        takes the load transfer through zero on its way to the other side, and the raw
        alert lapses in that lull (0.22 s on the sample log, before the lift it predicted);
        at the NHTSA robot's 720 deg/s a reversal of 180 to 270 deg of handwheel takes 0.25
        to 0.4 s, and the roll follows it by its own lag. The latch never moves a first
        alert (the lead times, detection and nuisance-run figures stay), only how long an
        alert lasts. 0 turns latching off (``alert_lift_margin`` too).
    lift_margin : float
        Model-structure margin m on the predicted lift: a prediction counts as lifting once
        its |LTR| reaches 1 - m (besides both tires of a side leaving the road), for the
        caution tier (the ensemble's probability of lift, the held-input prediction's time to
        lift, the reachable-set bound); the warning tier stays on the rollover. Another truth
        family (CommonRoad's multibody model) lifts where our model's |LTR| is still short of 1.
        Calibrated at 0.05: the 90th percentile of 1 - |LTR_ours| at that truth's lift over
        the tuning vehicle's 16 tip-ups (CommonRoad vehicle 1; 0.045, rounded up), never on the
        check vehicles; with it the check vehicles' tip-ups alerted before the lift are 43 of 43
        (42 without), the lead share median 0.77 (0.73), nuisance 0 of 18 (docs/evaluation.md).
        0 (the default, the tires alone): at 0.05 the caution comes in a fishhook's first steer
        and names that side where the lift comes after the countersteer on the other (our
        family's first-alert side 3 of 10 against 6 of 10; the bundled sample's alerts name the
        left side from 1.19 s, the lift is on the right), which the lift side's contract
        (tests/test_monitor_latch.py) does not allow; see docs/evaluation.md.
    grip_estimate : bool
        Lower the predictors' road friction to the grip the car shows (:mod:`.grip`: achieved
        lateral acceleration saturating below the model's linear demand while the load
        transfer is clear of the lift), never above the vehicle file's. Off by default.
    alert_lift_margin : float
        The latched alert holds until the predicted lift (the earliest of the held-input
        prediction's, the reachable-set bound's and the ensemble's lifting members') has
        passed by this much [s]: 0.2 s, about the timing error of a lift predicted a second
        ahead (the driver's next input is unknown), so that an alert lapses only once the
        lift it named is clearly not coming.
    bank_estimate : BankSettings
        The online bank estimate's steady-state limits, gate and bound.
    handwheel : HandwheelSettings
        The handwheel rate's low-pass and hold.
    driver_model : DriverModelSettings
        The driver model that weights the continuations.
    reachable : ReachableSettings
        The reachable-set bound's steering bounds and family.
    cg_height_estimate : CgHeightSettings
        Bounds and gates of the CG heights the predictors take.
    health : HealthSettings
        Physical ranges of the channels and those never flagged stuck.
    noise : NoiseSettings
        The observer's Q, R and P0 sigmas by state and measurement name.
    """

    horizon: float = 2.0
    dt: float = 0.01
    method: str = "heun"
    model: str = "full"
    observer: str = "full"
    caution_probability: float = 0.5
    warning_probability: float = 0.3
    probability_gate_ltr: float = 0.7
    sigma_per_update: int = 2
    cg_height_std: float = 0.05
    mass_std: float = 0.06
    roll_stiffness_std: float = 0.0
    friction_std: float = 0.09
    roll_std_floor: float = 0.0
    roll_rate_std_floor: float = 0.0
    lateral_velocity_std_floor: float = 0.0
    continuations: bool = True
    reachable_caution: bool = True
    steer_extrapolation: float = 0.0
    bank: str | float = "estimate"
    bank_time_constant: float = 1.0
    cg_height_online: bool = True
    stuck_samples: int = 50
    max_gap: float = 0.5
    record: int = 100_000
    alert_hold: float = 0.5
    alert_lift_margin: float = 0.2
    lift_margin: float = 0.0
    grip_estimate: bool = False
    bank_estimate: BankSettings = field(default_factory=BankSettings)
    handwheel: HandwheelSettings = field(default_factory=HandwheelSettings)
    driver_model: DriverModelSettings = field(default_factory=DriverModelSettings)
    reachable: ReachableSettings = field(default_factory=ReachableSettings)
    cg_height_estimate: CgHeightSettings = field(default_factory=CgHeightSettings)
    health: HealthSettings = field(default_factory=HealthSettings)
    noise: NoiseSettings = field(default_factory=NoiseSettings)

    def __post_init__(self) -> None:
        _check(_MonitorSchema, self, "monitor")
        if self.friction_std > 0 and not hasattr(road_module, "ROAD_FRICTION"):
            # hook for the road friction (issue 11): used once rollover.physics.road has the row
            raise MonitorError(
                "friction_std needs the road table's friction row (rollover.physics.road.ROAD_FRICTION),"
                " which this version does not have; leave friction_std at 0"
            )
        for name, cls in NESTED.items():
            record = _record_from(cls, _SCHEMAS[cls], f"monitor.{name}", getattr(self, name))
            object.__setattr__(self, name, record)
        check_noise(self.observer, self.noise.as_dict())

    @classmethod
    def from_dict(cls, data: Mapping) -> MonitorSettings:
        """Settings from a mapping (a TOML table), naming unknown keys.

        Parameters
        ----------
        data : Mapping
            Field name to value; the nested records (``bank_estimate``, ``handwheel``,
            ``cg_height_estimate``, ``health``, ``noise``) as sub-tables.

        Returns
        -------
        MonitorSettings
        """
        return _record_from(cls, _MonitorSchema, "monitor", data)

    def to_dict(self) -> dict:
        """The settings as a TOML-writable table (``from_dict`` reads it back).

        Returns
        -------
        dict
        """
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}
