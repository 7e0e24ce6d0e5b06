"""Run a model over a maneuver: a fixed-step compiled solver, the switching scheme, or an
adaptive reference solver.

The default is the fastest setting that keeps the roll within 0.01 deg RMS of a
tight-tolerance reference on a 10 s fishhook (``benchmarks/work_precision.py``,
``docs/scale.md``): for a model with stiff rows (the full car's wheel spins) exponential
RK4 (``etdrk4``) at ``FAST_DT``; for the others classical RK4 at ``CLASSIC_DT``.

:func:`simulate` returns a :class:`SimulationResult`: the trajectory as a DataFrame (SI
units, columns documented in ``docs/model.md``), the events (wheel lift of each tire,
two-wheel lift, rollover) and a summary.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from ..errors import RolloverError
from ..integration.records import rhs_arguments
from ..integration.solvers import EXPONENTIAL, METHODS, STATUS_DONE, STATUS_NONFINITE, STATUS_ROLL_LIMIT
from ..maneuvers.record import NEVER, Maneuver
from ..models.roll_plane import RollPlaneParams
from ..physics import params as P
from ..physics.road import Road
from ..runtime.interp import crossing_time
from ..runtime.interrupts import safe_interrupts
from ..units import GRAVITY, KMH
from ..vehicle.record import Vehicle
from .model_specs import MODELS, ModelSpec, UnknownModelError, get_model
from .runners import tilt_table_exponential, tilt_table_fixed

WHEELS = ("fl", "fr", "rr", "rl")
CLOSED_LOOP_MODELS = ("full", "yaw-roll")  # the models that read rollover.physics.command

# controller(t, state, outputs, command): reads the model's state and outputs at the start of
# a control interval, writes ``command`` (rollover.physics.command slots) for the interval
Controller = Callable[[float, np.ndarray, np.ndarray, np.ndarray], None]
FAST_DT = 5e-3  # s: the default step of exponential RK4 (models with stiff rows)
CLASSIC_DT = 1e-3  # s: the default step otherwise (and the adaptive solver's output interval)


class SimulationError(RolloverError, RuntimeError):
    """The integration failed (non-finite state) or was asked something impossible."""


@dataclass
class SimulationResult:
    """Trajectory, events and summary of one run.

    Attributes
    ----------
    table : pandas.DataFrame
        One row a recorded step; SI units.
    events : dict
        Times [s] or None: ``wheel_lift_fl`` ... ``wheel_lift_rl``, ``first_wheel_lift``,
        ``two_wheel_lift``, ``rollover``, and ``countersteer`` (fishhook switch).
    vehicle : Vehicle
    maneuver : Maneuver
    speed : float
        Entry speed [m/s].
    stopped : str or None
        Why the run ended early (``"roll limit"``), else None.
    """

    table: pd.DataFrame
    events: dict
    vehicle: Vehicle
    maneuver: Maneuver
    speed: float
    rollover_roll: float
    stopped: str | None = None
    road: Road = field(default_factory=Road.flat)
    model: str = "full"

    def summary(self) -> dict:
        """Peak values and event times, JSON-ready (times in s, null when absent).

        Keys are snake_case with the unit as the suffix (``_s``, ``_deg``, ``_m_s2`` ...);
        dimensionless figures (LTR) carry none. ``peak_roll_deg`` is the peak |roll| (as in
        ``rollover sweep``, ``evaluate`` and the standard tests), ``peak_roll_side`` the side
        that roll lifts.

        Returns
        -------
        dict
        """
        df = self.table
        peak = df.loc[df["roll"].abs().idxmax()]
        lift = self.events["two_wheel_lift"]
        bank_at_lift = None
        if lift is not None and "bank" in df:
            bank_at_lift = math.degrees(float(df["bank"].iloc[(df["t"] - lift).abs().argmin()]))
        return {
            "vehicle": self.vehicle.name,
            "model": self.model,
            "maneuver": self.maneuver.name,
            "description": self.maneuver.description,
            "speed_kmh": round(self.speed / KMH, 3),
            "duration_s": float(df["t"].iloc[-1]),
            "peak_roll_deg": float(np.degrees(abs(peak["roll"]))),
            "peak_roll_side": roll_side(float(peak["roll"])),
            "peak_abs_ltr": float(df["ltr"].abs().max()),
            "peak_ay_m_s2": float(df["ay"].abs().max()),
            "peak_ay_g": float(df["ay"].abs().max() / GRAVITY),
            "first_wheel_lift_s": self.events["first_wheel_lift"],
            "two_wheel_lift_s": lift,
            "rollover_s": self.events["rollover"],
            "countersteer_s": self.events["countersteer"],
            "rollover_threshold_deg": math.degrees(self.rollover_roll),
            "bank_at_two_wheel_lift_deg": bank_at_lift,
            "stopped": self.stopped,
        }


def roll_side(roll: float) -> str | None:
    """The side a roll angle lifts: positive roll lifts the left wheels.

    Parameters
    ----------
    roll : float
        Roll angle relative to the road [rad].

    Returns
    -------
    str or None
        ``"left"``, ``"right"``, or None for zero roll.
    """
    if roll > 0:
        return "left"
    if roll < 0:
        return "right"
    return None


def find_events(table: pd.DataFrame, rollover_roll: float, spec: ModelSpec | None = None) -> dict:
    """Wheel-lift, two-wheel-lift and rollover times of a trajectory.

    Parameters
    ----------
    table : pandas.DataFrame
        Trajectory with ``t``, ``roll`` and the model's tire-deflection columns.
    rollover_roll : float
        Roll angle relative to the road that counts as rollover [rad].
    spec : ModelSpec, optional
        The model that made the table (default the full car).

    Returns
    -------
    dict
        Times [s] or None. Reduced models have no single wheels: their first wheel lift is
        the lift of a side.
    """
    spec = spec or MODELS["full"]
    t = table["t"].to_numpy()
    ev: dict = {}
    # both wheels of one side off the ground: the later of the two lifts, per side
    left, right = spec.side_deflections(table)
    times = [c for c in (crossing_time(t, left), crossing_time(t, right)) if c is not None]
    ev["two_wheel_lift"] = min(times) if times else None
    if "tire_defl_fl" in table:
        for w in WHEELS:
            ev[f"wheel_lift_{w}"] = crossing_time(t, table[f"tire_defl_{w}"].to_numpy())
        lifts = [ev[f"wheel_lift_{w}"] for w in WHEELS if ev[f"wheel_lift_{w}"] is not None]
        ev["first_wheel_lift"] = min(lifts) if lifts else None
    else:
        ev["first_wheel_lift"] = ev["two_wheel_lift"]
    ev["rollover"] = crossing_time(t, rollover_roll - table["roll"].abs().to_numpy())
    return ev


def _check_inputs(speed: float, dt: float, duration: float, record_every: int) -> None:
    if not (math.isfinite(speed) and 0.0 <= speed <= 100.0):
        raise SimulationError(f"speed must be between 0 and 100 m/s (360 km/h), got {speed!r}")
    if not (math.isfinite(dt) and 1e-6 <= dt <= 0.02):
        raise SimulationError(f"dt must be between 1e-6 and 0.02 s, got {dt!r}")
    if not (math.isfinite(duration) and dt <= duration <= 36000.0):
        raise SimulationError(f"duration must be between dt and 36000 s, got {duration!r}")
    if not (isinstance(record_every, int) and record_every >= 1):
        raise SimulationError(f"record_every must be a positive integer, got {record_every!r}")


def simulate(
    vehicle: Vehicle,
    maneuver: Maneuver,
    speed: float,
    road: Road | None = None,
    *,
    duration: float | None = None,
    dt: float | None = None,
    method: str | None = None,
    record_every: int = 1,
    record_interval: float | None = None,
    rollover_roll: float | None = None,
    roll_stop: float = 1.2,
    adaptive: bool = False,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    adaptive_method: str = "LSODA",
    x0: np.ndarray | None = None,
    model: str = "full",
    scheme: str | None = None,
    tau: float | None = None,
    n_inner: int = 1,
    roll_plane: RollPlaneParams | None = None,
    controller: Controller | None = None,
    control_dt: float = 0.01,
) -> SimulationResult:
    """Simulate a vehicle model over a maneuver.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    maneuver : Maneuver
        Driver inputs.
    speed : float
        Entry speed [m/s]; the run starts in straight-ahead static equilibrium.
    road : Road, optional
        Road geometry; flat and straight by default.
    duration : float, optional
        Simulated time [s]; the maneuver's suggested duration by default.
    dt : float, optional
        Fixed step [s] (and output interval of the adaptive solver); default ``FAST_DT``
        (5 ms) with ``etdrk4``, shortened when a fast mode outside the stiff rows needs it
        (:func:`stable_step`), else ``CLASSIC_DT`` (1 ms).
    method : str, optional
        Fixed-step method: ``etdrk4`` (exponential RK4, the stiff rows' decay taken exactly;
        the default of a monolithic model with stiff rows), ``rk4`` (the default otherwise),
        ``rk3``, ``heun`` or ``euler``; the inner method of the switching scheme (a
        Butcher tableau: not ``etdrk4``).
    record_every : int
        Keep every n-th step in the table.
    record_interval : float, optional
        Keep a row every this many seconds instead (a whole number of steps, whatever the
        step chosen; the sensors' 0.01 s for a log).
    rollover_roll : float, optional
        Roll angle relative to the road counted as rollover [rad]; default the static tip
        angle atan(T / 2h).
    roll_stop : float
        End the run when |roll| exceeds this [rad]: past it the vehicle is on its side and
        the model no longer applies.
    adaptive : bool
        Use scipy's adaptive LSODA solver (the reference) instead of the fixed step.
    rtol, atol : float
        Tolerances of the adaptive solver.
    adaptive_method : str
        The adaptive solver: a ``scipy.integrate.solve_ivp`` method (``LSODA``, ``Radau``,
        ``BDF``, ``DOP853``, ...).
    x0 : numpy.ndarray, optional
        Initial state; static equilibrium at ``speed`` by default.
    model : str
        A registered model (``rollover.sim.model_specs.MODELS``): ``full``, ``yaw-roll``,
        ``separated``, ``separated-pitch``, ``roll-plane``.
    scheme : {"monolithic", "switching"}, optional
        Integrate all states together, or by the switching scheme of thesis 4.2 (the
        default for the separated models).
    tau : float, optional
        Switching interval [s]; default ``dt``.
    n_inner : int
        Steps of ``method`` each group takes inside one switching interval.
    roll_plane : RollPlaneParams, optional
        Parameters of the roll-plane model; default the vehicle's equivalent.
    controller : callable, optional
        A closed loop, ``controller(t, state, outputs, command)``: called at the start of
        every control interval with the model's state and outputs (the ``spec.aux_names``
        slots) there, it writes ``command`` (``rollover.physics.command`` slots), which holds over
        the interval. It sees the truth: a driver model may use it, a stability controller
        must read only its sensors (wrap them in the callable). Fixed step, full-car models
        only (``CLOSED_LOOP_MODELS``).
    control_dt : float
        The control interval [s], a whole number of steps ``dt``.

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationError
        For invalid arguments or when the state becomes non-finite.
    """
    road = road or Road.flat()
    duration = maneuver.duration if duration is None else float(duration)
    try:
        spec = get_model(model)
    except UnknownModelError as exc:
        raise SimulationError(str(exc)) from None
    if road.lip and spec.rhs is get_model("full").rhs:
        # the tilt table's lip acts on the full car's tires (the yaw-roll model's as well)
        spec = replace(spec, fixed=tilt_table_fixed, exponential=tilt_table_exponential)
    scheme = scheme or ("switching" if spec.group is not None else "monolithic")
    if scheme not in ("monolithic", "switching"):
        raise SimulationError(f"scheme must be 'monolithic' or 'switching', got {scheme!r}")
    auto_step = dt is None and not adaptive and scheme == "monolithic"
    method, dt = default_solver(spec, scheme, adaptive, method, dt)
    _check_inputs(float(speed), float(dt), duration, record_every)
    if record_interval is not None and not (math.isfinite(record_interval) and record_interval > 0.0):
        raise SimulationError(f"record_interval must be a positive time [s], got {record_interval!r}")
    if method not in METHODS and method != EXPONENTIAL:
        raise SimulationError(f"unknown method {method!r}; known: {EXPONENTIAL}, {', '.join(METHODS)}")
    if method == EXPONENTIAL and scheme == "switching":
        raise SimulationError(f"the switching scheme's inner method is a Runge-Kutta tableau, not {method}")
    if scheme == "switching" and spec.group is None:
        raise SimulationError(f"model {model!r} has no switching split; use the monolithic scheme")
    if scheme == "switching" and adaptive:
        raise SimulationError("the adaptive solver integrates monolithically; drop the switching scheme")
    if controller is not None and (adaptive or scheme == "switching" or model not in CLOSED_LOOP_MODELS):
        raise SimulationError(
            f"a controller runs with the fixed-step monolithic scheme on {' or '.join(CLOSED_LOOP_MODELS)}"
        )
    rollover_roll = vehicle.critical_roll if rollover_roll is None else float(rollover_roll)
    if not (math.isfinite(rollover_roll) and 0.0 < rollover_roll < math.pi / 2):
        raise SimulationError(
            f"the rollover angle must be between 0 and 90 deg, got {math.degrees(rollover_roll):g} deg"
        )
    if not (math.isfinite(roll_stop) and 0.0 < roll_stop <= math.pi / 2):
        raise SimulationError(f"roll_stop must be between 0 and 90 deg, got {math.degrees(roll_stop):g} deg")
    roll_stop = max(roll_stop, min(rollover_roll + 0.1, math.pi / 2))  # stop past the rollover angle
    p = P.pack(vehicle)
    x_init = spec.initial_state(vehicle, speed, p) if x0 is None else np.asarray(x0, dtype=float).copy()
    if x_init.shape != (spec.n_states,) or not np.all(np.isfinite(x_init)):
        raise SimulationError(f"x0 must be {spec.n_states} finite numbers for model {model!r}")
    args = rhs_arguments(p, road, maneuver, speed, spec.options(vehicle, roll_plane))
    settings, switch = args.settings, args.switch
    if auto_step:
        dt = stable_step(spec, x_init, args, dt)
    if record_interval is not None:
        record_every = max(1, int(round(record_interval / dt)))
        if abs(record_every * dt - record_interval) > 1e-9 * record_interval:
            raise SimulationError(
                f"record_interval {record_interval:g} s is not a whole number of {dt:g} s steps"
            )
    tab = METHODS.get(method)
    if adaptive:
        times, states, outputs, status = _run_adaptive(
            spec, x_init, duration, dt, args, switch, settings, rtol, atol, roll_stop, adaptive_method
        )
    elif scheme == "switching":
        tau = float(dt if tau is None else tau)
        if not (math.isfinite(tau) and 1e-6 <= tau <= 0.1):
            raise SimulationError(f"tau must be between 1e-6 and 0.1 s, got {tau!r}")
        if not (isinstance(n_inner, int) and n_inner >= 1):
            raise SimulationError(f"n_inner must be a positive integer, got {n_inner!r}")
        n_steps = int(round(duration / tau))

        def segment(x, t, n, every):
            return spec.run_switching(x, t, tau, n, n_inner, tab, args, roll_stop, every)

        with safe_interrupts():
            times, states, outputs, status = _run_in_chunks(segment, x_init, tau, n_steps, record_every)
    elif controller is not None:
        with safe_interrupts():
            times, states, outputs, status = _run_closed_loop(
                spec, x_init, duration, dt, method, args, roll_stop, record_every, controller, control_dt
            )
    else:
        n_steps = int(round(duration / dt))

        def segment(x, t, n, every):
            if method == EXPONENTIAL:
                return spec.run_exponential(x, t, dt, n, args, roll_stop, every)
            return spec.run_fixed(x, t, dt, n, tab, args, roll_stop, every)

        with safe_interrupts():
            times, states, outputs, status = _run_in_chunks(segment, x_init, dt, n_steps, record_every)
    if status == STATUS_NONFINITE:
        raise SimulationError(
            f"the state became non-finite at t = {times[-1] if len(times) else 0.0:.4f} s; "
            "try a smaller dt (stiff low-speed tire dynamics) or check the vehicle parameters"
        )
    table = _table(spec, times, states, outputs)
    events = find_events(table, rollover_roll, spec)
    events["countersteer"] = None if switch[0] >= NEVER else float(switch[0])
    stopped = "roll limit" if status == STATUS_ROLL_LIMIT else None
    return SimulationResult(
        table, events, vehicle, maneuver, float(speed), rollover_roll, stopped, road, model
    )


# A compiled run holds the interpreter until it returns, so a Ctrl-C waits for it: a long run
# is cut into segments of this many steps (about 0.1-0.3 s of compute each). Runs up to this
# length (every procedure and battery run) are one call, as before: bit for bit the same.
CHUNK_STEPS = 200_000


def _run_in_chunks(segment, x0, dt, n_steps, record_every):
    """``segment(x, t, n, every)`` over ``n_steps`` steps, in pieces of about
    :data:`CHUNK_STEPS` (a whole number of ``record_every``), their records joined."""
    if n_steps <= CHUNK_STEPS:
        return segment(x0, 0.0, n_steps, record_every)
    size = max(record_every, (CHUNK_STEPS // record_every) * record_every)
    times, states, outputs = [], [], []
    x, t, done = x0, 0.0, 0
    status = STATUS_DONE
    while done < n_steps:
        n = min(size, n_steps - done)
        seg_t, seg_x, seg_out, status = segment(x, t, n, record_every)
        done += n
        last = status != STATUS_DONE or done >= n_steps
        # a piece's final row is the next piece's first (the same state and time)
        keep = slice(0, len(seg_t)) if last else slice(0, len(seg_t) - 1)
        times.append(seg_t[keep])
        states.append(seg_x[keep])
        outputs.append(seg_out[keep])
        if last:
            break
        x, t = seg_x[-1].copy(), float(seg_t[-1])
    return np.concatenate(times), np.concatenate(states), np.concatenate(outputs), status


def _run_closed_loop(spec, x0, duration, dt, method, args, roll_stop, record_every, controller, control_dt):
    """Integrate one control interval at a time, the controller writing ``args.command``
    between intervals; the intervals' records joined into one trajectory."""

    def segment(x, t, n):
        if method == EXPONENTIAL:
            return spec.run_exponential(x, t, dt, n, args, roll_stop, record_every if n else 1)
        return spec.run_fixed(x, t, dt, n, METHODS[method], args, roll_stop, record_every if n else 1)

    steps_per = int(round(control_dt / dt))
    if not (math.isfinite(control_dt) and steps_per >= 1 and abs(steps_per * dt - control_dt) < 1e-9):
        raise SimulationError(f"control_dt must be a whole number of steps dt = {dt:g} s, got {control_dt!r}")
    if steps_per % record_every != 0:
        raise SimulationError(
            f"record_every ({record_every}) must divide the steps of a control interval ({steps_per})"
        )
    n_intervals = int(round(duration / control_dt))
    # the outputs at the start (zero steps: the state and its outputs)
    _, x_rec, out_rec, _ = segment(x0, 0.0, 0)
    x, out = x_rec[-1], out_rec[-1]
    times, states, outputs = [], [], []
    status = STATUS_DONE
    t = 0.0
    for k in range(n_intervals):
        t = k * control_dt
        controller(t, x.copy(), out.copy(), args.command)
        seg_t, seg_x, seg_out, status = segment(x, t, steps_per)
        last = status == STATUS_DONE and k < n_intervals - 1
        # an interval's last row is the next one's first
        keep = slice(0, len(seg_t) - 1) if last else slice(0, len(seg_t))
        times.append(seg_t[keep])
        states.append(seg_x[keep])
        outputs.append(seg_out[keep])
        if status != STATUS_DONE:
            break
        x, out = seg_x[-1], seg_out[-1]
    return np.concatenate(times), np.concatenate(states), np.concatenate(outputs), status


