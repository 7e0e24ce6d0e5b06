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
from ..physics.sensors import DEFAULT_SENSORS, with_measurements
from ..runtime.optional import require
from ..units import DEG, GRAVITY, KMH
from ..vehicle.importer import from_commonroad
from .commonroad_model import ROLL_RATE, STEER, VX, initial_state, side_margins, truth_table

VEHICLE_NUMBERS = (1, 2, 3)  # CommonRoad's Ford Escort, BMW 320i, VW Vanagon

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
    vm = vehiclemodels()
    mb = vm.vehicle_dynamics_mb.vehicle_dynamics_mb
    p = parameters(number)
    _check_request(maneuver, speed)
    ratio = monitor_vehicle(number).steering.ratio
    t_end = float(maneuver.duration if duration is None else duration)
    state = {"switch": NEVER}
    functions = _model_functions(mb, p, maneuver, ratio, speed, state)
    times, states, lift_time, completed = _integrate(
        functions, initial_state(p, speed), maneuver, speed, t_end, after_lift, rtol, state
    )
    t = np.concatenate(times)
    y = np.concatenate(states, axis=1)
    table = truth_table(t, y, p, maneuver, ratio, state["switch"], mb)
    side = _lift_side(t, y, p, lift_time)
    events = {
        "two_wheel_lift": lift_time,
        "countersteer": None if state["switch"] == NEVER else float(state["switch"]),
        "rollover": None,
        "end": float(t[-1]),
    }
    return CommonRoadRun(int(number), maneuver.name, float(speed), table, events, side, completed)


def _check_request(maneuver: Maneuver, speed: float) -> None:
    """Refuse brake or drive tables and an entry speed below ``MIN_SPEED``."""
    if np.any(maneuver.brake[1] != 0) or np.any(maneuver.drive[1] != 0):
        raise CommonRoadTruthError("the CommonRoad truth takes no brake or drive torque tables")
    if not (math.isfinite(speed) and speed >= MIN_SPEED):
        # below 0.1 m/s the model turns kinematic, and at standstill its wheels chatter between
        # the tire's zero-slip force and the "no negative spin" clamp: the integrator stalls
        raise CommonRoadTruthError(f"speed must be at least {MIN_SPEED:g} m/s, got {speed!r}")


def _model_functions(mb, p, maneuver: Maneuver, ratio: float, speed: float, state: dict):
    """The right-hand side with the road-wheel angle prescribed, the lift event and the
    countersteer event (``state["switch"]``: the time the countersteer fired, ``NEVER`` before)."""

    def rhs(t: float, x: np.ndarray) -> list[float]:
        xs = x.copy()
        xs[STEER] = _road_wheel(maneuver, ratio, t, state["switch"])  # prescribed, not integrated
        accel = SPEED_HOLD_GAIN * (speed - xs[VX]) if maneuver.speed_hold else 0.0
        f = mb(xs, [0.0, accel], p)
        f[STEER] = 0.0
        return f

    def lift_event(t: float, x: np.ndarray) -> float:
        left, right = side_margins(x, p)
        return min(left, right)

    lift_event.terminal = True
    lift_event.direction = -1

    def switch_event(t: float, x: np.ndarray) -> float:
        # our roll rate is CommonRoad's (a rate about x keeps its sign between SAE and ISO)
        return maneuver.trigger_sign * x[ROLL_RATE] - maneuver.trigger_rate

    switch_event.terminal = True
    switch_event.direction = -1
    return rhs, lift_event, switch_event


def _integrate(functions, x0: np.ndarray, maneuver: Maneuver, speed, t_end, after_lift, rtol, state: dict):
    """LSODA from segment to segment, each ended by the lift, the countersteer or the end.

    Returns the segments' times and states (to be joined), the lift time (None without a
    lift) and whether the states stayed finite; ``state["switch"]`` is set where the
    countersteer fires.
    """
    rhs, lift_event, switch_event = functions
    settings = maneuver.settings(speed)
    has_switch = not math.isnan(maneuver.trigger_rate)
    grid = np.round(np.arange(0.0, t_end + 1e-9, SAMPLE_DT), 10)
    times: list[np.ndarray] = [np.zeros(1)]
    states: list[np.ndarray] = [x0[:, None]]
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
            sol = _segment(rhs, grid, t0, t1, x, watched, rtol)
            finite = np.all(np.isfinite(sol.y), axis=0) if sol.y.size else np.zeros(0, bool)
            times.append(sol.t[finite])
            states.append(sol.y[:, finite])
            if sol.status < 0 or not finite.all():
                completed = False
                break
            if sol.status == 1:  # an event ended the segment
                t_hit, hits = _first_hits(sol, watched)
                for name, x_event in hits:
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
    return times, states, lift_time, completed


def _segment(rhs, grid: np.ndarray, t0: float, t1: float, x: np.ndarray, watched: list, rtol: float):
    """One LSODA segment from ``t0`` to ``t1``, sampled on the grid, ``watched``'s events on."""
    from scipy.integrate import solve_ivp

    sel = grid[(grid > t0 + 1e-12) & (grid < t1 - 1e-12)]
    return solve_ivp(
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


def _first_hits(sol, watched: list) -> tuple[float, list]:
    """The earliest event time of a segment and the (name, state) of every event there."""
    hits = [
        (float(sol.t_events[i][0]), name, sol.y_events[i][0])
        for i, (name, _) in enumerate(watched)
        if len(sol.t_events[i])
    ]
    t_hit = min(h[0] for h in hits)
    return t_hit, [(name, x_event) for t_event, name, x_event in hits if t_event == t_hit]


def _lift_side(t: np.ndarray, y: np.ndarray, p, lift_time: float | None) -> str:
    """The side off the road at the lift (the one with the smaller margin), ``"none"`` without one."""
    if lift_time is None:
        return "none"
    x_lift = y[:, np.searchsorted(t, lift_time - 1e-9)]
    left, right = side_margins(x_lift, p)
    return "left" if left <= right else "right"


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
