"""Centre-of-gravity height by recursive least squares, Rajamani et al. (2011) section V.

Formulation 1 (27)-(29), steady cornering:
    y = (k l_s^2 / 2) sin(phi),   psi = m a_y cos(phi) + m g sin(phi),   theta = h_R.
Formulation 2 (30), transients kept:
    y = (k l_s^2 / 2) sin(phi) + (c l_s^2 / 2) phi' cos(phi) + I_xx [s / (tau s + 1)] phi',
    psi as in formulation 1 (the m h_R^2 part of the inertia neglected, as in the paper).

RLS (31)-(35) with a forgetting factor lambda, or the variable forgetting factor: the alarm
a_k = max(a_{k-1} + |e_k| - d, 0) (a_0 = 0) switches to the small factor while a_k > h. The
update runs only on informative samples (:meth:`CgHeightEstimator.is_excited`: |a_y| and
|roll| beyond thresholds, |a_y| below a ceiling short of tire saturation and lift-off, the roll
rate bounded): at zero roll both sides of (27) vanish. An update that would leave the physical
bounds (below the wheel centre, above the roof) is rejected. Before the first update the
estimate holds the prior, so the output has no NaN.

We divide y and psi by m g, so that psi is dimensionless (about a_y / g + roll) and theta, P,
the prior and the thresholds are in metres of height, independent of the vehicle's size. The
alarm integrates e_k / |psi_k| [m]. With a confident prior (P_0 = (3 cm)^2) the convergence
is set by how fast the factor forgets the prior: about 4.6 s to 90 % at lambda = 0.995 and
0.2 s at 0.9 at 100 Hz, the behaviour of Rajamani's Figs. 15-16.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..models.roll_plane import RollPlaneParams
from ..runtime.jit import jit
from ..units import GRAVITY

# state slots
THETA, COV, ALARM, RATE_FILTERED, ACCEL_FILTERED, PREV_RATE, UPDATES = range(7)
RESIDUAL_VAR, INFORMATION, PRIOR_WEIGHT = range(7, 10)  # the honest sigma's running sums
N_RLS = 10


@dataclass(frozen=True)
class RlsSettings:
    """Settings of the CG-height estimator.

    Parameters
    ----------
    formulation : int
        1 (steady state, (29)) or 2 (with transients, (30)).
    forgetting : float or str
        A fixed forgetting factor in (0, 1] (default 0.995: about 2 s of memory at 100 Hz),
        or ``"variable"`` (Rajamani's alarm; on the full car's transients its small factor
        forgets everything but the last few noisy samples and the estimate runs off).
    large, small : float
        The variable factor's two values.
    alarm_d : float
        Error below which the alarm ignores the error [m of height].
    alarm_h : float
        Alarm level that switches to the small factor [m].
    min_lateral_acceleration : float
        Update only while |a_y| exceeds this [m/s^2]. 1.5 m/s^2 (0.15 g) gives a roll of
        about 1 deg on a passenger car, ten times the tilt sensor's noise; below it the
        regressor psi is mostly noise and the bias of the roll estimate dominates.
    min_roll : float
        Update only while |roll| exceeds this [rad]; 0.5 deg, for the same reason.
    max_lateral_acceleration : float
        No update while |a_y| exceeds this [m/s^2]: 6 m/s^2 (0.6 g) stays below the tire
        saturation of the magic-formula tire and well below the tip-up range of a car
        (SSF g >= 9 m/s^2), where a wheel lifts and the linear roll model no longer holds.
    max_roll_rate : float
        No update while |roll rate| exceeds this [rad/s]: 0.35 rad/s (20 deg/s) keeps
        the regression out of the fast transients where the damping and inertia terms,
        known only nominally, outweigh the stiffness term.
    max_roll_acceleration : float
        No update while the filtered roll acceleration exceeds this [rad/s^2]: where the roll
        rate crosses zero in a violent reversal (a double lane change) the rate gate passes
        while the inertia term, known only nominally and seen through the derivative's lag,
        carries a third of the moment.
    max_travel_share : float
        No update while a suspension deflection (the log's ``meas_susp_*``) uses more than this
        share of its bump or rebound travel [-]: on the stops the roll stiffness is no longer
        the springs' and bars' (and a wheel about to lift has run out of rebound).
    min_height, max_height : float
        Physical bounds of the estimate [m] (-inf, inf: none): an update that would leave them is rejected
        (the estimate holds, :attr:`CgHeightEstimator.rejected` counts it). The runner sets
        them from the vehicle: the wheel centre (tire radius) and the roof.
    tau : float
        Time constant of the filtered derivative s/(tau s + 1) of formulation 2 [s].
    prior : float
        Initial estimate [m].
    prior_covariance : float
        Initial covariance [m^2] of the normalised regression.
    regression_noise : float
        Standard deviation of the normalised regression's residual [m] that weighs the data
        against the prior (Rajamani's RLS takes 1, which with a prior of +-10 cm holds the prior
        for hundreds of samples: in a double lane change, with 1-2 s of informative samples,
        the estimate moved a quarter of the way). 1 keeps the paper's behaviour.
    correlation_samples : float
        Samples over which the regression's residuals are correlated: the data's variance
        R / sum(psi^2) is inflated by it (at 100 Hz the model-error residuals of a roll
        transient last about half a second).
    model_error : float
        Relative floor of the sigma [-]: the nominal roll stiffness, damping and the
        accelerometer's bias stay in every estimate (about 2 % of the height on the thesis car).
    residual_weighting : bool
        Weigh the data against the prior by the residuals' own variance, R_hat N_c (the running
        residual variance times the correlation length, the variance :attr:`CgHeightEstimator.sigma`
        reports), instead of ``regression_noise`` squared, once ``correlation_samples`` updates
        have been taken (before that there is not one independent residual to estimate it
        from). The estimate is then the posterior mean under the noise its sigma claims; with
        the paper's unit noise a prior of +-10 cm is worth some 1000 samples and is forgotten
        only by the forgetting factor (in a sine with dwell of a car 10 cm above the file, 3.5 cm
        of error left after 3 s of excitation against 0.5 cm weighted). False keeps Rajamani's RLS.
    """

    formulation: int = 2
    forgetting: float | str = 0.995
    large: float = 0.995
    small: float = 0.9
    alarm_d: float = 0.02
    alarm_h: float = 0.05
    min_lateral_acceleration: float = 1.5
    min_roll: float = 0.5 * math.pi / 180.0
    max_lateral_acceleration: float = 6.0
    max_roll_rate: float = 0.35
    max_roll_acceleration: float = 2.0
    max_travel_share: float = 0.7
    min_height: float = 0.0
    max_height: float = math.inf
    tau: float = 0.05
    prior: float = 0.5
    prior_covariance: float = 0.03**2
    regression_noise: float = 1.0
    correlation_samples: float = 50.0
    model_error: float = 0.02
    residual_weighting: bool = True

    def __post_init__(self) -> None:
        if self.formulation not in (1, 2):
            raise InputError(f"formulation must be 1 or 2, got {self.formulation!r}")
        if self.forgetting != "variable":
            f = self.forgetting
            if isinstance(f, str) or not (0.0 < float(f) <= 1.0):
                raise InputError(f"forgetting must be in (0, 1] or 'variable', got {f!r}")
        for name in ("large", "small"):
            if not 0.0 < getattr(self, name) <= 1.0:
                raise InputError(f"{name} forgetting factor must be in (0, 1]")
        for name in (
            "alarm_d",
            "alarm_h",
            "min_lateral_acceleration",
            "min_roll",
            "tau",
            "prior",
            "prior_covariance",
            "correlation_samples",
            "model_error",
            "regression_noise",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise InputError(f"{name} must be a finite number >= 0, got {v!r}")
        for name in (
            "max_lateral_acceleration",
            "max_roll_rate",
            "max_roll_acceleration",
            "max_height",
            "max_travel_share",
        ):
            v = getattr(self, name)
            if math.isnan(v) or v <= 0:
                raise InputError(f"{name} must be > 0, got {v!r}")
        if math.isnan(self.min_height) or self.min_height == math.inf:
            raise InputError(f"min_height must be a number below max_height, got {self.min_height!r}")
        if not self.min_height < self.max_height:
            raise InputError(f"min_height {self.min_height} must be below max_height {self.max_height}")


class RlsModel(NamedTuple):
    """The roll-plane model the regression of one sample reads (its load may change).

    Parameters
    ----------
    mass : float
        Vehicle mass [kg] (an estimate of it).
    roll_stiffness : float
        Roll stiffness [N m/rad].
    roll_damping : float
        Roll damping [N m s/rad].
    roll_inertia : float
        Roll inertia about the CG [kg m^2].
    gravity_arm : float
        The weight's known arm below the roll axis [m] (the full car's mount depth); read
        only when ``gravity_arm_known``.
    gravity_arm_known : bool
        Whether ``gravity_arm`` is known; otherwise the weight's arm is the estimated height.
    """

    mass: float
    roll_stiffness: float
    roll_damping: float
    roll_inertia: float
    gravity_arm: float
    gravity_arm_known: bool


class RlsTuning(NamedTuple):
    """The estimator's settings as the compiled step reads them (from :class:`RlsSettings`).

    Parameters
    ----------
    formulation : int
        1 (steady state, (29)) or 2 (with transients, (30)).
    variable : bool
        Rajamani's variable forgetting (the alarm) instead of a fixed factor.
    fixed_forgetting : float
        The fixed factor (read when not ``variable``).
    large_forgetting, small_forgetting : float
        The variable factor's two values.
    alarm_d, alarm_h : float
        The alarm's dead band [m] and level [m].
    min_lateral_acceleration : float
        Below this |a_y| [m/s^2] a sample does not update.
    tau : float
        Time constant of the roll acceleration's filter [s].
    """

    formulation: int
    variable: bool
    fixed_forgetting: float
    large_forgetting: float
    small_forgetting: float
    alarm_d: float
    alarm_h: float
    min_lateral_acceleration: float
    tau: float


def rls_tuning(settings: RlsSettings) -> RlsTuning:
    """The compiled step's :class:`RlsTuning` from the estimator's settings.

    Parameters
    ----------
    settings : RlsSettings
        The estimator's settings.

    Returns
    -------
    RlsTuning
    """
    variable = settings.forgetting == "variable"
    return RlsTuning(
        int(settings.formulation),
        bool(variable),
        1.0 if variable else float(settings.forgetting),
        float(settings.large),
        float(settings.small),
        float(settings.alarm_d),
        float(settings.alarm_h),
        float(settings.min_lateral_acceleration),
        float(settings.tau),
    )


@jit
def rls_step(state, dt, roll, roll_rate, a_y, model, tuning, noise_var=1.0):
    """One sample of the CG-height RLS; returns the forgetting factor used (0 if no update).

    ``state`` is the estimator's vector (slots ``THETA`` ... ``PRIOR_WEIGHT``), updated in
    place; ``model`` an :class:`RlsModel`, ``tuning`` an :class:`RlsTuning`; ``noise_var``
    the regression's noise variance.
    """
    m, k_roll, c_roll, inertia = model.mass, model.roll_stiffness, model.roll_damping, model.roll_inertia
    tau, min_ay = tuning.tau, tuning.min_lateral_acceleration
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
    if tuning.formulation == 2:
        y += (c_roll * rate * math.cos(roll) + inertia * state[ACCEL_FILTERED]) / weight  # (30)
    if not model.gravity_arm_known:
        psi = (a_y * math.cos(roll) + GRAVITY * math.sin(roll)) / GRAVITY  # the weight's arm is h_R
    else:
        # a known gravity arm (the full car's mount depth) moves its term to the left side
        y -= model.gravity_arm * math.sin(roll)
        psi = a_y * math.cos(roll) / GRAVITY
    e = y - psi * state[THETA]  # (32)
    lam = tuning.fixed_forgetting
    if tuning.variable:
        state[ALARM] = max(state[ALARM] + abs(e) / max(abs(psi), 0.02) - tuning.alarm_d, 0.0)
        lam = tuning.small_forgetting if state[ALARM] > tuning.alarm_h else tuning.large_forgetting
    # the honest sigma's sums: residual variance (the a-priori residual, seeded by the first)
    # and the data's information, both with the same forgetting
    if state[UPDATES] == 0.0:
        state[RESIDUAL_VAR] = e * e
        state[PRIOR_WEIGHT] = 1.0
    else:
        state[RESIDUAL_VAR] = lam * state[RESIDUAL_VAR] + (1.0 - lam) * e * e
    state[INFORMATION] = lam * state[INFORMATION] + psi * psi
    state[PRIOR_WEIGHT] *= lam
    p = state[COV]
    gain = p * psi / (lam * noise_var + psi * p * psi)  # (33), with the residual's variance
    state[COV] = (p - p * psi * psi * p / (lam * noise_var + psi * p * psi)) / lam  # (34)
    state[THETA] += gain * e  # (35)
    state[UPDATES] += 1.0
    return lam


def loaded_roll_inertia(
    mass: float,
    cg_height: float,
    roll_inertia: float,
    loaded_mass: float,
    loaded_cg_height: float,
    payload_heights: tuple[float, float] = (-2.0, 2.0),
) -> float:
    """Roll inertia about the CG once a payload has changed the mass and the CG height.

    The payload ``loaded_mass - mass`` is a point mass at the height that moves the CG from
    ``cg_height`` to ``loaded_cg_height``, within ``payload_heights`` of the nominal CG (a payload
    sits between the floor and the roof); the empty car's inertia is moved to the CG the payload
    makes (parallel axes), as :class:`rollover.physics.mismatch.MismatchDraw` builds a truth vehicle. The
    rest of the CG's change, where a light payload would have to sit above the roof to explain
    it, is a shift of the whole body that leaves its inertia about the CG as it is (a CG 10 cm
    higher with 40 kg more would otherwise put the 40 kg 4.8 m up and the inertia 37 % high). A
    payload lighter than 1 kg, or a lighter car, leaves the inertia as it is.

    Parameters
    ----------
    mass, cg_height, roll_inertia : float
        The nominal vehicle's mass [kg], CG height [m] and roll inertia [kg m^2].
    loaded_mass, loaded_cg_height : float
        The loaded vehicle's mass [kg] and CG height [m].
    payload_heights : tuple of float
        The lowest and highest height of the payload above the nominal CG [m].

    Returns
    -------
    float
        Roll inertia [kg m^2].
    """
    payload = loaded_mass - mass
    if not payload > 1.0:
        return roll_inertia
    low, high = payload_heights
    # the payload's height above the nominal CG that explains the CG's change, within the bounds
    height = max(min(loaded_mass * (loaded_cg_height - cg_height) / payload, high), low)
    dz = payload * height / loaded_mass  # the CG rise the payload makes
    return roll_inertia + mass * dz**2 + payload * (height - dz) ** 2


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
        self._tuning_for: RlsSettings | None = None  # the settings _tuning_record was built from
        self._tuning_record: RlsTuning | None = None
        self.state = np.zeros(N_RLS)
        self.state[THETA] = self.settings.prior
        self.state[COV] = self.settings.prior_covariance
        self.t_last: float | None = None
        self.forgetting_used = 0.0
        self.excited = False
        self.rejected = 0

    @property
    def sigma(self) -> float:
        """Standard deviation of the estimate [m], calibrated on the residuals.

        The prior's variance (forgotten as the data come in) combined with the data's,
        R_hat N_c / sum(psi^2) (R_hat the running residual variance, N_c the residuals'
        correlation length in samples), plus the model-error share of the height. Before
        the first update it is the prior's sigma.
        """
        s, st = self.settings, self.state
        if st[UPDATES] == 0.0:
            return math.sqrt(s.prior_covariance)
        prior_info = st[PRIOR_WEIGHT] / max(s.prior_covariance, 1e-12)
        data_info = st[INFORMATION] / max(st[RESIDUAL_VAR] * s.correlation_samples, 1e-12)
        var = 1.0 / max(prior_info + data_info, 1e-12)
        return math.sqrt(var + (s.model_error * abs(float(st[THETA]))) ** 2)

    def _tuning(self) -> RlsTuning:
        """The compiled step's tuning, built once for the settings in force (not every sample)."""
        if self._tuning_for is not self.settings:
            self._tuning_for, self._tuning_record = self.settings, rls_tuning(self.settings)
        return self._tuning_record

    def _noise_var(self) -> float:
        """The regression's noise variance that weighs the next sample against the prior."""
        s, st = self.settings, self.state
        if not s.residual_weighting or st[UPDATES] < max(s.correlation_samples, 1.0):
            # fewer updates than one correlation length: not one independent residual yet
            return s.regression_noise**2
        return max(st[RESIDUAL_VAR] * s.correlation_samples, 1e-8)

    def is_excited(self, roll: float, roll_rate: float, lateral_acceleration: float) -> bool:
        """Whether a sample is informative enough to update the estimate.

        Parameters
        ----------
        roll : float
            Roll angle [rad].
        roll_rate : float
            Roll rate [rad/s] (NaN counts as zero).
        lateral_acceleration : float
            Lateral acceleration [m/s^2].

        Returns
        -------
        bool
            |a_y| and |roll| above their thresholds, |a_y| below the ceiling, the roll rate
            and the (filtered, last sample's) roll acceleration bounded (see :class:`RlsSettings`).
        """
        s = self.settings
        if math.isnan(roll) or math.isnan(lateral_acceleration):
            return False
        rate = 0.0 if math.isnan(roll_rate) else abs(roll_rate)
        a = abs(lateral_acceleration)
        return (
            s.min_lateral_acceleration < a < s.max_lateral_acceleration
            and abs(roll) > s.min_roll
            and rate < s.max_roll_rate
            and abs(self.state[ACCEL_FILTERED]) < s.max_roll_acceleration
        )

    @property
    def cg_height(self) -> float:
        """Current estimate [m] (the prior before the first update)."""
        return float(self.state[THETA])

    @property
    def updates(self) -> int:
        """Number of samples that updated the estimate."""
        return int(self.state[UPDATES])

    def step(
        self,
        t: float,
        roll: float,
        roll_rate: float,
        lateral_acceleration: float,
        mass: float | None = None,
        roll_stiffness: float | None = None,
        roll_damping: float | None = None,
    ) -> float:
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
        mass : float, optional
            The vehicle's mass [kg] (an estimate of it); default the model's. The roll inertia
            follows it and the current height as a payload would (:func:`loaded_roll_inertia`).
        roll_stiffness : float, optional
            The roll stiffness [N m/rad] at that load (progressive springs stiffen under a
            payload); default the model's.
        roll_damping : float, optional
            The roll damping [N m s/rad] the body's roll rate sees; default the model's
            (0.5 c l_s^2).

        Returns
        -------
        float
            CG height estimate [m].
        """
        dt = 0.0 if self.t_last is None else t - self.t_last
        if self.t_last is not None and not dt > 0:
            raise InputError(f"time must increase: {t} after {self.t_last}")
        self.t_last = t
        s, p = self.settings, self.params
        self.excited = self.is_excited(roll, roll_rate, lateral_acceleration)
        saved = self.state.copy()
        if not self.excited:
            lateral_acceleration = math.nan  # the derivative filter still runs, no update
        m = p.mass if mass is None or not math.isfinite(mass) or mass <= 0 else float(mass)
        # the payload between the bounds of the estimate (the wheel centre, the roof), at most 2 m off
        heights = (max(s.min_height - p.cg_height, -2.0), min(s.max_height - p.cg_height, 2.0))
        inertia = loaded_roll_inertia(p.mass, p.cg_height, p.roll_inertia, m, self.cg_height, heights)
        model = RlsModel(
            float(m),
            float(p.roll_stiffness if roll_stiffness is None else roll_stiffness),
            float(0.5 * p.damping * p.spring_spacing**2 if roll_damping is None else roll_damping),
            float(inertia),
            0.0 if p.gravity_arm is None else float(p.gravity_arm),
            p.gravity_arm is not None,
        )
        self.forgetting_used = rls_step(
            self.state, dt, roll, roll_rate, lateral_acceleration, model, self._tuning(), self._noise_var()
        )
        if self.excited and not s.min_height <= self.state[THETA] <= s.max_height:
            # a physically impossible value is never the estimate: the update is rejected
            self.state[[THETA, COV, ALARM, UPDATES]] = saved[[THETA, COV, ALARM, UPDATES]]
            self.rejected += 1
            self.excited = False
            self.forgetting_used = 0.0
        return self.cg_height
