"""Centre-of-gravity height by recursive least squares, Rajamani et al. (2011) section V.

Formulation 1 (27)-(29), steady cornering:
    y = (k l_s^2 / 2) sin(phi),   psi = m a_y cos(phi) + m g sin(phi),   theta = h_R.
Formulation 2 (30), transients kept:
    y = (k l_s^2 / 2) sin(phi) + (c l_s^2 / 2) phi' cos(phi) + I_xx [s / (tau s + 1)] phi',
    psi as in formulation 1 (the m h_R^2 part of the inertia neglected, as in the paper).

RLS (31)-(35) with a forgetting factor lambda, or the variable forgetting factor: the alarm
a_k = max(a_{k-1} + |e_k| - d, 0) (a_0 = 0) switches to the small factor while a_k > h. The
update runs only while |a_y| exceeds a threshold (0.5 m/s^2): at zero roll both sides of (27)
vanish. Before the first update the estimate holds the prior, so the output has no NaN.

We divide y and psi by m g, so that psi is dimensionless (about a_y / g + roll) and theta, P,
the prior and the thresholds are in metres of height, independent of the vehicle's size. The
alarm integrates e_k / |psi_k| [m]. With a confident prior (P_0 = (3 cm)^2) the convergence
is set by how fast the factor forgets the prior: about 4.6 s to 90 % at lambda = 0.995 and
0.2 s at 0.9 at 100 Hz, the behaviour of Rajamani's Figs. 15-16.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import jit
from ..models.roll_plane import RollPlaneParams
from ..units import GRAVITY

# state slots
THETA, COV, ALARM, RATE_FILTERED, ACCEL_FILTERED, PREV_RATE, UPDATES = range(7)
N_RLS = 7


@dataclass(frozen=True)
class RlsSettings:
    """Settings of the CG-height estimator.

    Parameters
    ----------
    formulation : int
        1 (steady state, (29)) or 2 (with transients, (30)).
    forgetting : float or str
        A fixed forgetting factor in (0, 1], or ``"variable"``.
    large, small : float
        The variable factor's two values.
    alarm_d : float
        Error below which the alarm ignores the error [m of height].
    alarm_h : float
        Alarm level that switches to the small factor [m].
    min_lateral_acceleration : float
        Update only while |a_y| exceeds this [m/s^2].
    tau : float
        Time constant of the filtered derivative s/(tau s + 1) of formulation 2 [s].
    prior : float
        Initial estimate [m].
    prior_covariance : float
        Initial covariance [m^2] of the normalised regression.
    """

    formulation: int = 2
    forgetting: float | str = "variable"
    large: float = 0.995
    small: float = 0.9
    alarm_d: float = 0.02
    alarm_h: float = 0.05
    min_lateral_acceleration: float = 0.5
    tau: float = 0.05
    prior: float = 0.5
    prior_covariance: float = 0.03**2

    def __post_init__(self) -> None:
        if self.formulation not in (1, 2):
            raise ValueError(f"formulation must be 1 or 2, got {self.formulation!r}")
        if self.forgetting != "variable":
            f = self.forgetting
            if isinstance(f, str) or not (0.0 < float(f) <= 1.0):
                raise ValueError(f"forgetting must be in (0, 1] or 'variable', got {f!r}")
        for name in ("large", "small"):
            if not 0.0 < getattr(self, name) <= 1.0:
                raise ValueError(f"{name} forgetting factor must be in (0, 1]")
        for name in ("alarm_d", "alarm_h", "min_lateral_acceleration", "tau", "prior", "prior_covariance"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")


@jit
def rls_step(
    state,
    dt,
    roll,
    roll_rate,
    a_y,
    m,
    k_roll,
    c_roll,
    inertia,
    gravity_arm,
    formulation,
    variable,
    lam_fixed,
    lam_large,
    lam_small,
    alarm_d,
    alarm_h,
    min_ay,
    tau,
):
    """One sample of the CG-height RLS; returns the forgetting factor used (0 if no update)."""
    # filtered derivative of the roll rate, s/(tau s + 1), by exact first-order discretisation
    if not math.isnan(roll_rate):
        if dt > 0.0:
            w = math.exp(-dt / tau)
            raw = (roll_rate - state[PREV_RATE]) / dt
            state[ACCEL_FILTERED] = w * state[ACCEL_FILTERED] + (1.0 - w) * raw
        state[PREV_RATE] = roll_rate
    if math.isnan(roll) or math.isnan(a_y) or abs(a_y) <= min_ay:
        return 0.0
    rate = 0.0 if math.isnan(roll_rate) else roll_rate
    weight = m * GRAVITY  # normalisation: y and psi per m g
    y = k_roll * math.sin(roll) / weight  # (29)
    if formulation == 2:
        y += (c_roll * rate * math.cos(roll) + inertia * state[ACCEL_FILTERED]) / weight  # (30)
    if gravity_arm < 0.0:
        psi = (a_y * math.cos(roll) + GRAVITY * math.sin(roll)) / GRAVITY  # the weight's arm is h_R
    else:
        # a known gravity arm (the full car's mount depth) moves its term to the left side
        y -= gravity_arm * math.sin(roll)
        psi = a_y * math.cos(roll) / GRAVITY
    e = y - psi * state[THETA]  # (32)
    lam = lam_fixed
    if variable:
        state[ALARM] = max(state[ALARM] + abs(e) / max(abs(psi), 0.02) - alarm_d, 0.0)
        lam = lam_small if state[ALARM] > alarm_h else lam_large
    p = state[COV]
    gain = p * psi / (lam + psi * p * psi)  # (33)
    state[COV] = (p - p * psi * psi * p / (lam + psi * p * psi)) / lam  # (34)
    state[THETA] += gain * e  # (35)
    state[UPDATES] += 1.0
    return lam


class CgHeightEstimator:
    """Online CG-height estimate from roll, roll rate and lateral acceleration.

    Parameters
    ----------
    params : RollPlaneParams
        Roll-plane model of the vehicle (m, k, c, l_s, I_xx; its h_R is not used).
    settings : RlsSettings, optional
        Formulation, forgetting and thresholds.
    """

    def __init__(self, params: RollPlaneParams, settings: RlsSettings | None = None):
        self.params = params
        self.settings = settings or RlsSettings()
        self.state = np.zeros(N_RLS)
        self.state[THETA] = self.settings.prior
        self.state[COV] = self.settings.prior_covariance
        self.t_last: float | None = None
        self.forgetting_used = 0.0

    @property
    def cg_height(self) -> float:
        """Current estimate [m] (the prior before the first update)."""
        return float(self.state[THETA])

    @property
    def updates(self) -> int:
        """Number of samples that updated the estimate."""
        return int(self.state[UPDATES])

    def step(self, t: float, roll: float, roll_rate: float, lateral_acceleration: float) -> float:
        """Take one sample and return the current estimate.

        Parameters
        ----------
        t : float
            Time [s].
        roll : float
            Roll angle estimate [rad].
        roll_rate : float
            Roll rate [rad/s].
        lateral_acceleration : float
            Lateral acceleration a_y [m/s^2].

        Returns
        -------
        float
            CG height estimate [m].
        """
        dt = 0.0 if self.t_last is None else t - self.t_last
        if self.t_last is not None and not dt > 0:
            raise ValueError(f"time must increase: {t} after {self.t_last}")
        self.t_last = t
        s, p = self.settings, self.params
        variable = s.forgetting == "variable"
        lam_fixed = 1.0 if variable else float(s.forgetting)
        self.forgetting_used = rls_step(
            self.state,
            dt,
            roll,
            roll_rate,
            lateral_acceleration,
            p.mass,
            p.roll_stiffness,
            0.5 * p.damping * p.spring_spacing**2,
            p.roll_inertia,
            -1.0 if p.gravity_arm is None else p.gravity_arm,
            s.formulation,
            variable,
            lam_fixed,
            s.large,
            s.small,
            s.alarm_d,
            s.alarm_h,
            s.min_lateral_acceleration,
            s.tau,
        )
        return self.cg_height
