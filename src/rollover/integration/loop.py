"""One compiled run loop for every fixed-step scheme, parameterised by its step.

:func:`run_loop` steps, records and stops a run; what a step is, is its argument: a step
function of the one signature of :mod:`rollover.integration.steps` (explicit Runge-Kutta,
exponential RK4, the switching scheme), that step's data and the ``prepare`` that makes its
workspace. :func:`run_fixed_step`, :func:`run_exponential` and :func:`run_switching` are the
loop with each step.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..maneuvers.record import NEVER, TRIGGER_ARMED, TRIGGER_LATEST, TRIGGER_RATE, TRIGGER_SIGN, switch_fires
from ..runtime.jit import borrowed, jit, keep_alive
from . import steps as ST
from .solvers import all_finite

# run status codes
STATUS_DONE = 0
STATUS_NONFINITE = 1
STATUS_ROLL_LIMIT = 2


class RunConfig(NamedTuple):
    """How a run loop steps, records and stops: everything but the model and its method.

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
    roll_slot, roll_rate_slot : int
        State slots of roll and roll rate: the run stops on roll, the countersteer switch
        fires on its rate.
    roll_stop : float
        Stop when |roll| exceeds this [rad].
    """

    dt: float
    n_steps: int
    record_every: int
    n_aux: int
    roll_slot: int
    roll_rate_slot: int
    roll_stop: float


def run_config(
    dt: float,
    n_steps: int,
    n_aux: int,
    roll_slot: int,
    roll_rate_slot: int,
    roll_stop: float,
    record_every: int = 1,
) -> RunConfig:
    """A :class:`RunConfig` with its field types fixed.

    Parameters
    ----------
    dt : float
        The step (the switching interval) [s].
    n_steps : int
        Number of steps.
    n_aux : int
        Length of the model's output vector.
    roll_slot : int
        State slot of roll.
    roll_rate_slot : int
        State slot of roll rate.
    roll_stop : float
        Stop when |roll| exceeds this [rad].
    record_every : int
        Keep every n-th step.

    Returns
    -------
    RunConfig
    """
    return RunConfig(
        float(dt),
        int(n_steps),
        int(record_every),
        int(n_aux),
        int(roll_slot),
        int(roll_rate_slot),
        float(roll_stop),
    )


@jit(inline="always")
def after_step(t, x, switch, settings, config):
    """Checks after a step: non-finite state, the countersteer switch, the roll limit."""
    if not all_finite(x):
        return STATUS_NONFINITE
    if switch[0] >= NEVER and switch_fires(t, x[config.roll_rate_slot], settings):
        switch[0] = t
    if abs(x[config.roll_slot]) > config.roll_stop:
        return STATUS_ROLL_LIMIT
    return STATUS_DONE


@jit(inline="always")
def switch_time(t, h, roll_rate_start, roll_rate_end, settings):
    """When inside the step [t, t + h] the countersteer switch fires (it fired by t + h).

    The trigger ``sign * roll_rate - rate`` is taken as linear over the step; its zero is
    clipped to the armed window. The run loop redoes the step with the switch there, so the
    switch time does not depend on the step (else it lags by up to a step: at 1 ms that
    alone is a 0.006 deg RMS roll error in a fishhook).
    """
    g0 = settings[TRIGGER_SIGN] * roll_rate_start - settings[TRIGGER_RATE]
    g1 = settings[TRIGGER_SIGN] * roll_rate_end - settings[TRIGGER_RATE]
    t_sw = t + h
    if g1 <= 0.0:
        t_sw = t + h * g0 / (g0 - g1) if g0 > 0.0 else t
    t_sw = max(t_sw, settings[TRIGGER_ARMED])
    return min(max(t_sw, t), settings[TRIGGER_LATEST], t + h)


# -- the loop ----------------------------------------------------------------------------------


@jit(cache=False, model=True)
def run_loop(rhs, step, prepare, x0, t0, config, method, args, switch, settings):
    """Integrate ``config.n_steps`` steps of ``step`` (its data ``method``, its workspace made
    by ``prepare``) of ``rhs`` from ``x0`` at ``t0``.

    ``config`` is a :class:`RunConfig`; ``args`` goes to ``rhs`` unchanged. ``switch`` and
    ``settings`` are the countersteer switch and the maneuver's settings vector (an
    :class:`~rollover.integration.records.RhsArgs` carries both; the loop reads them beside an
    ``args`` it does not know). Returns (times, states, outputs, rows, status). ``rows`` is the
    number of recorded rows filled (every ``config.record_every``-th state); the run stops early
    when |roll| exceeds ``config.roll_stop`` or a state becomes non-finite. ``switch[0]``
    receives the time the countersteer switch fired: located inside its step
    (:func:`switch_time`) and the step redone with it when the step's first stage is the start
    of the step, else the end of the step it fired in.
    """
    dt, n_steps, record_every, n_aux = config.dt, config.n_steps, config.record_every, config.n_aux
    roll_rate_slot = config.roll_rate_slot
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
        if (
            first_stage
            and switch[0] >= NEVER
            and all_finite(x_new)
            and switch_fires(t_end, x_new[roll_rate_slot], settings)
        ):
            # the switch fired inside this step: locate it, then redo the step with it
            switch[0] = switch_time(t, dt, x[roll_rate_slot], x_new[roll_rate_slot], settings)
            step(rhs, t, x, dt, method, work, args, aux, first, x_new)
        t = t_end
        x, x_new = x_new, x
        status = after_step(t, x, switch, settings, config)
        if status != STATUS_DONE:
            break
    if status != STATUS_NONFINITE:  # the final state and its outputs
        rhs(t, x, args, outputs[row], x_new)
        times[row] = t
        states[row] = x
        row += 1
    keep_alive(owners)
    return times, states, outputs_owner, row, status


@jit(cache=False, model=True)
def run_fixed_step(rhs, x0, t0, config, tableau, args, switch, settings):
    """:func:`run_loop` with explicit Runge-Kutta steps of ``tableau`` (a :class:`TableauArrays`)."""
    return run_loop(rhs, ST.rk_method_step, ST.rk_prepare, x0, t0, config, tableau, args, switch, settings)


@jit(cache=False, model=True)
def run_exponential(rhs, x0, t0, config, stiff_rows, args, switch, settings):
    """:func:`run_loop` with ETDRK4 steps, exponential on ``stiff_rows`` (int64 state slots;
    empty: classical RK4)."""
    return run_loop(rhs, ST.etd_step, ST.etd_prepare, x0, t0, config, stiff_rows, args, switch, settings)


@jit(cache=False, model=True)
def run_switching(rhs, x0, t0, config, tableau, group, n_inner, args, switch, settings):
    """:func:`run_loop` with the switching scheme's intervals ``tau = config.dt``
    (:func:`~rollover.integration.steps.switching_step` over the split ``group``,
    ``n_inner`` steps of ``tableau`` each)."""
    split = (tableau, group, n_inner)
    return run_loop(
        rhs, ST.switching_step, ST.switching_prepare, x0, t0, config, split, args, switch, settings
    )
