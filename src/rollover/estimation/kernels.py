"""Compiled model functions of the filters, selected by an integer code.

Numba cannot cache a kernel that receives a function as a value, so the filters in
:mod:`rollover.estimation.filters` take a model *code* and call :func:`model_fx` and
:func:`model_hx`, which dispatch statically. Every model shares one argument tuple

    args = (p, road, steer, settings, switch, full, rows)

(packed parameters, road table, handwheel table, maneuver settings, switch time, the full
separated-model state and the rows a group filter estimates); a model ignores what it does
not use.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit
from ..driver import N_SETTINGS
from ..integrate import rk_step, rk_step_masked
from ..models import full_car as FC
from ..models import separated as SEP

N_SUB = 4  # RK4 sub-steps a sample: keeps the wheel-spin mode stable at 100 Hz
# An observer may ask for another number of sub-steps in one extra slot after the maneuver
# settings (the model right-hand sides read only the slots below N_SETTINGS).
SUBSTEPS_SLOT = N_SETTINGS
ROLL_BIAS, YAW_BIAS = 15, 16
N_FILTER = 17
# the full-car filter: the 21 full-car states, then the gyro biases
FC_ROLL_BIAS, FC_YAW_BIAS = 21, 22
N_FC_FILTER = 23
N_FC_MEAS = 8  # vx, ay_body, yaw rate, roll rate, four suspension deflections

# transition codes
FX_FULL, FX_GROUP, FX_PENDULUM, FX_LINEAR, FX_FULL_CAR = 0, 1, 2, 3, 4
# measurement codes
HX_FULL, HX_YAW, HX_ROLL, HX_PENDULUM, HX_LINEAR, HX_FULL_CAR = 0, 1, 2, 3, 4, 5

# (no global arrays inside the kernels: numba would refuse to cache them)


@jit
def _rk4_tableau():
    a = np.zeros((4, 4))
    a[1, 0] = 0.5
    a[2, 1] = 0.5
    a[3, 2] = 1.0
    return a, np.array([1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0]), np.array([0.0, 0.5, 0.5, 1.0])


@jit(inline="always")
def _substeps(settings):
    """RK4 sub-steps a sample: the observer's extra settings slot, else N_SUB."""
    return N_SUB if settings.shape[0] <= SUBSTEPS_SLOT else int(settings[SUBSTEPS_SLOT])


@jit
def _advance(full, dt, group, p, road, steer, settings, switch):
    """Advance the rows of ``full`` where group is 1 over dt (others frozen), in place."""
    n = full.shape[0]
    aux = np.zeros(SEP.N_AUX)
    work = np.zeros((4, n))
    stage = np.zeros(n)
    out = np.zeros(n)
    n_sub = _substeps(settings)
    h = dt / n_sub
    zero = np.zeros((2, 1))
    ta, tb, tc = _rk4_tableau()
    args = (p, road, False, steer, zero, zero, zero, settings, switch)
    for _ in range(n_sub):
        rk_step_masked(SEP.separated_rhs, 0.0, full, h, ta, tb, tc, args, aux, work, stage, out, group)
        full[:] = out


@jit
def _outputs(full, p, road, steer, settings, switch):
    aux = np.zeros(SEP.N_AUX)
    dx = np.zeros(SEP.N_STATES)
    zero = np.zeros((2, 1))
    SEP.separated_rhs(0.0, full, p, road, False, steer, zero, zero, zero, settings, switch, aux, dx)
    return aux


@jit
def fx_full(x, dt, args):
    """Transition of the 17-state filter: the separated model over dt, biases constant."""
    p, road, steer, settings, switch, _, _ = args
    out = x.copy()
    full = x[: SEP.N_STATES].copy()
    _advance(full, dt, np.ones(SEP.N_STATES), p, road, steer, settings, switch)
    out[: SEP.N_STATES] = full
    return out


@jit
def hx_full(x, args):
    """[vx, ay_body, yaw_rate + bias, roll_rate + bias, susp_left, susp_right]."""
    p, road, steer, settings, switch, _, _ = args
    aux = _outputs(x[: SEP.N_STATES].copy(), p, road, steer, settings, switch)
    z = np.empty(6)
    z[0] = aux[SEP.AUX_VX]
    z[1] = aux[SEP.AUX_AY_BODY]
    z[2] = x[SEP.YAW_RATE] + x[YAW_BIAS]
    z[3] = x[SEP.ROLL_RATE] + x[ROLL_BIAS]
    z[4] = x[SEP.SUSP_LEFT]
    z[5] = x[SEP.SUSP_RIGHT]
    return z


@jit
def fx_group(x, dt, args):
    """Transition of one sub-filter of the switching observer, the other group frozen."""
    p, road, steer, settings, switch, full, rows = args
    work = full.copy()
    group = np.zeros(SEP.N_STATES)
    for i in range(rows.shape[0]):
        work[rows[i]] = x[i]
        group[rows[i]] = 1.0
    _advance(work, dt, group, p, road, steer, settings, switch)
    out = np.empty(rows.shape[0])
    for i in range(rows.shape[0]):
        out[i] = work[rows[i]]
    return out


@jit
def hx_yaw(x, args):
    """Yaw filter: [vx, ay_body] with the roll states from the roll filter."""
    p, road, steer, settings, switch, full, rows = args
    work = full.copy()
    for i in range(rows.shape[0]):
        work[rows[i]] = x[i]
    aux = _outputs(work, p, road, steer, settings, switch)
    z = np.empty(2)
    z[0] = aux[SEP.AUX_VX]
    z[1] = aux[SEP.AUX_AY_BODY]
    return z


