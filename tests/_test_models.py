"""Small models for the tests only: a damped pendulum and a linear system for the filters,
and a 2-state roll pendulum that registers as a vehicle model inside a test.

They are compiled without a cache (``numba.njit``): the filters and the runners take model
functions as arguments, so a model need not be compiled into the package.
"""

from __future__ import annotations

import math

import numba
import numpy as np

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
