"""Kalman filters, compiled and generic over a model: EKF, iterated EKF and UKF.

A model is a transition and a measurement, compiled functions passed as arguments:

    fx(x, dt, args) -> x_next    (the discrete transition over one sample)
    hx(x, args) -> z             (the measurement prediction)

where ``args`` is whatever the model reads (the production models take a
:class:`rollover.estimation.kernels.FilterArgs`), passed through unchanged. The filters are
not cached themselves (numba keys a kernel that receives a function from Python by that
function object, which never matches in another process); the observers' entry points that
call them with fixed model functions are (:mod:`rollover.estimation.model_observers`). A
test model can therefore be any compiled function, e.g. ``numba.njit`` without a cache. Missing
measurements (NaN in z) are left out of the update. Updates are in Joseph form
P = (I - K H) P (I - K H)^T + K R K^T; after each step the covariance is symmetrised and, if it
lost definiteness, its eigenvalues are floored (:func:`guard_covariance`), and the step reports
that it did.

Jacobians are central finite differences (step relative to the state's magnitude). The UKF
uses Van der Merwe's scaled sigma points (alpha, beta, kappa), the convention of filterpy's
``MerweScaledSigmaPoints``, against which the tests check all three filters.
"""

from __future__ import annotations

import numpy as np

from ..runtime.jit import jit

FD_STEP = 1e-6


@jit(cache=False)
def numerical_jacobian_f(fx, x, dt, args):
    """d fx / d x by central differences."""
    n = x.shape[0]
    f0 = fx(x, dt, args)
    jac = np.empty((f0.shape[0], n))
    xp = x.copy()
    for j in range(n):
        h = FD_STEP * max(1.0, abs(x[j]))
        xp[j] = x[j] + h
        fp = fx(xp, dt, args)
        xp[j] = x[j] - h
        fm = fx(xp, dt, args)
        xp[j] = x[j]
        jac[:, j] = (fp - fm) / (2.0 * h)
    return jac


@jit(cache=False)
def numerical_jacobian_h(hx, x, args):
    """d hx / d x by central differences."""
    n = x.shape[0]
    z0 = hx(x, args)
    jac = np.empty((z0.shape[0], n))
    xp = x.copy()
    for j in range(n):
        h = FD_STEP * max(1.0, abs(x[j]))
        xp[j] = x[j] + h
        zp = hx(xp, args)
        xp[j] = x[j] - h
        zm = hx(xp, args)
        xp[j] = x[j]
        jac[:, j] = (zp - zm) / (2.0 * h)
    return jac


@jit
def guard_covariance(p, floor):
    """Symmetrise; if an eigenvalue fell below ``floor``, raise it. Returns True if repaired."""
    n = p.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            m = 0.5 * (p[i, j] + p[j, i])
            p[i, j] = m
            p[j, i] = m
    ok = True
    for i in range(n):
        if not p[i, i] > floor:
            ok = False
    if ok:
        # a cheap test first: Cholesky succeeds for a positive-definite matrix
        try:
            np.linalg.cholesky(p)
            return False
        except Exception:  # noqa: BLE001 - numba raises a generic error
            pass
    w, v = np.linalg.eigh(p)
    for i in range(n):
        if w[i] < floor:
            w[i] = floor
    p[:, :] = (v * w) @ v.T
    return True


@jit(cache=False)
def ekf_predict(fx, x, p, q, dt, args):
    """EKF prediction: x <- f(x), P <- F P F^T + Q (in place). Returns True if P was repaired."""
    f = numerical_jacobian_f(fx, x, dt, args)
    x[:] = fx(x, dt, args)
    p[:, :] = f @ p @ f.T + q
    return guard_covariance(p, 1e-15)


@jit
def _select(z, r):
    """Indices of the finite measurements."""
    idx = np.empty(z.shape[0], dtype=np.int64)
    m = 0
    for i in range(z.shape[0]):
        if np.isfinite(z[i]):
            idx[m] = i
            m += 1
    return idx[:m]


