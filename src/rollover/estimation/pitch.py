"""The CG height from the pitch under braking and acceleration: the longitudinal load transfer
the springs carry, against the longitudinal acceleration.

Why pitch: steady roll balances m a_y h against the roll stiffness, which the anti-roll bars
set and a vehicle file may not know; the pitch moment m a_x h is carried by the springs alone
(an anti-roll bar twists only when the two wheels of an axle move apart), whose rates the file
does know. So the front-rear spring-force transfer under a_x measures the product m h without
the roll stiffness (docs/estimation.md, errata R10).

The balance (full car, tire forces at the contact patches, quasi-static, level road): the
moment about the CG of the tire forces is zero, so with L the wheelbase, dF_f and dF_r the
axle loads' changes since static and theta the body pitch (nose down positive),

    L (dF_r - dF_f) / 2 = m h a_x - m g h_m theta

where h_m is the depth of the suspension mounts below the CG: a pitched body moves the contact
patches along the body against the CG, the pitch analogue of the roll's gravity arm. The
massless-wheel corner passes the spring (and damper) force to the tire, so the spring forces
the deflection sensors give, at the file's spring curve, stand for dF. The CG height above
the ground the regression returns is m h / m_file: the CG height at the file's mass.

What else moves it: the springs are progressive and the deflection sensors read from the
truth's own static compression, so a heavier car's springs are stiffer there than the file's
at its static load. The regression then reads m_file h mu^(1 - beta) with mu = m / m_file and
beta = d log k / d log F at the static load (:func:`spring_load_exponent`: about 0.5 for the
bundled cars); :func:`rollover.monitor.cg_height_posterior.combine` takes it in that form.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from ..errors import RolloverError
from ..models.full_car import corner_geometry
from ..physics import params as P
from ..physics.suspension import spring_force
from ..units import GRAVITY
from ..vehicle.record import Vehicle


class PitchEstimateError(RolloverError, ValueError):
    """Invalid settings of the pitch-based CG-height regression."""


@dataclass(frozen=True)
class PitchSettings:
    """Gates and filters of the pitch-based CG-height regression.

    Parameters
    ----------
    min_accel : float
        A sample updates only when the longitudinal acceleration's magnitude exceeds this
        [m/s^2] (below it the transfer is lost in noise and the pitch in road unevenness).
    max_accel : float
        ... and stays below this [m/s^2] (beyond it wheels lock or spin and the wheel speed no
        longer gives the acceleration).
    time_constant : float
        Time constant of each of the two first-order low-passes both the speed and the load
        transfer pass through before the speed is differentiated [s] (the same filter on
        both keeps them in phase).
    max_lateral : float
        A sample updates only below this lateral acceleration [m/s^2] (NaN: no lateral gate).
    max_jerk : float
        ... and only while the filtered acceleration changes slower than this [m/s^3] (a
        wheel spinning back up after a brake release reads as a sudden acceleration the body
        never had; the pitch mode rings at the ends of a ramp).
    correlation_samples : int
        Samples of one independent piece of information (the filters and the pitch mode make
        neighbouring samples alike): the sigma counts the updates divided by this.
    min_updates : int
        Updates before the fit counts at all (a handful of samples has a residual that says
        nothing of its error).
    """

    min_accel: float = 1.0
    max_accel: float = 6.0
    time_constant: float = 0.1
    max_lateral: float = 2.0
    max_jerk: float = 8.0
    correlation_samples: int = 10
    min_updates: int = 30

    def __post_init__(self) -> None:
        for name in ("min_accel", "max_accel", "time_constant", "max_lateral", "max_jerk"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise PitchEstimateError(f"pitch {name} must be a positive number, got {v!r}")
        if self.max_accel <= self.min_accel:
            raise PitchEstimateError(
                f"pitch max_accel must exceed min_accel, got {self.max_accel!r} <= {self.min_accel!r}"
            )
        for name in ("correlation_samples", "min_updates"):
            c = getattr(self, name)
            if isinstance(c, bool) or not isinstance(c, int) or c < 1:
                raise PitchEstimateError(f"pitch {name} must be an integer >= 1, got {c!r}")


@dataclass(frozen=True)
class PitchGeometry:
    """What the regression takes from the vehicle file.

    Parameters
    ----------
    mass : float
        The file's mass [kg].
    wheelbase : float
        [m].
    mount_depth : float
        Depth of the suspension mounts below the CG [m].
    spring_slots : tuple of int
        Each corner's spring-curve slot in the packed parameters (fl, fr, rr, rl).
    static_compression : tuple of float
        Each corner's static spring compression [m].
    params : numpy.ndarray
        The packed parameters (the spring curves).
    load_exponent : float
        beta = d log k / d log F of the springs at the static load, mean over the axles [-].
    tire_stiffness : float
        Vertical tire stiffness [N/m] (the tires' share of the body's pitch).
    """

    mass: float
    wheelbase: float
    mount_depth: float
    spring_slots: tuple[int, int, int, int]
    static_compression: tuple[float, float, float, float]
    params: np.ndarray
    load_exponent: float
    tire_stiffness: float = math.inf

    @classmethod
    def from_vehicle(cls, vehicle: Vehicle) -> PitchGeometry:
        """The geometry of a vehicle file.

        Parameters
        ----------
        vehicle : Vehicle
            The vehicle the monitor is told.

        Returns
        -------
        PitchGeometry
        """
        p = P.pack(vehicle)
        corners = [corner_geometry(p, i) for i in range(4)]
        wheelbase = float(corners[0][0] - corners[2][0])
        slots = tuple(int(c[2]) for c in corners)
        static = tuple(float(v) for v in p[P.STATIC_COMPRESSION : P.STATIC_COMPRESSION + 4])
        geometry = cls(
            mass=float(vehicle.body.mass),
            wheelbase=wheelbase,
            mount_depth=float(p[P.MOUNT_BELOW_CG]),
            spring_slots=slots,  # type: ignore[arg-type]
            static_compression=static,  # type: ignore[arg-type]
            params=p,
            load_exponent=0.0,
            tire_stiffness=float(p[P.TIRE_VERTICAL_STIFFNESS]),
        )
        beta = 0.5 * (spring_load_exponent(geometry, 0) + spring_load_exponent(geometry, 2))
        return replace(geometry, load_exponent=beta)

    def spring_forces(self, deflections: Sequence[float]) -> tuple[float, float, float, float]:
        """Each corner's spring-force change since static [N] (fl, fr, rr, rl).

        Parameters
        ----------
        deflections : sequence of float
            Spring compressions beyond static (fl, fr, rr, rl) [m].

        Returns
        -------
        tuple of float
        """
        p = self.params
        return tuple(  # type: ignore[return-value]
            spring_force(p, slot, s0 + d, s0) - spring_force(p, slot, s0, s0)
            for slot, s0, d in zip(self.spring_slots, self.static_compression, deflections, strict=True)
        )

    def transfer(self, deflections: Sequence[float]) -> float:
        """m h a_x as the springs carry it: L (dF_r - dF_f) / 2 plus the pitched body's weight shift [N m].

        Parameters
        ----------
        deflections : sequence of float
            Spring compressions beyond static (fl, fr, rr, rl) [m].

        Returns
        -------
        float
        """
        df = self.spring_forces(deflections)
        transfer = 0.5 * self.wheelbase * ((df[2] + df[3]) - (df[0] + df[1]))
        return transfer + self.mass * GRAVITY * self.mount_depth * self.pitch(deflections, df)

    def pitch(self, deflections: Sequence[float], forces: Sequence[float] | None = None) -> float:
        """Body pitch, nose down positive [rad]: the suspensions' and the tires' deflections.

        Parameters
        ----------
        deflections : sequence of float
            Spring compressions beyond static (fl, fr, rr, rl) [m].
        forces : sequence of float, optional
            The corners' load changes [N] (:meth:`spring_forces`; computed when absent): the
            tires deflect by them over the tire stiffness.

        Returns
        -------
        float
        """
        df = self.spring_forces(deflections) if forces is None else forces
        drop = [d + f / self.tire_stiffness for d, f in zip(deflections, df, strict=True)]
        return math.atan2(0.5 * (drop[0] + drop[1]) - 0.5 * (drop[2] + drop[3]), self.wheelbase)


def spring_load_exponent(geometry: PitchGeometry, corner: int) -> float:
    """beta = d log k / d log F of a corner's spring at its static load [-].

    A progressive spring is stiffer under a heavier car: a load share mu of the file's moves
    the local rate by about mu^beta.

    Parameters
    ----------
    geometry : PitchGeometry
        The vehicle's geometry.
    corner : int
        0-3 (fl, fr, rr, rl).

    Returns
    -------
    float
    """
    p, slot, s0 = geometry.params, geometry.spring_slots[corner], geometry.static_compression[corner]

    def rate(x: float, dx: float = 1e-5) -> float:
        return (spring_force(p, slot, x + dx, s0) - spring_force(p, slot, x - dx, s0)) / (2 * dx)

    force, k = spring_force(p, slot, s0, s0), rate(s0)
    dk = (rate(s0 + 1e-4) - rate(s0 - 1e-4)) / 2e-4
    return float(force / k * dk / k)


class PitchCgHeight:
    """The CG height at the file's mass, m h / m_file, from pitch under braking and acceleration.

    One sample at a time: the speed (from the wheels) and the load transfer pass through the
    same two low-passes, the speed is differentiated, and a sample whose acceleration is
    within the gates updates a least-squares fit of the transfer (with the pitch term) on
    the acceleration through the origin.

    Parameters
    ----------
    geometry : PitchGeometry
        The vehicle file's geometry.
    settings : PitchSettings, optional
        Gates and filters.
    prior : tuple of float, optional
        (cg_height, sigma) of an earlier drive's pitch estimate [m], taken as that much
        information already in.
    """

    def __init__(
        self,
        geometry: PitchGeometry,
        settings: PitchSettings | None = None,
        prior: tuple[float, float] | None = None,
    ):
        self.geometry = geometry
        self.settings = settings or PitchSettings()
        self._t: float | None = None
        self._speed = [math.nan, math.nan]  # the two low-passes' states
        self._transfer = [math.nan, math.nan]
        self._filtered_speed = math.nan
        self._sxy = self._sxx = self._syy = 0.0
        self.updates = 0
        self._prior = prior
        self.acceleration = math.nan
        self._settled_at = -math.inf  # no update before the filters have settled after a (re)start

    @property
    def has_prior(self) -> bool:
        """Whether an earlier drive's estimate is in."""
        return self._prior is not None

    def _lowpass(self, state: list[float], value: float, alpha: float) -> float:
        for k in range(2):
            state[k] = value if not math.isfinite(state[k]) else state[k] + alpha * (value - state[k])
            value = state[k]
        return value

    def reset_filters(self) -> None:
        """Forget the filters' states (after a gap in the data); the fit is kept."""
        self._t = None
        self._speed = [math.nan, math.nan]
        self._transfer = [math.nan, math.nan]
        self._filtered_speed = math.nan
        self.acceleration = math.nan

    def step(
        self, t: float, speed: float, deflections: Sequence[float], lateral_acceleration: float = 0.0
    ) -> bool:
        """Take one sample; whether it updated the fit.

        Parameters
        ----------
        t : float
            Time [s].
        speed : float
            Vehicle speed from the wheel speeds [m/s] (NaN: missing).
        deflections : sequence of float
            Spring compressions beyond static (fl, fr, rr, rl) [m] (NaN: missing).
        lateral_acceleration : float
            Lateral acceleration [m/s^2], for the lateral gate (NaN passes it: a log without
            the channel is taken as driving straight).

        A sample with a missing reading or a time not after the last one is skipped and the
        filters hold; after a gap longer than two time constants they restart, and no sample
        updates until five time constants later.

        Returns
        -------
        bool
        """
        d = tuple(float(v) for v in deflections)
        if not (math.isfinite(t) and math.isfinite(speed) and all(math.isfinite(v) for v in d)):
            return False  # a missing reading: skipped, the filters hold (a long gap restarts them)
        if self._t is not None and not t > self._t:
            return False  # a repeated or earlier time: skipped
        s, g = self.settings, self.geometry
        dt = math.nan if self._t is None else t - self._t
        if dt > 2.0 * s.time_constant:  # a gap: the filters start again from this sample
            self.reset_filters()
            dt = math.nan
        if not math.isfinite(dt):  # a (re)start: the two filters take 5 time constants to agree
            self._settled_at = t + 5.0 * s.time_constant
        alpha = 1.0 if not math.isfinite(dt) else 1.0 - math.exp(-dt / s.time_constant)
        y = g.transfer(d)  # m h a_x, the pitched body's weight shift added back
        v_f = self._lowpass(self._speed, speed, alpha)
        y_f = self._lowpass(self._transfer, y, alpha)
        previous, self._filtered_speed, self._t = self._filtered_speed, v_f, t
        if not (math.isfinite(dt) and math.isfinite(previous)):
            return False
        a = (v_f - previous) / dt
        jerk = (a - self.acceleration) / dt if math.isfinite(self.acceleration) else math.inf
        self.acceleration = a
        if t < self._settled_at:
            return False
        if not s.min_accel < abs(a) < s.max_accel or not abs(jerk) < s.max_jerk:
            return False
        if math.isfinite(lateral_acceleration) and abs(lateral_acceleration) > s.max_lateral:
            return False
        self._sxy += y_f * a
        self._sxx += a * a
        self._syy += y_f * y_f
        self.updates += 1
        return True

    @property
    def estimate(self) -> tuple[float, float]:
        """The CG height at the file's mass, m h / m_file [m], and its sigma [m] (NaN and inf
        before any update; with a prior, the prior and the fit combined)."""
        mass = self.geometry.mass
        est, var = math.nan, math.inf
        if self.updates >= max(self.settings.min_updates, 2) and self._sxx > 0.0:
            mh = self._sxy / self._sxx
            residual = max(self._syy - mh * self._sxy, 0.0) / (self.updates - 1)
            independent = max(self.updates / self.settings.correlation_samples, 1.0)
            var = residual / self._sxx * self.updates / independent / mass**2
            est = mh / mass
        if self._prior is not None:
            h_p, s_p = self._prior
            if not math.isfinite(est):
                return h_p, s_p
            w_fit, w_prior = 1.0 / max(var, 1e-12), 1.0 / s_p**2
            est = (w_fit * est + w_prior * h_p) / (w_fit + w_prior)
            var = 1.0 / (w_fit + w_prior)
        return est, math.sqrt(var)


