"""The steps of the run loop (:func:`rollover.integration.loop.run_loop`): one signature, each
with its own data and workspace.

A step is ``step(rhs, t, x, h, method, work, args, aux, aux_first, out)``: it advances ``x``
over ``[t, t + h]`` into ``out`` by the model's ``rhs(t, x, args, aux, dx)``, ``method`` being
its data (a :class:`~rollover.integration.solvers.TableauArrays`, the stiff rows, or the
switching split) and ``work`` its workspace. Each step comes with
``prepare(method, n, dt) -> (work, first_stage)``, which makes the workspace of an ``n``-state
run at step ``dt`` and says whether the step's first stage is the right-hand side at the start
of the step: then its outputs go into ``aux_first``, which the loop points at the record row
(outputs cost no extra call), and the loop may redo the step once an event has been located
inside it. The Runge-Kutta step (:func:`rk_method_step`) and the exponential one
(:func:`rollover.integration.solvers.etd_step`) are such steps; the switching scheme's
(:func:`switching_step`) is not: the loop records its outputs by a call of its own and an event
takes effect at the end of the interval.
"""

from __future__ import annotations

import numpy as np

from ..runtime.jit import jit
from .solvers import etd_step, rk_step, rk_step_masked

__all__ = [
    "etd_prepare",
    "etd_step",
    "rk_method_step",
    "rk_prepare",
    "switching_prepare",
    "switching_step",
]


@jit(model=True)
def rk_prepare(tableau, n, dt):
    """Workspace of :func:`rk_method_step`: the stage derivatives (s x n) and a stage (n).

    Parameters
    ----------
    tableau : TableauArrays
        The method.
    n : int
        Number of states.
    dt : float
        The step [s] (unused).

    Returns
    -------
    (tuple of numpy.ndarray, bool)
        The workspace, and True: the first stage is the start of the step.
    """
    return (np.zeros((tableau[1].shape[0], n)), np.zeros(n)), True


@jit(cache=False, model=True)
def rk_method_step(rhs, t, x, h, tableau, work, args, aux, aux_first, out):
    """One explicit Runge-Kutta step of ``tableau`` (a ``TableauArrays``), by
    :func:`rollover.integration.solvers.rk_step`; ``work`` is :func:`rk_prepare`'s."""
    a, b, c = tableau
    k, stage = work
    rk_step(rhs, t, x, h, a, b, c, args, aux, aux_first, k, stage, out)


@jit(model=True)
def etd_prepare(stiff_rows, n, dt):
    """Workspace of :func:`rollover.integration.solvers.etd_step`.

    Parameters
    ----------
    stiff_rows : numpy.ndarray
        The stiff state slots (int64).
    n : int
        Number of states.
    dt : float
        The step [s]: off the stiff rows the weights are RK4's at ``dt``.

    Returns
    -------
    (tuple of numpy.ndarray, bool)
        The stages (8 x n) and the weights (7 x n), and True: the first stage is the start
        of the step.
    """
    coef = np.zeros((7, n))
    for q in range(n):
        coef[1, q] = 1.0
        coef[2, q] = 1.0
        coef[3, q] = 0.5 * dt
        coef[4, q] = dt / 6.0
        coef[5, q] = dt / 6.0
        coef[6, q] = dt / 6.0
    return (np.zeros((8, n)), coef), True


@jit(model=True)
def switching_prepare(split, n, dt):
    """Workspace of :func:`switching_step`.

    Parameters
    ----------
    split : tuple
        ``(tableau, group, n_inner)``, as :func:`switching_step` takes it.
    n : int
        Number of states.
    dt : float
        The switching interval [s] (unused).

    Returns
    -------
    (tuple of numpy.ndarray, bool)
        The inner method's stages, a stage, a scratch state and the two groups' masks, and
        False: the loop records the outputs itself.
    """
    tableau, group, _ = split
    s = tableau[1].shape[0]
    return (np.zeros((s, n)), np.zeros(n), np.zeros(n), group.copy(), 1.0 - group), False


@jit(cache=False, model=True)
def switching_step(rhs, t, x, h, split, work, args, aux, aux_first, out):
    """One interval ``h`` of the switching (ADI-like) scheme of thesis (4.5)-(4.8), (4.17).

    ``split`` is ``(tableau, group, n_inner)``: advance the rows with ``group == 1`` over the
    interval (``n_inner`` steps of ``tableau``) with the other rows frozen, then the other rows
    over the same interval with the fresh values of the first group. Euler with
    ``n_inner = 1`` is (4.7); RK4 with fine inner steps approaches (4.17). ``work`` is
    :func:`switching_prepare`'s; ``aux_first`` is not written.
    """
    tableau, _, n_inner = split
    a, b, c = tableau
    k, stage, scratch, first, second = work
    h_inner = h / n_inner
    out[:] = x
    for mask_id in range(2):
        mask = first if mask_id == 0 else second
        for j in range(n_inner):
            rk_step_masked(rhs, t + j * h_inner, out, h_inner, a, b, c, args, aux, k, stage, scratch, mask)
            out[:] = scratch