@jit
def hx_roll(x, args):
    """Roll filter: [susp_left, susp_right]."""
    z = np.empty(2)
    z[0] = x[SEP.SUSP_LEFT - SEP.N_YAW]
    z[1] = x[SEP.SUSP_RIGHT - SEP.N_YAW]
    return z


@jit
def fx_full_car(x, dt, args):
    """Transition of the 23-state full-car filter: the full car over dt by RK4 sub-steps
    (the settings choose free-rolling wheels and the sub-steps), biases constant."""
    p, road, steer, settings, switch, _, _ = args
    n = FC.N_STATES
    n_sub = _substeps(settings)
    h = dt / n_sub
    ta, tb, tc = _rk4_tableau()
    zero = np.zeros((2, 1))
    rhs_args = (p, road, False, steer, zero, zero, zero, settings, switch)
    aux = np.zeros(FC.N_AUX)
    aux_first = np.zeros(FC.N_AUX)
    work = np.zeros((4, n))
    stage = np.zeros(n)
    state = x[:n].copy()
    new = np.zeros(n)
    for _ in range(n_sub):
        rk_step(FC.full_car_rhs, 0.0, state, h, ta, tb, tc, rhs_args, aux, aux_first, work, stage, new)
        state[:] = new
    out = x.copy()
    out[:n] = state
    return out


@jit
def hx_full_car(x, args):
    """[vx, ay_body, yaw_rate_body + bias, roll_rate_body + bias, 4 spring deflections]."""
    p, road, steer, settings, switch, _, _ = args
    aux = np.zeros(FC.N_AUX)
    dx = np.zeros(FC.N_STATES)
    zero = np.zeros((2, 1))
    FC.full_car_rhs(0.0, x[: FC.N_STATES], p, road, False, steer, zero, zero, zero, settings, switch, aux, dx)
    z = np.empty(N_FC_MEAS)
    z[0] = aux[FC.AUX_VX]
    z[1] = aux[FC.AUX_AY_BODY]
    z[2] = aux[FC.AUX_YAW_RATE_BODY] + x[FC_YAW_BIAS]
    z[3] = aux[FC.AUX_ROLL_RATE_BODY] + x[FC_ROLL_BIAS]
    for i in range(4):
        z[4 + i] = aux[FC.AUX_SUSP_DEFL + i]
    return z


@jit
def pendulum_fx(x, dt, args):
    """Damped pendulum (p[0] = g/L, p[1] = damping) over dt by RK4: the filters' test model."""
    p = args[0]
    th, om = x[0], x[1]

    def f(a, b):
        return b, -p[0] * math.sin(a) - p[1] * b

    k1 = f(th, om)
    k2 = f(th + 0.5 * dt * k1[0], om + 0.5 * dt * k1[1])
    k3 = f(th + 0.5 * dt * k2[0], om + 0.5 * dt * k2[1])
    k4 = f(th + dt * k3[0], om + dt * k3[1])
    out = np.empty(2)
    out[0] = th + dt / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
    out[1] = om + dt / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return out


@jit
def pendulum_hx(x, args):
    """Bob position (p[2] = length): [L sin(theta), -L cos(theta)]."""
    p = args[0]
    z = np.empty(2)
    z[0] = p[2] * math.sin(x[0])
    z[1] = -p[2] * math.cos(x[0])
    return z


@jit
def linear_fx(x, dt, args):
    """x <- A x with A (n x n, row-major) in args[5] (the ``full`` slot): the linear test model."""
    n = x.shape[0]
    return args[5][: n * n].reshape((n, n)) @ x


@jit
def linear_hx(x, args):
    """z = H x with H (1 x n) in args[0][:n]: the linear test model's measurement."""
    n = x.shape[0]
    z = np.empty(1)
    z[0] = args[0][:n] @ x
    return z


@jit
def model_fx(code, x, dt, args):
    """The transition of model ``code`` (FX_*)."""
    if code == FX_FULL:
        return fx_full(x, dt, args)
    if code == FX_GROUP:
        return fx_group(x, dt, args)
    if code == FX_LINEAR:
        return linear_fx(x, dt, args)
    if code == FX_FULL_CAR:
        return fx_full_car(x, dt, args)
    return pendulum_fx(x, dt, args)


@jit
def model_hx(code, x, args):
    """The measurement of model ``code`` (HX_*)."""
    if code == HX_FULL:
        return hx_full(x, args)
    if code == HX_YAW:
        return hx_yaw(x, args)
    if code == HX_ROLL:
        return hx_roll(x, args)
    if code == HX_LINEAR:
        return linear_hx(x, args)
    if code == HX_FULL_CAR:
        return hx_full_car(x, args)
    return pendulum_hx(x, args)


def test_args(p: np.ndarray, full: np.ndarray | None = None) -> tuple:
    """An argument tuple of the common type for the test models (pendulum, linear).

    Parameters
    ----------
    p : numpy.ndarray
        Model parameters (pendulum: g/L, damping, L; linear: H).
    full : numpy.ndarray, optional
        The linear model's A, row-major.

    Returns
    -------
    tuple
    """
    empty = np.zeros((2, 1))
    return (
        np.asarray(p, float),
        np.zeros((4, 1)),
        empty,
        np.zeros(7),
        np.array([1e300]),
        np.zeros(1) if full is None else np.asarray(full, float).ravel(),
        np.zeros(0, dtype=np.int64),
    )
