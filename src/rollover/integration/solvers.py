"""Fixed-step explicit Runge-Kutta integration, the solvers' data kept as data.

A right-hand side is ``rhs(t, x, args, aux, dx)``: ``args`` is whatever the model reads
(the production models take a :class:`rollover.integration.records.RhsArgs`), passed through unchanged.
A method is its Butcher tableau (``a``, ``b``, ``c``); one compiled stepper runs any of
them, and the tests check each tableau's invariants (``sum(b) == 1``, ``c_i = sum_j a_ij``,
the order conditions). The first stage writes its outputs into a vector of its own, which is
the state's at the start of the step, so a run loop records outputs at no extra call
(:mod:`rollover.integration.loop`). The masked stepper of the switching (ADI-like) scheme of
thesis 4.2 and the exponential RK4 step build on the same pieces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..runtime.jit import jit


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
EXPONENTIAL = "etdrk4"  # the exponential RK4 of etd_step (not a Butcher tableau)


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
def etd_step(rhs, t, x, h, stiff_rows, work, args, aux, aux_first, out):
    """One ETDRK4 step of ``rhs`` into ``out``, the linear part on ``stiff_rows``.

    The linear part is the Jacobian's diagonal on the stiff rows, by a forward difference
    (one extra right-hand side with every stiff row nudged at once). ``work`` is
    ``(stages, coef)`` (:func:`rollover.integration.steps.etd_prepare`): ``stages`` (8 x n)
    holds the four stage derivatives, the probe and the three stage states, ``coef`` (7 x n)
    the per-row weights. The first stage writes its outputs into ``aux_first``, the later
    ones into ``aux``: the run loop's step signature
    (:mod:`rollover.integration.steps`).
    """
    n = x.shape[0]
    stages, coef = work
    k0, k1, k2, k3, probe, sa, sb, sc = (
        stages[0],
        stages[1],
        stages[2],
        stages[3],
        stages[4],
        stages[5],
        stages[6],
        stages[7],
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
