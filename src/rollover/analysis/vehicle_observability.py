"""Observability of the vehicle models: thesis Tables 4.1-4.4 and 3.1, and sensor ranking.

- :func:`yaw_model_modes` -- the yaw model of thesis 4.1 linearised about a steady turn,
  its observability gramian for a set of outputs and the eigen-decomposition (the
  structure of thesis Tables 4.1-4.4);
- :func:`full_car_modes` -- the same for the 21-state full car;
- :func:`trajectory_gramian` -- the empirical gramian of the full car along a maneuver,
  with every state as output (thesis 3.2, Table 3.1) or with a sensor set's outputs;
- :func:`rank_sensor_sets` -- the candidate sensor sets of thesis 6.2 ranked by the
  information their outputs carry about roll angle and load-transfer ratio, under a cost.

The generic mathematics is in :mod:`rollover.analysis.observability`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..integration.loop import events, run_config
from ..integration.records import model_options, rhs_arguments
from ..integration.solvers import RK4
from ..maneuvers import standard as M
from ..maneuvers.record import NEVER
from ..models import full_car as FC
from ..models import separated as SEP
from ..physics import params as P
from ..physics.road import Road
from ..sim.runners import full_car_fixed
from ..sim.simulate import simulate
from ..standards.procedures import build
from ..units import DEG, GRAVITY, KMH
from ..vehicle.record import Vehicle
from .observability import Modes, gramian, gramian_from_responses, linearize, modes, output_responses

YAW_STATES = (
    SEP.X,
    SEP.VX_ROAD,
    SEP.Y,
    SEP.VY_ROAD,
    SEP.YAW,
    SEP.YAW_RATE,
    SEP.WHEEL_SPEED_FRONT,
    SEP.WHEEL_SPEED_REAR,
)
YAW_OUTPUTS = {"ay": SEP.AUX_AY_BODY, "vx": SEP.AUX_VX, "yaw_rate": None}
FULL_OUTPUTS = {
    "ay": FC.AUX_AY_BODY,
    "vx": FC.AUX_VX,
    "yaw_rate": FC.AUX_YAW_RATE_BODY,
    "roll_rate": FC.AUX_ROLL_RATE_BODY,
    "susp_fl": FC.AUX_SUSP_DEFL,
    "susp_fr": FC.AUX_SUSP_DEFL + 1,
    "susp_rr": FC.AUX_SUSP_DEFL + 2,
    "susp_rl": FC.AUX_SUSP_DEFL + 3,
    "ltr": FC.AUX_LTR,
}

# perturbation of each full-car state for the empirical gramian (a typical error of it)
FULL_PERTURBATION = np.array(
    [0.1, 0.1, 0.1, 0.1, 0.005, 0.05, 0.01, 0.01, 0.002, 0.01, 0.005, 0.02, 0.01] + [0.5] * 4 + [0.002] * 4
)


def _check_outputs(outputs, known) -> list[str]:
    names = [o.strip() for o in outputs if o.strip()]
    if not names:
        raise InputError("give at least one output")
    unknown = [o for o in names if o not in known]
    if unknown:
        raise InputError(f"unknown output(s) {', '.join(unknown)}; known: {', '.join(known)}")
    return names


def steady_turn(vehicle: Vehicle, speed: float, handwheel: float, model: str = "separated") -> np.ndarray:
    """The state of a steady turn: constant handwheel held for 6 s from straight running.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    speed : float
        Speed [m/s] (held).
    handwheel : float
        Handwheel angle [rad]; 0 is straight running.
    model : str
        ``separated`` or ``full``.

    Returns
    -------
    numpy.ndarray
        The final state.
    """
    man = M.Maneuver("steady", steer=M.profile([0.0, 1.0], [0.0, handwheel]), duration=6.0, speed_hold=True)
    scheme = "monolithic" if model == "separated" else None
    res = simulate(vehicle, man, speed, model=model, duration=6.0, dt=2e-3, scheme=scheme)
    names = SEP.STATE_NAMES if model == "separated" else FC.STATE_NAMES
    return res.table[list(names)].iloc[-1].to_numpy()


def yaw_model_modes(
    vehicle: Vehicle, outputs, speed: float = 25.0, handwheel: float = 20 * DEG, horizon: float = 2.0
) -> Modes:
    """Gramian modes of the yaw model (thesis 4.1) linearised about a steady turn.

    The roll-model states are frozen at the operating point; the yaw model's states are
    x, vx, y, vy, yaw, yaw rate and the two wheel speeds, as in thesis Tables 4.1-4.4.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    outputs : sequence of str
        ``ay`` (body lateral accelerometer) and/or ``vx`` (heading speed).
    speed : float
        Speed [m/s].
    handwheel : float
        Handwheel angle of the turn [rad].
    horizon : float
        Gramian horizon [s] (position and heading are integrators: no infinite gramian).

    Returns
    -------
    Modes
    """
    names = _check_outputs(outputs, ("ay", "vx"))
    x_op = steady_turn(vehicle, speed, handwheel)
    man = M.Maneuver.held(handwheel, duration=1.0)
    args = rhs_arguments(P.pack(vehicle), Road.flat(), man, speed, model_options(pitch_locked=True))
    idx = np.array(YAW_STATES)

    def full(xs):
        x = x_op.copy()
        x[idx] = xs
        aux = np.zeros(SEP.N_AUX)
        dx = np.zeros(SEP.N_STATES)
        SEP.separated_rhs(0.0, x, args, aux, dx)
        return dx, aux

    a, c = linearize(
        lambda xs: full(xs)[0][idx],
        lambda xs: np.array([full(xs)[1][YAW_OUTPUTS[o]] for o in names]),
        x_op[idx],
    )
    return modes(gramian(a, c, horizon), [SEP.STATE_NAMES[i] for i in idx])


def _full_rhs_args(vehicle: Vehicle, maneuver: M.Maneuver, speed: float, road: Road | None = None):
    p = P.pack(vehicle)
    args = rhs_arguments(p, road or Road.flat(), maneuver, speed)
    return p, args, args.settings, args.switch


def full_car_modes(
    vehicle: Vehicle, outputs, speed: float = 25.0, handwheel: float = 20 * DEG, horizon: float = 2.0
) -> Modes:
    """Gramian modes of the 21-state full car linearised about a steady turn.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    outputs : sequence of str
        Names of ``FULL_OUTPUTS``.
    speed : float
        Speed [m/s].
    handwheel : float
        Handwheel angle of the turn [rad].
    horizon : float
        Gramian horizon [s].

    Returns
    -------
    Modes
    """
    names = _check_outputs(outputs, tuple(FULL_OUTPUTS))
    x_op = steady_turn(vehicle, speed, handwheel, model="full")
    man = M.Maneuver.held(handwheel, duration=1.0, speed_hold=True)
    _, args, _, _ = _full_rhs_args(vehicle, man, speed)

    def evaluate(x):
        aux = np.zeros(FC.N_AUX)
        dx = np.zeros(FC.N_STATES)
        FC.full_car_rhs(0.0, x, args, aux, dx)
        return dx, aux

    a, c = linearize(
        lambda x: evaluate(x)[0], lambda x: np.array([evaluate(x)[1][FULL_OUTPUTS[o]] for o in names]), x_op
    )
    return modes(gramian(a, c, horizon), FC.STATE_NAMES)


# -- along a trajectory -----------------------------------------------------------------------


@dataclass(frozen=True)
class SensorChannel:
    """One measured quantity of the full car.

    Parameters
    ----------
    name : str
        Channel name.
    noise : float
        Noise standard deviation (SI).
    bias : bool
        The channel carries an unknown constant bias (a gyro).
    """

    name: str
    noise: float
    bias: bool = False


CHANNELS = {
    "vx": SensorChannel("vx", 0.1),
    "ay": SensorChannel("ay", 0.05),
    "yaw_rate": SensorChannel("yaw_rate", 0.2 * DEG, bias=True),
    "roll_rate": SensorChannel("roll_rate", 0.2 * DEG, bias=True),
    "susp_fl": SensorChannel("susp_fl", 0.5e-3),
    "susp_fr": SensorChannel("susp_fr", 0.5e-3),
    "susp_rr": SensorChannel("susp_rr", 0.5e-3),
    "susp_rl": SensorChannel("susp_rl", 0.5e-3),
    "tilt": SensorChannel("tilt", 0.1 * DEG),
}


def _channel_values(states: np.ndarray, outputs: np.ndarray, names) -> np.ndarray:
    """The channels' values along a simulated window (samples x channels)."""
    cols = []
    for name in names:
        if name == "tilt":  # the static tilt of the accelerometer: asin((a_y - u r) / g)
            s = (outputs[:, FC.AUX_AY_BODY] - outputs[:, FC.AUX_VX] * states[:, FC.YAW_RATE]) / GRAVITY
            cols.append(np.arcsin(np.clip(s, -1.0, 1.0)))
        else:
            cols.append(outputs[:, FULL_OUTPUTS[name]])
    return np.column_stack(cols)


