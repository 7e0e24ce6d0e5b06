"""An independent truth: CommonRoad's multibody model driven through our test maneuvers.

Every other quality figure of the project comes from one model family: our full car is the
truth, the observer's model and the predictor's (the design notes' *truth family*). This
module makes a second family: the multibody model of the ``commonroad-vehicle-models``
package (``vehiclemodels.vehicle_dynamics_mb``, 29 states, Althoff & Würsching 2020, the DOT
model), vehicles 1-3, driven through the handwheel programs of :mod:`rollover.maneuvers.standard`
(the fishhook's roll-rate countersteer included) and written as a production-sensor log
(t, vx, ay, yaw rate, roll rate, handwheel) through our sensor models
(:func:`rollover.physics.sensors.with_measurements`). The monitor is then told the vehicle that
:func:`rollover.vehicle.importer.from_commonroad` makes of the same parameter file.

Conventions. CommonRoad's multibody model is written in SAE axes (x forward, **y right, z
down**; a positive steer, yaw rate and lateral acceleration turn right, the body's positive
roll puts the right side down). Ours are ISO 8855 (y left, z up). The two frames differ by a
half turn about x, so angles and rates about x (roll, roll rate) keep their sign and every
lateral or yaw quantity changes it: our handwheel ``h`` (positive left) is CommonRoad's road
wheel angle ``-h / ratio``; our yaw rate, lateral speed and acceleration are minus theirs.
The four normal loads keep their names (CommonRoad's left wheels are on the left).

Lift. The model has no lift-off: a tire's normal load is its (linear) deflection times the
tire stiffness and goes negative when the wheel would leave the road. The two-wheel lift is
the first instant at which both tires of one side carry zero or negative load (the design
notes' definition, |LTR| = 1 with the loads clipped at zero); past it the model means
nothing, so a run ends ``AFTER_LIFT`` later. The LTR is (right - left) / (right + left) of
the clipped loads (rollover.physics.indices, Rajamani (1)): +1 when the left wheels are off the road.

Needs the optional extra: ``pip install "rollover[commonroad]"``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources

import numpy as np
import pandas as pd

from ..errors import RolloverError
from ..maneuvers.record import NEVER, TRIGGER_ARMED, TRIGGER_LATEST, Maneuver, handwheel_at, switch_fires
from ..physics.indices import load_transfer_ratio
from ..physics.sensors import DEFAULT_SENSORS, with_measurements
from ..runtime.optional import require
from ..units import DEG, GRAVITY, KMH
from ..vehicle.importer import from_commonroad

VEHICLE_NUMBERS = (1, 2, 3)  # CommonRoad's Ford Escort, BMW 320i, VW Vanagon
N_STATES = 29
# the slots of vehicle_dynamics_mb's state this module reads or sets (CommonRoad's SAE axes)
STEER = 2  # front road-wheel angle, positive right [rad]
VX = 3  # sprung-mass longitudinal speed [m/s]
YAW_RATE = 5  # positive turning right [rad/s]
ROLL = 6  # sprung-mass roll, positive right side down [rad]
ROLL_RATE = 7  # [rad/s]
PITCH = 8  # [rad]
VY = 10  # sprung-mass lateral speed, positive right [m/s]
VZ = 12  # sprung-mass vertical speed, positive down [m/s]
ROLL_FRONT = 13  # front unsprung mass roll [rad]
Z_FRONT = 16  # front unsprung mass vertical position, positive down [m]
ROLL_REAR = 18  # rear unsprung mass roll [rad]
Z_REAR = 21  # rear unsprung mass vertical position, positive down [m]
WHEEL_SPEED_FL, WHEEL_SPEED_FR, WHEEL_SPEED_RL, WHEEL_SPEED_RR = 23, 24, 25, 26  # [rad/s]

AFTER_LIFT = 0.3  # s a run goes on after the two-wheel lift (the model has no lift-off)
MIN_SPEED = 1.0  # m/s: the slowest entry speed the model runs at (see simulate_commonroad)
SAMPLE_DT = 0.01  # s between the truth table's rows (the sensors' 100 Hz)
SPEED_HOLD_GAIN = 2.0  # 1/s: acceleration per m/s of speed error for a maneuver that holds speed
REFERENCE_SPEED = 80 * KMH  # the slowly-increasing-steer run of the 0.3 g reference angle
# the production sensor cluster the monitor needs (rollover.monitor.sensor_sets.NEEDED)
LOG_CHANNELS = ("vx", "ay", "yaw_rate", "roll_rate", "handwheel")
SIDES = ("left", "right", "none")


class CommonRoadTruthError(RolloverError, ValueError):
    """The CommonRoad truth cannot run: a request is invalid (a missing package raises
    :class:`~rollover.errors.MissingExtraError`)."""


def vehiclemodels():
    """The ``vehiclemodels`` package, or a one-line error saying how to install it.

    Returns
    -------
    module

    Raises
    ------
    MissingExtraError
        When ``commonroad-vehicle-models`` is not installed (the ``commonroad`` extra).
    """
    purpose = "the CommonRoad truth"
    vm = require("vehiclemodels", extra="commonroad", purpose=purpose)
    require("vehiclemodels.vehicle_dynamics_mb", extra="commonroad", purpose=purpose)  # the model itself
    require("vehiclemodels.vehicle_parameters", extra="commonroad", purpose=purpose)
    return vm


def check_vehicle_number(number) -> int:
    """A CommonRoad vehicle number, checked.

    Parameters
    ----------
    number : int
        1, 2 or 3.

    Returns
    -------
    int

    Raises
    ------
    CommonRoadTruthError
        For anything else (vehicle 4 is a truck with a trailer, not a rollover car).
    """
    if isinstance(number, bool) or not isinstance(number, (int, np.integer)) or number not in VEHICLE_NUMBERS:
        raise CommonRoadTruthError(
            f"CommonRoad vehicle must be one of {', '.join(map(str, VEHICLE_NUMBERS))}, got {number!r}"
        )
    return int(number)


def parameter_file(number: int):
    """The package's ``parameters_vehicleN.yaml`` (what the importer reads).

    Parameters
    ----------
    number : int
        CommonRoad vehicle number.

    Returns
    -------
    pathlib.Path-like
    """
    vm = vehiclemodels()
    return resources.files(vm) / "parameters" / f"parameters_vehicle{check_vehicle_number(number)}.yaml"


def parameters(number: int):
    """CommonRoad's parameter record of a vehicle, its steering-rate limit lifted.

    The road-wheel angle is prescribed by the maneuver (the driver turns the handwheel; the
    model's rate limit belongs to its planning use).

    Parameters
    ----------
    number : int
        CommonRoad vehicle number.

    Returns
    -------
    vehiclemodels.vehicle_parameters.VehicleParameters
    """
    vm = vehiclemodels()
    p = vm.vehicle_parameters.setup_vehicle_parameters(vehicle_id=check_vehicle_number(number))
    p.steering.v_max, p.steering.v_min = 100.0, -100.0
    return p


@lru_cache(maxsize=8)
def monitor_vehicle(number: int):
    """The vehicle the monitor is told: our importer's reading of the same parameter file.

    Parameters
    ----------
    number : int
        CommonRoad vehicle number.

    Returns
    -------
    rollover.vehicle.record.Vehicle
    """
    return from_commonroad(parameter_file(number), name=f"commonroad{check_vehicle_number(number)}").vehicle


def initial_state(p, speed: float) -> np.ndarray:
    """CommonRoad's own initial state (``init_mb``): straight ahead at ``speed``, at rest on its
    springs.

    Parameters
    ----------
    p : VehicleParameters
        The vehicle.
    speed : float
        Speed [m/s].

    Returns
    -------
    numpy.ndarray
        (29,)
    """
    from vehiclemodels.init_mb import init_mb

    return np.asarray(init_mb([0.0, 0.0, 0.0, float(speed), 0.0, 0.0, 0.0], p), dtype=float)


def normal_loads(states: np.ndarray, p) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The four tires' normal loads of the multibody model (negative when a wheel would lift).

    The tire is a linear spring between its unsprung mass and the road: load = (axle
    deflection + the wheel's share of the axle roll) x ``K_zt``.

    Parameters
    ----------
    states : numpy.ndarray
        (29,) or (29, n) states.
    p : VehicleParameters
        The vehicle.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, numpy.ndarray, numpy.ndarray)
        Front left, front right, rear left, rear right [N].
    """
    x = np.asarray(states, dtype=float)
    out = []
    for z, roll, track in ((x[Z_FRONT], x[ROLL_FRONT], p.T_f), (x[Z_REAR], x[ROLL_REAR], p.T_r)):
        deflection = z + p.R_w * (np.cos(roll) - 1.0)
        side = 0.5 * track * np.sin(roll)  # positive roll (right side down) unloads the left tire
        out.append(p.K_zt * (deflection - side))
        out.append(p.K_zt * (deflection + side))
    fl, fr, rl, rr = out
    return fl, fr, rl, rr


def _side_margins(x: np.ndarray, p) -> tuple[float, float]:
    """The larger normal load of each side: a side is off the road when its margin is <= 0."""
    fl, fr, rl, rr = normal_loads(x, p)
    return float(max(fl, rl)), float(max(fr, rr))


@dataclass(frozen=True)
class CommonRoadRun:
    """A multibody-model run in our axes.

    Attributes
    ----------
    vehicle_number : int
        CommonRoad vehicle number.
    maneuver : str
        The maneuver's name.
    speed : float
        Entry speed [m/s].
    table : pandas.DataFrame
        One row every ``SAMPLE_DT`` (ISO 8855 axes, SI): ``t``, ``handwheel``, ``steer`` (road
        wheel), ``vx``, ``vy``, ``yaw_rate``, ``roll``, ``roll_rate``, ``ay`` (horizontal
        lateral acceleration of the sprung mass), the body-frame ``ay_body``,
        ``yaw_rate_body``, ``roll_rate_body`` (what an IMU at the sprung-mass CG reads),
        ``wheel_speed_fl`` ... ``wheel_speed_rl`` (held while the wheel is off the road),
        ``fz_fl`` ... ``fz_rl`` (unclipped) and ``ltr``.
    events : dict
        ``two_wheel_lift``, ``countersteer``, ``rollover`` (always None: after the lift the
        model means nothing), ``end`` [s] (None when absent).
    lift_side : str
        ``"left"``, ``"right"`` or ``"none"``.
    completed : bool
        False when the model stopped with non-finite states before the planned end.
    """

    vehicle_number: int
    maneuver: str
    speed: float
    table: pd.DataFrame
    events: dict = field(default_factory=dict)
    lift_side: str = "none"
    completed: bool = True


def _road_wheel(maneuver: Maneuver, ratio: float, t: float, t_switch: float) -> float:
    """CommonRoad's road-wheel angle (SAE: positive right) for our handwheel (positive left)."""
    return -handwheel_at(t, t_switch, maneuver.steer, maneuver.steer_after) / ratio


def simulate_commonroad(
    number: int,
    maneuver: Maneuver,
    speed: float,
    duration: float | None = None,
    after_lift: float = AFTER_LIFT,
    rtol: float = 1e-6,
) -> CommonRoadRun:
    """Drive CommonRoad's multibody model through one of our maneuvers.

    The road-wheel angle is the maneuver's handwheel over the steering ratio of the vehicle
    file our importer writes (:func:`monitor_vehicle`), so truth and monitor read the same
    handwheel. The longitudinal input is zero (coasting) unless the maneuver holds its speed;
    brake and drive tables are not supported. The fishhook's countersteer fires as in our
    simulator (:func:`rollover.maneuvers.record.switch_fires`) on the sprung mass's roll rate. Integrated
    with scipy's LSODA (steps of at most 10 ms); the run ends ``after_lift`` after the
    two-wheel lift, at ``duration``, or where the model's states stop being finite.

    Parameters
    ----------
    number : int
        CommonRoad vehicle number (1-3).
    maneuver : Maneuver
        The driver program (handwheel positive left).
    speed : float
        Entry speed [m/s], at least ``MIN_SPEED``.
    duration : float, optional
        Longest run [s]; the maneuver's own by default.
    after_lift : float
        How long the run goes on after the lift [s].
    rtol : float
        Relative tolerance of the integrator.

    Returns
    -------
    CommonRoadRun
    """
    from scipy.integrate import solve_ivp

    vm = vehiclemodels()
    mb = vm.vehicle_dynamics_mb.vehicle_dynamics_mb
    p = parameters(number)
    if np.any(maneuver.brake[1] != 0) or np.any(maneuver.drive[1] != 0):
        raise CommonRoadTruthError("the CommonRoad truth takes no brake or drive torque tables")
    if not (math.isfinite(speed) and speed >= MIN_SPEED):
        # below 0.1 m/s the model turns kinematic, and at standstill its wheels chatter between
        # the tire's zero-slip force and the "no negative spin" clamp: the integrator stalls
        raise CommonRoadTruthError(f"speed must be at least {MIN_SPEED:g} m/s, got {speed!r}")
    ratio = monitor_vehicle(number).steering.ratio
    t_end = float(maneuver.duration if duration is None else duration)
    settings = maneuver.settings(speed)
    has_switch = not math.isnan(maneuver.trigger_rate)
    state = {"switch": NEVER}

    def rhs(t: float, x: np.ndarray) -> list[float]:
        xs = x.copy()
        xs[STEER] = _road_wheel(maneuver, ratio, t, state["switch"])  # prescribed, not integrated
        accel = SPEED_HOLD_GAIN * (speed - xs[VX]) if maneuver.speed_hold else 0.0
        f = mb(xs, [0.0, accel], p)
        f[STEER] = 0.0
        return f

    def lift_event(t: float, x: np.ndarray) -> float:
        left, right = _side_margins(x, p)
        return min(left, right)

    lift_event.terminal = True
    lift_event.direction = -1

    def switch_event(t: float, x: np.ndarray) -> float:
        # our roll rate is CommonRoad's (a rate about x keeps its sign between SAE and ISO)
        return maneuver.trigger_sign * x[ROLL_RATE] - maneuver.trigger_rate

    switch_event.terminal = True
    switch_event.direction = -1

    grid = np.round(np.arange(0.0, t_end + 1e-9, SAMPLE_DT), 10)
    times: list[np.ndarray] = [np.zeros(1)]
    states: list[np.ndarray] = [initial_state(p, speed)[:, None]]
    x = states[0][:, 0].copy()
    t0 = 0.0
    lift_time = None
    completed = True
    stop = t_end
    armed, latest = settings[TRIGGER_ARMED], settings[TRIGGER_LATEST]
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        # past the lift the model divides by vanishing wheel speeds: its NaNs end the run
        warnings.simplefilter("ignore", RuntimeWarning)
        while t0 < stop - 1e-12:
            watched = [("lift", lift_event)] if lift_time is None else []
            t1 = stop
            if has_switch and state["switch"] == NEVER:
                if t0 < armed - 1e-12:
                    t1 = min(t1, armed)
                elif switch_fires(t0, float(x[ROLL_RATE]), settings):
                    state["switch"] = t0  # fires at the start of the segment (as at a step's end)
                    continue
                else:
                    t1 = min(t1, latest)
                    watched.append(("switch", switch_event))
            sel = grid[(grid > t0 + 1e-12) & (grid < t1 - 1e-12)]
            sol = solve_ivp(
                rhs,
                (t0, t1),
                x,
                method="LSODA",
                t_eval=np.append(sel, t1),
                events=[e for _, e in watched] or None,
                max_step=SAMPLE_DT,
                rtol=rtol,
                atol=1e-8,
            )
            finite = np.all(np.isfinite(sol.y), axis=0) if sol.y.size else np.zeros(0, bool)
            times.append(sol.t[finite])
            states.append(sol.y[:, finite])
            if sol.status < 0 or not finite.all():
                completed = False
                break
            if sol.status == 1:  # an event ended the segment
                hits = [
                    (float(sol.t_events[i][0]), name, sol.y_events[i][0])
                    for i, (name, _) in enumerate(watched)
                    if len(sol.t_events[i])
                ]
                t_hit = min(h[0] for h in hits)
                for t_event, name, x_event in hits:
                    if t_event != t_hit:
                        continue
                    x = np.asarray(x_event, dtype=float).copy()
                    if name == "lift":
                        lift_time = t_hit
                        stop = min(t_end, t_hit + after_lift)
                    else:
                        state["switch"] = t_hit
                times.append(np.array([t_hit]))
                states.append(x[:, None])
                t0 = t_hit
            else:
                x = sol.y[:, -1].copy()
                t0 = t1
                if has_switch and state["switch"] == NEVER and t0 >= latest - 1e-12:
                    state["switch"] = t0  # the longest dwell: countersteer now
    t = np.concatenate(times)
    y = np.concatenate(states, axis=1)
    table = _table(t, y, p, maneuver, ratio, state["switch"], mb)
    side = "none"
    if lift_time is not None:
        x_lift = y[:, np.searchsorted(t, lift_time - 1e-9)]
        left, right = _side_margins(x_lift, p)
        side = "left" if left <= right else "right"
    events = {
        "two_wheel_lift": lift_time,
        "countersteer": None if state["switch"] == NEVER else float(state["switch"]),
        "rollover": None,
        "end": float(t[-1]),
    }
    return CommonRoadRun(int(number), maneuver.name, float(speed), table, events, side, completed)


def _table(t, y, p, maneuver: Maneuver, ratio: float, t_switch: float, mb) -> pd.DataFrame:
    """The run's samples in our axes, with the body-frame IMU signals and the loads."""
    # one sample per grid time (an event time may repeat a grid time)
    t, keep = np.unique(np.round(t, 9), return_index=True)
    y = y[:, keep]
    handwheel = np.array([handwheel_at(ti, t_switch, maneuver.steer, maneuver.steer_after) for ti in t])
    # the sprung mass's specific force: horizontal lateral (SAE) and vertical (up), from the rhs
    lateral_sae = np.empty(len(t))
    vertical_up = np.empty(len(t))
    with np.errstate(all="ignore"):
        for k in range(len(t)):
            xs = y[:, k].copy()
            xs[STEER] = -handwheel[k] / ratio
            f = mb(xs, [0.0, 0.0], p)
            lateral_sae[k] = f[VY] + xs[YAW_RATE] * xs[VX]  # dv_y/dt + r v_x = sum of Y / m_s
            vertical_up[k] = GRAVITY_CR - f[VZ]  # dv_z/dt = g - sum of Z / m_s (z down)
    roll = y[ROLL]
    pitch = y[PITCH]
    ay = -lateral_sae  # ISO: y left
    # an accelerometer on the body reads the specific force along the rolled body y axis
    ay_body = ay * np.cos(roll) + vertical_up * np.sin(roll)
    yaw_rate = -y[YAW_RATE]
    fl, fr, rl, rr = normal_loads(y, p)
    left = np.maximum(fl, 0.0) + np.maximum(rl, 0.0)
    right = np.maximum(fr, 0.0) + np.maximum(rr, 0.0)
    return pd.DataFrame(
        {
            "t": t,
            "handwheel": handwheel,
            "steer": handwheel / ratio,
            "vx": y[VX],
            "vy": -y[VY],
            "yaw_rate": yaw_rate,
            "roll": roll,
            "roll_rate": y[ROLL_RATE],
            "pitch": -pitch,
            "ay": ay,
            "ay_body": ay_body,
            # body-frame gyros: the yaw rate turned by the roll (pitch coupling left out: under 2 deg)
            "yaw_rate_body": yaw_rate * np.cos(roll),
            "roll_rate_body": y[ROLL_RATE],
            "wheel_speed_fl": _held_off_the_road(y[WHEEL_SPEED_FL], fl),
            "wheel_speed_fr": _held_off_the_road(y[WHEEL_SPEED_FR], fr),
            "wheel_speed_rr": _held_off_the_road(y[WHEEL_SPEED_RR], rr),
            "wheel_speed_rl": _held_off_the_road(y[WHEEL_SPEED_RL], rl),
            "fz_fl": fl,
            "fz_fr": fr,
            "fz_rr": rr,
            "fz_rl": rl,
            "ltr": load_transfer_ratio(left, right),
        }
    )


def _held_off_the_road(wheel_speed: np.ndarray, load: np.ndarray) -> np.ndarray:
    """A wheel's speed, held at its last value while its normal load is zero or negative.

    On a negative load the model's tire force changes sign and spins the wheel up (several
    m/s of surface speed in a tenth of a second); a real wheel in the air, unbraked and
    undriven, spins on at its speed. The wheel-speed sensor reads the held value.
    """
    out = np.asarray(wheel_speed, dtype=float).copy()
    for k in range(1, len(out)):
        if load[k] <= 0.0:
            out[k] = out[k - 1]
    return out


GRAVITY_CR = 9.81  # m/s^2: CommonRoad's gravity (vehicle_dynamics_mb hard-codes it)


def sensor_log(run: CommonRoadRun, seed: int) -> pd.DataFrame:
    """The run as a production-sensor log, with the truth beside it.

    The five channels of :data:`LOG_CHANNELS` through our own sensor models
    (:data:`rollover.physics.sensors.DEFAULT_SENSORS`, the same noise, bias, drift, quantisation and
    100 Hz as every battery run): ``meas_vx`` from the mean wheel speed, ``meas_ay`` from the
    body-frame lateral specific force at the sprung-mass CG, the gyros from the body-frame
    rates, ``meas_handwheel`` from the handwheel.

    Parameters
    ----------
    run : CommonRoadRun
        The truth.
    seed : int
        Sensor-noise seed.

    Returns
    -------
    pandas.DataFrame
        ``t``, the truth columns of ``run.table`` and ``meas_vx``, ``meas_ay``,
        ``meas_yaw_rate``, ``meas_roll_rate``, ``meas_handwheel`` (SI: m/s, m/s^2, rad/s,
        rad/s, rad). Dropping all but ``t``, the ``meas_*`` columns, ``roll`` and ``ltr``
        leaves a log ``rollover run`` reads (docs/log-format.md).
    """
    sensors = {name: DEFAULT_SENSORS[name] for name in LOG_CHANNELS}
    table = run.table.copy()
    table.attrs["rolling_radius"] = parameters(run.vehicle_number).R_w
    return with_measurements(table, sensors, seed=seed)


def log_columns() -> list[str]:
    """The columns of a written log: time, the five measurements and the truth's roll and LTR.

    Returns
    -------
    list of str
    """
    return ["t", *(f"meas_{c}" for c in LOG_CHANNELS), "roll", "ltr"]


def write_sensor_log(run: CommonRoadRun, path, seed: int):
    """Write the run's production-sensor log as a file ``rollover run`` reads.

    Parameters
    ----------
    run : CommonRoadRun
        The truth.
    path : str or Path
        ``.csv`` or ``.parquet``.
    seed : int
        Sensor-noise seed.

    Returns
    -------
    Path
        The file: the columns of :func:`log_columns` (SI units, docs/log-format.md; ``roll`` and
        ``ltr`` are the truth's, which ``rollover run`` scores its alerts against).
    """
    from ..io.tables import write_table

    return write_table(sensor_log(run, seed)[log_columns()], path)


@lru_cache(maxsize=8)
def reference_handwheel_angle(number: int, rate: float = 13.5 * DEG) -> float:
    """The truth's 0.3 g handwheel angle A, from a slowly-increasing-steer run on the model.

    As our :func:`rollover.standards.procedures.reference_steer_angle` does on our car (FMVSS 126 S7.6):
    a ramp of ``rate`` handwheel at 80 km/h held by the drive, a line fitted to the handwheel
    angle against the lateral acceleration between 0.1 g and 0.375 g, read at 0.3 g. One side
    only: the multibody model is mirror symmetric. The maneuver multiples of the battery (3 A
    to 6.5 A) are of this angle, as a test of the real car would measure it.

    Parameters
    ----------
    number : int
        CommonRoad vehicle number.
    rate : float
        Handwheel rate of the ramp [rad/s].

    Returns
    -------
    float
        A [rad], positive.
    """
    from ..maneuvers.standard import ramp_steer

    # 4.5 s of ramp: past 0.375 g on each of the three cars (they need about 2 deg of road wheel)
    man = ramp_steer(rate, start=0.5, maximum=rate * 4.5, duration=5.0, speed_hold=True)
    run = simulate_commonroad(number, man, REFERENCE_SPEED, duration=5.0)
    g = run.table["ay"].to_numpy()
    hw = run.table["handwheel"].to_numpy()
    sel = (g >= 0.1 * GRAVITY) & (g <= 0.375 * GRAVITY)
    if sel.sum() < 10:
        raise CommonRoadTruthError(f"CommonRoad vehicle {number}: the ramp did not reach 0.375 g")
    slope, intercept = np.polyfit(g[sel], hw[sel], 1)
    return float(slope * 0.3 * GRAVITY + intercept)


def lift_side_of_ltr(ltr_at_lift: float | None) -> str:
    """The side that lifts, from the sign of the LTR at the lift (LTR = (right - left) / total).

    Parameters
    ----------
    ltr_at_lift : float or None
        The truth's LTR at the two-wheel lift; None or NaN without a lift.

    Returns
    -------
    str
        ``"left"`` (LTR > 0: the right wheels carry the car, the left ones are off),
        ``"right"`` (LTR < 0) or ``"none"``.
    """
    if ltr_at_lift is None or not math.isfinite(ltr_at_lift) or ltr_at_lift == 0:
        return "none"
    return "left" if ltr_at_lift > 0 else "right"
