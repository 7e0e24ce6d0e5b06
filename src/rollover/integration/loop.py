"""One compiled run loop for every fixed-step scheme, parameterised by its step.

:func:`run_loop` steps, records and stops a run; what a step is, is its argument: a step
function of the one signature of :mod:`rollover.integration.steps` (explicit Runge-Kutta,
exponential RK4, the switching scheme), that step's data and the ``prepare`` that makes its
workspace. No solver knows a state slot: the run's events are compiled functions of the model
(``stop``: the roll limit; ``switch_signal``: the roll rate the countersteer switch watches,
declared on its ``ModelSpec``) and the driver's switch test (``maneuvers.record.switch_fires``,
``switch_time``), with their data in an :class:`Events` record. :func:`run_fixed_step`,
:func:`run_exponential` and :func:`run_switching` are the loop with each step.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ..maneuvers.record import NEVER, switch_fires, switch_time
from ..runtime.jit import borrowed, jit, keep_alive
from . import steps as ST
from .solvers import all_finite

# run status codes
STATUS_DONE = 0
STATUS_NONFINITE = 1
STATUS_ROLL_LIMIT = 2


class RunConfig(NamedTuple):
    """How a run loop steps and records: everything but the model, its method and its events.

    Build one with :func:`run_config`, which fixes the field types (numba compiles one
    specialisation per combination of types).

    Attributes
    ----------
    dt : float
        The step (the switching scheme's interval tau) [s].
    n_steps : int
        Number of steps.
    record_every : int
        Keep every n-th step.
    n_aux : int
        Length of the model's output vector.
    """

    dt: float
    n_steps: int
    record_every: int
    n_aux: int


def run_config(dt: float, n_steps: int, n_aux: int, record_every: int = 1) -> RunConfig:
    """A :class:`RunConfig` with its field types fixed.

    Parameters
    ----------
    dt : float
        The step (the switching interval) [s].
    n_steps : int
        Number of steps.
    n_aux : int
        Length of the model's output vector.
    record_every : int
        Keep every n-th step.

    Returns
    -------
    RunConfig
    """
    return RunConfig(float(dt), int(n_steps), int(record_every), int(n_aux))


class Events(NamedTuple):
    """What a run's events read: the driver's countersteer switch and the model's stop.

    Build one with :func:`events`. The loop hands it to the model's ``stop(x, events)`` and
    keeps the switch; the driver's test (``maneuvers.record.switch_fires``) reads
    ``settings`` and the signal the model's ``switch_signal(x)`` takes from its state.

    Attributes
    ----------
    switch : numpy.ndarray
        One element: the time the countersteer switch fired (``NEVER`` before); the loop
        writes it (``RhsArgs.switch``, which the model reads).
    settings : numpy.ndarray
        The maneuver's settings vector (``maneuvers.record`` slots: the switch's trigger).
    roll_stop : float
        The model's stop: |roll| beyond this [rad].
    """

    switch: np.ndarray
    settings: np.ndarray
    roll_stop: float


def events(switch: np.ndarray, settings: np.ndarray, roll_stop: float) -> Events:
    """An :class:`Events` with its field types fixed.

    Parameters
    ----------
    switch : numpy.ndarray
        The switch's one-element vector (``RhsArgs.switch``).
    settings : numpy.ndarray
        The maneuver's settings vector (``RhsArgs.settings``).
    roll_stop : float
        Stop when |roll| exceeds this [rad].

    Returns
    -------
    Events
    """
    return Events(switch, settings, float(roll_stop))


@functools.cache
def slot_events(roll_slot: int, roll_rate_slot: int) -> tuple[Callable, Callable]:
    """A ``stop`` and a ``switch_signal`` for a model that declares only its slots (compiled
    once a process, not cached: the production models declare their own, cached).

    Parameters
    ----------
    roll_slot : int
        State slot of roll (the stop: |roll| beyond ``events.roll_stop``).
    roll_rate_slot : int
        State slot of roll rate (the signal the countersteer switch watches).

    Returns
    -------
    (callable, callable)
        ``stop(x, events) -> bool`` and ``switch_signal(x) -> float``.
    """

    @jit(cache=False)
    def stop(x, events):
        return abs(x[roll_slot]) > events.roll_stop

    @jit(cache=False)
    def switch_signal(x):
        return x[roll_rate_slot]

    return stop, switch_signal


# -- the loop ----------------------------------------------------------------------------------


@jit(cache=False, model=True)
def run_loop(rhs, step, prepare, stop, signal, x0, t0, config, method, args, events):
    """Integrate ``config.n_steps`` steps of ``step`` of ``rhs`` from ``x0`` at ``t0``.

    Parameters
    ----------
    rhs : callable
        The model's compiled ``rhs(t, x, args, aux, dx)``.
    step : callable
        A step of the signature of :mod:`rollover.integration.steps`.
    prepare : callable
        The step's ``prepare(method, n, dt) -> (work, first_stage)``.
    stop : callable
        The model's stop event, compiled: ``stop(x, events) -> bool``, tested after every
        step (the roll limit).
    signal : callable
        The model's compiled ``signal(x) -> float``: what the driver's countersteer switch
        watches (``maneuvers.record.switch_fires``, ``switch_time``).
    x0 : numpy.ndarray
        Initial state.
    t0 : float
        Initial time [s].
    config : RunConfig
        Step, steps, recording, output length.
    method : object
        The step's data (a ``TableauArrays``, the stiff rows, the switching split).
    args : object
        Passed to ``rhs`` unchanged.
    events : Events
        The switch (written when it fires), the driver's settings and the model's stop.

    Returns
    -------
    tuple
        (times, states, outputs, rows, status): ``rows`` recorded rows are filled (every
        ``config.record_every``-th state and the last); the run stops early when ``stop``
        says so (``STATUS_ROLL_LIMIT``) or a state becomes non-finite (``STATUS_NONFINITE``).
        ``events.switch[0]`` receives the time the countersteer switch fired: located inside
        its step (``switch_time``) and the step redone with it when the step's first stage is
        the start of the step, else the end of the step it fired in.
    """
    dt, n_steps, record_every, n_aux = config.dt, config.n_steps, config.record_every, config.n_aux
    n = x0.shape[0]
    n_rec = n_steps // record_every + 2
    times = np.empty(n_rec)
    states = np.empty((n_rec, n))
    outputs_owner = np.empty((n_rec, n_aux))
    work_owner, first_stage = prepare(method, n, dt)
    owners = (np.zeros(n_aux), np.zeros(n_aux), x0.copy(), x0.copy(), work_owner)
    # the loop works on borrowed views (no atomic reference counts a call: rollover.runtime.jit)
    aux, aux_first, x, x_new, work = borrowed(owners)
    outputs = borrowed(outputs_owner)
    args = borrowed(args)
    method = borrowed(method)
    ev = borrowed(events)
    switch, settings = ev.switch, ev.settings
    t = t0
    row = 0
    status = STATUS_DONE
    for k in range(n_steps):
        record = k % record_every == 0
        # the first stage's outputs go straight into the record (or a scratch row)
        first = outputs[row] if record else aux_first
        if record and not first_stage:
            rhs(t, x, args, aux, x_new)
            first[:] = aux
        step(rhs, t, x, dt, method, work, args, aux, first, x_new)
        if record:
            times[row] = t
            states[row] = x
            row += 1
        t_end = t0 + (k + 1) * dt
        if switch[0] >= NEVER and all_finite(x_new) and switch_fires(t_end, signal(x_new), settings):
            if first_stage:  # the switch fired inside this step: locate it, then redo the step
                switch[0] = switch_time(t, dt, signal(x), signal(x_new), settings)
                step(rhs, t, x, dt, method, work, args, aux, first, x_new)
            else:
                switch[0] = t_end
        t = t_end
        x, x_new = x_new, x
        if not all_finite(x):
            status = STATUS_NONFINITE
            break
        if stop(x, ev):
            status = STATUS_ROLL_LIMIT
            break
    if status != STATUS_NONFINITE:  # the final state and its outputs
        rhs(t, x, args, outputs[row], x_new)
        times[row] = t
        states[row] = x
        row += 1
    keep_alive(owners)
    return times, states, outputs_owner, row, status


@jit(cache=False, model=True)
def run_fixed_step(rhs, stop, signal, x0, t0, config, tableau, args, events):
    """:func:`run_loop` with explicit Runge-Kutta steps of ``tableau`` (a :class:`TableauArrays`)."""
    return run_loop(
        rhs, ST.rk_method_step, ST.rk_prepare, stop, signal, x0, t0, config, tableau, args, events
    )


@jit(cache=False, model=True)
def run_exponential(rhs, stop, signal, x0, t0, config, stiff_rows, args, events):
    """:func:`run_loop` with ETDRK4 steps, exponential on ``stiff_rows`` (int64 state slots;
    empty: classical RK4)."""
    step, prepare = ST.etd_step, ST.etd_prepare
    return run_loop(rhs, step, prepare, stop, signal, x0, t0, config, stiff_rows, args, events)


@jit(cache=False, model=True)
def run_switching(rhs, stop, signal, x0, t0, config, split, args, events):
    """:func:`run_loop` with the switching scheme's intervals ``tau = config.dt``: ``split`` is
    ``(tableau, group, n_inner)`` (:func:`~rollover.integration.steps.switching_step`)."""
    step, prepare = ST.switching_step, ST.switching_prepare
    return run_loop(rhs, step, prepare, stop, signal, x0, t0, config, split, args, events)
