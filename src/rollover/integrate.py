"""Fixed-step explicit Runge-Kutta integration, the solvers' data kept as data.

A right-hand side is ``rhs(t, x, args, aux, dx)``: ``args`` is whatever the model reads
(the production models take a :class:`rollover.inputs.RhsArgs`), passed through unchanged.
A method is its Butcher tableau (``a``, ``b``, ``c``); one compiled stepper runs any of
them, and the tests check each tableau's invariants (``sum(b) == 1``, ``c_i = sum_j a_ij``,
the order conditions). The run loop records the outputs the right-hand side writes at the
first stage, which is the state at the start of the step, so outputs cost no extra call.
The switching (ADI-like) stepper of thesis 4.2 and the adaptive reference solver build on
the same pieces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._jit import jit
from .driver import NEVER, switch_fires


@dataclass(frozen=True)
class ButcherTableau:
    """An explicit Runge-Kutta method.

    Parameters
    ----------
    name : str
        Short name used on the command line.
    a : numpy.ndarray
        Strictly lower-triangular stage matrix (s x s).
    b : numpy.ndarray
        Weights (s).
    c : numpy.ndarray
        Nodes (s).
    order : int
        Classical order of accuracy.
    """

    name: str
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    order: int

    @property
    def stages(self) -> int:
        """Number of stages s."""
        return len(self.b)


def _tableau(name: str, a, b, c, order: int) -> ButcherTableau:
    arrays = [np.asarray(v, dtype=np.float64) for v in (a, b, c)]
    for arr in arrays:
        arr.setflags(write=False)
    return ButcherTableau(name, *arrays, order)


EULER = _tableau("euler", [[0.0]], [1.0], [0.0], 1)
HEUN = _tableau("heun", [[0.0, 0.0], [1.0, 0.0]], [0.5, 0.5], [0.0, 1.0], 2)
KUTTA3 = _tableau(
    "rk3", [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [-1.0, 2.0, 0.0]], [1 / 6, 2 / 3, 1 / 6], [0.0, 0.5, 1.0], 3
)
RK4 = _tableau(
    "rk4",
    [[0.0, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, 0.0], [0.0, 0.5, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]],
    [1 / 6, 1 / 3, 1 / 3, 1 / 6],
    [0.0, 0.5, 0.5, 1.0],
    4,
)
METHODS = {m.name: m for m in (EULER, HEUN, KUTTA3, RK4)}


# Higher-order kernels take the model's rhs as an argument. They are not cached: numba keys a
# cache entry by the argument's dispatcher object, so the entry never matches in another
# process, and pickling the index breaks when an entry's function is gone. They compile in
# about a second; kernels that call them with a fixed rhs (rollover.estimation.kernels) are
# cached. They run with full fast-math, so finiteness is tested on the bits, which fast-math
# cannot fold away.
_EXPONENT_MASK = 0x7FF0000000000000


@jit
def all_finite(x: np.ndarray) -> bool:
    """True if no element of the float64 vector is NaN or infinite (bit test)."""
    bits = x.view(np.int64)
    for q in range(bits.shape[0]):
        if (bits[q] & _EXPONENT_MASK) == _EXPONENT_MASK:
            return False
    return True


@jit(cache=False, model=True)
def rk_step(rhs, t, x, h, a, b, c, args, aux, aux_first, k, stage, out):
    """One explicit Runge-Kutta step of ``rhs(t, x, args, aux, dx)`` into ``out``.

    ``k`` (s x n) and ``stage`` (n) are work arrays. The first stage (the start of the step)
    writes its outputs into ``aux_first``, the later stages into ``aux``.
    """
    s = b.shape[0]
    n = x.shape[0]
    rhs(t, x, args, aux_first, k[0])
    for i in range(1, s):
        stage[:] = x
        for j in range(i):
            w = h * a[i, j]
            if w != 0.0:
                for q in range(n):
                    stage[q] += w * k[j, q]
        rhs(t + c[i] * h, stage, args, aux, k[i])
    out[:] = x
    for i in range(s):
        w = h * b[i]
        for q in range(n):
            out[q] += w * k[i, q]


# run status codes
STATUS_DONE = 0
STATUS_NONFINITE = 1
STATUS_ROLL_LIMIT = 2


@jit(inline="always")
def after_step(t, x, switch, settings, roll_slot, roll_rate_slot, roll_stop):
    """Checks after a step: non-finite state, the countersteer switch, the roll limit."""
    if not all_finite(x):
        return STATUS_NONFINITE
    if switch[0] >= NEVER and switch_fires(t, x[roll_rate_slot], settings):
        switch[0] = t
    if abs(x[roll_slot]) > roll_stop:
        return STATUS_ROLL_LIMIT
    return STATUS_DONE


@jit(cache=False, model=True)
def run_fixed_step(
    rhs,
    x0,
    t0,
    dt,
    n_steps,
    a,
    b,
    c,
    args,
    switch,
    settings,
    n_aux,
    roll_slot,
    roll_rate_slot,
    roll_stop,
    record_every,
):
    """Integrate ``n_steps`` fixed steps, recording every ``record_every``-th state.

    Returns (times, states, outputs, rows, status). ``rows`` is the number of recorded
    rows filled; the run stops early when |roll| exceeds ``roll_stop`` or a state becomes
    non-finite. ``switch[0]`` receives the time the countersteer switch fired.
    """
    n = x0.shape[0]
    n_rec = n_steps // record_every + 2
    times = np.empty(n_rec)
    states = np.empty((n_rec, n))
    outputs = np.empty((n_rec, n_aux))
    aux = np.zeros(n_aux)
    aux_first = np.zeros(n_aux)
    work = np.zeros((b.shape[0], n))
    stage = np.zeros(n)
    x = x0.copy()
    x_new = x0.copy()
    t = t0
    row = 0
    status = STATUS_DONE
    for k in range(n_steps):
        record = k % record_every == 0
        # the first stage's outputs go straight into the record (or a scratch row)
        rk_step(rhs, t, x, dt, a, b, c, args, aux, outputs[row] if record else aux_first, work, stage, x_new)
        if record:
            times[row] = t
            states[row] = x
            row += 1
        t = t0 + (k + 1) * dt
        x, x_new = x_new, x
        status = after_step(t, x, switch, settings, roll_slot, roll_rate_slot, roll_stop)
        if status != STATUS_DONE:
            break
    if status != STATUS_NONFINITE:  # the final state and its outputs
        rhs(t, x, args, outputs[row], stage)
        times[row] = t
        states[row] = x
        row += 1
    return times, states, outputs, row, status


@jit(cache=False, model=True)
def rk_step_masked(rhs, t, x, h, a, b, c, args, aux, k, stage, out, mask):
    """One Runge-Kutta step of the rows where ``mask`` is 1; the other rows stay frozen."""
    s = b.shape[0]
    n = x.shape[0]
    for i in range(s):
        for q in range(n):
            acc = x[q]
            for j in range(i):
                acc += h * a[i, j] * k[j, q] * mask[q]
            stage[q] = acc
        rhs(t + c[i] * h, stage, args, aux, k[i])
    for q in range(n):
        acc = x[q]
        for i in range(s):
            acc += h * b[i] * k[i, q] * mask[q]
        out[q] = acc


@jit(cache=False, model=True)
def run_switching(
    rhs,
    x0,
    t0,
    tau,
    n_steps,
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
    roll_rate_slot,
    roll_stop,
    record_every,
):
    """The switching (ADI-like) scheme of thesis (4.5)-(4.8), (4.17).

    Each switching interval ``tau``: advance the rows with ``group == 1`` over tau (``n_inner``
    steps of the given tableau) with the other rows frozen, then the other rows over the
    same interval with the fresh values of the first group. Euler with ``n_inner = 1`` is
    (4.7); RK4 with fine inner steps approaches (4.17). Returns what ``run_fixed_step`` does.
    """
    n = x0.shape[0]
    n_rec = n_steps // record_every + 2
    times = np.empty(n_rec)
    states = np.empty((n_rec, n))
    outputs = np.empty((n_rec, n_aux))
    aux = np.zeros(n_aux)
    work = np.zeros((b.shape[0], n))
    stage = np.zeros(n)
    scratch = np.zeros(n)
    first = group.copy()
    second = 1.0 - group
    x = x0.copy()
    h = tau / n_inner
    t = t0
    row = 0
    status = STATUS_DONE
    for k in range(n_steps):
        if k % record_every == 0:
            rhs(t, x, args, aux, stage)
            times[row] = t
            states[row] = x
            outputs[row] = aux
            row += 1
        for mask_id in range(2):
            mask = first if mask_id == 0 else second
            for j in range(n_inner):
                rk_step_masked(rhs, t + j * h, x, h, a, b, c, args, aux, work, stage, scratch, mask)
                x[:] = scratch
        t = t0 + (k + 1) * tau
        status = after_step(t, x, switch, settings, roll_slot, roll_rate_slot, roll_stop)
        if status != STATUS_DONE:
            break
    if status != STATUS_NONFINITE:  # the final state and its outputs
        rhs(t, x, args, outputs[row], stage)
        times[row] = t
        states[row] = x
        row += 1
    return times, states, outputs, row, status


@jit(model=True)
def forced_oscillator_rhs(t, x, args, aux, dx):
    """x'' + w^2 x = cos t as a first-order system, ``args = (w,)``: the integrators' test problem."""
    w = args[0]
    dx[0] = x[1]
    dx[1] = -w * w * x[0] + np.cos(t)
    aux[0] = x[0]
