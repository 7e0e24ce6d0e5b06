"""Vehicle mass from the longitudinal dynamics: a recursive mass-and-grade estimator.

Driving straight, the wheels' torques balance the car's inertia and the grade:

    (T_drive - T_brake) / r = m_eq (dv/dt) + m g sin(grade),
    m_eq = m + 4 I_wheel / r_e^2  (the wheels' rotary inertia seen at the contact patch),

linear in theta = [m_eq, m g sin(grade)] with the regressor psi = [dv/dt, 1]. The speed is
the wheel-speed reading, differentiated through a first-order filter s / (tau s + 1); the
force goes through the same 1 / (tau s + 1), so the filter does not bias the regression. An
update needs excitation (|dv/dt| beyond a threshold, at speed, the handwheel near centre so
the lateral forces do not take part); a forgetting factor lets the grade change. Aerodynamic
drag and rolling resistance are not modelled (the package's full car has neither).

The covariance is honest: the RLS gain is scaled by the running residual variance, so
``sigma`` is the parameter's standard deviation, inflated by the residuals' correlation
time and floored by a model-error share.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..errors import InputError
from ..units import DEG, GRAVITY
from ..vehicle.record import Vehicle

SETTLE_TIME_CONSTANTS = 5.0  # filter time constants after a restart before the filters update


@dataclass(frozen=True)
class MassSettings:
    """Settings of the mass-and-grade estimator.

    Parameters
    ----------
    forgetting : float
        Forgetting factor per updating sample in (0, 1] (0.998: about 5 s of excitation).
    tau : float
        Time constant of the derivative filter [s].
    min_acceleration : float
        Update only while |dv/dt| exceeds this [m/s^2].
    min_speed : float
        Update only above this speed [m/s] (the brakes fade in near standstill).
    max_handwheel : float
        Update only while |handwheel| is below this [rad].
    max_lateral_acceleration : float
        Update only while |a_y| (the accelerometer's) is below this [m/s^2]: in a turn or
        a slide the tires' cornering drag decelerates the car without any brake torque.
    max_yaw_rate : float
        Update only while |yaw rate| is below this [rad/s].
    prior_sigma : float
        Standard deviation of the prior mass [kg].
    force_noise : float
        Nominal standard deviation of the force residual [N] that weighs each sample (the
        reported sigma is rescaled by the residuals' actual variance).
    max_gap : float
        A gap in the log longer than this [s] restarts the derivative filters (a stop, a
        new trip).
    correlation_samples : float
        Samples over which the residuals are correlated (the covariance is inflated by it).
    model_error : float
        Relative model-error floor of the mass's sigma [-].
    loaded_radius : bool
        Take each sample's force through the tires' effective radius at the mass estimated so
        far (:func:`effective_radii`); False: at the vehicle file's mass.
    """

    forgetting: float = 0.998
    tau: float = 0.2
    min_acceleration: float = 0.5
    min_speed: float = 3.0
    max_handwheel: float = 5.0 * DEG
    max_lateral_acceleration: float = 1.0
    max_yaw_rate: float = 5.0 * DEG
    prior_sigma: float = 300.0
    force_noise: float = 200.0
    max_gap: float = 0.5
    correlation_samples: float = 20.0
    model_error: float = 0.025
    loaded_radius: bool = True

    def __post_init__(self) -> None:
        if not 0.0 < self.forgetting <= 1.0:
            raise InputError(f"forgetting must be in (0, 1], got {self.forgetting!r}")
        for name in ("tau", "prior_sigma", "correlation_samples", "force_noise", "max_gap"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"{name} must be a finite number > 0, got {v!r}")
        for name in (
            "min_acceleration",
            "min_speed",
            "max_handwheel",
            "max_lateral_acceleration",
            "max_yaw_rate",
            "model_error",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise InputError(f"{name} must be a finite number >= 0, got {v!r}")


def rotating_mass(vehicle: Vehicle) -> float:
    """The four wheels' rotary inertia as a mass at the contact patch [kg].

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    float
        4 I_wheel / r_e^2, r_e the effective rolling radius at the mean static load.
    """
    re = vehicle.tire.radius - 0.25 * sum(vehicle.static_loads) / vehicle.tire.vertical_stiffness
    return 4.0 * vehicle.tire.wheel_inertia / re**2


def effective_radii(vehicle: Vehicle, mass: float | np.ndarray | None = None) -> tuple:
    """Each axle's effective rolling radius r - F_z / K_vertical at the static load [m].

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    mass : float or numpy.ndarray, optional
        The loaded mass [kg]: the payload ``mass - vehicle mass`` adds its weight to the axles as
        the CG's position shares it (a payload compresses the tires: 300 kg on the thesis car take
        2.6 mm off 0.27 m, which read the mass 2 % low). Default the vehicle's own mass.

    Returns
    -------
    tuple
        ``(front, rear)``, floats or arrays like ``mass``.
    """
    kt = vehicle.tire.vertical_stiffness
    r = vehicle.tire.radius
    loads = vehicle.static_loads
    b = vehicle.body
    payload = 0.0 if mass is None else np.asarray(mass, dtype=float) - b.mass
    front_share = b.cg_to_rear_axle / vehicle.wheelbase
    extra_front = 0.5 * payload * GRAVITY * front_share
    extra_rear = 0.5 * payload * GRAVITY * (1.0 - front_share)
    return (
        r - (0.5 * (loads[0] + loads[1]) + extra_front) / kt,
        r - (0.5 * (loads[2] + loads[3]) + extra_rear) / kt,
    )


def wheel_force(
    vehicle: Vehicle,
    drive_torque: np.ndarray,
    brake_torque: np.ndarray,
    mass: float | np.ndarray | None = None,
) -> np.ndarray:
    """Total longitudinal force the torques put on the road [N].

    Each axle's torque acts through its effective rolling radius at the static load
    (r - F_z / K_vertical, thesis (2.31), :func:`effective_radii`), about 10 % below the
    unloaded radius: dividing by the unloaded radius would read the mass 10 % low.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (its driven axle, brake split and static loads).
    drive_torque, brake_torque : numpy.ndarray
        Total drive and brake torques [N m] (the brake's sign: positive retards).
    mass : float or numpy.ndarray, optional
        The loaded mass [kg] the static loads are taken at; default the vehicle's.

    Returns
    -------
    numpy.ndarray
        (T_drive / r_e,drive) - (T_brake share / r_e per axle).
    """
    re_front, re_rear = effective_radii(vehicle, mass)
    axle = vehicle.drivetrain.driven_axle
    re_drive = {"front": re_front, "rear": re_rear}.get(axle, 0.5 * (re_front + re_rear))
    share = vehicle.drivetrain.brake_front_share
    return drive_torque / re_drive - brake_torque * (share / re_front + (1.0 - share) / re_rear)


class WheelSlip:
    """Mean longitudinal slip ratio of the four wheels that the torques ask for [-].

    The wheel-speed reading is the wheels' mean surface speed, v (1 + slip): under a drive
    torque the driven wheels run a few per cent fast, under braking all run slow. Left in, that
    slip changes with the torque and reads the mass some 5 % low. Each wheel's slip is its
    force over the tire's slip stiffness at its load (the magic formula's slope at zero slip:
    tracking for drive, braking for brake), the load moved by the longitudinal load transfer
    F h / L (the file's CG height). The slip stiffnesses are tabulated over the load once.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    """

    def __init__(self, vehicle: Vehicle):
        from ..physics.tire import longitudinal_curve

        self.vehicle = vehicle
        kt = vehicle.tire.vertical_stiffness
        r = vehicle.tire.radius
        loads = vehicle.static_loads
        axle = vehicle.drivetrain.driven_axle
        self.drive_share = {"front": (0.5, 0.5, 0.0, 0.0), "rear": (0.0, 0.0, 0.5, 0.5)}.get(
            axle, (0.25,) * 4
        )
        bf = vehicle.drivetrain.brake_front_share
        self.brake_share = (0.5 * bf, 0.5 * bf, 0.5 * (1 - bf), 0.5 * (1 - bf))
        eps = 0.002
        self.loads, self.radii, self.grids, self.c_drive, self.c_brake = [], [], [], [], []
        for i in range(4):
            fz0 = loads[i]
            grid = fz0 + np.linspace(-0.6, 0.6, 13) * fz0
            c_drive = np.empty(len(grid))
            c_brake = np.empty(len(grid))
            for j, fz in enumerate(grid):
                f = longitudinal_curve(vehicle, fz, np.array([-eps, eps]))
                c_brake[j], c_drive[j] = -f[0] / eps, f[1] / eps
            self.loads.append(fz0)
            self.radii.append(r - fz0 / kt)
            self.grids.append(grid)
            self.c_drive.append(c_drive)
            self.c_brake.append(c_brake)

    def __call__(self, drive_torque, brake_torque):
        """The mean slip ratio for total drive and brake torques [N m] (arrays or floats).

        Parameters
        ----------
        drive_torque, brake_torque : float or numpy.ndarray
            Total drive and brake torques [N m].

        Returns
        -------
        float or numpy.ndarray
            The mean slip ratio, like the torques.
        """
        v = self.vehicle
        # the longitudinal load transfer moves each wheel's load, and with it its slip stiffness:
        # the unloaded rear wheels slip more under braking (F h / L over the axle's two wheels)
        force = wheel_force(v, drive_torque, brake_torque)
        transfer = 0.5 * force * v.body.cg_height / v.wheelbase
        slip = 0.0
        for i in range(4):
            grid = self.grids[i]
            fz = self.loads[i] + (-transfer if i < 2 else transfer)
            fz = np.clip(fz, grid[0], grid[-1])
            re = self.radii[i]
            slip = slip + self.drive_share[i] * drive_torque / re / np.interp(fz, grid, self.c_drive[i])
            slip = slip - self.brake_share[i] * brake_torque / re / np.interp(fz, grid, self.c_brake[i])
        return 0.25 * slip


def wheel_slip(vehicle: Vehicle, drive_torque: np.ndarray, brake_torque: np.ndarray) -> np.ndarray:
    """Mean longitudinal slip ratio of the four wheels that the torques ask for [-] (:class:`WheelSlip`).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    drive_torque, brake_torque : numpy.ndarray
        Total drive and brake torques [N m].

    Returns
    -------
    numpy.ndarray
        The mean slip ratio per sample.
    """
    return np.asarray(
        WheelSlip(vehicle)(np.asarray(drive_torque, dtype=float), np.asarray(brake_torque, dtype=float))
    )


class MassTracker:
    """The mass-and-grade estimator, one sample at a time (the monitor's; :func:`estimate_mass`
    runs it over a log).

    Parameters
    ----------
    vehicle : Vehicle
        The nominal vehicle (the prior mass, the tire radius, the wheels' inertia).
    settings : MassSettings, optional
        Thresholds, forgetting and the prior.
    prior : tuple of float, optional
        ``(mass, sigma)`` [kg] of a drive so far to start from; default the file's mass with
        ``settings.prior_sigma``.
    """

    def __init__(self, vehicle: Vehicle, settings: MassSettings | None = None, prior: tuple | None = None):
        s = self.settings = settings or MassSettings()
        self.vehicle = vehicle
        self.slip = WheelSlip(vehicle)
        self.m0 = m0 = vehicle.body.mass
        self.rot = rotating_mass(vehicle)
        start, prior_sigma = (m0, s.prior_sigma) if prior is None else (float(prior[0]), float(prior[1]))
        if not (
            math.isfinite(start)
            and 0.5 * m0 <= start <= 2.0 * m0
            and math.isfinite(prior_sigma)
            and prior_sigma > 0
        ):
            raise InputError(
                f"mass prior must be (mass within 0.5-2 x the file's, sigma > 0) in kg, got {prior!r}"
            )
        self.has_prior = prior is not None
        self.theta = np.array([start + self.rot, 0.0])
        # information in units of the data: normalised by the residual variance in sigma
        self.info = np.diag([1.0 / prior_sigma**2, 1.0 / (m0 * GRAVITY * 0.1) ** 2])  # grade within ~6 deg
        self.b = self.info @ self.theta
        self.prior_sigma = prior_sigma
        self.res_var = math.nan
        self.v1 = self.v2 = self.f1 = self.f2 = math.nan
        self.t_last: float | None = None
        self.settled_at = -math.inf
        self.updates = 0
        self.mass = start
        self.sigma = math.hypot(prior_sigma, s.model_error * start)
        self.grade = 0.0

    def force(self, drive_torque: float, brake_torque: float) -> float:
        """The torques' force on the road [N] through each axle's effective radius at the load
        the estimate so far says (a payload compresses the tires), or the file's
        (``settings.loaded_radius`` false).

        Parameters
        ----------
        drive_torque, brake_torque : float
            Total drive and brake torques [N m].

        Returns
        -------
        float
        """
        mass = self.mass if self.settings.loaded_radius else None
        return float(wheel_force(self.vehicle, drive_torque, brake_torque, mass))

    def step(
        self,
        t: float,
        wheel_speed: float,
        drive_torque: float,
        brake_torque: float,
        handwheel: float = 0.0,
        lateral_acceleration: float = 0.0,
        yaw_rate: float = 0.0,
    ) -> bool:
        """Take one sample; whether it updated the estimate.

        Parameters
        ----------
        t : float
            Time [s].
        wheel_speed : float
            Wheel-speed reading [m/s] (NaN: skipped).
        drive_torque, brake_torque : float
            Total drive and brake torques at the wheels [N m] (NaN: skipped).
        handwheel : float
            Handwheel angle [rad] (NaN counts as straight).
        lateral_acceleration : float
            Lateral acceleration [m/s^2] (NaN counts as none).
        yaw_rate : float
            Yaw rate [rad/s] (NaN counts as none).

        Returns
        -------
        bool
        """
        v = wheel_speed / (1.0 + float(self.slip(drive_torque, brake_torque)))
        force = float(wheel_force(self.vehicle, drive_torque, brake_torque))
        return self._update(
            t, v, force, drive_torque, brake_torque, handwheel, lateral_acceleration, yaw_rate
        )

    def _update(self, t, v, force, drive, brake, hw, ay, yaw) -> bool:
        s = self.settings
        if math.isnan(v) or math.isnan(force):
            # skipped: the next sample's step (and the gap test) runs from the last one used,
            # so a missing reading does not put two samples' change of speed into one step
            return False
        dt = t - self.t_last if self.t_last is not None else 0.0
        self.t_last = t
        excited = False
        if math.isnan(self.v1) or dt > s.max_gap:
            self.v1 = self.v2 = v  # the first sample, or after a gap in the log: the filters restart
            self.f1 = self.f2 = force
            # and settle before they update: restarted at rest in mid-braking, the speed's
            # derivative ramps up from zero under the full force and would read the mass high
            self.settled_at = t + SETTLE_TIME_CONSTANTS * s.tau
            return False
        if not dt > 0:
            return False
        force_k = self.force(drive, brake) if s.loaded_radius else force
        # two first-order lags in series on both sides: the speed's derivative through
        # s / (tau s + 1)^2 carries little of the wheel-speed noise (noise on the regressor
        # would bias the mass low)
        w = math.exp(-dt / s.tau)
        self.v1 = w * self.v1 + (1.0 - w) * v
        self.v2 = w * self.v2 + (1.0 - w) * self.v1
        self.f1 = w * self.f1 + (1.0 - w) * force_k
        self.f2 = w * self.f2 + (1.0 - w) * self.f1
        # v1 - v2 = w / (1 - w) L^2 (v_k - v_{k-1}) for the discrete lag L = (1 - w) / (1 - w z^-1):
        # the same L^2 as the force's. (v1 - v2) / tau has a DC gain of w dt / (tau (1 - w)),
        # 0.975 at 100 Hz and tau = 0.2 s, which read the mass 2.5 % high
        accel = (self.v1 - self.v2) * (1.0 - w) / (w * dt)
        f_f, v_f = self.f2, self.v2
        straight = (
            not abs(hw) > s.max_handwheel
            and not abs(ay) > s.max_lateral_acceleration
            and not abs(yaw) > s.max_yaw_rate
        )
        settled = t >= self.settled_at
        if settled and abs(accel) > s.min_acceleration and v_f > s.min_speed and straight:
            lam = s.forgetting
            psi = np.array([accel, 1.0])
            e = f_f - psi @ self.theta
            # residual variance, running with the same memory (seeded by the first residual)
            self.res_var = e * e if math.isnan(self.res_var) else lam * self.res_var + (1.0 - lam) * e * e
            r = s.force_noise**2
            info = lam * self.info + np.outer(psi, psi) / r
            b = lam * self.b + psi * f_f / r
            candidate = np.linalg.solve(info, b)
            # a physically impossible mass is never the estimate: the update is not taken
            if 0.5 * self.m0 <= candidate[0] - self.rot <= 2.0 * self.m0:
                self.info, self.b, self.theta = info, b, candidate
                self.updates += 1
                excited = True
        self._publish()
        return excited

    def _publish(self) -> None:
        s = self.settings
        cov = np.linalg.inv(self.info)
        self.mass = float(self.theta[0] - self.rot)
        # the covariance scaled by the residuals' variance against the nominal one
        scale = 1.0 if math.isnan(self.res_var) else s.correlation_samples * self.res_var / s.force_noise**2
        sd = math.sqrt(max(cov[0, 0], 0.0) * scale)
        self.sigma = math.hypot(min(sd, self.prior_sigma), s.model_error * self.mass)
        self.grade = math.asin(max(-1.0, min(1.0, self.theta[1] / (max(self.mass, 1.0) * GRAVITY))))


def estimate_mass(log: pd.DataFrame, vehicle: Vehicle, settings: MassSettings | None = None) -> pd.DataFrame:
    """Mass (and grade) over a log, from the drive and brake torques against the acceleration.

    Parameters
    ----------
    log : pandas.DataFrame
        Normalised log with ``t``, ``meas_vx`` (wheel speed), ``drive_torque`` and
        ``brake_torque`` (total at the wheels [N m], as a CAN bus reports them) and optionally
        ``meas_handwheel``.
    vehicle : Vehicle
        The nominal vehicle (the prior mass, the tire radius, the wheels' inertia).
    settings : MassSettings, optional
        Thresholds, forgetting and the prior.

    Returns
    -------
    pandas.DataFrame
        ``t, mass`` [kg], ``mass_sigma`` [kg], ``grade`` [rad] and ``mass_excited`` (the sample
        updated the estimate). Without the torque columns the mass is the vehicle file's with
        its prior sigma throughout.
    """
    s = settings or MassSettings()
    t = log["t"].to_numpy(dtype=float)
    n = len(t)
    m0 = vehicle.body.mass
    mass = np.full(n, m0)
    sigma = np.full(n, s.prior_sigma)
    grade = np.zeros(n)
    excited = np.zeros(n, dtype=bool)
    if not {"drive_torque", "brake_torque", "meas_vx"} <= set(log.columns):
        return pd.DataFrame(
            {"t": t, "mass": mass, "mass_sigma": sigma, "grade": grade, "mass_excited": excited}
        )
    tracker = MassTracker(vehicle, s)
    drive = log["drive_torque"].to_numpy(dtype=float)
    brake = log["brake_torque"].to_numpy(dtype=float)
    # the wheels' surface speed over (1 + slip): the car's speed (whole columns at once)
    v = log["meas_vx"].to_numpy(dtype=float) / (1.0 + wheel_slip(vehicle, drive, brake))
    force = wheel_force(vehicle, drive, brake)
    zeros = np.zeros(n)
    hw, ay, yaw = (
        log[c].to_numpy(dtype=float) if c in log else zeros
        for c in ("meas_handwheel", "meas_ay", "meas_yaw_rate")
    )
    for k in range(n):
        excited[k] = tracker._update(t[k], v[k], force[k], drive[k], brake[k], hw[k], ay[k], yaw[k])
        mass[k], sigma[k], grade[k] = tracker.mass, tracker.sigma, tracker.grade
    return pd.DataFrame({"t": t, "mass": mass, "mass_sigma": sigma, "grade": grade, "mass_excited": excited})
