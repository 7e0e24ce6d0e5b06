"""Run a model over a maneuver: a fixed-step compiled solver, the switching scheme, or an
adaptive reference solver.

The default method and step are :mod:`rollover.sim.step_size`'s (exponential RK4 at 5 ms for
a model with stiff rows, classical RK4 at 1 ms otherwise). :func:`simulate` returns a
:class:`~rollover.sim.results.SimulationResult`: the trajectory as a DataFrame (SI units,
columns documented in ``docs/model.md``), the events (wheel lift of each tire, two-wheel
lift, rollover) and a summary.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ..errors import RolloverError
from ..integration.loop import STATUS_DONE, STATUS_NONFINITE, STATUS_ROLL_LIMIT
from ..integration.records import rhs_arguments
from ..integration.solvers import EXPONENTIAL, METHODS
from ..maneuvers.record import NEVER, Maneuver
from ..models.roll_plane import RollPlaneParams
from ..physics import params as P
from ..physics.road import Road
from ..runtime.interrupts import safe_interrupts
from ..vehicle.record import Vehicle
from .model_specs import ModelSpec, UnknownModelError, get_model
from .results import SimulationResult, find_events, trajectory_table
from .runners import tilt_table_exponential, tilt_table_fixed
from .step_size import default_solver, stable_step

CLOSED_LOOP_MODELS = ("full", "yaw-roll")  # the models that read rollover.physics.command

# controller(t, state, outputs, command): reads the model's state and outputs at the start of
# a control interval, writes ``command`` (rollover.physics.command slots) for the interval
Controller = Callable[[float, np.ndarray, np.ndarray, np.ndarray], None]


class SimulationError(RolloverError, RuntimeError):
    """The integration failed (non-finite state) or was asked something impossible."""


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
    spec = _model_spec(model, road)
    scheme = scheme or ("switching" if spec.group is not None else "monolithic")
    if scheme not in ("monolithic", "switching"):
        raise SimulationError(f"scheme must be 'monolithic' or 'switching', got {scheme!r}")
    auto_step = dt is None and not adaptive and scheme == "monolithic"
    method, dt = default_solver(spec, scheme, adaptive, method, dt)
    _check_inputs(float(speed), float(dt), duration, record_every)
    _check_options(spec, model, scheme, method, adaptive, record_interval, controller)
    rollover_roll, roll_stop = _roll_limits(vehicle, rollover_roll, roll_stop)
    p = P.pack(vehicle)
    x_init = _initial_state(spec, model, vehicle, speed, p, x0)
    args = rhs_arguments(p, road, maneuver, speed, spec.options(vehicle, roll_plane))
    settings, switch = args.settings, args.switch
    if auto_step:
        dt = stable_step(spec, x_init, args, dt)
    if record_interval is not None:
        record_every = _steps_per_record(record_interval, dt)
    tab = METHODS.get(method)
    if adaptive:
        times, states, outputs, status = _run_adaptive(
            spec, x_init, duration, dt, args, switch, settings, rtol, atol, roll_stop, adaptive_method
        )
    elif scheme == "switching":
        times, states, outputs, status = _run_switching(
            spec, x_init, duration, dt, tau, n_inner, tab, args, roll_stop, record_every
        )
    elif controller is not None:
        with safe_interrupts():
            times, states, outputs, status = _run_closed_loop(
                spec, x_init, duration, dt, method, args, roll_stop, record_every, controller, control_dt
            )
    else:
        times, states, outputs, status = _run_fixed(
            spec, x_init, duration, dt, method, tab, args, roll_stop, record_every
        )
    _check_finite(times, status)
    table = trajectory_table(spec, times, states, outputs)
    events = find_events(table, rollover_roll, spec)
    events["countersteer"] = None if switch[0] >= NEVER else float(switch[0])
    stopped = "roll limit" if status == STATUS_ROLL_LIMIT else None
    return SimulationResult(
        table, events, vehicle, maneuver, float(speed), rollover_roll, stopped, road, model
    )


def _model_spec(model: str, road: Road) -> ModelSpec:
    """The registered model, its runners swapped for the tilt table's when the road has a lip."""
    try:
        spec = get_model(model)
    except UnknownModelError as exc:
        raise SimulationError(str(exc)) from None
    if road.lip and spec.rhs is get_model("full").rhs:
        # the tilt table's lip acts on the full car's tires (the yaw-roll model's as well)
        spec = replace(spec, fixed=tilt_table_fixed, exponential=tilt_table_exponential)
    return spec


