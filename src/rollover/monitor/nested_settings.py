"""The nested records of the monitor's settings, one a ``[monitor.*]`` sub-table.

The road-bank estimate (:class:`BankSettings`, ``[monitor.bank_estimate]``), the handwheel rate
(:class:`HandwheelSettings`), the driver model (:class:`DriverModelSettings`), the reachable-set
bound (:class:`ReachableSettings`), the online CG height (:class:`CgHeightSettings`,
``[monitor.cg_height_estimate]``), the sensor health checks (:class:`HealthSettings`) and the
observer's noise (:class:`NoiseSettings`), each with the schema it is validated against.
:class:`rollover.monitor.settings.MonitorSettings` holds them (:data:`NESTED`); import them from
:mod:`rollover.monitor.settings`, the settings' entry point.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Field, ValidationInfo, create_model, field_validator, model_validator

from ..config import ConfigModel
from ..vehicle.record import Vehicle
from .health import NEVER_STUCK, SENSOR_RANGE
from .observer import NOISE_KINDS
from .settings_toml import Table, _check, _in
from .status import SENSORS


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
