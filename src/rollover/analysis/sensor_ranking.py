"""The candidate sensor sets of thesis 6.2 ranked by the information their outputs carry
about roll angle and load-transfer ratio, under a cost (``rollover sensors rank``).

- :func:`rank_sensor_sets` -- each set's roll and LTR bounds from the full car's trajectory
  gramian (:func:`rollover.analysis.vehicle_observability.trajectory_gramian`) over the
  ranking maneuvers, one maneuver's perturbed runs shared by every set;
- :func:`variance_bounds` -- a gramian's bounds under the weak prior of
  :func:`prior_covariance`;
- :func:`achieved_roll_error` -- what an observer built for a set reaches (``--check``).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..maneuvers import standard as M
from ..models import full_car as FC
from ..sim.simulate import simulate
from ..standards.procedures import build
from ..units import DEG, KMH
from ..vehicle.record import Vehicle
from .vehicle_observability import FULL_PERTURBATION, TrajectoryGramian, _trajectory_gramian

SENSOR_SETS = {
    "thesis: vx + ay + 4 suspensions": ("vx", "ay", "susp_fl", "susp_fr", "susp_rr", "susp_rl"),
    "vx + ay + 2 suspensions (left side)": ("vx", "ay", "susp_fl", "susp_rl"),
    "vx + ay + 2 suspensions (front axle)": ("vx", "ay", "susp_fl", "susp_fr"),
    "Rajamani dynamic: ay + roll gyro": ("ay", "roll_rate"),
    "Rajamani kinematic: roll gyro + tilt": ("roll_rate", "tilt"),
    "vx + ay + yaw gyro": ("vx", "ay", "yaw_rate"),
    "vx + ay + yaw and roll gyros": ("vx", "ay", "yaw_rate", "roll_rate"),
    "monitor: vx + ay + gyros + 4 suspensions": (
        "vx",
        "ay",
        "yaw_rate",
        "roll_rate",
        "susp_fl",
        "susp_fr",
        "susp_rr",
        "susp_rl",
    ),
}
# relative cost of a sensor (ASSUMED, for the ranking): wheel speeds come with ABS, the
# accelerometer and yaw gyro with ESC; a roll gyro and a tilt sensor are extra parts, a
# suspension height sensor is an extra part at each corner
SENSOR_COST = {
    "vx": 0.0,
    "ay": 0.5,
    "yaw_rate": 0.5,
    "roll_rate": 1.0,
    "tilt": 1.0,
    "susp_fl": 1.5,
    "susp_fr": 1.5,
    "susp_rr": 1.5,
    "susp_rl": 1.5,
}


def prior_covariance(names) -> np.ndarray:
    """Weak prior on the initial state: 10 x each state's perturbation, 1 deg/s for a bias.

    Parameters
    ----------
    names : sequence of str
        State names (full-car states, then biases).

    Returns
    -------
    numpy.ndarray
    """
    n_bias = len(names) - FC.N_STATES
    return np.diag(np.concatenate([(10 * FULL_PERTURBATION) ** 2, np.full(n_bias, (1.0 * DEG) ** 2)]))


def variance_bounds(tg: TrajectoryGramian) -> tuple[float, float]:
    """RMS over the points of the roll and LTR standard-deviation bounds.

    Parameters
    ----------
    tg : TrajectoryGramian
        Gramians of one sensor set.

    Returns
    -------
    (float, float)
        Roll bound [rad], LTR bound.
    """
    p0_inv = np.linalg.inv(prior_covariance(tg.names))
    roll_var, ltr_var = [], []
    for w, g in zip(tg.gramians, tg.ltr_gradients, strict=True):
        cov = np.linalg.inv(w + p0_inv)
        roll_var.append(cov[FC.ROLL, FC.ROLL])
        ltr_var.append(float(g @ cov @ g))
    return math.sqrt(float(np.mean(roll_var))), math.sqrt(float(np.mean(ltr_var)))


# trajectory_gramian's options past the channels, and their defaults
_GRAMIAN_DEFAULTS = {"points": 12, "window": 0.5, "dt": 1e-3, "record_every": 10}


def rank_sensor_sets(vehicle: Vehicle, maneuvers, sets=None, **kwargs) -> list[dict]:
    """Rank sensor sets by the roll and LTR bounds their outputs give, with their cost.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    maneuvers : sequence of (Maneuver, float)
        Maneuvers and entry speeds [m/s]; the bounds are averaged over them.
    sets : dict, optional
        Name to channels; ``SENSOR_SETS`` by default.
    **kwargs
        Passed to :func:`trajectory_gramian`: ``points``, ``window``, ``dt``,
        ``record_every``. Its perturbed runs are simulated once a maneuver and read by every
        set (the runs do not depend on the channels).

    Returns
    -------
    list of dict
        One a set, best roll bound first: ``name``, ``channels``, ``cost``,
        ``roll_bound_deg``, ``ltr_bound``.
    """
    sets = sets or SENSOR_SETS
    options = {**_GRAMIAN_DEFAULTS, **kwargs}
    if set(options) != set(_GRAMIAN_DEFAULTS):
        unknown = ", ".join(sorted(set(options) - set(_GRAMIAN_DEFAULTS)))
        raise TypeError(f"rank_sensor_sets got unexpected options: {unknown}")
    bounds: dict[str, list[tuple[float, float]]] = {name: [] for name in sets}
    for man, speed in maneuvers:
        runs: dict = {}  # one simulation a perturbed run, shared by every set
        for name, channels in sets.items():
            tg = _trajectory_gramian(vehicle, man, speed, channels, runs=runs, **options)
            bounds[name].append(variance_bounds(tg))
    out = []
    for name, channels in sets.items():
        rolls = [r for r, _ in bounds[name]]
        ltrs = [ltr for _, ltr in bounds[name]]
        out.append(
            {
                "name": name,
                "channels": tuple(channels),
                "cost": sum(SENSOR_COST[c] for c in channels),
                "roll_bound_deg": float(np.mean(rolls)) / DEG,
                "ltr_bound": float(np.mean(ltrs)),
            }
        )
    return sorted(out, key=lambda r: r["roll_bound_deg"])


def achieved_roll_error(vehicle: Vehicle, maneuvers, channels, seeds=(1, 2)) -> float:
    """RMS roll error [deg] an observer reaches with only ``channels``, over maneuvers and seeds.

    Each set runs the observer built for it: roll gyro + tilt Rajamani's kinematic
    observer (4)-(5), lateral accelerometer + roll gyro his dynamic observer (16)-(17), any
    other set the monitor's full-car EKF with the other channels left NaN (the filter skips
    them).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    maneuvers : sequence of (Maneuver, float)
        Maneuvers and entry speeds [m/s].
    channels : sequence of str
        Sensor channels.
    seeds : sequence of int
        Sensor-noise seeds.

    Returns
    -------
    float
    """
    from ..estimation import signals as S
    from ..estimation.complementary import DynamicObserver, KinematicObserver
    from ..estimation.model_observers import FullCarKalmanObserver
    from ..models.roll_plane import RollPlaneParams
    from ..physics.sensors import with_measurements

    channels = set(channels)
    if "tilt" in channels and channels != {"roll_rate", "tilt"}:
        raise InputError(
            "a set with a tilt sensor is evaluated only as roll gyro + tilt (the kinematic observer)"
        )

    def observer():
        if channels == {"roll_rate", "tilt"}:
            return KinematicObserver()
        if channels == {"ay", "roll_rate"}:
            return DynamicObserver(RollPlaneParams.from_vehicle(vehicle))
        return FullCarKalmanObserver(vehicle)

    keep = {f"meas_{c}" for c in channels} | {"meas_handwheel"}
    errors = []
    for man, speed in maneuvers:
        truth = simulate(vehicle, man, speed, dt=1e-3, record_every=10)
        for seed in seeds:
            log = with_measurements(truth.table, seed=seed)
            z_all = S.measurement_matrix(log)
            for i, name in enumerate(S.MEAS_NAMES):
                if name not in keep:
                    z_all[:, i] = np.nan
            obs = observer()
            est = np.empty(len(log))
            for k, (t, z) in enumerate(zip(log["t"].to_numpy(), z_all, strict=True)):
                obs.step(float(t), z, 0.0)
                est[k] = obs.roll
            errors.append(est - log["roll"].to_numpy())
    e = np.concatenate(errors)
    return float(np.sqrt(np.mean(e**2))) / DEG


def ranking_maneuvers(vehicle: Vehicle) -> list[tuple[M.Maneuver, float]]:
    """The maneuvers the sensor ranking averages over: sine with dwell at 80 km/h (5 A) and
    a fishhook at 60 km/h, below the tip-up speed of the presets.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    list of (Maneuver, float)
    """
    return [
        (build("sine-with-dwell", vehicle, 80 * KMH), 80 * KMH),
        (build("fishhook", vehicle, 60 * KMH), 60 * KMH),
    ]
