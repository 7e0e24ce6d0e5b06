"""The default method and step of a run, and the step shortened for the model's fastest mode.

The default is the fastest setting that keeps the roll within 0.01 deg RMS of a
tight-tolerance reference on a 10 s fishhook (``benchmarks/work_precision.py``,
``docs/scale.md``): for a model with stiff rows (the full car's wheel spins) exponential
RK4 (``etdrk4``) at ``FAST_DT``; for the others classical RK4 at ``CLASSIC_DT``.
:func:`stable_step` shortens the default step where a fast mode outside the stiff rows
would make the explicit part unstable.
"""

from __future__ import annotations

import numpy as np

from ..integration.solvers import EXPONENTIAL
from .model_specs import ModelSpec

FAST_DT = 5e-3  # s: the default step of exponential RK4 (models with stiff rows)
CLASSIC_DT = 1e-3  # s: the default step otherwise (and the adaptive solver's output interval)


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