@jit(cache=False)
def ekf_update(hx, x, p, z, r, args, iterations):
    """(Iterated) EKF update with the finite entries of z, Joseph form, in place.

    ``iterations`` = 1 is the EKF; more relinearise h about the updated state (the iterated
    EKF, Gauss-Newton on the measurement). Returns the number of measurements used.
    """
    idx = _select(z, r)
    m = idx.shape[0]
    if m == 0:
        return 0
    n = x.shape[0]
    x_prior = x.copy()
    zs = z[idx]
    rs = r[idx][:, idx]
    xi = x.copy()
    k = np.zeros((n, m))
    hs = np.zeros((m, n))
    for _ in range(iterations):
        h_full = numerical_jacobian_h(hx, xi, args)
        hs = h_full[idx]
        s = hs @ p @ hs.T + rs
        k = np.linalg.solve(s, hs @ p).T  # K = P H^T S^-1 (S symmetric)
        innovation = zs - hx(xi, args)[idx] - hs @ (x_prior - xi)
        xi = x_prior + k @ innovation
    x[:] = xi
    i_kh = np.eye(n) - k @ hs
    p[:, :] = i_kh @ p @ i_kh.T + k @ rs @ k.T
    guard_covariance(p, 1e-15)
    return m


@jit
def merwe_weights(n, alpha, beta, kappa):
    """Mean and covariance weights of the scaled sigma points (2n + 1 of them)."""
    lam = alpha * alpha * (n + kappa) - n
    wm = np.full(2 * n + 1, 0.5 / (n + lam))
    wc = wm.copy()
    wm[0] = lam / (n + lam)
    wc[0] = lam / (n + lam) + (1.0 - alpha * alpha + beta)
    return wm, wc, lam


@jit
def merwe_sigma_points(x, p, lam):
    """Sigma points x, x + col_k(sqrt((n+lam) P)), x - col_k(...), as rows."""
    n = x.shape[0]
    l = np.linalg.cholesky((n + lam) * p)
    sig = np.empty((2 * n + 1, n))
    sig[0] = x
    for k in range(n):
        sig[k + 1] = x + l[:, k]
        sig[n + k + 1] = x - l[:, k]
    return sig


@jit(cache=False)
def ukf_predict(fx, x, p, q, dt, args, alpha, beta, kappa, sigmas_f):
    """UKF prediction in place; sigma points of the prior are left in ``sigmas_f``."""
    n = x.shape[0]
    wm, wc, lam = merwe_weights(n, alpha, beta, kappa)
    sig = merwe_sigma_points(x, p, lam)
    for i in range(2 * n + 1):
        sigmas_f[i] = fx(sig[i], dt, args)
    xm = wm @ sigmas_f
    pm = q.copy()
    for i in range(2 * n + 1):
        d = sigmas_f[i] - xm
        pm += wc[i] * np.outer(d, d)
    x[:] = xm
    p[:, :] = pm
    repaired = guard_covariance(p, 1e-15)
    # redraw the sigma points from the prior, so that they carry Q too (filterpy does the same)
    sigmas_f[:, :] = merwe_sigma_points(x, p, lam)
    return repaired


@jit(cache=False)
def ukf_update(hx, x, p, z, r, args, alpha, beta, kappa, sigmas_f):
    """UKF update with the finite entries of z, from the prior's sigma points, in place."""
    idx = _select(z, r)
    m = idx.shape[0]
    if m == 0:
        return 0
    n = x.shape[0]
    wm, wc, lam = merwe_weights(n, alpha, beta, kappa)
    ns = 2 * n + 1
    zsig = np.empty((ns, m))
    for i in range(ns):
        zsig[i] = hx(sigmas_f[i], args)[idx]
    zm = wm @ zsig
    s = r[idx][:, idx].copy()
    pxz = np.zeros((n, m))
    for i in range(ns):
        dz = zsig[i] - zm
        s += wc[i] * np.outer(dz, dz)
        pxz += wc[i] * np.outer(sigmas_f[i] - x, dz)
    k = pxz @ np.linalg.inv(s)
    x[:] = x + k @ (z[idx] - zm)
    p[:, :] = p - k @ s @ k.T
    guard_covariance(p, 1e-15)
    return m