# Bytes a recorded row costs at the peak of a run, per state and output slot (the kernel's
# records, the joined pieces of a long run) and per table column (the DataFrame): measured
# 0.53 GB at the peak for 2000 s of the full car at 5 ms (400 000 rows).
_ROW_SLOT_BYTES = 16
_ROW_COLUMN_BYTES = 8
_TABLE_COLUMNS = 75


def estimated_memory(
    model: str = "full",
    duration: float = 10.0,
    dt: float | None = None,
    record_every: int = 1,
    method: str | None = None,
    scheme: str | None = None,
) -> float:
    """The memory a run's trajectory takes at its peak, estimated [bytes].

    Parameters
    ----------
    model : str
        Model name.
    duration : float
        Simulated time [s].
    dt : float, optional
        Step [s]; the model's default otherwise.
    record_every : int
        Keep every n-th step.
    method, scheme : str, optional
        As :func:`simulate` takes them.

    Returns
    -------
    float
        Bytes (the trajectory only, not the interpreter and its libraries).
    """
    spec = get_model(model)
    scheme = scheme or ("switching" if spec.group is not None else "monolithic")
    _, step = default_solver(spec, scheme, False, method, dt)
    rows = float(duration) / step / max(1, int(record_every)) + 2.0
    slots = 1 + spec.n_states + spec.n_aux
    return rows * (slots * _ROW_SLOT_BYTES + _TABLE_COLUMNS * _ROW_COLUMN_BYTES)