@dataclass(frozen=True)
class PitchCgHeightResult:
    """The pitch regression over a log.

    Parameters
    ----------
    cg_height : float
        The CG height above the ground [m], at the mass given (NaN: the log never passed
        the gate).
    sigma : float
        Its standard deviation [m] (inf without updates).
    at_file_mass : float
        The regression's own output, m h / m_file [m].
    updates : int
        Samples that updated the fit.
    informative_s : float
        Time those samples cover [s].
    at_file_mass_series, sigma_series : numpy.ndarray or None
        The regression's output m h / m_file [m] and its sigma [m] after each sample of the log
        (NaN and inf before the fit has its updates), for a combination sample by sample.
    """

    cg_height: float
    sigma: float
    at_file_mass: float
    updates: int
    informative_s: float
    at_file_mass_series: np.ndarray | None = None
    sigma_series: np.ndarray | None = None


def estimate_pitch_cg_height(
    log: pd.DataFrame, vehicle: Vehicle, mass: float | None = None, settings: PitchSettings | None = None
) -> PitchCgHeightResult:
    """The CG height from the pitch under braking and acceleration over a whole log.

    It needs the wheel-speed channel ``meas_vx`` and the four suspension deflections
    ``meas_susp_fl`` ... ``meas_susp_rl`` (``meas_ay``, where present, gates out cornering).
    The regression reads m h / m_file whatever the roll stiffness; told the mass
    (:func:`rollover.estimation.mass.estimate_mass` from the drive and brake torques) it
    returns h = (m h / m_file) / mu^(1 - beta), the springs' load exponent beta accounting
    for the stiffer springs under a heavier car (module docstring).

    Parameters
    ----------
    log : pandas.DataFrame
        Normalised log (``rollover.io.logs.normalise``).
    vehicle : Vehicle
        The vehicle file.
    mass : float, optional
        The vehicle's mass [kg]; default the file's.
    settings : PitchSettings, optional
        Gates and filters.

    Returns
    -------
    PitchCgHeightResult

    Raises
    ------
    PitchEstimateError
        When the log lacks a channel the regression needs, or the mass is not a positive number.
    """
    needed = ["t", "meas_vx"] + [f"meas_susp_{w}" for w in ("fl", "fr", "rr", "rl")]
    missing = [c for c in needed if c not in log.columns]
    if missing:
        raise PitchEstimateError(f"the pitch regression needs the log's {', '.join(missing)}")
    if mass is not None and not (isinstance(mass, (int, float)) and math.isfinite(mass) and mass > 0):
        raise PitchEstimateError(f"mass must be a positive number of kg, got {mass!r}")
    geometry = PitchGeometry.from_vehicle(vehicle)
    est = PitchCgHeight(geometry, settings)
    t = log["t"].to_numpy(dtype=float)
    vx = log["meas_vx"].to_numpy(dtype=float)
    ay = log["meas_ay"].to_numpy(dtype=float) if "meas_ay" in log.columns else np.full(len(t), math.nan)
    d = log[needed[2:]].to_numpy(dtype=float)
    dt = np.diff(t, prepend=t[0] if len(t) else 0.0)
    informative = 0.0
    series = np.full(len(t), np.nan)
    sigmas = np.full(len(t), np.inf)
    for k in range(len(t)):
        if est.step(float(t[k]), float(vx[k]), d[k], float(ay[k])):
            informative += float(dt[k])
            series[k], sigmas[k] = est.estimate
        elif k:
            series[k], sigmas[k] = series[k - 1], sigmas[k - 1]  # no update: the estimate holds
    h_file, sigma = est.estimate
    mu = 1.0 if mass is None else mass / geometry.mass
    scale = mu ** (1.0 - geometry.load_exponent)
    return PitchCgHeightResult(
        h_file / scale, sigma / scale, h_file, est.updates, informative, series, sigmas
    )
