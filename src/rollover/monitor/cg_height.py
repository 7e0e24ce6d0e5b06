"""The online CG height the predictors take: the log estimator's RLS (docs/estimation.md) run
sample by sample in the monitor.

The roll comes from the suspension-deflection sensors where all four read (it holds in
transients); on a car without them, the kinematic roll of the IMU and the wheel speed
(:class:`rollover.estimation.roll_sources.ObserverRollTracker`, in quasi-steady cornering), never the
monitor's observer's roll, which is its model's, that of the file's CG height (fed it, the
regression read 0.704 m for a car at 0.800 m with a 1.5 cm sigma). The lateral acceleration is the
body accelerometer's with its gravity share removed. The estimate is the CG height above the
ground with a calibrated sigma.

With ``cg_height_estimate.pitch`` (the default) a second regression runs beside it: the pitch
under braking and acceleration (:class:`rollover.estimation.pitch.PitchCgHeight`), which reads
h mu^(1 - beta) without the roll stiffness (the anti-roll bars do not stiffen pitch), so that
the two together separate the CG height from the roll stiffness (errata R10). With
``cg_height_estimate.mass`` (the default) and the drive and brake torques among the monitor's
inputs (``RolloverMonitor.update(t, z, {"drive_torque": ..., "brake_torque": ...})``) a third
runs: the mass from the torques against the wheel-speed derivative
(:class:`rollover.estimation.mass.MassTracker`), which splits the pitch's m h into the two.

Told the file's mass and roll stiffness, steady roll identifies only the product
h (m / m_file) (k_file / k): a softer or heavier car looks like a higher CG. With
``cg_height_estimate.combine`` (the default) the regression's output is read as that product
and combined, with the pitch regression's, with the priors of the CG height, the mass and the
roll stiffness (:func:`rollover.monitor.cg_height_posterior.combine`); the predictors take the
posterior CG height, mass and stiffness, and the ensemble's CG members the posterior sigma
(:meth:`rollover.monitor.ensemble.Ensemble.rebuild`).

A monitor that starts in the middle of a drive takes the estimate of the drive so far as its
prior (:class:`rollover.monitor.cg_height_posterior.CgHeightPrior`,
``RolloverMonitor(..., cg_height_prior=...)``): the RLS starts from it with its variance, and
the estimate is used at once if the drive's updates passed the gate.
:meth:`CgHeightTracker.prior` hands the current estimate on.
"""

from __future__ import annotations

import math

import numpy as np

from ..estimation import signals as S
from ..estimation.cg_height import CgHeightEstimator, RlsSettings
from ..estimation.mass import MassTracker
from ..estimation.pitch import PitchCgHeight
from ..estimation.roll_moment import suspension_roll_gains
from ..estimation.roll_regression import cg_height_bounds, effective_roll_damping, roll_axis_height
from ..estimation.roll_sources import ObserverRollTracker
from ..models.roll_plane import RollPlaneParams
from ..units import GRAVITY
from ..vehicle.record import Vehicle
from .cg_height_posterior import CgHeightPosterior, CgHeightPrior, combine, pitch_geometry
from .nested_settings import CgHeightSettings
from .observer import Observer

_SUSPENSION = (S.SUSP_FL, S.SUSP_FR, S.SUSP_RR, S.SUSP_RL)


