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

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationInfo, field_validator

from ..config import ConfigModel
from ..physics import road as road_module
from .nested_settings import (
    _SCHEMAS,
    NESTED,
    BankSettings,
    CgHeightSettings,
    DriverModelSettings,
    HandwheelSettings,
    HealthSettings,
    NoiseSettings,
    ReachableSettings,
)
from .observer import OBSERVER_KINDS, check_noise
from .settings_toml import Table, _check, _in, _plain, _record_from
from .status import MonitorError

# the settings' entry point: the nested records and the table type import from here too
__all__ = [
    "NESTED",
    "BankSettings",
    "CgHeightSettings",
    "DriverModelSettings",
    "HandwheelSettings",
    "HealthSettings",
    "MonitorSettings",
    "NoiseSettings",
    "ReachableSettings",
    "Table",
]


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
