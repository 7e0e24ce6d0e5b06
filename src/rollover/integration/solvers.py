"""Fixed-step explicit Runge-Kutta integration, the solvers' data kept as data.

A right-hand side is ``rhs(t, x, args, aux, dx)``: ``args`` is whatever the model reads
(the production models take a :class:`rollover.integration.records.RhsArgs`), passed through unchanged.
A method is its Butcher tableau (``a``, ``b``, ``c``); one compiled stepper runs any of
them, and the tests check each tableau's invariants (``sum(b) == 1``, ``c_i = sum_j a_ij``,
the order conditions). The run loop records the outputs the right-hand side writes at the
first stage, which is the state at the start of the step, so outputs cost no extra call.
The switching (ADI-like) stepper of thesis 4.2 and the adaptive reference solver build on
the same pieces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..maneuvers.record import NEVER, TRIGGER_ARMED, TRIGGER_LATEST, TRIGGER_RATE, TRIGGER_SIGN, switch_fires
from ..runtime.jit import borrowed, jit, keep_alive


class TableauArrays(NamedTuple):
    """The arrays of a :class:`ButcherTableau`, as the compiled run loops take them.

    Attributes
    ----------
    a : numpy.ndarray
        Strictly lower-triangular stage matrix (s x s).
    b : numpy.ndarray
        Weights (s).
    c : numpy.ndarray
        Nodes (s).
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray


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

    @property
    def arrays(self) -> TableauArrays:
        """The stage matrix, weights and nodes as one record for the run loops."""
        return TableauArrays(self.a, self.b, self.c)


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
EXPONENTIAL = "etdrk4"  # the exponential RK4 of run_exponential (not a Butcher tableau)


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
    clipped to the armed window. The fixed-step runner redoes the step with the switch there,
    so the switch time does not depend on the step (else it lags by up to a step: at 1 ms
    that alone is a 0.006 deg RMS roll error in a fishhook).
    """
    g0 = settings[TRIGGER_SIGN] * roll_rate_start - settings[TRIGGER_RATE]
    g1 = settings[TRIGGER_SIGN] * roll_rate_end - settings[TRIGGER_RATE]
    t_sw = t + h
    if g1 <= 0.0:
        t_sw = t + h * g0 / (g0 - g1) if g0 > 0.0 else t
    t_sw = max(t_sw, settings[TRIGGER_ARMED])
    return min(max(t_sw, t), settings[TRIGGER_LATEST], t + h)


@jit(cache=False, model=True)
def run_fixed_step(rhs, x0, t0, config, tableau, args, switch, settings):
    """Integrate ``config.n_steps`` fixed steps of ``tableau`` (a :class:`TableauArrays`).

    ``config`` is a :class:`RunConfig`; ``args`` goes to ``rhs`` unchanged. ``switch`` and
    ``settings`` are the countersteer switch and the maneuver's settings vector (an
    :class:`~rollover.integration.records.RhsArgs` carries both; the loop reads them beside an ``args`` it
    does not know). Returns (times, states, outputs, rows, status). ``rows`` is the number
    of recorded rows filled (every ``config.record_every``-th state); the run stops early
    when |roll| exceeds ``config.roll_stop`` or a state becomes non-finite. ``switch[0]``
    receives the time the countersteer switch fired, located inside its step
    (:func:`switch_time`) and the step redone with it.
    """
    dt, n_steps, record_every, n_aux = config.dt, config.n_steps, config.record_every, config.n_aux
    roll_rate_slot = config.roll_rate_slot
    a, b, c = tableau
    n = x0.shape[0]
    n_rec = n_steps // record_every + 2
    times = np.empty(n_rec)
    states = np.empty((n_rec, n))
    outputs_owner = np.empty((n_rec, n_aux))
    owners = (np.zeros(n_aux), np.zeros(n_aux), np.zeros((b.shape[0], n)), np.zeros(n), x0.copy(), x0.copy())
    # the loop works on borrowed views (no atomic reference counts a call: rollover.runtime.jit)
    aux, aux_first, work, stage, x, x_new = borrowed(owners)
    outputs = borrowed(outputs_owner)
    args = borrowed(args)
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
        t_end = t0 + (k + 1) * dt
        if switch[0] >= NEVER and all_finite(x_new) and switch_fires(t_end, x_new[roll_rate_slot], settings):
            # the switch fired inside this step: locate it, then redo the step with it
            switch[0] = switch_time(t, dt, x[roll_rate_slot], x_new[roll_rate_slot], settings)
            scratch = outputs[row - 1] if record else aux_first
            rk_step(rhs, t, x, dt, a, b, c, args, aux, scratch, work, stage, x_new)
        t = t_end
        x, x_new = x_new, x
        status = after_step(t, x, switch, settings, config)
        if status != STATUS_DONE:
            break
    if status != STATUS_NONFINITE:  # the final state and its outputs
        rhs(t, x, args, outputs[row], stage)
        times[row] = t
        states[row] = x
        row += 1
    keep_alive(owners)
    return times, states, outputs_owner, row, status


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
def run_switching(rhs, x0, t0, config, tableau, group, n_inner, args, switch, settings):
    """The switching (ADI-like) scheme of thesis (4.5)-(4.8), (4.17).

    Each switching interval ``tau = config.dt``: advance the rows with ``group == 1`` over
    tau (``n_inner`` steps of ``tableau``) with the other rows frozen, then the other rows
    over the same interval with the fresh values of the first group. Euler with
    ``n_inner = 1`` is (4.7); RK4 with fine inner steps approaches (4.17). Takes and returns
    what ``run_fixed_step`` does.
    """
    tau, n_steps, record_every, n_aux = config.dt, config.n_steps, config.record_every, config.n_aux
    a, b, c = tableau
    n = x0.shape[0]
    n_rec = n_steps // record_every + 2
    times = np.empty(n_rec)
    states = np.empty((n_rec, n))
    outputs_owner = np.empty((n_rec, n_aux))
    owners = (
        np.zeros(n_aux),
        np.zeros((b.shape[0], n)),
        np.zeros(n),
        np.zeros(n),
        group.copy(),
        1.0 - group,
        x0.copy(),
    )
    # the loop works on borrowed views (no atomic reference counts a call: rollover.runtime.jit)
    aux, work, stage, scratch, first, second, x = borrowed(owners)
    outputs = borrowed(outputs_owner)
    args = borrowed(args)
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
        status = after_step(t, x, switch, settings, config)
        if status != STATUS_DONE:
            break
    if status != STATUS_NONFINITE:  # the final state and its outputs
        rhs(t, x, args, outputs[row], stage)
        times[row] = t
        states[row] = x
        row += 1
    keep_alive(owners)
    return times, states, outputs_owner, row, status


@jit(model=True)
def forced_oscillator_rhs(t, x, args, aux, dx):
    """x'' + w^2 x = cos t as a first-order system, ``args = (w,)``: the integrators' test problem."""
    w = args[0]
    dx[0] = x[1]
    dx[1] = -w * w * x[0] + np.cos(t)
    aux[0] = x[0]