class CgHeightTracker:
    """The online CG-height estimate and its sigma, clamped, and whether the predictors need a rebuild.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (its nominal CG height, suspension geometry and mass).
    settings : CgHeightSettings
        Gate, bounds and rebuild step.
    prior : CgHeightPrior, optional
        The estimate of the drive so far (the regression's, as :meth:`prior` hands it on);
        the RLS starts from the vehicle file's CG height with a 10 cm sigma without it.
    cg_height_std : float
        Prior standard deviation of the vehicle's CG height [m] (the combination's).
    mass_std : float
        Prior relative standard deviation of the vehicle's mass [-] (the combination's).
    """

    def __init__(
        self,
        vehicle: Vehicle,
        settings: CgHeightSettings,
        prior: CgHeightPrior | None = None,
        cg_height_std: float = 0.05,
        mass_std: float = 0.06,
    ):
        rp = RollPlaneParams.from_vehicle(vehicle)
        self.vehicle = vehicle
        self.cg_height_std, self.mass_std = cg_height_std, mass_std
        self.nominal = vehicle.body.cg_height
        self.floor = settings.floor(vehicle)
        self.settings = settings
        self.axis = roll_axis_height(vehicle)
        low, high = cg_height_bounds(vehicle)
        start, variance, self.prior_updates = self.nominal - self.axis, 0.1**2, 0
        if prior is not None:
            # the prior's variance as the estimator's (its model-error floor included: the
            # estimator forgets the prior's weight as data come in)
            start = min(max(prior.cg_height, low), high) - self.axis
            variance = prior.sigma**2
            self.prior_updates = settings.min_updates if prior.updates is None else prior.updates
        rls = RlsSettings(
            prior=max(start, 0.0),
            prior_covariance=variance,
            min_height=max(low - self.axis, 0.0),
            max_height=high - self.axis,
        )
        self.estimator = CgHeightEstimator(rp, rls)
        self.roll_damping = effective_roll_damping(vehicle)
        self.gains = suspension_roll_gains(vehicle)
        b, s = vehicle.body, vehicle.suspension
        self.tracks = (b.track_front, b.track_rear)
        self.stops = (rls.max_travel_share * s.bump_travel, rls.max_travel_share * s.rebound_travel)
        self.sigma = math.inf
        # a car without suspension sensors: the roll from the IMU and the wheel speed (model-free)
        self.observer_roll = ObserverRollTracker()
        self.suspension_seen = False
        self._observer_rolls = [0.0, 0]  # sum of squares and count of the observer rolls updating
        # the roll-stiffness and mass factors a predictor can take: within 3 sigma of the file's
        # (the ensemble keeps the anti-roll bars it scales feasible, Ensemble.rebuild)
        self.stiffness_bounds = (
            1.0 - 3.0 * settings.roll_stiffness_std,
            1.0 + 3.0 * settings.roll_stiffness_std,
        )
        self.mass_bounds = (max(1.0 - 3.0 * mass_std, 0.5), 1.0 + 3.0 * mass_std)
        self.pitch: PitchCgHeight | None = None
        if settings.combine and settings.pitch:
            pitch_prior = None
            if prior is not None and prior.pitch_cg_height is not None:
                pitch_prior = (prior.pitch_cg_height, prior.pitch_sigma)
            self.pitch = PitchCgHeight(pitch_geometry(vehicle), prior=pitch_prior)
        self.mass_rls: MassTracker | None = None
        if settings.combine and settings.mass:
            mass_prior = None
            if prior is not None and prior.mass is not None:
                m0 = vehicle.body.mass
                clamped = min(max(prior.mass, 0.5 * m0), 2.0 * m0)
                # a clamped mass is no better known than the distance the clamp moved it
                mass_prior = (clamped, max(prior.mass_sigma, abs(prior.mass - clamped)))
            self.mass_rls = MassTracker(vehicle, prior=mass_prior)

    @property
    def updates(self) -> int:
        """RLS updates behind the estimate: the prior's and this tracker's."""
        return self.prior_updates + self.estimator.updates

    @property
    def roll_ready(self) -> bool:
        """Whether the roll regression has passed the ``min_updates`` gate."""
        return self.updates >= self.settings.min_updates

    @property
    def pitch_estimate(self) -> tuple[float, float]:
        """The pitch regression's CG height at the file's mass [m] and its sigma [m] (NaN and
        inf without pitch information)."""
        if self.pitch is None:
            return math.nan, math.inf
        h, sigma = self.pitch.estimate
        return (h, sigma) if math.isfinite(h) and math.isfinite(sigma) else (math.nan, math.inf)

    @property
    def mass_estimate(self) -> tuple[float, float]:
        """The mass from the drive and brake torques over the file's [-] and its sigma [-] (NaN
        and inf before ``mass_min_updates`` updates, unless a prior brought one)."""
        m = self.mass_rls
        if m is None or not (m.has_prior or m.updates >= self.settings.mass_min_updates):
            return math.nan, math.inf
        m0 = self.vehicle.body.mass
        return m.mass / m0, m.sigma / m0

    @property
    def ready(self) -> bool:
        """Whether the estimate has passed the ``min_updates`` gate (the predictors take it):
        the roll regression's, or with ``pitch`` as many pitch updates."""
        if self.roll_ready:
            return True
        if self.pitch is None:
            return False
        return self.pitch.has_prior or self.pitch.updates >= self.pitch.settings.min_updates

    @property
    def estimate(self) -> tuple[float, float]:
        """The current CG height above the ground [m], clamped to the predictors' bounds, and its sigma [m].

        Before the gate it is the RLS's current value all the same (the prior's, or what the
        first updates made of it).
        """
        h = self.estimator.cg_height + self.axis
        return min(max(h, self.floor), self.settings.max_height), self.estimator.sigma

    @property
    def posterior(self) -> CgHeightPosterior:
        """What the predictors take: with ``combine`` the combination of the regression's
        estimate with the CG-height, mass and roll-stiffness priors (:func:`combine`), clamped
        to the predictors' bounds; without it the regression's estimate at the file's mass and
        stiffness."""
        h, sigma = self.estimate
        s = self.settings
        if not s.combine:
            return CgHeightPosterior(h, sigma)
        pitch, pitch_sigma = self.pitch_estimate
        model_std = s.model_std
        squares, count = self._observer_rolls
        if count:  # the observer roll's offset, relative to the roll it regressed on
            model_std = math.hypot(model_std, self.observer_roll.offset_sigma / math.sqrt(squares / count))
        post = combine(
            h,
            sigma if self.roll_ready else math.inf,
            self.nominal,
            self.cg_height_std,
            self.mass_std,
            s.roll_stiffness_std,
            s.payload_height,
            model_std,
            self.axis,
            pitch=pitch,
            pitch_sigma=pitch_sigma,
            pitch_exponent=self.pitch.geometry.load_exponent if self.pitch is not None else 0.5,
            pitch_model_std=s.pitch_model_std,
            mass_factor=self.mass_estimate[0],
            mass_factor_std=self.mass_estimate[1],
        )
        clamped = min(max(post.cg_height, self.floor), s.max_height)
        low, high = self.stiffness_bounds
        stiffness = min(max(post.roll_stiffness_factor, low), high)
        low, high = self.mass_bounds
        mass = min(max(post.mass_factor, low), high)
        # a clamped CG is no better known than the distance the clamp moved it
        sigma = max(post.sigma, abs(post.cg_height - clamped))
        return CgHeightPosterior(clamped, sigma, mass, stiffness)

    def prior(self) -> CgHeightPrior:
        """The current estimate as the prior of a monitor that continues the drive (the
        regression's: the next monitor combines it with the priors itself).

        Returns
        -------
        CgHeightPrior
        """
        h, sigma = self.estimate
        pitch, pitch_sigma = self.pitch_estimate
        extra = {}
        if math.isfinite(pitch) and 0.0 < pitch < 5.0:
            extra["pitch_cg_height"] = float(pitch)
            extra["pitch_sigma"] = float(min(max(pitch_sigma, 1e-6), 1.0))
        factor, factor_std = self.mass_estimate
        if math.isfinite(factor):
            m0 = self.vehicle.body.mass
            extra["mass"], extra["mass_sigma"] = float(factor * m0), float(factor_std * m0)
        return CgHeightPrior(float(h), float(sigma), self.updates, **extra)

    def suspension_roll(self, z: np.ndarray) -> float:
        """Body roll from the four suspension deflections (NaN when one is missing).

        Parameters
        ----------
        z : numpy.ndarray
            The measurement vector (``rollover.estimation.signals`` slots).

        Returns
        -------
        float
            Roll [rad], as :func:`rollover.estimation.roll_sources.suspension_roll`.
        """
        fl, fr, rr, rl = (z[i] for i in _SUSPENSION)
        if not all(math.isfinite(v) for v in (fl, fr, rr, rl)):
            return math.nan
        front = -math.asin(max(min((fl - fr) / self.tracks[0], 1.0), -1.0)) * self.gains[0]
        rear = -math.asin(max(min((rl - rr) / self.tracks[1], 1.0), -1.0)) * self.gains[1]
        return 0.5 * (front + rear)

    def step(
        self,
        t: float,
        obs: Observer,
        current: float,
        z: np.ndarray | None = None,
        bank: float = 0.0,
        torques: tuple[float, float] | None = None,
    ):
        """Take one sample; the new CG height [m] and its sigma [m] when a rebuild is due, else None.

        Parameters
        ----------
        t : float
            Time [s].
        obs : Observer
            The observer, after this sample (its roll rate and lateral acceleration are used where
            the measurements lack the gyro or the accelerometer; its roll is not: without the
            suspension deflections the roll is the IMU's kinematic one).
        current : float
            The CG height the predictors take now [m].
        z : numpy.ndarray, optional
            The sample's healthy measurements (``rollover.estimation.signals`` slots).
        bank : float
            The road bank estimate [rad].
        torques : tuple of float, optional
            The total drive and brake torques at the wheels [N m] (the mass regression's;
            NaN or None: not known this sample).

        Returns
        -------
        CgHeightPosterior or None
            The predictors' CG height, its sigma, mass and stiffness factors (:attr:`posterior`)
            when the CG height moved more than the rebuild step (or its sigma did), else None.
        """
        s = self.settings
        roll, rate, a_y = obs.roll, obs.roll_rate, obs.lateral_acceleration
        if self.pitch is not None and z is not None:
            self.pitch.step(t, z[S.VX], [z[i] for i in _SUSPENSION], z[S.AY])
        if self.mass_rls is not None and z is not None and torques is not None:
            drive, brake = torques
            if math.isfinite(drive) and math.isfinite(brake):
                self.mass_rls.step(t, z[S.VX], drive, brake, z[S.HANDWHEEL], z[S.AY], z[S.YAW_RATE])
        near_stops, from_suspension, from_observer = False, False, False
        if z is not None:
            # not told the monitor's bank estimate: it is learnt from the same accelerometer and
            # would take the roll with it; the straight driving's calibration takes out a steady bank
            kinematic = self.observer_roll.step(
                t, z[S.AY], z[S.VX], z[S.YAW_RATE], z[S.ROLL_RATE], z[S.HANDWHEEL]
            )
            roll_susp = self.suspension_roll(z)
            if math.isfinite(roll_susp):
                roll, from_suspension = roll_susp, True
                self.suspension_seen = True
            elif not self.suspension_seen and self.observer_roll.ready:
                # a car without suspension sensors (never one reading): the kinematic roll, in
                # quasi-steady cornering; a car whose sensors drop out keeps to them
                roll, from_observer = kinematic, True
                d = [z[i] for i in _SUSPENSION]
                near_stops = any(v > self.stops[0] or v < -self.stops[1] for v in d)
            if math.isfinite(z[S.ROLL_RATE]):
                rate = z[S.ROLL_RATE]
            if math.isfinite(z[S.AY]):
                a_y = z[S.AY]
        if (
            near_stops
            or not (from_suspension or from_observer)
            or not (math.isfinite(a_y) and math.isfinite(roll))
        ):
            # never the monitor's observer's roll: it is its model's, and the regression would read
            # the file's CG height back (0.704 m for a car at 0.800 m) and narrow the sigma on nothing
            a_y = math.nan
        else:  # the body accelerometer's gravity share removed: the road-plane lateral force
            a_y = (a_y - GRAVITY * math.cos(bank) * math.sin(roll)) / math.cos(roll)
        self.estimator.step(t, roll, rate, a_y, roll_damping=self.roll_damping)
        if from_observer and self.estimator.excited:
            self._observer_rolls[0] += roll * roll
            self._observer_rolls[1] += 1
        if not self.ready:
            return None
        post = self.posterior
        moved = (
            abs(post.cg_height - current) > s.rebuild_step or abs(post.sigma - self.sigma) > s.rebuild_step
        )
        if not moved:
            return None
        self.sigma = post.sigma
        return post
