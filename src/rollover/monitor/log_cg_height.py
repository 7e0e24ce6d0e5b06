"""The CG height and mass of a whole log (``rollover estimate-cg``): three regressions combined
with the priors.

The mass from the drive and brake torques, the roll regression at that mass
(:func:`rollover.estimation.roll_regression.estimate_cg_height`) and the pitch regression where
the log has the suspension deflections, combined sample by sample (:func:`combine_log`, through
:func:`rollover.monitor.cg_height_posterior.combine`) with the priors of :class:`LogCgPriors`;
:func:`estimate_log_cg` runs all of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..estimation.cg_height import RlsSettings
from ..estimation.roll_regression import cg_height_bounds
from ..vehicle.record import Vehicle
from .cg_height_posterior import combine, pitch_geometry
from .status import MonitorError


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
        (:func:`rollover.estimation.roll_regression.estimate_cg_height`), at the mass ``mass``.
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
    beta = pitch_geometry(vehicle).load_exponent if pitch is not None else 0.5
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
    the roll regression at that mass (:func:`rollover.estimation.roll_regression.estimate_cg_height`, the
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
        ``auto``, ``suspension`` or ``observer``
        (:func:`rollover.estimation.roll_sources.resolve_roll_source`).
    bank : float, optional
        Known road bank [rad].
    priors : LogCgPriors
        The priors' spreads.

    Returns
    -------
    pandas.DataFrame
        :func:`rollover.estimation.roll_regression.estimate_cg_height`'s columns with ``cg_height``,
        ``cg_height_sigma`` and ``ssf`` the combination's, ``cg_height_regression`` and
        ``cg_height_regression_sigma`` the roll regression's own, ``mass``, ``mass_sigma`` and
        ``mass_excited`` the torques'. ``attrs`` add ``mass_factor`` and
        ``roll_stiffness_factor`` (the posterior's, over the file's), ``mass_updates``,
        ``mass_observed``, ``pitch`` (the :class:`rollover.estimation.pitch.PitchCgHeightResult`
        or None) and ``pitch_missing`` (why none).
    """
    from ..estimation.mass import estimate_mass
    from ..estimation.pitch import PitchEstimateError, estimate_pitch_cg_height
    from ..estimation.roll_regression import estimate_cg_height
    from ..estimation.roll_sources import resolve_roll_source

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
