"""Observability: linear gramians, the empirical gramian along a trajectory, sensor ranking.

**Linear** (thesis 4.3): a model's right-hand side and outputs are linearised by central
differences about an operating point, ``dx = A dx + ...``, ``dy = C dx``. The observability
matrix stacks ``C A^k``; the finite-horizon gramian ``W(T) = int_0^T e^{A't} C'C e^{At} dt``
comes from the matrix exponential of a block matrix (Van Loan); the infinite-horizon gramian
solves ``A'W + WA + C'C = 0`` where A is stable. For stiff models the block exponential is taken
over a short interval and doubled up to the horizon. Eigenvalue ``lambda_i`` of W is the output
energy of the unit initial state along its eigenvector: zero for a direction no output sees.

**Empirical** (thesis 3.2, after Hahn and Edgar): at operating points along a trajectory,
each state is perturbed by +-c_i, the nonlinear model simulated over a window, and

    W_ij = sum over points of  int  dy_i(t)' dy_j(t) dt / (4 c_i c_j)

with ``dy_i = y(x + c_i e_i) - y(x - c_i e_i)``. For a linear system this is exactly the
finite-horizon gramian (``tests/test_observability.py``). With every state as output, each
scaled by its perturbation, and normalised to a unit diagonal, it is the thesis's Table 3.1:
entry (i, j) says how alike the output responses to states i and j are.

**Sensor ranking** (thesis 6.2 future work): with the outputs a sensor set gives, each divided
by the sensor's noise, the empirical gramian is the information the set's outputs carry
about the initial state over the window; with a weak prior P0 the Cramer-Rao-like bound of the
roll variance is ``[(W + P0^-1)^-1]_roll,roll`` and that of the load-transfer ratio
``g' (W + P0^-1)^-1 g`` with g the LTR's gradient. The gyro biases are two more states: a
constant on their gyro's output.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..errors import InputError

# -- linear ---------------------------------------------------------------------------------


def linearize(f: Callable, h: Callable, x: np.ndarray, step: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians ``A = df/dx`` and ``C = dh/dx`` by central differences.

    Parameters
    ----------
    f : callable
        ``f(x) -> dx/dt``.
    h : callable
        ``h(x) -> y``.
    x : numpy.ndarray
        Operating point.
    step : float
        Relative difference step (scaled by max(1, |x_i|)).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        A (n x n) and C (p x n).
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    a_cols, c_cols = [], []
    for j in range(n):
        d = step * max(1.0, abs(x[j]))
        xp, xm = x.copy(), x.copy()
        xp[j] += d
        xm[j] -= d
        a_cols.append((np.asarray(f(xp)) - np.asarray(f(xm))) / (2 * d))
        c_cols.append((np.asarray(h(xp)) - np.asarray(h(xm))) / (2 * d))
    return np.column_stack(a_cols), np.column_stack(c_cols)


def observability_matrix(a: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The observability matrix [C; CA; ...; CA^(n-1)].

    Parameters
    ----------
    a : numpy.ndarray
        State matrix (n x n).
    c : numpy.ndarray
        Output matrix (p x n).

    Returns
    -------
    numpy.ndarray
        (n p x n).
    """
    blocks, m = [], np.array(c, dtype=float)
    for _ in range(a.shape[0]):
        blocks.append(m)
        m = m @ a
    return np.vstack(blocks)


def gramian(a: np.ndarray, c: np.ndarray, horizon: float | None = None) -> np.ndarray:
    """Observability gramian over ``[0, horizon]``, or infinite-horizon when None.

    Parameters
    ----------
    a : numpy.ndarray
        State matrix.
    c : numpy.ndarray
        Output matrix.
    horizon : float, optional
        Horizon [s]; None for the infinite horizon (A must be stable).

    Returns
    -------
    numpy.ndarray
        The symmetric gramian (n x n).
    """
    a = np.asarray(a, dtype=float)
    q = c.T @ c
    n = a.shape[0]
    if horizon is None:
        if np.max(np.linalg.eigvals(a).real) >= 0:
            raise InputError(
                "the infinite-horizon gramian needs a stable A (all eigenvalues in the left half-plane)"
            )
        w = sla.solve_continuous_lyapunov(a.T, -q)
    else:
        if not (math.isfinite(horizon) and horizon > 0):
            raise InputError(f"horizon must be positive, got {horizon!r}")
        # Van Loan over a short interval h, where expm(-A' h) cannot overflow for a stiff
        # stable A, then doubling: W(2h) = W(h) + Phi(h)' W(h) Phi(h)
        norm = float(np.linalg.norm(a, 1))
        k = max(0, math.ceil(math.log2(max(norm * horizon / 0.5, 1.0))))
        h = horizon / 2**k
        m = np.zeros((2 * n, 2 * n))
        m[:n, :n] = -a.T
        m[:n, n:] = q
        m[n:, n:] = a
        e = sla.expm(m * h)
        phi = e[n:, n:]
        w = phi.T @ e[:n, n:]
        for _ in range(k):
            w = w + phi.T @ w @ phi
            phi = phi @ phi
    return 0.5 * (w + w.T)


