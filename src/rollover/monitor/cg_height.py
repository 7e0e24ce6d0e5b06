"""The online CG height the predictors take: the log estimator's RLS (docs/estimation.md) run
sample by sample in the monitor.

The roll comes from the suspension-deflection sensors where all four read (it holds in
transients); on a car without them, the kinematic roll of the IMU and the wheel speed
(:class:`rollover.estimation.runner.ObserverRollTracker`, in quasi-steady cornering), never the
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
roll stiffness (:func:`combine`); the predictors take the posterior CG height, mass and stiffness, and the
ensemble's CG members the posterior sigma (:meth:`rollover.monitor.ensemble.Ensemble.rebuild`).

A monitor that starts in the middle of a drive takes the estimate of the drive so far as its
prior (:class:`CgHeightPrior`, ``RolloverMonitor(..., cg_height_prior=...)``): the RLS starts
from it with its variance, and the estimate is used at once if the drive's updates passed the
gate. :meth:`CgHeightTracker.prior` hands the current estimate on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..estimation import signals as S
from ..estimation.cg_height import CgHeightEstimator, RlsSettings
from ..estimation.mass import MassTracker
from ..estimation.pitch import PitchCgHeight, PitchGeometry
from ..estimation.runner import (
    ObserverRollTracker,
    cg_height_bounds,
    effective_roll_damping,
    roll_axis_height,
    suspension_roll_gains,
)
from ..models.roll_plane import RollPlaneParams
from ..units import GRAVITY
from ..vehicle.record import Vehicle
from .observer import Observer
from .settings import CgHeightSettings
from .status import MonitorError

_SUSPENSION = (S.SUSP_FL, S.SUSP_FR, S.SUSP_RR, S.SUSP_RL)


def _height_and_sigma(height_name: str, height, sigma_name: str, sigma) -> None:
    """Refuse a prior's CG height outside (0, 5) m or its sigma outside (0, 1] m, by name."""
    for name, v in ((height_name, height), (sigma_name, sigma)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise MonitorError(f"cg_height_prior: {name} must be a finite number, got {v!r}")
    if not 0.0 < height < 5.0:
        raise MonitorError(f"cg_height_prior: {height_name} must be in (0, 5) m, got {height!r}")
    if not 0.0 < sigma <= 1.0:
        raise MonitorError(f"cg_height_prior: {sigma_name} must be in (0, 1] m, got {sigma!r}")


@dataclass(frozen=True)
class CgHeightPrior:
    """The CG-height estimate of a drive so far, handed to a monitor that continues it.

    It is the regression's estimate (at the file's mass and roll stiffness); the monitor that
    takes it combines it with its priors itself (``cg_height_estimate.combine``).

    Parameters
    ----------
    cg_height : float
        CG height above the ground [m].
    sigma : float
        Its standard deviation [m].
    updates : int or None
        Recursive-least-squares updates behind it; None: a trusted value (counts as the
        ``cg_height_estimate.min_updates`` gate passed).
    pitch_cg_height : float or None
        The pitch regression's CG height at the file's mass, m h / m_file [m]
        (:class:`rollover.estimation.pitch.PitchCgHeight`); None: the drive had no braking or
        acceleration to learn from.
    pitch_sigma : float or None
        Its standard deviation [m].
    mass : float or None
        The mass from the drive and brake torques [kg]
        (:class:`rollover.estimation.mass.MassTracker`); None: the drive had no torques or no
        excitation to learn from.
    mass_sigma : float or None
        Its standard deviation [kg].
    """

    cg_height: float
    sigma: float
    updates: int | None = None
    pitch_cg_height: float | None = None
    pitch_sigma: float | None = None
    mass: float | None = None
    mass_sigma: float | None = None

    def __post_init__(self):
        _height_and_sigma("cg_height", self.cg_height, "sigma", self.sigma)
        u = self.updates
        if u is not None and (isinstance(u, bool) or not isinstance(u, int) or u < 0):
            raise MonitorError(f"cg_height_prior: updates must be an integer >= 0 or None, got {u!r}")
        hp, sp = self.pitch_cg_height, self.pitch_sigma
        if (hp is None) != (sp is None):
            raise MonitorError(
                "cg_height_prior: pitch_cg_height and pitch_sigma go together (both or neither)"
            )
        if hp is not None:
            _height_and_sigma("pitch_cg_height", hp, "pitch_sigma", sp)
        m, sm = self.mass, self.mass_sigma
        if (m is None) != (sm is None):
            raise MonitorError("cg_height_prior: mass and mass_sigma go together (both or neither)")
        if m is not None:
            for name, v in (("mass", m), ("mass_sigma", sm)):
                ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0
                if not ok:
                    raise MonitorError(f"cg_height_prior: {name} must be a finite number > 0 kg, got {v!r}")

    @classmethod
    def coerce(cls, value) -> CgHeightPrior | None:
        """A prior from a :class:`CgHeightPrior`, a ``(cg_height, sigma)`` pair or None.

        Parameters
        ----------
        value : CgHeightPrior, tuple of float or None
            The prior; a pair is a trusted value.

        Returns
        -------
        CgHeightPrior or None
        """
        if value is None or isinstance(value, cls):
            return value
        if isinstance(value, (tuple, list)) and len(value) == 2:
            return cls(value[0], value[1])
        raise MonitorError(
            f"cg_height_prior must be (cg_height, sigma) in m or a CgHeightPrior, got {value!r}"
        )


@dataclass(frozen=True)
class CgHeightPosterior:
    """What the predictors take from the online estimate: the CG height, its sigma, and the
    mass and roll stiffness consistent with it.

    Parameters
    ----------
    cg_height : float
        CG height above the ground [m].
    sigma : float
        Its standard deviation [m].
    mass_factor : float
        Mass over the vehicle file's [-].
    roll_stiffness_factor : float
        Roll stiffness over the vehicle file's [-].
    """

    cg_height: float
    sigma: float
    mass_factor: float = 1.0
    roll_stiffness_factor: float = 1.0


def combine(
    seen: float,
    seen_sigma: float,
    nominal: float,
    cg_height_std: float,
    mass_std: float,
    roll_stiffness_std: float,
    payload_height: float,
    model_std: float = 0.0,
    axis: float = 0.0,
    pitch: float = math.nan,
    pitch_sigma: float = math.inf,
    pitch_exponent: float = 0.5,
    pitch_model_std: float = 0.01,
    mass_factor: float = math.nan,
    mass_factor_std: float = math.inf,
) -> CgHeightPosterior:
    """The CG height, mass and roll stiffness after the regressions' outputs, from their priors.

    Steady roll balances the roll moment m a_y h_R against the roll stiffness k times the
    roll: told the file's mass and stiffness, the regression identifies the product
    p = h_R mu / kappa (h_R the CG height above the roll axis, mu = m / m_file,
    kappa = k / k_file), not h_R. The pitch under braking and acceleration
    (:class:`rollover.estimation.pitch.PitchCgHeight`) balances m a_x h against the springs
    alone, which the anti-roll bars do not stiffen: it identifies h mu^(1 - beta) (beta the
    springs' load exponent, :func:`rollover.estimation.pitch.spring_load_exponent`), without
    kappa. In logs both are linear in (log h_R, log mu, log kappa), so with Gaussian priors on
    the three logs (the CG height's and the mass's coupled through a payload placed
    ``payload_height`` above the CG) the posterior follows from one Kalman update per
    observation. With no information (an infinite sigma) an observation changes nothing.

    Parameters
    ----------
    seen : float
        The roll regression's CG height above the ground [m] (the file's mass and stiffness).
    seen_sigma : float
        Its standard deviation [m] (inf: no information).
    nominal : float
        The vehicle file's CG height above the ground [m], the prior's mean.
    cg_height_std : float
        Prior standard deviation of the CG height [m].
    mass_std : float
        Prior relative standard deviation of the mass [-].
    roll_stiffness_std : float
        Prior relative standard deviation of the roll stiffness [-].
    payload_height : float
        Height above the CG at which a payload sits [m]; a payload of a share dmu of the
        mass raises the CG by about payload_height dmu.
    model_std : float
        Relative standard deviation of what else moves the roll regression's output [-].
    axis : float
        Roll-axis height above the ground [m].
    pitch : float
        The pitch regression's CG height at the file's mass, m h / m_file [m] (NaN: none).
    pitch_sigma : float
        Its standard deviation [m] (inf: no information).
    pitch_exponent : float
        The springs' load exponent beta [-].
    pitch_model_std : float
        Relative standard deviation of what else moves the pitch regression's output [-].
    mass_factor : float
        A measured mass over the vehicle file's (the drive and brake torques against the
        acceleration, :class:`rollover.estimation.mass.MassTracker`) [-] (NaN: none).
    mass_factor_std : float
        Its standard deviation [-] (inf: no information).

    Returns
    -------
    CgHeightPosterior
        The posterior means (CG height, mass and stiffness factors) and the CG height's sigma.
    """
    h0 = nominal - axis
    if not (h0 > 0.0 and seen - axis > 0.0):
        raise MonitorError(f"combine: CG heights must lie above the roll axis, got {nominal!r} and {seen!r}")
    # states log(h_R / h0), log mu, log kappa
    var_h, var_m, var_k = (cg_height_std / h0) ** 2, mass_std**2, roll_stiffness_std**2
    cov_hm = min(payload_height * var_m / h0, 0.95 * math.sqrt(var_h * var_m))  # the payload's lift
    x = np.zeros(3)
    cov = np.array([[var_h, cov_hm, 0.0], [cov_hm, var_m, 0.0], [0.0, 0.0, var_k]])
    observations = []
    if math.isfinite(seen_sigma):
        rel = seen_sigma / (seen - axis)
        observations.append((np.array([1.0, 1.0, -1.0]), math.log((seen - axis) / h0), rel**2 + model_std**2))
    if math.isfinite(pitch) and pitch > 0.0 and math.isfinite(pitch_sigma):
        # log(m h / (m_file nominal)) with h = axis + h_R: linear in log h_R near the prior
        row = np.array([h0 / nominal, 1.0 - pitch_exponent, 0.0])
        rel = pitch_sigma / pitch
        observations.append((row, math.log(pitch / nominal), rel**2 + pitch_model_std**2))
    if math.isfinite(mass_factor) and mass_factor > 0.0 and math.isfinite(mass_factor_std):
        rel = mass_factor_std / mass_factor
        observations.append((np.array([0.0, 1.0, 0.0]), math.log(mass_factor), rel**2))
    for row, y, noise in observations:
        pc = cov @ row
        total = float(row @ pc) + noise
        if not total > 0.0:  # nothing unknown and an exact regression: nothing to update
            continue
        x = x + pc * ((y - float(row @ x)) / total)
        cov = cov - np.outer(pc, pc) / total
    h_r = h0 * math.exp(x[0])
    sigma = h_r * math.sqrt(max(cov[0, 0], 0.0))
    if not observations:
        return CgHeightPosterior(nominal, cg_height_std)
    return CgHeightPosterior(axis + h_r, sigma, math.exp(x[1]), math.exp(x[2]))


@dataclass(frozen=True)
class LogCgPriors:
    """The priors a whole log's CG height is combined with (``rollover estimate-cg``, :func:`combine_log`).

    What a log cannot see stays in the sigma: the roll regression reads h mu / kappa, so without
    the mass (no torques or no speed change) the mass prior's spread is in the CG height's sigma,
    and without the pitch (no suspension sensors or no braking) the roll stiffness prior's.
    The spreads are argued from the design notes' model mismatch (the vehicle file differs from
    the car in mass, CG height and stiffness) and :class:`rollover.physics.mismatch.MismatchSpec`'s draws.

    Parameters
    ----------
    cg_shift_std : float
        Prior standard deviation of the CG height beyond what a payload explains [m]: the
        mismatch's further CG shift of +-8 cm uniform is 4.6 cm; 5 cm. The CG height's prior
        spread is this and the payload's lift, ``payload_height`` times ``mass_std``, together
        (:attr:`cg_height_std`).
    mass_std : float
        Prior relative standard deviation of the mass [-]: a roof load of 0-300 kg uniform about
        the file's mass has an RMS of 173 kg, 10 % of the 1740 kg sedan (300 kg is 1.7 sigma); the
        mismatch's +-10 % uniform is 5.8 %. 0.10 (the monitor's ``mass_std`` is 0.06: it is told
        the torques, and its replays are recorded with it).
    roll_stiffness_std : float
        Prior relative standard deviation of the roll stiffness [-]: the mismatch's +-20 % uniform
        is 11.5 % (the monitor's ``cg_height_estimate.roll_stiffness_std``).
    payload_height : float
        Height of a payload above the CG [m] (a roof load, the mismatch's 0.6 m), coupling the
        mass prior to the CG height's.
    model_std : float
        Relative standard deviation of what else moves the roll regression's output (roll
        inertia, damping, tires, the accelerometer's scale) [-] (the monitor's 3 %).
    pitch_model_std : float
        The same for the pitch regression (dampers, the pitch mode, wheel slip) [-] (2 %).
    mass_min_updates : int
        Updates of the mass regression before its estimate counts as observed (the monitor's
        ``mass_min_updates``).
    """

    cg_shift_std: float = 0.05
    mass_std: float = 0.10
    roll_stiffness_std: float = 0.115
    payload_height: float = 0.6
    model_std: float = 0.03
    pitch_model_std: float = 0.02
    mass_min_updates: int = 50

    def __post_init__(self) -> None:
        names = (
            "cg_shift_std",
            "mass_std",
            "roll_stiffness_std",
            "payload_height",
            "model_std",
            "pitch_model_std",
        )
        for name in names:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v >= 0):
                raise MonitorError(f"LogCgPriors: {name} must be a finite number >= 0, got {v!r}")
        m = self.mass_min_updates
        if isinstance(m, bool) or not isinstance(m, int) or m < 1:
            raise MonitorError(f"LogCgPriors: mass_min_updates must be an integer >= 1, got {m!r}")

    @property
    def cg_height_std(self) -> float:
        """The CG height's prior standard deviation [m]: the shift and the payload's lift (7.8 cm)."""
        return math.hypot(self.cg_shift_std, self.payload_height * self.mass_std)