@dataclass(frozen=True)
class TrajectoryGramian:
    """Empirical gramians at operating points along a maneuver.

    Attributes
    ----------
    times : numpy.ndarray
        Operating-point times [s].
    gramians : numpy.ndarray
        One gramian a point (points x n x n).
    names : tuple of str
        State names (full car, then the gyro biases of the channels that have them).
    ltr_gradients : numpy.ndarray
        d LTR / d state at each point (points x n).
    """

    times: np.ndarray
    gramians: np.ndarray
    names: tuple
    ltr_gradients: np.ndarray

    @property
    def total(self) -> np.ndarray:
        """The gramians summed over the points (thesis 3.2, step 4)."""
        return self.gramians.sum(axis=0)


def trajectory_gramian(
    vehicle: Vehicle,
    maneuver: M.Maneuver,
    speed: float,
    channels=None,
    points: int = 12,
    window: float = 0.5,
    dt: float = 1e-3,
    record_every: int = 10,
) -> TrajectoryGramian:
    """Empirical observability gramian of the full car along a maneuver.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    maneuver : Maneuver
        Driver inputs (time-based; a countersteer switch keeps the truth's time).
    speed : float
        Entry speed [m/s].
    channels : sequence of str, optional
        Sensor channels (``CHANNELS``), each output divided by its noise; None: every state
        as an output, divided by its perturbation size (thesis Table 3.1).
    points : int
        Operating points, evenly spread over the run (the first at 10 % of it).
    window : float
        Simulated window after each point [s].
    dt : float
        Integration step [s].
    record_every : int
        Output sample every n steps.

    Returns
    -------
    TrajectoryGramian
    """
    if channels is not None:
        channels = _check_outputs(channels, tuple(CHANNELS))
    truth = simulate(vehicle, maneuver, speed, dt=dt)
    table = truth.table
    t_end = float(table["t"].iloc[-1]) - window
    if t_end <= 0:
        raise InputError("the maneuver is shorter than the window")
    times = np.linspace(0.1 * t_end, t_end, points)
    _, args, _, switch = _full_rhs_args(vehicle, maneuver, speed)
    fired = truth.events.get("countersteer")
    n_steps = int(round(window / dt))
    config = run_config(dt, n_steps, FC.N_AUX, record_every)
    ev = events(switch, args.settings, math.pi)
    tab = RK4
    bias_channels = [] if channels is None else [c for c in channels if CHANNELS[c].bias]
    n = FC.N_STATES + len(bias_channels)
    names = tuple(FC.STATE_NAMES) + tuple(f"{c}_bias" for c in bias_channels)
    grams, grads = [], []
    states_all = table[list(FC.STATE_NAMES)].to_numpy()
    for t0 in times:
        k = int(round(t0 / dt))
        x_op = states_all[k]

        def run(x0, t0=float(table["t"].iloc[k])):
            switch[0] = NEVER if fired is None else fired
            _, xs, outs, rows, _ = full_car_fixed(x0, t0, config, tab.arrays, args, ev)
            xs, outs = xs[:rows], outs[:rows]
            want = n_steps // record_every + 1
            if rows < want:  # stopped early (rollover): hold the last sample
                xs = np.vstack([xs, np.repeat(xs[-1:], want - rows, axis=0)])
                outs = np.vstack([outs, np.repeat(outs[-1:], want - rows, axis=0)])
            if channels is None:
                return xs / FULL_PERTURBATION
            noise = np.array([CHANNELS[c].noise for c in channels])
            return _channel_values(xs, outs, channels) / noise

        responses = output_responses(run, x_op, FULL_PERTURBATION)  # (states, samples, channels)
        w_states = gramian_from_responses(responses, dt * record_every)
        w = np.zeros((n, n))
        w[: FC.N_STATES, : FC.N_STATES] = w_states
        if bias_channels:
            # a unit bias adds 1/noise to its channel at every sample: its information
            # column is the integral of the state responses on that channel
            duration = n_steps * dt
            for b, name in enumerate(bias_channels):
                j = channels.index(name)
                col = FC.N_STATES + b
                unit = 1.0 / CHANNELS[name].noise
                cross = np.trapezoid(responses[:, :, j], dx=dt * record_every, axis=1) * unit
                w[: FC.N_STATES, col] = w[col, : FC.N_STATES] = cross
                w[col, col] = unit**2 * duration
        grams.append(w)
        grads.append(_ltr_gradient(x_op, args, float(t0), n))
    return TrajectoryGramian(times, np.array(grams), names, np.array(grads))


def _ltr_gradient(x: np.ndarray, args, t: float, n: int) -> np.ndarray:
    def ltr(xx):
        aux = np.zeros(FC.N_AUX)
        FC.full_car_rhs(t, xx, args, aux, np.zeros(FC.N_STATES))
        return np.array([aux[FC.AUX_LTR]])

    _, c = linearize(lambda xx: np.zeros(FC.N_STATES), ltr, x)
    g = np.zeros(n)
    g[: FC.N_STATES] = c[0]
    return g


# -- sensor ranking -------------------------------------------------------------------------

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
        Passed to :func:`trajectory_gramian`.

    Returns
    -------
    list of dict
        One a set, best roll bound first: ``name``, ``channels``, ``cost``,
        ``roll_bound_deg``, ``ltr_bound``.
    """
    sets = sets or SENSOR_SETS
    out = []
    for name, channels in sets.items():
        rolls, ltrs = [], []
        for man, speed in maneuvers:
            r, ltr = variance_bounds(trajectory_gramian(vehicle, man, speed, channels, **kwargs))
            rolls.append(r)
            ltrs.append(ltr)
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
