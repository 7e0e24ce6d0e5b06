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

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields

from .. import road as road_module
from ..vehicle import Vehicle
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


def _number(where: str, value, lo: float = 0.0, hi: float = math.inf, lo_closed: bool = False) -> None:
    """Refuse a value that is not a finite number in (lo, hi] ([lo, hi] if lo_closed)."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not (ok and (lo <= value if lo_closed else lo < value) and value <= hi):
        left = "[" if lo_closed else "("
        raise MonitorError(f"{where} must be in {left}{lo:g}, {hi:g}], got {value!r}")


def _integer(where: str, value, lo: int, hi: int | None = None) -> None:
    ok = (
        isinstance(value, int) and not isinstance(value, bool) and value >= lo and (hi is None or value <= hi)
    )
    if not ok:
        span = f"in {lo}..{hi}" if hi is not None else f">= {lo}"
        raise MonitorError(f"{where} must be an integer {span}, got {value!r}")


def _record_from(cls, where: str, data):
    """A nested record from a record or a mapping, naming unknown keys."""
    if isinstance(data, cls):
        return data
    if not isinstance(data, Mapping):
        raise MonitorError(f"{where} must be a table, got {data!r}")
    known = [f.name for f in fields(cls)]
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise MonitorError(f"unknown {where} setting(s): {', '.join(unknown)}; known: {', '.join(known)}")
    return cls(**dict(data))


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

    def __post_init__(self):
        w = "bank_estimate."
        _number(w + "max_roll_rate", self.max_roll_rate, hi=1.0)
        _number(w + "limit", self.limit, hi=math.pi / 2)
        _number(w + "max_step", self.max_step, hi=1.0)
        _number(w + "steady_time_constant", self.steady_time_constant, hi=10.0)
        _number(w + "steady_lateral_acceleration", self.steady_lateral_acceleration, hi=10.0)
        _number(w + "steady_yaw_acceleration", self.steady_yaw_acceleration, hi=10.0)
        _number(w + "steady_roll_rate", self.steady_roll_rate, hi=1.0)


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

    def __post_init__(self):
        _number("handwheel.rate_time_constant", self.rate_time_constant, hi=1.0)
        _number("handwheel.hold_after", self.hold_after, hi=10.0)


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

    def __post_init__(self):
        w = "driver_model."
        _number(w + "fast_rate", self.fast_rate, hi=100.0)
        _number(w + "large_steer", self.large_steer, hi=20.0)
        _number(w + "memory", self.memory, hi=60.0)
        _number(w + "reverse_weight", self.reverse_weight, hi=1.0, lo_closed=True)
        _number(w + "centre_weight", self.centre_weight, hi=1.0, lo_closed=True)
        if self.reverse_weight + self.centre_weight > 1.0:
            raise MonitorError("driver_model.reverse_weight + centre_weight must not exceed 1")
        _number(w + "reversal_dwell", self.reversal_dwell, hi=10.0, lo_closed=True)
        _number(w + "min_rate", self.min_rate, hi=100.0)
        _number(w + "min_weight", self.min_weight, hi=1.0, lo_closed=True)
        _number(w + "same_angle", self.same_angle, hi=1.0, lo_closed=True)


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

    def __post_init__(self):
        w = "reachable."
        _number(w + "horizon", self.horizon, hi=30.0)
        _number(w + "rate", self.rate, hi=100.0)
        if isinstance(self.angle, str):
            if self.angle != "seen":
                raise MonitorError(f"reachable.angle must be 'seen' or an angle in rad, got {self.angle!r}")
        else:
            _number(w + "angle", self.angle, hi=20.0)
        _number(w + "angle_limit", self.angle_limit, hi=20.0)
        times = self.switch_times
        if isinstance(times, str) or not all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x >= 0
            for x in times
        ):
            raise MonitorError(f"reachable.switch_times must be a list of times >= 0 s, got {times!r}")
        object.__setattr__(self, "switch_times", tuple(float(x) for x in times))
        _integer(w + "per_update", self.per_update, 1, 64)
        _number(w + "gate_ltr", self.gate_ltr, hi=1.0, lo_closed=True)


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

    def __post_init__(self):
        _integer("cg_height_estimate.min_updates", self.min_updates, 1)
        _number("cg_height_estimate.min_height", self.min_height, hi=5.0)
        _number("cg_height_estimate.max_height", self.max_height, hi=5.0)
        if self.max_height <= self.min_height:
            raise MonitorError(
                f"cg_height_estimate.max_height must exceed min_height, got {self.max_height!r}"
                f" <= {self.min_height!r}"
            )
        _number("cg_height_estimate.rebuild_step", self.rebuild_step, hi=1.0)
        _number("cg_height_estimate.mount_margin", self.mount_margin, hi=1.0)
        if not isinstance(self.combine, bool):
            raise MonitorError(f"cg_height_estimate.combine must be true or false, got {self.combine!r}")
        _number("cg_height_estimate.roll_stiffness_std", self.roll_stiffness_std, hi=0.5, lo_closed=True)
        _number("cg_height_estimate.payload_height", self.payload_height, hi=2.0, lo_closed=True)
        _number("cg_height_estimate.model_std", self.model_std, hi=0.5, lo_closed=True)
        if not isinstance(self.pitch, bool):
            raise MonitorError(f"cg_height_estimate.pitch must be true or false, got {self.pitch!r}")
        _number("cg_height_estimate.pitch_model_std", self.pitch_model_std, hi=0.5, lo_closed=True)
        _number("cg_height_estimate.member_std_floor", self.member_std_floor, hi=0.5, lo_closed=True)
        if not isinstance(self.mass, bool):
            raise MonitorError(f"cg_height_estimate.mass must be true or false, got {self.mass!r}")
        _integer("cg_height_estimate.mass_min_updates", self.mass_min_updates, 1)
        _number("cg_height_estimate.margin_sigmas", self.margin_sigmas, hi=5.0, lo_closed=True)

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

    def __post_init__(self):
        if not isinstance(self.ranges, Mapping):
            raise MonitorError(f"health.ranges must be a table of channel = [low, high], got {self.ranges!r}")
        merged = dict(SENSOR_RANGE)
        for name, span in self.ranges.items():
            where = f"health.ranges.{name}"
            if name not in SENSORS:
                raise MonitorError(f"health.ranges: unknown channel {name!r}; known: {', '.join(SENSORS)}")
            if not (isinstance(span, (tuple, list)) and len(span) == 2):
                raise MonitorError(f"{where} must be [low, high], got {span!r}")
            lo, hi = span
            for v in (lo, hi):
                if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)):
                    raise MonitorError(f"{where} must be two finite numbers, got {span!r}")
            if not lo < hi:
                raise MonitorError(f"{where}: low must be below high, got {span!r}")
            merged[name] = (float(lo), float(hi))
        object.__setattr__(self, "ranges", Table(merged))
        if isinstance(self.never_stuck, str) or not all(isinstance(n, str) for n in self.never_stuck):
            raise MonitorError(
                f"health.never_stuck must be a list of channel names, got {self.never_stuck!r}"
            )
        unknown = [n for n in self.never_stuck if n not in SENSORS]
        if unknown:
            raise MonitorError(
                f"health.never_stuck: unknown channel(s) {', '.join(unknown)}; known: {', '.join(SENSORS)}"
            )
        object.__setattr__(self, "never_stuck", tuple(self.never_stuck))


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

    def __post_init__(self):
        for which in NOISE_KINDS:
            value = getattr(self, which)
            if not isinstance(value, Mapping):
                raise MonitorError(f"noise.{which} must be a table of name = sigma, got {value!r}")
            object.__setattr__(self, which, Table(value))

    def as_dict(self) -> dict[str, Mapping]:
        """The three mappings by kind.

        Returns
        -------
        dict
        """
        return {which: getattr(self, which) for which in NOISE_KINDS}


NESTED = {
    "bank_estimate": BankSettings,
    "handwheel": HandwheelSettings,
    "driver_model": DriverModelSettings,
    "reachable": ReachableSettings,
    "cg_height_estimate": CgHeightSettings,
    "health": HealthSettings,
    "noise": NoiseSettings,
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
        set the predictor's road friction row (``rollover.road.ROAD_FRICTION``).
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

    def __post_init__(self):
        def positive(name, hi=math.inf):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0 < v <= hi):
                raise MonitorError(f"{name} must be in (0, {hi:g}], got {v!r}")

        positive("horizon", 30.0)
        positive("dt", 0.05)
        positive("cg_height_std", 1.0)
        _number("mass_std", self.mass_std, hi=0.5, lo_closed=True)
        _number("roll_stiffness_std", self.roll_stiffness_std, hi=0.5, lo_closed=True)
        _number("friction_std", self.friction_std, hi=0.5, lo_closed=True)
        if self.friction_std > 0 and not hasattr(road_module, "ROAD_FRICTION"):
            # hook for the road friction (issue 11): used once rollover.road has the row
            raise MonitorError(
                "friction_std needs the road table's friction row (rollover.road.ROAD_FRICTION),"
                " which this version does not have; leave friction_std at 0"
            )
        _number("roll_std_floor", self.roll_std_floor, hi=0.5, lo_closed=True)
        _number("roll_rate_std_floor", self.roll_rate_std_floor, hi=1.0, lo_closed=True)
        _number("lateral_velocity_std_floor", self.lateral_velocity_std_floor, hi=5.0, lo_closed=True)
        for name in ("continuations", "reachable_caution", "cg_height_online"):
            if not isinstance(getattr(self, name), bool):
                raise MonitorError(f"{name} must be true or false, got {getattr(self, name)!r}")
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
        if self.method not in ("heun", "rk4"):
            raise MonitorError(f"method must be heun or rk4, got {self.method!r}")
        if self.observer not in OBSERVER_KINDS:
            raise MonitorError(f"observer must be one of {', '.join(OBSERVER_KINDS)}, got {self.observer!r}")
        if self.model not in ("full", "yaw-roll"):
            raise MonitorError(f"model must be full or yaw-roll, got {self.model!r}")
        if not (isinstance(self.sigma_per_update, int) and 1 <= self.sigma_per_update <= 64):
            raise MonitorError(f"sigma_per_update must be an integer in 1..64, got {self.sigma_per_update!r}")
        if not (isinstance(self.stuck_samples, int) and self.stuck_samples >= 2):
            raise MonitorError(f"stuck_samples must be an integer >= 2, got {self.stuck_samples!r}")
        # the latch: 0 is allowed (off), a negative time is a slip
        _number("alert_hold", self.alert_hold, hi=60.0, lo_closed=True)
        _number("alert_lift_margin", self.alert_lift_margin, hi=60.0, lo_closed=True)
        # a margin of half the load transfer would call a lift at |LTR| 0.5: a slip
        _number("lift_margin", self.lift_margin, hi=0.5, lo_closed=True)
        if not isinstance(self.grip_estimate, bool):
            raise MonitorError(f"grip_estimate must be true or false, got {self.grip_estimate!r}")
        if not (isinstance(self.record, int) and self.record >= 0):
            raise MonitorError(f"record must be a non-negative integer, got {self.record!r}")
        if isinstance(self.bank, str):
            if self.bank not in ("estimate", "none"):
                raise MonitorError(f"bank must be 'estimate', 'none' or an angle in rad, got {self.bank!r}")
        elif not (isinstance(self.bank, (int, float)) and math.isfinite(self.bank) and abs(self.bank) < 1.0):
            raise MonitorError(f"bank must be 'estimate', 'none' or an angle below 1 rad, got {self.bank!r}")
        for name, cls in NESTED.items():
            object.__setattr__(self, name, _record_from(cls, name, getattr(self, name)))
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
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise MonitorError(
                f"unknown monitor setting(s): {', '.join(unknown)}; known: {', '.join(sorted(known))}"
            )
        return cls(**dict(data))

    def to_dict(self) -> dict:
        """The settings as a TOML-writable table (``from_dict`` reads it back).

        Returns
        -------
        dict
        """
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}