LOG_CG_PRIORS = LogCgPriors()  # the defaults of estimate-cg (a settings record once the CLI takes one)


def combine_log(
    vehicle: Vehicle,
    cg_height: np.ndarray,
    cg_height_sigma: np.ndarray,
    updated: np.ndarray,
    mass: np.ndarray,
    mass_sigma: np.ndarray,
    mass_updated: np.ndarray,
    pitch: np.ndarray | None = None,
    pitch_sigma: np.ndarray | None = None,
    roll_std: float = 0.0,
    priors: LogCgPriors = LOG_CG_PRIORS,
    axis: float = 0.0,
    cg_height_prior: float | None = None,
) -> dict[str, np.ndarray]:
    """The CG height, mass and roll stiffness of a log, sample by sample, from its regressions.

    Each sample's regressions so far go through :func:`combine` with the priors.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle file (its CG height and mass are the priors' means).
    cg_height, cg_height_sigma : numpy.ndarray
        The roll regression's CG height above the ground [m] and its sigma [m]
        (:func:`rollover.estimation.runner.estimate_cg_height`), at the mass ``mass``.
    updated : numpy.ndarray
        Whether the roll regression has been updated by each sample (bool; before that it
        carries no information).
    mass, mass_sigma : numpy.ndarray
        The mass the roll regression took and the torques' estimate of it [kg]
        (:func:`rollover.estimation.mass.estimate_mass`).
    mass_updated : numpy.ndarray
        Updates of the mass regression so far (int); below ``priors.mass_min_updates`` the mass
        is unobserved and its prior's spread stays in the sigma.
    pitch, pitch_sigma : numpy.ndarray, optional
        The pitch regression's CG height at the file's mass [m] and its sigma [m] per sample
        (NaN and inf: none yet); None: no pitch (no suspension sensors).
    roll_std : float
        Relative standard deviation of the roll the regression was fed [-] (its offset over
        the updating samples' RMS roll: the IMU observer's; 0 for the suspension sensors).
    priors : LogCgPriors
        The priors' spreads.
    axis : float
        Roll-axis height above the ground [m].
    cg_height_prior : float, optional
        The CG-height prior's mean above the ground [m] (default the vehicle file's).

    Returns
    -------
    dict of numpy.ndarray
        ``cg_height`` [m], ``cg_height_sigma`` [m], ``mass_factor`` and ``roll_stiffness_factor``
        (over the file's, the posterior means) per sample.
    """
    n = len(cg_height)
    m0 = vehicle.body.mass
    h0 = vehicle.body.cg_height if cg_height_prior is None else float(cg_height_prior)
    beta = _pitch_geometry(vehicle).load_exponent if pitch is not None else 0.5
    model_std = math.hypot(priors.model_std, roll_std if math.isfinite(roll_std) else 0.0)
    out = {k: np.empty(n) for k in ("cg_height", "cg_height_sigma", "mass_factor", "roll_stiffness_factor")}
    last_key, last = None, None
    for k in range(n):
        mu_used = float(mass[k]) / m0
        seen, seen_sigma = math.nan, math.inf
        if updated[k] and float(cg_height[k]) > axis:
            # the regression at the mass it took reads m h / (m_used kappa): at the file's mass, h mu / kappa
            seen = axis + (float(cg_height[k]) - axis) * mu_used
            seen_sigma = float(cg_height_sigma[k]) * mu_used
        mf, mf_std = math.nan, math.inf
        if mass_updated[k] >= priors.mass_min_updates:
            mf, mf_std = mu_used, float(mass_sigma[k]) / m0
        p, ps = math.nan, math.inf
        if pitch is not None and pitch_sigma is not None and math.isfinite(pitch[k]) and pitch[k] > 0:
            p, ps = float(pitch[k]), float(pitch_sigma[k])
        key = (seen, seen_sigma, mf, mf_std, p, ps)
        if key != last_key:  # most samples update nothing: the posterior holds
            last_key = key
            last = combine(
                seen if math.isfinite(seen) else h0,
                seen_sigma,
                h0,
                priors.cg_height_std,
                priors.mass_std,
                priors.roll_stiffness_std,
                priors.payload_height,
                model_std,
                axis,
                pitch=p,
                pitch_sigma=ps,
                pitch_exponent=beta,
                pitch_model_std=priors.pitch_model_std,
                mass_factor=mf,
                mass_factor_std=mf_std,
            )
        out["cg_height"][k] = last.cg_height
        out["cg_height_sigma"][k] = last.sigma
        out["mass_factor"][k] = last.mass_factor
        out["roll_stiffness_factor"][k] = last.roll_stiffness_factor
    return out