def _check_options(spec, model, scheme, method, adaptive, record_interval, controller) -> None:
    """Refuse a record interval, method, scheme, solver or controller that do not go together."""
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


def _roll_limits(vehicle: Vehicle, rollover_roll: float | None, roll_stop: float) -> tuple[float, float]:
    """The rollover angle (the static tip angle by default) and the roll that ends the run, checked."""
    rollover_roll = vehicle.critical_roll if rollover_roll is None else float(rollover_roll)
    if not (math.isfinite(rollover_roll) and 0.0 < rollover_roll < math.pi / 2):
        raise SimulationError(
            f"the rollover angle must be between 0 and 90 deg, got {math.degrees(rollover_roll):g} deg"
        )
    if not (math.isfinite(roll_stop) and 0.0 < roll_stop <= math.pi / 2):
        raise SimulationError(f"roll_stop must be between 0 and 90 deg, got {math.degrees(roll_stop):g} deg")
    roll_stop = max(roll_stop, min(rollover_roll + 0.1, math.pi / 2))  # stop past the rollover angle
    return rollover_roll, roll_stop


def _initial_state(spec: ModelSpec, model: str, vehicle: Vehicle, speed: float, p, x0) -> np.ndarray:
    """The given initial state, checked, or the model's static equilibrium at ``speed``."""
    x_init = spec.initial_state(vehicle, speed, p) if x0 is None else np.asarray(x0, dtype=float).copy()
    if x_init.shape != (spec.n_states,) or not np.all(np.isfinite(x_init)):
        raise SimulationError(f"x0 must be {spec.n_states} finite numbers for model {model!r}")
    return x_init


def _steps_per_record(record_interval: float, dt: float) -> int:
    """The steps between recorded rows for a record interval, which must be a whole number of steps."""
    record_every = max(1, int(round(record_interval / dt)))
    if abs(record_every * dt - record_interval) > 1e-9 * record_interval:
        raise SimulationError(
            f"record_interval {record_interval:g} s is not a whole number of {dt:g} s steps"
        )
    return record_every


def _run_switching(spec, x_init, duration, dt, tau, n_inner, tab, args, roll_stop, record_every):
    """The switching scheme of thesis 4.2 over the run, in interruptible pieces."""
    tau = float(dt if tau is None else tau)
    if not (math.isfinite(tau) and 1e-6 <= tau <= 0.1):
        raise SimulationError(f"tau must be between 1e-6 and 0.1 s, got {tau!r}")
    if not (isinstance(n_inner, int) and n_inner >= 1):
        raise SimulationError(f"n_inner must be a positive integer, got {n_inner!r}")
    n_steps = int(round(duration / tau))

    def segment(x, t, n, every):
        return spec.run_switching(x, t, tau, n, n_inner, tab, args, roll_stop, every)

    with safe_interrupts():
        return _run_in_chunks(segment, x_init, tau, n_steps, record_every)


def _run_fixed(spec, x_init, duration, dt, method, tab, args, roll_stop, record_every):
    """A fixed-step monolithic run (exponential RK4 or a Runge-Kutta tableau), in interruptible pieces."""
    n_steps = int(round(duration / dt))

    def segment(x, t, n, every):
        if method == EXPONENTIAL:
            return spec.run_exponential(x, t, dt, n, args, roll_stop, every)
        return spec.run_fixed(x, t, dt, n, tab, args, roll_stop, every)

    with safe_interrupts():
        return _run_in_chunks(segment, x_init, dt, n_steps, record_every)


def _check_finite(times: np.ndarray, status: int) -> None:
    """Refuse a run whose state became non-finite."""
    if status == STATUS_NONFINITE:
        raise SimulationError(
            f"the state became non-finite at t = {times[-1] if len(times) else 0.0:.4f} s; "
            "try a smaller dt (stiff low-speed tire dynamics) or check the vehicle parameters"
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
