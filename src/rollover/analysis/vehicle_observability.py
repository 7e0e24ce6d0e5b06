"""Observability of the vehicle models: thesis Tables 4.1-4.4 and 3.1.

- :func:`yaw_model_modes` -- the yaw model of thesis 4.1 linearised about a steady turn,
  its observability gramian for a set of outputs and the eigen-decomposition (the
  structure of thesis Tables 4.1-4.4);
- :func:`full_car_modes` -- the same for the 21-state full car;
- :func:`trajectory_gramian` -- the empirical gramian of the full car along a maneuver,
  with every state as output (thesis 3.2, Table 3.1) or with a sensor set's outputs;
The sensor ranking built on the trajectory gramian is :mod:`rollover.analysis.sensor_ranking`;
the generic mathematics is in :mod:`rollover.analysis.observability`.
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
from ..units import DEG, GRAVITY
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
    return _trajectory_gramian(vehicle, maneuver, speed, channels, points, window, dt, record_every, None)


def _trajectory_gramian(
    vehicle: Vehicle,
    maneuver: M.Maneuver,
    speed: float,
    channels,
    points: int,
    window: float,
    dt: float,
    record_every: int,
    runs: dict | None,
) -> TrajectoryGramian:
    """:func:`trajectory_gramian`, the perturbed runs' states and outputs kept in ``runs``.

    The runs do not depend on the channels (only what is read from them does), so a caller
    that asks for several channel sets along one maneuver passes one dict for all of them
    and each run, and the maneuver's truth, is simulated once (the sensor ranking: eight
    sets, one simulation each).
    """
    if channels is not None:
        channels = _check_outputs(channels, tuple(CHANNELS))
    if runs is not None and "truth" in runs:
        truth = runs["truth"]
    else:
        truth = simulate(vehicle, maneuver, speed, dt=dt)
        if runs is not None:
            runs["truth"] = truth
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

        def run(x0, t0=float(table["t"].iloc[k]), k=k):
            key = (k, x0.tobytes())
            if runs is not None and key in runs:
                xs, outs = runs[key]
            else:
                xs, outs = _perturbed_run(x0, t0, config, tab, args, ev, switch, fired, n_steps, record_every)
                if runs is not None:
                    runs[key] = (xs, outs)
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


def _perturbed_run(x0, t0, config, tab, args, ev, switch, fired, n_steps: int, record_every: int):
    """One perturbed run of the window: its recorded states and outputs, the last sample
    held where it stopped early (a rollover)."""
    switch[0] = NEVER if fired is None else fired
    _, xs, outs, rows, _ = full_car_fixed(x0, t0, config, tab.arrays, args, ev)
    xs, outs = xs[:rows], outs[:rows]
    want = n_steps // record_every + 1
    if rows < want:  # stopped early (rollover): hold the last sample
        xs = np.vstack([xs, np.repeat(xs[-1:], want - rows, axis=0)])
        outs = np.vstack([outs, np.repeat(outs[-1:], want - rows, axis=0)])
    return xs, outs


def _ltr_gradient(x: np.ndarray, args, t: float, n: int) -> np.ndarray:
    def ltr(xx):
        aux = np.zeros(FC.N_AUX)
        FC.full_car_rhs(t, xx, args, aux, np.zeros(FC.N_STATES))
        return np.array([aux[FC.AUX_LTR]])

    _, c = linearize(lambda xx: np.zeros(FC.N_STATES), ltr, x)
    g = np.zeros(n)
    g[: FC.N_STATES] = c[0]
    return g