def estimate_log_cg(
    log,
    vehicle: Vehicle,
    settings: RlsSettings | None = None,
    roll_source: str = "auto",
    bank: float | None = None,
    priors: LogCgPriors = LOG_CG_PRIORS,
):
    """The CG height and mass of a whole log (``rollover estimate-cg``): three regressions, combined.

    The mass from the drive and brake torques (:func:`rollover.estimation.mass.estimate_mass`),
    the roll regression at that mass (:func:`rollover.estimation.runner.estimate_cg_height`, the
    roll from ``roll_source``), the pitch regression where the log has the suspension
    deflections (:func:`rollover.estimation.pitch.estimate_pitch_cg_height`), combined sample by
    sample with the priors (:func:`combine_log`). The mass is taken as the log estimates it so far:
    a log that drives straight (accelerating, braking) before it corners gives the roll regression
    its mass.

    Parameters
    ----------
    log : pandas.DataFrame
        Normalised log.
    vehicle : Vehicle
        The vehicle file.
    settings : RlsSettings, optional
        The roll regression's settings (default: the file's CG height, +-10 cm).
    roll_source : str
        ``auto``, ``suspension`` or ``observer`` (:func:`rollover.estimation.runner.resolve_roll_source`).
    bank : float, optional
        Known road bank [rad].
    priors : LogCgPriors
        The priors' spreads.

    Returns
    -------
    pandas.DataFrame
        :func:`rollover.estimation.runner.estimate_cg_height`'s columns with ``cg_height``,
        ``cg_height_sigma`` and ``ssf`` the combination's, ``cg_height_regression`` and
        ``cg_height_regression_sigma`` the roll regression's own, ``mass``, ``mass_sigma`` and
        ``mass_excited`` the torques'. ``attrs`` add ``mass_factor`` and
        ``roll_stiffness_factor`` (the posterior's, over the file's), ``mass_updates``,
        ``mass_observed``, ``pitch`` (the :class:`rollover.estimation.pitch.PitchCgHeightResult`
        or None) and ``pitch_missing`` (why none).
    """
    from ..estimation.mass import estimate_mass
    from ..estimation.pitch import PitchEstimateError, estimate_pitch_cg_height
    from ..estimation.runner import estimate_cg_height, resolve_roll_source

    source = resolve_roll_source(log.columns, roll_source)
    mass = estimate_mass(log, vehicle)
    pitch, pitch_missing = None, ""
    try:
        pitch = estimate_pitch_cg_height(log, vehicle, mass=float(mass["mass"].iloc[-1]))
    except PitchEstimateError as exc:  # no suspension channels: no pitch, the stiffness stays unknown
        pitch_missing = str(exc)
    est = estimate_cg_height(
        log, vehicle, settings, roll_source=source, bank=bank, mass=mass["mass"].to_numpy()
    )
    est["cg_height_regression"] = est["cg_height"].to_numpy()
    est["cg_height_regression_sigma"] = est["cg_height_sigma"].to_numpy()
    rms = est.attrs["roll_rms"]
    mass_updates = np.cumsum(mass["mass_excited"].to_numpy())
    post = combine_log(
        vehicle,
        est["cg_height"].to_numpy(),
        est["cg_height_sigma"].to_numpy(),
        np.cumsum(est["excited"].to_numpy()) > 0,
        mass["mass"].to_numpy(),
        mass["mass_sigma"].to_numpy(),
        mass_updates,
        pitch=None if pitch is None else pitch.at_file_mass_series,
        pitch_sigma=None if pitch is None else pitch.sigma_series,
        roll_std=est.attrs["roll_offset_sigma"] / rms if rms > 0 else 0.0,
        priors=priors,
        axis=float(est["roll_axis_height"].iloc[-1]),
        # a prior the caller set (estimate-cg --prior) is the combination's too
        cg_height_prior=None
        if settings is None
        else settings.prior + float(est["roll_axis_height"].iloc[-1]),
    )
    low, high = cg_height_bounds(vehicle)
    est["cg_height"] = post["cg_height"]
    est["cg_height_sigma"] = post["cg_height_sigma"]
    est["cg_height_above_roll_axis"] = post["cg_height"] - est["roll_axis_height"].to_numpy()
    est["ssf"] = vehicle.track / (2.0 * post["cg_height"])
    est["valid"] = (post["cg_height"] >= low) & (post["cg_height"] <= high)
    est["mass"] = mass["mass"].to_numpy()
    est["mass_sigma"] = mass["mass_sigma"].to_numpy()
    est["mass_excited"] = mass["mass_excited"].to_numpy()
    est.attrs.update(
        mass_factor=float(post["mass_factor"][-1]),
        roll_stiffness_factor=float(post["roll_stiffness_factor"][-1]),
        mass_updates=int(mass_updates[-1]) if len(mass_updates) else 0,
        mass_observed=bool(len(mass_updates) and mass_updates[-1] >= priors.mass_min_updates),
        pitch=pitch,
        pitch_missing=pitch_missing,
    )
    return est


@lru_cache(maxsize=16)
def _pitch_geometry(vehicle: Vehicle) -> PitchGeometry:
    return PitchGeometry.from_vehicle(vehicle)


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
            self.pitch = PitchCgHeight(_pitch_geometry(vehicle), prior=pitch_prior)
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
            Roll [rad], as :func:`rollover.estimation.runner.suspension_roll`.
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
