"""Cached entry points of the runners, one per production model and scheme (the registry,
:mod:`rollover.sim.model_specs`, hands them out as ``ModelSpec.fixed`` and ``ModelSpec.switching``).

``rollover.integration.loop.run_fixed_step``, ``run_exponential`` and ``run_switching`` take the
model's right-hand side and its events as arguments, which numba cannot cache across processes.
These wrappers call them with fixed functions, so their signatures hold no function and numba
caches them: a fresh process starts a simulation in about two seconds instead of seven. Their
``args`` is a :class:`rollover.integration.records.RhsArgs`, their ``events`` a
:class:`rollover.integration.loop.Events`.
"""

from __future__ import annotations

from ..integration.loop import run_exponential, run_fixed_step, run_switching
from ..models import full_car as FC
from ..models import roll_plane as RP
from ..models import separated as SEP
from ..models import tilt_table as TT
from ..runtime.jit import jit

# Explicit one-liners, not made by a factory: numba keys a cache entry by the function's
# source location, which all the functions of one factory share. Each takes ``(x0, t0,
# config, method, args, events)``: ``config`` a RunConfig, ``method`` the loop's TableauArrays
# (its stiff rows for the exponential, its (tableau, group, n_inner) for the switching
# runners), ``args`` an RhsArgs and ``events`` the loop's Events (its switch and settings
# those of ``args``). Each binds the model's right-hand side and its events (the roll stop,
# the signal the countersteer switch watches), module attributes all.


@jit
def full_car_fixed(x0, t0, config, tableau, args, events):
    """``run_fixed_step`` of the full-car model (and the yaw-roll model, pitch locked in p)."""
    return run_fixed_step(
        FC.full_car_rhs, FC.roll_stop_reached, FC.switch_signal, x0, t0, config, tableau, args, events
    )


@jit
def full_car_exponential(x0, t0, config, stiff_rows, args, events):
    """``run_exponential`` of the full-car model (ETDRK4, the wheel spins exponential)."""
    return run_exponential(
        FC.full_car_rhs, FC.roll_stop_reached, FC.switch_signal, x0, t0, config, stiff_rows, args, events
    )


@jit
def full_car_switching(x0, t0, config, split, args, events):
    """``run_switching`` of the full-car model (the separated yaw-roll-pitch model)."""
    return run_switching(
        FC.full_car_rhs, FC.roll_stop_reached, FC.switch_signal, x0, t0, config, split, args, events
    )


@jit
def separated_fixed(x0, t0, config, tableau, args, events):
    """``run_fixed_step`` of the separated yaw-roll model."""
    return run_fixed_step(
        SEP.separated_rhs, SEP.roll_stop_reached, SEP.switch_signal, x0, t0, config, tableau, args, events
    )


@jit
def separated_switching(x0, t0, config, split, args, events):
    """``run_switching`` of the separated yaw-roll model."""
    return run_switching(
        SEP.separated_rhs, SEP.roll_stop_reached, SEP.switch_signal, x0, t0, config, split, args, events
    )


@jit
def roll_plane_fixed(x0, t0, config, tableau, args, events):
    """``run_fixed_step`` of the yaw model with Rajamani's roll-plane model (the separated
    model's slots and events)."""
    return run_fixed_step(
        RP.roll_plane_rhs, SEP.roll_stop_reached, SEP.switch_signal, x0, t0, config, tableau, args, events
    )


# The tilt table: the full car with the lip (rollover.models.tilt_table). Its right-hand side
# goes in through its module's attribute, as the other runners pass theirs: named as a bare
# global of this module (where it used to live) it made numba refuse to cache these two ("uses
# dynamic globals"), and every process compiled them again, ~20 s.
@jit
def tilt_table_fixed(x0, t0, config, tableau, args, events):
    """``run_fixed_step`` of the full car on a tilt table with its lip."""
    return run_fixed_step(
        TT.tilt_table_lip_rhs, FC.roll_stop_reached, FC.switch_signal, x0, t0, config, tableau, args, events
    )


@jit
def tilt_table_exponential(x0, t0, config, stiff_rows, args, events):
    """``run_exponential`` of the full car on a tilt table with its lip."""
    return run_exponential(
        TT.tilt_table_lip_rhs,
        FC.roll_stop_reached,
        FC.switch_signal,
        x0,
        t0,
        config,
        stiff_rows,
        args,
        events,
    )