def default_solver(
    spec: ModelSpec, scheme: str, adaptive: bool, method: str | None, dt: float | None
) -> tuple[str, float]:
    """The method and step a run uses when they are not given.

    Parameters
    ----------
    spec : ModelSpec
        The model.
    scheme : str
        ``monolithic`` or ``switching``.
    adaptive : bool
        Whether the adaptive reference solver runs (``dt`` is then its output interval).
    method : str or None
        The method asked for, None for the default.
    dt : float or None
        The step asked for [s], None for the default.

    Returns
    -------
    (str, float)
        ``etdrk4`` at ``FAST_DT`` for a monolithic fixed-step run of a model with stiff
        rows, else ``rk4`` at ``CLASSIC_DT``; a given method or step is kept (a step given
        without a method keeps ``rk4``, as before the exponential default). An explicit
        Runge-Kutta method keeps the 1 ms default step, which it needs for stability.
    """
    fast = dt is None and scheme == "monolithic" and not adaptive and len(spec.stiff_rows) > 0
    if method is None:
        method = EXPONENTIAL if fast else "rk4"
    if dt is None:
        dt = FAST_DT if (method == EXPONENTIAL and not adaptive) else CLASSIC_DT
    return method, float(dt)


# default steps, largest first: each divides the sensors' 10 ms sample interval
STEP_LADDER = (5e-3, 2.5e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 2e-4, 1e-4)
STABILITY_MARGIN = 2.0  # |lambda| dt kept below this (RK4's real-axis limit is 2.79)