# -- exponential Runge-Kutta: the stiff rows' own decay integrated exactly ------------------
# ETDRK4 of Cox and Matthews (J. Comput. Phys. 176, 2002) with a diagonal linear part L on
# the model's stiff rows (the full car's wheel spins: -200 to -1500 1/s, against -100 1/s
# for the next fastest mode). L is the diagonal of the Jacobian on those rows at the start of
# the step, found by one extra right-hand side with every stiff row nudged at once (each
# wheel's spin equation reads its own speed only).
# On rows where L = 0 the scheme is classical RK4 exactly, so a model without stiff rows
# runs RK4.
_SERIES_TERMS = 16


@jit(inline="always")
def etd_coefficients(z: float) -> tuple[float, float, float, float, float, float]:
    """ETDRK4's scalar weights at z = L h: exp(z), exp(z/2), phi1(z/2) and the three
    final-stage weights f1, f2, f3 (each 1/6 at z = 0), by series near 0."""
    ez2 = math.exp(0.5 * z)
    ez = ez2 * ez2
    if abs(z) < 1.0:
        # phi1(w) = sum w^k/(k+1)!; f1, f2, f3 = sum c_k z^k/(k+3)! with c_k = (k+1)^2, k+1, 1-k
        w = 0.5 * z
        phi = 0.0
        f1 = 0.0
        f2 = 0.0
        f3 = 0.0
        zk = 1.0
        wk = 1.0
        fact1 = 1.0  # (k+1)!
        fact3 = 6.0  # (k+3)!
        for k in range(_SERIES_TERMS):
            phi += wk / fact1
            f1 += (k + 1) * (k + 1) * zk / fact3
            f2 += (k + 1) * zk / fact3
            f3 += (1 - k) * zk / fact3
            zk *= z
            wk *= w
            fact1 *= k + 2
            fact3 *= k + 4
        return ez, ez2, phi, f1, f2, f3
    z3 = z * z * z
    phi = (ez2 - 1.0) / (0.5 * z)
    f1 = (-4.0 - z + ez * (4.0 - 3.0 * z + z * z)) / z3
    f2 = (2.0 + z + ez * (z - 2.0)) / z3
    f3 = (-4.0 - 3.0 * z - z * z + ez * (4.0 - z)) / z3
    return ez, ez2, phi, f1, f2, f3


