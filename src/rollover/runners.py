"""Cached entry points of the runners, one per production model and scheme (the registry,
:mod:`rollover.registry`, hands them out as ``ModelSpec.fixed`` and ``ModelSpec.switching``).

``rollover.integrate.run_fixed_step`` and ``run_switching`` take the model's right-hand side as
an argument, which numba cannot cache across processes. These wrappers call them with a fixed
right-hand side, so their signatures hold no function and numba caches them: a fresh process
starts a simulation in about two seconds instead of seven. Their ``args`` is a
:class:`rollover.inputs.RhsArgs`.
"""

from __future__ import annotations

from ._jit import jit
from .integrate import run_exponential, run_fixed_step, run_switching
from .models import full_car as FC
from .models import roll_plane as RP
from .models import separated as SEP


@jit
def full_car_fixed(x0, t0, dt, n, a, b, c, args, switch, settings, n_aux, roll_slot, rate_slot, stop, every):
    """``run_fixed_step`` of the full-car model (and the yaw-roll model, pitch locked in p)."""
    return run_fixed_step(
        FC.full_car_rhs,
        x0,
        t0,
        dt,
        n,
        a,
        b,
        c,
        args,
        switch,
        settings,
        n_aux,
        roll_slot,
        rate_slot,
        stop,
        every,
    )


@jit
def full_car_exponential(
    x0, t0, dt, n, stiff_rows, args, switch, settings, n_aux, roll_slot, rate_slot, stop, every
):
    """``run_exponential`` of the full-car model (ETDRK4, the wheel spins exponential)."""
    return run_exponential(
        FC.full_car_rhs,
        x0,
        t0,
        dt,
        n,
        stiff_rows,
        args,
        switch,
        settings,
        n_aux,
        roll_slot,
        rate_slot,
        stop,
        every,
    )


@jit
def full_car_switching(
    x0, t0, tau, n, group, n_inner, a, b, c, args, switch, settings, n_aux, roll_slot, rate_slot, stop, every
):
    """``run_switching`` of the full-car model (the separated yaw-roll-pitch model)."""
    return run_switching(
        FC.full_car_rhs,
        x0,
        t0,
        tau,
        n,
        group,
        n_inner,
        a,
        b,
        c,
        args,
        switch,
        settings,
        n_aux,
        roll_slot,
        rate_slot,
        stop,
        every,
    )


@jit
def separated_fixed(x0, t0, dt, n, a, b, c, args, switch, settings, n_aux, roll_slot, rate_slot, stop, every):
    """``run_fixed_step`` of the separated yaw-roll model."""
    return run_fixed_step(
        SEP.separated_rhs,
        x0,
        t0,
        dt,
        n,
        a,
        b,
        c,
        args,
        switch,
        settings,
        n_aux,
        roll_slot,
        rate_slot,
        stop,
        every,
    )


@jit
def separated_switching(
    x0, t0, tau, n, group, n_inner, a, b, c, args, switch, settings, n_aux, roll_slot, rate_slot, stop, every
):
    """``run_switching`` of the separated yaw-roll model."""
    return run_switching(
        SEP.separated_rhs,
        x0,
        t0,
        tau,
        n,
        group,
        n_inner,
        a,
        b,
        c,
        args,
        switch,
        settings,
        n_aux,
        roll_slot,
        rate_slot,
        stop,
        every,
    )


@jit
def roll_plane_fixed(
    x0, t0, dt, n, a, b, c, args, switch, settings, n_aux, roll_slot, rate_slot, stop, every
):
    """``run_fixed_step`` of the yaw model with Rajamani's roll-plane model."""
    return run_fixed_step(
        RP.roll_plane_rhs,
        x0,
        t0,
        dt,
        n,
        a,
        b,
        c,
        args,
        switch,
        settings,
        n_aux,
        roll_slot,
        rate_slot,
        stop,
        every,
    )