def stable_step(spec: ModelSpec, x0: np.ndarray, args, dt: float) -> float:
    """The default step shortened, if need be, for the fastest mode the explicit part meets.

    The exponential runner takes the stiff rows' decay exactly; every other mode is stepped
    by RK4, stable while |lambda| dt < 2.79. The Jacobian at the start (by finite
    differences, the stiff rows and columns struck out) gives the fastest such mode; the step
    is the largest of ``STEP_LADDER`` at most ``dt`` with |lambda| dt <= ``STABILITY_MARGIN``.
    Most vehicles keep ``FAST_DT``; one with a stiff suspension (the thesis as printed, a
    -1260 1/s spring-damper mode) gets 1 ms.

    Parameters
    ----------
    spec : ModelSpec
        The model.
    x0 : numpy.ndarray
        Initial state.
    args : RhsArgs
        The right-hand side's record.
    dt : float
        The default step [s].

    Returns
    -------
    float
        The step [s].
    """
    n = spec.n_states
    aux = np.zeros(spec.n_aux)
    f0 = np.empty(n)
    spec.rhs(0.0, x0, args, aux, f0)
    jac = np.empty((n, n))
    f = np.empty(n)
    for j in range(n):
        x = x0.copy()
        h = 1e-7 * max(1.0, abs(x0[j]))
        x[j] += h
        spec.rhs(0.0, x, args, aux, f)
        jac[:, j] = (f - f0) / h
    keep = [q for q in range(n) if q not in spec.stiff_rows]
    block = jac[np.ix_(keep, keep)]
    if not np.all(np.isfinite(block)):
        return dt
    rate = float(np.max(np.abs(np.linalg.eigvals(block))))
    for step in STEP_LADDER:
        if step <= dt and rate * step <= STABILITY_MARGIN:
            return step
    return min(dt, STEP_LADDER[-1])