@dataclass(frozen=True)
class Modes:
    """Eigen-decomposition of a gramian, strongest mode first.

    Attributes
    ----------
    values : numpy.ndarray
        Eigenvalues (output energy of a unit initial state along the mode).
    vectors : numpy.ndarray
        Unit eigenvectors as columns.
    names : tuple of str
        State names of the rows.
    """

    values: np.ndarray
    vectors: np.ndarray
    names: tuple

    def observable(self, rel_tol: float = 1e-9) -> int:
        """Number of modes whose energy exceeds ``rel_tol`` times the largest.

        Parameters
        ----------
        rel_tol : float
            Relative threshold.

        Returns
        -------
        int
        """
        top = float(self.values[0]) if self.values.size else 0.0
        return int(np.sum(self.values > rel_tol * top)) if top > 0 else 0

    def table(self) -> str:
        """Markdown table: eigenvalues in the first row, eigenvectors below (thesis Tables 4.1-4.4).

        Returns
        -------
        str
        """
        head = "| state | " + " | ".join(f"mode {i + 1}" for i in range(len(self.values))) + " |"
        sep = "|---|" + "---|" * len(self.values)
        rows = [head, sep, "| **eigenvalue** | " + " | ".join(f"{v:.3g}" for v in self.values) + " |"]
        for i, name in enumerate(self.names):
            rows.append(
                f"| {name} | "
                + " | ".join(f"{self.vectors[i, j]:.3f}" for j in range(len(self.values)))
                + " |"
            )
        return "\n".join(rows)


def modes(w: np.ndarray, names) -> Modes:
    """Eigen-decomposition of a symmetric gramian, strongest first, signs fixed.

    Parameters
    ----------
    w : numpy.ndarray
        Gramian.
    names : sequence of str
        State names.

    Returns
    -------
    Modes
    """
    vals, vecs = np.linalg.eigh(0.5 * (w + w.T))
    order = np.argsort(vals)[::-1]
    vals, vecs = np.maximum(vals[order], 0.0), vecs[:, order]
    for j in range(vecs.shape[1]):  # the largest component positive: a deterministic sign
        if vecs[np.argmax(np.abs(vecs[:, j])), j] < 0:
            vecs[:, j] *= -1
    return Modes(vals, vecs, tuple(names))


# -- empirical ------------------------------------------------------------------------------


def empirical_gramian(
    simulate_outputs: Callable, x0: np.ndarray, perturbation: np.ndarray, dt: float
) -> np.ndarray:
    """Empirical observability gramian at one operating point.

    Parameters
    ----------
    simulate_outputs : callable
        ``simulate_outputs(x0) -> Y`` with Y (n_samples x p), the outputs at times
        0, dt, 2 dt, ... (the same times for every call).
    x0 : numpy.ndarray
        Operating point.
    perturbation : numpy.ndarray
        Perturbation size of each state, c_i > 0.
    dt : float
        Sample interval [s] (Simpson's rule over an even number of intervals, else the
        trapezoid).

    Returns
    -------
    numpy.ndarray
        W (n x n).
    """
    return gramian_from_responses(output_responses(simulate_outputs, x0, perturbation), dt)


def output_responses(simulate_outputs: Callable, x0: np.ndarray, perturbation: np.ndarray) -> np.ndarray:
    """Output response to each state's perturbation, ``(y(x + c_i e_i) - y(x - c_i e_i)) / 2 c_i``.

    Parameters
    ----------
    simulate_outputs : callable
        ``simulate_outputs(x0) -> Y`` (n_samples x p), as for :func:`empirical_gramian`.
    x0 : numpy.ndarray
        Operating point.
    perturbation : numpy.ndarray
        Perturbation size of each state, c_i > 0.

    Returns
    -------
    numpy.ndarray
        (n_states, n_samples, p).
    """
    x0 = np.asarray(x0, dtype=float)
    c = np.asarray(perturbation, dtype=float)
    if c.shape != x0.shape or not np.all(c > 0):
        raise ValueError("perturbation needs one positive size per state")
    diffs = []
    for i in range(x0.size):
        xp, xm = x0.copy(), x0.copy()
        xp[i] += c[i]
        xm[i] -= c[i]
        diffs.append((np.asarray(simulate_outputs(xp)) - np.asarray(simulate_outputs(xm))) / (2 * c[i]))
    return np.stack(diffs)


def gramian_from_responses(responses: np.ndarray, dt: float) -> np.ndarray:
    """The empirical gramian from :func:`output_responses`.

    Parameters
    ----------
    responses : numpy.ndarray
        (n_states, n_samples, p) output responses.
    dt : float
        Sample interval [s].

    Returns
    -------
    numpy.ndarray
        W (n x n).
    """
    w = _integrate(np.einsum("isp,jsp->ijs", responses, responses), dt)
    return 0.5 * (w + w.T)


def _integrate(values: np.ndarray, dt: float) -> np.ndarray:
    """Integrate over the last axis: Simpson for an even number of intervals."""
    m = values.shape[-1] - 1
    if m >= 2 and m % 2 == 0:
        w = np.ones(m + 1)
        w[1:-1:2] = 4.0
        w[2:-1:2] = 2.0
        return values @ w * dt / 3.0
    return np.trapezoid(values, dx=dt, axis=-1)


def normalised(w: np.ndarray) -> np.ndarray:
    """W_ij / sqrt(W_ii W_jj): the unit-diagonal form of thesis Table 3.1.

    Parameters
    ----------
    w : numpy.ndarray
        Gramian.

    Returns
    -------
    numpy.ndarray
    """
    d = np.sqrt(np.maximum(np.diag(w), 1e-300))
    return w / np.outer(d, d)
