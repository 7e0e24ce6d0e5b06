"""The CG height's prior and posterior: what a drive so far hands on, and the regressions'
outputs combined with the priors of the CG height, the mass and the roll stiffness.

A monitor that continues a drive starts from :class:`CgHeightPrior`; the predictors take a
:class:`CgHeightPosterior`, which :func:`combine` makes (a Bayesian update in log space) from the
roll regression's h mu / kappa, the pitch regression's h mu^(1 - beta) and the torques' mass.
The online estimate (:mod:`rollover.monitor.cg_height`) and a whole log's
(:mod:`rollover.monitor.log_cg_height`) both combine through it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..estimation.pitch import PitchGeometry
from ..vehicle.record import Vehicle
from .status import MonitorError


@lru_cache(maxsize=16)
def pitch_geometry(vehicle: Vehicle) -> PitchGeometry:
    """The vehicle's pitch geometry, cached (its springs' load exponent is :func:`combine`'s
    ``pitch_exponent``).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle file.

    Returns
    -------
    PitchGeometry
    """
    return PitchGeometry.from_vehicle(vehicle)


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
