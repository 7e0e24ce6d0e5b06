"""Small models for the tests only: a damped pendulum and a linear system for the filters,
and a 2-state roll pendulum that registers as a vehicle model inside a test.

They are compiled without a cache (``numba.njit``): the filters and the runners take model
functions as arguments, so a model need not be compiled into the package.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rollover.maneuvers.record import handwheel_at
from rollover.sim.model_specs import ModelSpec

# -- filter test models: fx(x, dt, args), hx(x, args) -------------------------------------
# args = (p, a): pendulum p = (g/L, damping, L); linear p = H (1 x n), a = A (n x n) row-major


def filter_args(p, a=None) -> tuple:
    """The test models' argument tuple.

    Parameters
    ----------
    p : array_like
        Model parameters (pendulum: g/L, damping, L; linear: H).
    a : array_like, optional
        The linear model's A.

    Returns
    -------
    tuple
    """
    return (np.asarray(p, float), np.zeros(1) if a is None else np.asarray(a, float).ravel())


@numba.njit
def pendulum_fx(x, dt, args):
    """Damped pendulum over dt by RK4."""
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


@numba.njit
def pendulum_hx(x, args):
    """Bob position: [L sin(theta), -L cos(theta)]."""
    p = args[0]
    z = np.empty(2)
    z[0] = p[2] * math.sin(x[0])
    z[1] = -p[2] * math.cos(x[0])
    return z


@numba.njit
def linear_fx(x, dt, args):
    """x <- A x."""
    n = x.shape[0]
    return args[1][: n * n].reshape((n, n)) @ x


@numba.njit
def linear_hx(x, args):
    """z = H x."""
    n = x.shape[0]
    z = np.empty(1)
    z[0] = args[0][:n] @ x
    return z


# -- a vehicle model that registers only inside a test ------------------------------------
# a 2-state roll pendulum driven by the handwheel:
#   roll'' = -W^2 roll - 2 ZETA W roll' + GAIN handwheel
ROLL, ROLL_RATE = 0, 1
ROLL_PENDULUM_STATES = ("roll", "roll_rate")
AUX_LTR, AUX_AY, AUX_HANDWHEEL, AUX_DEFL_LEFT, AUX_DEFL_RIGHT = 0, 1, 2, 3, 4
ROLL_PENDULUM_OUTPUTS = {
    "ltr": AUX_LTR,
    "ay": AUX_AY,
    "handwheel": AUX_HANDWHEEL,
    "tire_defl_left": AUX_DEFL_LEFT,
    "tire_defl_right": AUX_DEFL_RIGHT,
}
W, ZETA, GAIN = 4.0, 0.3, 2.0
ROLL_AT_LIFT = 0.05  # rad: the pendulum "lifts a side" beyond this roll


@numba.njit
def roll_pendulum_rhs(t, x, args, aux, dx):
    """The roll pendulum's right-hand side with the production signature."""
    handwheel = handwheel_at(t, args.switch[0], args.steer, args.steer_after)
    dx[ROLL] = x[ROLL_RATE]
    dx[ROLL_RATE] = -W * W * x[ROLL] - 2.0 * ZETA * W * x[ROLL_RATE] + GAIN * handwheel
    ltr = x[ROLL] / ROLL_AT_LIFT
    aux[AUX_LTR] = ltr
    aux[AUX_AY] = GAIN * handwheel
    aux[AUX_HANDWHEEL] = handwheel
    aux[AUX_DEFL_LEFT] = 1.0 + ltr
    aux[AUX_DEFL_RIGHT] = 1.0 - ltr


def roll_pendulum_spec(name: str = "test-roll-pendulum", group=None):
    """The roll pendulum's registry entry.

    Parameters
    ----------
    name : str
        Its model name.
    group : numpy.ndarray, optional
        A switching split.

    Returns
    -------
    ModelSpec
    """
    return ModelSpec(
        name,
        "roll pendulum (tests only)",
        rhs=roll_pendulum_rhs,
        state_names=ROLL_PENDULUM_STATES,
        aux_names=ROLL_PENDULUM_OUTPUTS,
        n_aux=len(ROLL_PENDULUM_OUTPUTS),
        roll_slot=ROLL,
        roll_rate_slot=ROLL_RATE,
        initial_state=lambda vehicle, speed, p: np.zeros(2),
        side_deflections=lambda c: (np.asarray(c["tire_defl_left"]), np.asarray(c["tire_defl_right"])),
        group=group,
    )