@jit(cache=False, model=True)
def etd_step(rhs, t, x, h, stiff_rows, args, aux, aux_first, work, coef, out):
    """One ETDRK4 step of ``rhs`` into ``out``, the linear part on ``stiff_rows``.

    The linear part is the Jacobian's diagonal on the stiff rows, by a forward difference
    (one extra right-hand side with every stiff row nudged at once). ``work`` (8 x n) holds
    the four stage derivatives, the probe and the three stage states; ``coef`` (7 x n) the
    per-row weights. The first stage writes its outputs into ``aux_first``, the later ones
    into ``aux``.
    """
    n = x.shape[0]
    k0, k1, k2, k3, probe, sa, sb, sc = (
        work[0],
        work[1],
        work[2],
        work[3],
        work[4],
        work[5],
        work[6],
        work[7],
    )
    lin, e1, e2, p2, w1, w2, w3 = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5], coef[6]
    rhs(t, x, args, aux_first, k0)
    if stiff_rows.shape[0] > 0:
        for q in range(n):
            sa[q] = x[q]
        for r in stiff_rows:
            sa[r] += 1e-6 * max(1.0, abs(x[r]))
        rhs(t, sa, args, aux, probe)
        for r in stiff_rows:
            lin[r] = (probe[r] - k0[r]) / (sa[r] - x[r])
    for r in stiff_rows:
        d = lin[r]
        if not (d == d and abs(d) < 1e12):
            d = 0.0
            lin[r] = 0.0
        ez, ez2, phi, f1, f2, f3 = etd_coefficients(d * h)
        e1[r] = ez
        e2[r] = ez2
        p2[r] = 0.5 * h * phi
        w1[r] = h * f1
        w2[r] = h * f2
        w3[r] = h * f3
    # N(y) = f(y) - L y on every row (L = 0 off the stiff rows)
    for q in range(n):
        sa[q] = e2[q] * x[q] + p2[q] * (k0[q] - lin[q] * x[q])
    rhs(t + 0.5 * h, sa, args, aux, k1)
    for q in range(n):
        sb[q] = e2[q] * x[q] + p2[q] * (k1[q] - lin[q] * sa[q])
    rhs(t + 0.5 * h, sb, args, aux, k2)
    for q in range(n):
        nu = k0[q] - lin[q] * x[q]
        sc[q] = e2[q] * sa[q] + p2[q] * (2.0 * (k2[q] - lin[q] * sb[q]) - nu)
    rhs(t + h, sc, args, aux, k3)
    for q in range(n):
        nu = k0[q] - lin[q] * x[q]
        na = k1[q] - lin[q] * sa[q]
        nb = k2[q] - lin[q] * sb[q]
        nc = k3[q] - lin[q] * sc[q]
        out[q] = e1[q] * x[q] + w1[q] * nu + 2.0 * w2[q] * (na + nb) + w3[q] * nc


@jit(cache=False, model=True)
def run_exponential(rhs, x0, t0, config, stiff_rows, args, switch, settings):
    """``run_fixed_step`` with ETDRK4 steps (:func:`etd_step`), stiff on ``stiff_rows``.

    ``stiff_rows`` is an int64 array of state slots (empty: classical RK4). Takes and
    returns what ``run_fixed_step`` does; the countersteer switch is located inside its
    step the same way.
    """
    dt, n_steps, record_every, n_aux = config.dt, config.n_steps, config.record_every, config.n_aux
    roll_rate_slot = config.roll_rate_slot
    n = x0.shape[0]
    n_rec = n_steps // record_every + 2
    times = np.empty(n_rec)
    states = np.empty((n_rec, n))
    outputs_owner = np.empty((n_rec, n_aux))
    owners = (np.zeros(n_aux), np.zeros(n_aux), np.zeros((8, n)), np.zeros((7, n)), x0.copy(), x0.copy())
    # the loop works on borrowed views (no atomic reference counts a call: rollover.runtime.jit)
    aux, aux_first, work, coef, x, x_new = borrowed(owners)
    outputs = borrowed(outputs_owner)
    args = borrowed(args)
    # off the stiff rows: RK4's weights
    for q in range(n):
        coef[1, q] = 1.0
        coef[2, q] = 1.0
        coef[3, q] = 0.5 * dt
        coef[4, q] = dt / 6.0
        coef[5, q] = dt / 6.0
        coef[6, q] = dt / 6.0
    t = t0
    row = 0
    status = STATUS_DONE
    for k in range(n_steps):
        record = k % record_every == 0
        first = outputs[row] if record else aux_first
        etd_step(rhs, t, x, dt, stiff_rows, args, aux, first, work, coef, x_new)
        if record:
            times[row] = t
            states[row] = x
            row += 1
        t_end = t0 + (k + 1) * dt
        if switch[0] >= NEVER and all_finite(x_new) and switch_fires(t_end, x_new[roll_rate_slot], settings):
            switch[0] = switch_time(t, dt, x[roll_rate_slot], x_new[roll_rate_slot], settings)
            etd_step(rhs, t, x, dt, stiff_rows, args, aux, first, work, coef, x_new)
        t = t_end
        x, x_new = x_new, x
        status = after_step(t, x, switch, settings, config)
        if status != STATUS_DONE:
            break
    if status != STATUS_NONFINITE:  # the final state and its outputs
        rhs(t, x, args, outputs[row], work[4])
        times[row] = t
        states[row] = x
        row += 1
    keep_alive(owners)
    return times, states, outputs_owner, row, status
