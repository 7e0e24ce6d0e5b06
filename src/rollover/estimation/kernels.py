"""The filters' model functions: transitions ``fx(x, dt, args)`` and measurements
``hx(x, args)`` of the separated yaw-roll model and of the full car.

The filters of :mod:`rollover.estimation.filters` take these functions as arguments; the
observers' cached entry points (:mod:`rollover.estimation.model_observers`) pass them as
compile-time constants, which keeps them cacheable (a kernel that receives a function from
Python is keyed by that object and recompiles in every process). Every function here takes
one :class:`FilterArgs`: the model's :class:`rollover.integration.records.RhsArgs` (drive and brake are
unknown to the observers, zero tables), the full separated-model state and the rows a group
filter of the switching observer estimates; a function ignores what it does not use.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..integration.records import DEFAULT_SUBSTEPS, ModelOptions, RhsArgs
from ..integration.solvers import rk_step, rk_step_masked
from ..models import full_car as FC
from ..models import separated as SEP
from ..physics.command import open_loop_command
from ..runtime.jit import jit

N_SUB = DEFAULT_SUBSTEPS  # RK4 sub-steps a sample: keeps the wheel-spin mode stable at 100 Hz
# the separated-model filter: the 15 separated-model states, then the gyro biases
ROLL_BIAS, YAW_BIAS = 15, 16
N_FILTER = 17
# the full-car filter: the 21 full-car states, then the gyro biases
FC_ROLL_BIAS, FC_YAW_BIAS = 21, 22
N_FC_FILTER = 23
N_FC_MEAS = 8  # vx, ay_body, yaw rate, roll rate, four suspension deflections
# the thesis observer's two groups of separated-model rows
YAW_ROWS = np.arange(0, SEP.N_YAW)
ROLL_ROWS = np.arange(SEP.N_YAW, SEP.N_STATES)
_NO_FULL = np.zeros(SEP.N_STATES)
_NO_ROWS = np.zeros(0, dtype=np.int64)
_ZERO_TABLE = np.zeros((2, 1))  # an unknown input (drive, brake) held at zero
_OPEN_LOOP = open_loop_command()  # an observer's model runs open loop
for _a in (YAW_ROWS, ROLL_ROWS, _NO_FULL, _NO_ROWS, _ZERO_TABLE):
    _a.setflags(write=False)

# (no global arrays inside the kernels: numba would refuse to cache them)


class FilterArgs(NamedTuple):
    """What the filters' model functions read besides the state.

    Attributes
    ----------
    rhs : RhsArgs
        The model's right-hand-side record (parameters, road, handwheel, settings, options).
    full : numpy.ndarray
        The full separated-model state (the group filters of the switching observer).
    rows : numpy.ndarray
        The separated-model rows a group filter estimates (int64; empty otherwise).
    """

    rhs: RhsArgs
    full: np.ndarray
    rows: np.ndarray


def observer_rhs_arguments(
    p: np.ndarray,
    road: np.ndarray,
    steer: np.ndarray,
    settings: np.ndarray,
    switch: np.ndarray,
    options: ModelOptions,
) -> RhsArgs:
    """The right-hand-side record of an observer's model: road by distance, the measured
    handwheel, drive and brake unknown (zero).

    Parameters
    ----------
    p : numpy.ndarray
        Packed vehicle parameters.
    road : numpy.ndarray
        Road table (``Road.table()``).
    steer : numpy.ndarray
        (2, n) handwheel table.
    settings : numpy.ndarray
        Driver settings vector.
    switch : numpy.ndarray
        One-element switch time.
    options : ModelOptions
        The model's options (sub-steps, free-rolling wheels).

    Returns
    -------
    RhsArgs
    """
    return RhsArgs(
        p, road, False, steer, _ZERO_TABLE, _ZERO_TABLE, _ZERO_TABLE, settings, switch, options, _OPEN_LOOP
    )


def filter_arguments(
    rhs: RhsArgs, full: np.ndarray | None = None, rows: np.ndarray | None = None
) -> FilterArgs:
    """A :class:`FilterArgs` with its field types fixed.

    Parameters
    ----------
    rhs : RhsArgs
        The model's right-hand-side record.
    full : numpy.ndarray, optional
        The full separated-model state (group filters only).
    rows : numpy.ndarray, optional
        The rows a group filter estimates.

    Returns
    -------
    FilterArgs
    """
    return FilterArgs(rhs, _NO_FULL if full is None else full, _NO_ROWS if rows is None else rows)


@jit
def _rk4_tableau():
    a = np.zeros((4, 4))
    a[1, 0] = 0.5
    a[2, 1] = 0.5
    a[3, 2] = 1.0
    return a, np.array([1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0]), np.array([0.0, 0.5, 0.5, 1.0])


@jit
def _advance(full, dt, group, rhs):
    """Advance the rows of ``full`` where group is 1 over dt (others frozen), in place."""
    n = full.shape[0]
    aux = np.zeros(SEP.N_AUX)
    work = np.zeros((4, n))
    stage = np.zeros(n)
    out = np.zeros(n)
    n_sub = rhs.options.substeps
    h = dt / n_sub
    ta, tb, tc = _rk4_tableau()
    for _ in range(n_sub):
        rk_step_masked(SEP.separated_rhs, 0.0, full, h, ta, tb, tc, rhs, aux, work, stage, out, group)
        full[:] = out


@jit
def _outputs(full, rhs):
    aux = np.zeros(SEP.N_AUX)
    dx = np.zeros(SEP.N_STATES)
    SEP.separated_rhs(0.0, full, rhs, aux, dx)
    return aux


@jit
def fx_full(x, dt, args):
    """Transition of the 17-state filter: the separated model over dt, biases constant."""
    out = x.copy()
    full = x[: SEP.N_STATES].copy()
    _advance(full, dt, np.ones(SEP.N_STATES), args.rhs)
    out[: SEP.N_STATES] = full
    return out


@jit
def hx_full(x, args):
    """[vx, ay_body, yaw_rate + bias, roll_rate + bias, susp_left, susp_right]."""
    aux = _outputs(x[: SEP.N_STATES].copy(), args.rhs)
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
    full, rows = args.full, args.rows
    work = full.copy()
    group = np.zeros(SEP.N_STATES)
    for i in range(rows.shape[0]):
        work[rows[i]] = x[i]
        group[rows[i]] = 1.0
    _advance(work, dt, group, args.rhs)
    out = np.empty(rows.shape[0])
    for i in range(rows.shape[0]):
        out[i] = work[rows[i]]
    return out


@jit
def hx_yaw(x, args):
    """Yaw filter: [vx, ay_body] with the roll states from the roll filter."""
    rows = args.rows
    work = args.full.copy()
    for i in range(rows.shape[0]):
        work[rows[i]] = x[i]
    aux = _outputs(work, args.rhs)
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
    (the options choose free-rolling wheels and the sub-steps), biases constant."""
    rhs_args = args.rhs
    n = FC.N_STATES
    n_sub = rhs_args.options.substeps
    h = dt / n_sub
    ta, tb, tc = _rk4_tableau()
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
    aux = np.zeros(FC.N_AUX)
    dx = np.zeros(FC.N_STATES)
    FC.full_car_rhs(0.0, x[: FC.N_STATES], args.rhs, aux, dx)
    z = np.empty(N_FC_MEAS)
    z[0] = aux[FC.AUX_VX]
    z[1] = aux[FC.AUX_AY_BODY]
    z[2] = aux[FC.AUX_YAW_RATE_BODY] + x[FC_YAW_BIAS]
    z[3] = aux[FC.AUX_ROLL_RATE_BODY] + x[FC_ROLL_BIAS]
    for i in range(4):
        z[4 + i] = aux[FC.AUX_SUSP_DEFL + i]
    return z