def _table(spec: ModelSpec, times: np.ndarray, states: np.ndarray, outputs: np.ndarray) -> pd.DataFrame:
    # every column made before the frame: inserting columns one by one costs more than the run
    cols: dict[str, np.ndarray] = {"t": times}
    for i, name in enumerate(spec.state_names):
        cols[name] = states[:, i]
    for name, slot in spec.aux_names.items():
        cols[name] = outputs[:, slot]
    if "fz_fl" not in cols:
        left, right = spec.side_deflections(cols)
        cols["two_wheel_lift"] = (left <= 0.0) | (right <= 0.0)
        return pd.DataFrame(cols)
    for w in WHEELS:
        cols[f"wheel_lift_{w}"] = cols[f"fz_{w}"] <= 0.0
    cols["two_wheel_lift"] = (cols["wheel_lift_fl"] & cols["wheel_lift_rl"]) | (
        cols["wheel_lift_fr"] & cols["wheel_lift_rr"]
    )
    return pd.DataFrame(cols)


def _run_adaptive(spec, x0, duration, dt, args, switch, settings, rtol, atol, roll_stop, solver="LSODA"):
    """Adaptive reference run; the countersteer switch and the roll limit are solver events."""
    from scipy.integrate import solve_ivp

    from ..maneuvers.record import TRIGGER_ARMED, TRIGGER_ENABLED, TRIGGER_LATEST, TRIGGER_RATE, TRIGGER_SIGN

    aux = np.zeros(spec.n_aux)

    def f(t, x):
        dx = np.empty(spec.n_states)
        spec.rhs(t, x, args, aux, dx)
        return dx

    def roll_limit(t, x):
        return roll_stop - abs(x[spec.roll_slot])

    roll_limit.terminal = True

    def trigger(t, x):
        if switch[0] < NEVER or settings[TRIGGER_ENABLED] < 0.5 or t < settings[TRIGGER_ARMED]:
            return 1.0
        if t >= settings[TRIGGER_LATEST]:
            return -1.0
        return settings[TRIGGER_SIGN] * x[spec.roll_rate_slot] - settings[TRIGGER_RATE]

    trigger.terminal = True
    trigger.direction = -1
    t_eval_all = np.arange(0.0, duration + 0.5 * dt, dt)
    t0, x = 0.0, np.asarray(x0, dtype=float)
    ts, xs = [], []
    status = 0
    while t0 < duration - 1e-12:
        t_eval = t_eval_all[(t_eval_all >= t0) & (t_eval_all <= duration)]
        sol = solve_ivp(
            f,
            (t0, duration),
            x,
            method=solver,
            t_eval=t_eval,
            rtol=rtol,
            atol=atol,
            events=(roll_limit, trigger),
            max_step=0.01,
        )
        if not sol.success:
            raise SimulationError(f"adaptive solver failed: {sol.message}")
        ts.append(sol.t)
        xs.append(sol.y.T)
        if sol.status == 1 and len(sol.t_events[0]):
            status = STATUS_ROLL_LIMIT
            break
        if sol.status == 1 and len(sol.t_events[1]):
            t0 = float(sol.t_events[1][0])
            x = sol.y_events[1][0]
            switch[0] = t0
            continue
        break
    times = np.concatenate(ts)
    states = np.concatenate(xs)
    outputs = np.empty((len(times), spec.n_aux))
    dx = np.empty(spec.n_states)
    for k in range(len(times)):
        spec.rhs(times[k], states[k], args, aux, dx)
        outputs[k] = aux
    return times, states, outputs, status
