"""The monitor itself: one call a sample, a status back, every status recorded.

:class:`RolloverMonitor` coordinates the concerns, each in its own module: the readings'
health (:mod:`.health`), the handwheel (:mod:`.inputs`), the road bank (:mod:`.road_bank`),
the observer (:mod:`.observer`), the online CG height (:mod:`.cg_height`), the driver's
handwheel continuations (:mod:`.driver_model`), the prediction ensemble (:mod:`.ensemble`),
the reachable-set bound (:mod:`.reachable`) and the black box (:mod:`.blackbox`).

Levels (raw: one sample's predictions): ``caution`` when the probability of two-wheel lift
within the horizon reaches ``caution_probability`` or (``reachable_caution``) the
reachable-set bound lifts within ``reachable.horizon``; ``warning`` when the probability of
rollover within the horizon reaches ``warning_probability``. With online CG and
``cg_height_estimate.margin_sigmas`` the levels are decided at the CG's upper quantile and
the probabilities reported at its posterior mean
(:attr:`RolloverMonitor.decision_probability` holds the deciding one).

Latch (:meth:`RolloverMonitor._latch`): a raised alert holds while its raw condition has
been clear less than ``alert_hold``, or until the lift its last raw sample predicted has
passed by ``alert_lift_margin``, whichever is later; a higher tier escalates at once; a
raw warning also holds the caution. ``MonitorStatus.raw_level`` keeps the unlatched level.

Lift side: the side of the alert's predicted lift: the held-input prediction's LTR sign at
its lift where it lifts within the horizon; else the probability-weighted vote of the
ensemble's lifting (member, continuation) pairs; else the held-input prediction's LTR at its
peak. A held alert keeps the side of its last raw sample.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import pandas as pd

from ..estimation import signals as S
from ..estimation.bank import BankEstimator
from ..physics import params as P
from ..sim.fast_predictor import FastPredictor
from ..vehicle.record import Vehicle
from .blackbox import BlackBox
from .cg_height import CgHeightTracker
from .cg_height_posterior import CgHeightPrior
from .driver_model import DriverModel
from .ensemble import Ensemble, trajectory_side
from .grip import GripEstimate, GripReference
from .health import SensorHealth
from .inputs import HandwheelTracker, measurement_vector, torques
from .observer import Observer, make_observer
from .reachable import ReachableSet
from .road_bank import BankTracker
from .settings import MonitorSettings
from .status import CAUTION, NONE, WARNING, AlertLevel, MonitorError, MonitorStatus, side_of


class RolloverMonitor:
    """Streaming rollover monitor with a black box.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    settings : MonitorSettings, optional
        Thresholds and options.
    cg_height_prior : CgHeightPrior or tuple of float, optional
        With ``cg_height_online``: the CG-height estimate of the drive so far (a monitor that
        starts in the middle of a drive, e.g. after :meth:`observe` over the drive's log on
        another monitor and its :attr:`cg_height_prior`), or a ``(cg_height, sigma)`` pair in
        m: the regression's estimate (what steady roll identifies at the file's mass and
        stiffness). The predictors take it from the first sample (with
        ``cg_height_estimate.combine``, its combination with the CG, mass and roll-stiffness
        priors) and the online estimate continues from it. Without ``cg_height_online`` it is
        ignored: the predictors take the vehicle file's CG height.

    Examples
    --------
    >>> from rollover import load_vehicle
    >>> monitor = RolloverMonitor(load_vehicle("thesis"))
    >>> status = monitor.update(0.0, {"vx": 25.0, "ay": 0.0, "yaw_rate": 0.0, "roll_rate": 0.0})
    >>> status.level
    <AlertLevel.NONE: 0>
    >>> status.level == "none", str(status.level), status.lift_side
    (True, 'none', 'none')
    """

    def __init__(
        self,
        vehicle: Vehicle,
        settings: MonitorSettings | None = None,
        cg_height_prior: CgHeightPrior | tuple[float, float] | None = None,
    ):
        self.vehicle = vehicle
        self.settings = settings or MonitorSettings()
        s = self.settings
        self.p = P.pack(vehicle)
        self.observer: Observer = self._new_observer()
        self.bank_tracker = BankTracker(s)
        self.health = SensorHealth(s.stuck_samples, s.health.ranges, s.health.never_stuck)
        self.handwheel_tracker = HandwheelTracker(s.handwheel.rate_time_constant, s.handwheel.hold_after)
        prior = CgHeightPrior.coerce(cg_height_prior)
        self.cg_tracker = (
            CgHeightTracker(vehicle, s.cg_height_estimate, prior, s.cg_height_std, s.mass_std)
            if s.cg_height_online
            else None
        )
        self.ensemble = Ensemble(vehicle, s, vehicle.body.cg_height)
        # the grip the car shows lowers the predictors' friction (never above the file's)
        self.grip = GripEstimate(GripReference.of(vehicle)) if s.grip_estimate else None
        # with a CG margin: the ensemble at the posterior mean, for the reported probabilities
        self.calibration: Ensemble | None = None
        self.decision_probability = self.decision_probability_lift = 0.0
        # the posterior CG the predictors were last built on (the tracker's rebuild test)
        self._cg_current = vehicle.body.cg_height
        if self.cg_tracker is not None and self.cg_tracker.ready:
            # the drive so far already knows the CG: the predictors take it from the start
            post = self.cg_tracker.posterior
            self.cg_tracker.sigma = post.sigma
            self._take_estimate(post)
            self._cg_current = post.cg_height
        self.driver_model = DriverModel(s.driver_model)
        self.reachable = ReachableSet(s.reachable)
        self.box = BlackBox(s.record)
        self.t_last: float | None = None
        self.fan: dict | None = None
        self._status: MonitorStatus | None = None
        self._cg_posterior = None
        self._cg_stale = False
        # the latch: per tier, the time of its last raw sample and the lift that sample
        # predicted (absolute) [s]; the side of the last raw alert
        self._raw_at = {CAUTION: -math.inf, WARNING: -math.inf}
        self._lift_at = {CAUTION: -math.inf, WARNING: -math.inf}
        self._alert_side = 0.0

    def _new_observer(self) -> Observer:
        return make_observer(self.settings.observer, self.vehicle, self.p, self.settings.noise.as_dict())

    # -- what other modules read ----------------------------------------------------------------
    @property
    def status(self) -> MonitorStatus | None:
        """The latest status (None before the first sample)."""
        return self._status

    @property
    def predictor(self) -> FastPredictor:
        """The nominal predictor; after a sample it holds that sample's prediction."""
        return self.ensemble.nominal

    @property
    def cg_height(self) -> float:
        """The CG height the predictors take [m]."""
        return self.ensemble.cg_height

    @property
    def cg_height_prior(self) -> CgHeightPrior | None:
        """The online CG-height estimate so far, to hand to a monitor that continues the drive
        (None without ``cg_height_online``)."""
        return None if self.cg_tracker is None else self.cg_tracker.prior()

    @property
    def bank_estimator(self) -> BankEstimator:
        """The online road-bank estimator."""
        return self.bank_tracker.estimator

    @property
    def handwheel(self) -> float:
        """The handwheel angle the predictor takes [rad]."""
        return self.handwheel_tracker.angle

    @property
    def handwheel_rate(self) -> float:
        """The low-passed handwheel rate [rad/s]."""
        return self.handwheel_tracker.rate

    @property
    def records(self):
        """The black box's statuses, oldest first."""
        return self.box.records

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
            Inputs known to the system: ``handwheel`` [rad] (overrides the reading), and the
            total ``drive_torque`` and ``brake_torque`` at the wheels [N m] (a CAN bus's;
            with online CG the mass regression's, ``cg_height_estimate.mass``).

        Returns
        -------
        MonitorStatus
        """
        z_used, healthy, dropout, bank = self._estimate(t, measurements, inputs, rebuild=True)
        s = self.settings
        obs = self.observer
        x_full = obs.full_state(z_used)
        pred = self.predictor
        inputs_now = self._inputs(bank)
        ttr, t_lift, peak_ltr = pred.predict(x_full, *inputs_now)
        ltr_now = float(pred.ltr[0])
        hw = self.handwheel_tracker
        if self.grip is not None:
            self._follow_grip(t, z_used, hw.angle, ltr_now)
        self.driver_model.step(t, hw.angle, hw.rate)
        continuations = None
        gate_ltr = peak_ltr
        if s.continuations:
            continuations = self.driver_model.continuations(t, hw.angle)
            gate_ltr = self._reversal_gate_ltr(continuations, x_full, bank, peak_ltr)
        probability = self.ensemble.probability(obs, x_full, inputs_now, gate_ltr, continuations)
        probability_lift = self.ensemble.probability_lift
        # what decided the level (with a CG margin: at the CG's upper quantile)
        self.decision_probability, self.decision_probability_lift = probability, probability_lift
        reported, reported_lift = probability, probability_lift
        if self.calibration is not None:
            # the levels are decided at the CG's upper quantile; the probabilities are reported
            # at the posterior mean, so that they stay calibrated
            cal = self.calibration
            reported = cal.probability(obs, x_full, inputs_now, gate_ltr, continuations)
            reported_lift = cal.probability_lift
        reach = math.inf
        if s.reachable_caution:
            reach = self._reachable_lift(t, x_full, hw.angle, bank, t_lift, peak_ltr)
        raw = NONE
        if probability >= s.warning_probability:
            raw = WARNING
        elif probability_lift >= s.caution_probability or reach <= s.reachable.horizon:
            raw = CAUTION
        if raw > NONE:
            self._note_alert_side(pred, t_lift)
        lift_in = min(t_lift, reach, self.ensemble.earliest_lift())
        level = self._latch(float(t), raw, lift_in)
        if level == WARNING and self.fan is None:
            self.fan = self.ensemble.fan(t, obs, x_full, inputs_now)
        status = MonitorStatus(
            t=float(t),
            roll=obs.roll,
            roll_rate=obs.roll_rate,
            lateral_acceleration=float(obs.lateral_acceleration),
            ltr=ltr_now,
            ttr=ttr,
            time_to_lift=t_lift,
            peak_ltr=peak_ltr,
            probability=reported,
            probability_lift=reported_lift,
            reachable_time_to_lift=reach,
            level=level,
            bank=bank,
            cg_height=self.cg_height,
            healthy=tuple(bool(h) for h in healthy),
            dropout=bool(dropout),
            raw_level=raw,
            lift_side=side_of(self._alert_side) if level > NONE else "none",
        )
        self.box.record(status)
        self._status = status
        return status

    def _follow_grip(self, t: float, z_used: np.ndarray, handwheel: float, ltr_now: float) -> None:
        """Step the grip estimate; the predictors take a new friction factor from the next
        sample on (this one's prediction is made); a move below 1 % of the factor keeps them as
        they are."""
        factor = self.grip.step(t, z_used[S.VX], z_used[S.AY], z_used[S.YAW_RATE], handwheel, ltr_now)
        if abs(factor - self.ensemble.friction) > 0.01:
            self.ensemble.set_friction(factor)
            if self.calibration is not None:
                self.calibration.set_friction(factor)

    def _reversal_gate_ltr(self, continuations, x_full: np.ndarray, bank: float, peak_ltr: float) -> float:
        """The peak |LTR| that gates the ensemble: the held input's, or the nominal reversal's
        where that is higher (the gate also opens on it: the held input may not come near)."""
        reverse = [c for c in continuations if c.name == "reverse"]
        if reverse and peak_ltr < self.settings.probability_gate_ltr:
            r = reverse[0]
            _, _, peak_rev = self.ensemble.members_predictor.predict_profile(x_full, r.times, r.angles, bank)
            return max(peak_ltr, peak_rev)
        return peak_ltr

    def _reachable_lift(
        self, t: float, x_full: np.ndarray, handwheel: float, bank: float, t_lift: float, peak_ltr: float
    ) -> float:
        """The reachable-set bound's earliest lift [s] (inf: none within its horizon)."""
        dm = self.driver_model
        return self.reachable.step(
            t,
            self.ensemble.batch,
            x_full,
            handwheel,
            bank,
            dm.peak_angle,
            dm.peak_rate,
            t_lift,
            peak_ltr,
        )

    def _note_alert_side(self, pred, t_lift: float) -> None:
        """The side of the lift this sample predicts (``pred`` still holds the nominal
        trajectory): the held-input prediction's where it lifts (the lift ``time_to_lift``
        names; in a J-turn the reversal members would vote for the far side), else the lifting
        pairs' vote (a fishhook's first steer: the reversal carries the lift), else the
        held-input prediction's lean."""
        vote = 0.0 if math.isfinite(t_lift) else self.ensemble.lift_side()
        self._alert_side = vote if vote != 0.0 else trajectory_side(pred, t_lift)

    def _latch(self, t: float, raw: AlertLevel, lift_in: float) -> AlertLevel:
        """The latched level: the raw one, or a tier still held.

        A tier holds while its raw condition has been clear less than ``alert_hold``, or
        until the lift its last raw sample predicted (``lift_in`` from it) has passed by
        ``alert_lift_margin``, whichever is later. A raw warning refreshes the caution
        too (a warning's lift is a caution's), so a lapsing warning does not leave a caution
        behind it. ``alert_hold = 0`` returns the raw level.
        """
        s = self.settings
        if s.alert_hold <= 0.0:
            return raw
        for tier in (CAUTION, WARNING):
            if raw >= tier:
                self._raw_at[tier] = t
                self._lift_at[tier] = t + lift_in if math.isfinite(lift_in) else -math.inf
        level = raw
        for tier in (WARNING, CAUTION):
            if level >= tier:
                break
            until = max(self._raw_at[tier] + s.alert_hold, self._lift_at[tier] + s.alert_lift_margin)
            if t < until:
                level = tier
        return level

    def observe(self, t: float, measurements, inputs: Mapping | None = None) -> None:
        """Take one sample into the estimators only (observer, road bank, online CG height), no prediction.

        For a drive before the stretch the monitor is to judge: its log runs through here at
        a fraction of :meth:`update`'s cost and :attr:`cg_height_prior` hands the CG-height
        estimate on. The predictors are not rebuilt; nothing is recorded.

        Parameters
        ----------
        t : float
            Time [s]; must increase from sample to sample.
        measurements : Mapping or array_like
            Readings, as :meth:`update` takes them.
        inputs : Mapping, optional
            Driver inputs, as :meth:`update` takes them.
        """
        self._estimate(t, measurements, inputs, rebuild=False)

    def _estimate(self, t: float, measurements, inputs: Mapping | None, rebuild: bool):
        """Health, handwheel, bank, observer and online CG height of one sample."""
        if not math.isfinite(t):
            raise MonitorError(f"time must be finite, got {t!r}")
        if self.t_last is not None and not t > self.t_last:
            raise MonitorError(f"time must increase: {t!r} after {self.t_last!r}")
        s = self.settings
        z = measurement_vector(measurements, inputs)
        healthy = self.health.check(z)
        z_used = np.where(healthy, z, np.nan)
        dropout = self.t_last is not None and t - self.t_last > s.max_gap
        if dropout:  # restart the observer from the measurements, keep the bank and CG
            self.observer = self._new_observer()
        self.t_last = t
        z_used[S.HANDWHEEL] = self.handwheel_tracker.step(t, z[S.HANDWHEEL], bool(healthy[S.HANDWHEEL]))

        bank = self.bank_tracker.step(t, z_used, self.observer)
        obs = self.observer
        obs.step(t, z_used, bank)
        if not obs.finite:
            # never let a non-finite estimate through: restart and flag the sample
            self.observer = obs = self._new_observer()
            obs.step(t, z_used, bank)
            dropout = True
        if self.cg_tracker is not None:
            estimate = self.cg_tracker.step(t, obs, self._cg_current, z_used, bank, torques(inputs))
            if estimate is not None:
                self._cg_current = estimate.cg_height
                self._cg_posterior = estimate
                self._cg_stale = True
            if rebuild and self._cg_stale:
                # the predictors and the CG members take the estimate and its sigma, and the
                # mass and stiffness that go with it (also one that moved during observe())
                self._take_estimate(self._cg_posterior)
                self._cg_stale = False
        return z_used, healthy, dropout, bank

    def _take_estimate(self, post) -> None:
        """Rebuild the predictors on an online estimate: the CG height plus the margin of
        ``margin_sigmas`` posterior sigmas (within the tracker's bounds), the CG members
        spread over the sigma (at least ``member_std_floor``), the mass and roll stiffness;
        with a margin also the ensemble at the posterior mean that reports the probabilities."""
        c = self.settings.cg_height_estimate
        height = min(post.cg_height + c.margin_sigmas * post.sigma, c.max_height)
        spread = max(post.sigma, c.member_std_floor)
        self.ensemble.rebuild(height, spread, post.mass_factor, post.roll_stiffness_factor)
        if height == post.cg_height:
            self.calibration = None
            return
        if self.calibration is None:
            self.calibration = Ensemble(self.vehicle, self.settings, post.cg_height)
        self.calibration.rebuild(post.cg_height, spread, post.mass_factor, post.roll_stiffness_factor)
        self.calibration.set_friction(self.ensemble.friction)

    def _inputs(self, bank: float) -> tuple[float, float, float, float]:
        """The predictor's driver inputs: handwheel, bank, handwheel rate, extrapolation."""
        hw = self.handwheel_tracker
        return hw.angle, bank, hw.rate, self.settings.steer_extrapolation

    # -- black box ----------------------------------------------------------------------------
    def black_box(self) -> pd.DataFrame:
        """The recorded statuses as a table (``status_table`` columns).

        Returns
        -------
        pandas.DataFrame
        """
        return self.box.table()

    def drain(self) -> pd.DataFrame:
        """The recorded statuses as a table, emptying the black box (for chunked writing).

        Returns
        -------
        pandas.DataFrame
        """
        return self.box.drain()
