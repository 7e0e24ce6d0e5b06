"""CG height and mass as augmented states of the full-car EKF (the joint state-and-parameter filter).

The 23 states of :class:`rollover.estimation.model_observers.FullCarKalmanObserver` (the 21
full-car states and the two gyro biases) are augmented with the CG height above the ground and
the mass, both random walks. The process model is the full car itself with the vehicle
parameters re-packed from the augmented states: the mass carried as sprung payload
(:func:`rollover.estimation.roll_regression.loaded_vehicle`, progressive springs), the CG at the
augmented height and the roll inertia moved as a payload placed high would
(:func:`rollover.estimation.cg_height.loaded_roll_inertia`). Packed parameter sets are cached on
a grid (5 mm, 10 kg); the Jacobian is by one-sided finite differences, over the 23 states with
the parameters fixed and over the two parameters between neighbouring grid points.

The filter runs in Python around the cached full-car kernels (about fifty model evaluations
a sample): it is the comparison's reference, not a hot-path observer. The drive and brake
torques are not in its model (as in the monitor's observer), so the mass is seen only through
the lateral and roll dynamics. The CG height is updated on every sample; its covariance is what
the measurements leave, with the random walk's growth in between.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..errors import InputError
from ..physics import params as P
from ..vehicle.record import Vehicle
from . import kernels as K
from . import signals as S
from .cg_height import loaded_roll_inertia
from .kernels import filter_arguments
from .model_observers import FullCarKalmanObserver
from .roll_regression import cg_height_bounds, loaded_vehicle

N_STATE = K.N_FC_FILTER
CG_HEIGHT, MASS = N_STATE, N_STATE + 1  # the augmented slots
N_JOINT = N_STATE + 2
HEIGHT_STEP, MASS_STEP = 0.005, 10.0  # the packed-parameter grid [m], [kg]
FD_STEP = 1e-6
EXCITED_LATERAL_ACCELERATION = 1.5  # [m/s^2], as the RLS's gate


class JointCgMassFilter:
    """EKF on the full car with the CG height and the mass as random-walk states.

    Parameters
    ----------
    vehicle : Vehicle
        The nominal vehicle (the prior's CG height and mass, everything else).
    cg_height_sigma : float
        Prior standard deviation of the CG height [m].
    mass : float, optional
        Prior mass [kg] (a mass estimate, :func:`rollover.estimation.mass.estimate_mass`);
        default the file's.
    mass_sigma : float, optional
        Prior standard deviation of the mass [kg]; default 10 % of the file's.
    cg_height_walk : float
        Random-walk intensity of the CG height [m / sqrt(s)].
    mass_walk : float
        Random-walk intensity of the mass [kg / sqrt(s)].
    """

    def __init__(
        self,
        vehicle: Vehicle,
        cg_height_sigma: float = 0.1,
        mass: float | None = None,
        mass_sigma: float | None = None,
        cg_height_walk: float = 0.002,
        mass_walk: float = 1.0,
    ):
        for name, value in (
            ("cg_height_sigma", cg_height_sigma),
            ("cg_height_walk", cg_height_walk),
            ("mass_walk", mass_walk),
        ):
            if not (math.isfinite(value) and value >= 0):
                raise InputError(f"{name} must be a finite number >= 0, got {value!r}")
        self.vehicle = vehicle
        self.inner = FullCarKalmanObserver(vehicle)
        b = vehicle.body
        self.low, self.high = cg_height_bounds(vehicle)
        self.mass_bounds = (0.7 * b.mass, 1.6 * b.mass)
        sm = 0.1 * b.mass if mass_sigma is None else float(mass_sigma)
        self.x = np.zeros(N_JOINT)
        prior_mass = b.mass if mass is None else float(mass)
        if not (math.isfinite(prior_mass) and prior_mass > 0 and math.isfinite(sm) and sm >= 0):
            raise InputError(
                f"the prior mass must be > 0 kg with a finite sigma, got {mass!r} +- {mass_sigma!r}"
            )
        self.x[CG_HEIGHT], self.x[MASS] = b.cg_height, prior_mass
        self.cov = np.zeros((N_JOINT, N_JOINT))
        self.cov[:N_STATE, :N_STATE] = self.inner.cov
        self.cov[CG_HEIGHT, CG_HEIGHT] = cg_height_sigma**2
        self.cov[MASS, MASS] = sm**2
        self.q_rate = np.concatenate([self.inner.q_rate, [cg_height_walk**2, mass_walk**2]])
        self._packs: dict[tuple[int, int], np.ndarray] = {}
        self.t_last: float | None = None

    # -- parameters ----------------------------------------------------------------------------
    def _pack(self, ih: int, im: int) -> np.ndarray:
        key = (ih, im)
        if key not in self._packs:
            v0 = self.vehicle
            b = v0.body
            h, m = ih * HEIGHT_STEP, im * MASS_STEP
            v = loaded_vehicle(v0, m)
            inertia = loaded_roll_inertia(b.mass, b.cg_height, b.roll_inertia, m, h)
            try:
                v = v.with_changes(body={"cg_height": h, "roll_inertia": inertia})
            except ValueError:
                v = v0
            self._packs[key] = P.pack(v)
        return self._packs[key]

    def _args(self, p: np.ndarray):
        inner = self.inner
        inner.p = p
        return filter_arguments(inner._rhs_args())

    # -- one sample ----------------------------------------------------------------------------
    def step(self, t: float, z: np.ndarray, bank: float = 0.0) -> None:
        """Take one sample.

        Parameters
        ----------
        t : float
            Time [s].
        z : numpy.ndarray
            Measurement vector (``signals.MEAS_NAMES`` order).
        bank : float
            Road bank [rad].
        """
        inner = self.inner
        first, dt = inner._inputs(t, z, bank)
        self.t_last = t
        if first:
            inner.p = self._pack(*self._grid())
            speed = z[S.VX] if np.isfinite(z[S.VX]) else 0.0
            self.x[: inner._fc.N_STATES] = inner._fc.initial_state(self.vehicle, float(speed), inner.p)
            return
        inner.options = inner.options._replace(substeps=max(1, math.ceil(dt / inner.max_step - 1e-9)))
        ih, im = self._grid()
        h_frac = self.x[CG_HEIGHT] / HEIGHT_STEP - ih
        m_frac = self.x[MASS] / MASS_STEP - im
        args0 = self._args(self._pack(ih, im))
        args_h = self._args(self._pack(ih + 1, im))
        args_m = self._args(self._pack(ih, im + 1))
        x0 = self.x[:N_STATE]
        # predict: f(x, theta) interpolated between the grid's parameter sets
        f0 = K.fx_full_car(x0, dt, args0)
        dfh = (K.fx_full_car(x0, dt, args_h) - f0) / HEIGHT_STEP
        dfm = (K.fx_full_car(x0, dt, args_m) - f0) / MASS_STEP
        jac = np.eye(N_JOINT)
        xp = x0.copy()
        for j in range(N_STATE):
            step = FD_STEP * max(1.0, abs(x0[j]))
            xp[j] = x0[j] + step
            jac[:N_STATE, j] = (K.fx_full_car(xp, dt, args0) - f0) / step
            xp[j] = x0[j]
        jac[:N_STATE, CG_HEIGHT] = dfh
        jac[:N_STATE, MASS] = dfm
        self.x[:N_STATE] = f0 + dfh * h_frac * HEIGHT_STEP + dfm * m_frac * MASS_STEP
        self.cov = jac @ self.cov @ jac.T + np.diag(self.q_rate * dt)
        # update with the finite measurements
        zz = np.array([z[S.VX], z[S.AY], z[S.YAW_RATE], z[S.ROLL_RATE], *z[S.SUSP_FL : S.SUSP_RL + 1]])
        idx = np.flatnonzero(np.isfinite(zz))
        if idx.size:
            ih, im = self._grid()
            h_frac = self.x[CG_HEIGHT] / HEIGHT_STEP - ih
            m_frac = self.x[MASS] / MASS_STEP - im
            args0 = self._args(self._pack(ih, im))
            x0 = self.x[:N_STATE].copy()
            h0 = K.hx_full_car(x0, args0)
            dhh = (K.hx_full_car(x0, self._args(self._pack(ih + 1, im))) - h0) / HEIGHT_STEP
            dhm = (K.hx_full_car(x0, self._args(self._pack(ih, im + 1))) - h0) / MASS_STEP
            hj = np.zeros((K.N_FC_MEAS, N_JOINT))
            xp = x0.copy()
            for j in range(N_STATE):
                step = FD_STEP * max(1.0, abs(x0[j]))
                xp[j] = x0[j] + step
                hj[:, j] = (K.hx_full_car(xp, args0) - h0) / step
                xp[j] = x0[j]
            hj[:, CG_HEIGHT] = dhh
            hj[:, MASS] = dhm
            predicted = h0 + dhh * h_frac * HEIGHT_STEP + dhm * m_frac * MASS_STEP
            hs = hj[idx]
            r = inner.r[np.ix_(idx, idx)]
            s = hs @ self.cov @ hs.T + r
            gain = np.linalg.solve(s, hs @ self.cov).T
            self.x += gain @ (zz[idx] - predicted[idx])
            i_kh = np.eye(N_JOINT) - gain @ hs
            self.cov = i_kh @ self.cov @ i_kh.T + gain @ r @ gain.T
            self.cov = 0.5 * (self.cov + self.cov.T)
        # the parameters stay physical (a projection: the estimate is clamped, its variance kept)
        self.x[CG_HEIGHT] = min(max(self.x[CG_HEIGHT], self.low), self.high)
        self.x[MASS] = min(max(self.x[MASS], self.mass_bounds[0]), self.mass_bounds[1])
        inner.x[:] = self.x[:N_STATE]

    def _grid(self) -> tuple[int, int]:
        return math.floor(self.x[CG_HEIGHT] / HEIGHT_STEP), math.floor(self.x[MASS] / MASS_STEP)

    @property
    def cg_height(self) -> float:
        """CG height above the ground [m]."""
        return float(self.x[CG_HEIGHT])

    @property
    def cg_height_sigma(self) -> float:
        """Standard deviation of the CG height [m]."""
        return float(math.sqrt(max(self.cov[CG_HEIGHT, CG_HEIGHT], 0.0)))

    @property
    def mass(self) -> float:
        """Mass [kg]."""
        return float(self.x[MASS])

    @property
    def mass_sigma(self) -> float:
        """Standard deviation of the mass [kg]."""
        return float(math.sqrt(max(self.cov[MASS, MASS], 0.0)))


def estimate_cg_height_joint(
    log: pd.DataFrame, vehicle: Vehicle, bank: float | None = None, **options
) -> pd.DataFrame:
    """CG height above the ground (and mass) over a log by the joint filter :class:`JointCgMassFilter`.

    Parameters
    ----------
    log : pandas.DataFrame
        Normalised log.
    vehicle : Vehicle
        The nominal vehicle.
    bank : float, optional
        Known road bank [rad]; default the log's ``road_bank`` column, else flat.
    **options
        Passed to :class:`JointCgMassFilter`.

    Returns
    -------
    pandas.DataFrame
        ``t, cg_height, cg_height_sigma, cg_height_above_roll_axis, roll_axis_height, ssf,
        excited`` (every sample updates the filter; True where |a_y| exceeds 1.5 m/s^2, the
        samples that carry the CG height's information), ``valid``, ``mass``, ``mass_sigma``.
    """
    from .roll_regression import roll_axis_height
    from .runner import _bank_series

    f = JointCgMassFilter(vehicle, **options)
    t = log["t"].to_numpy(dtype=float)
    z_all = S.measurement_matrix(log)
    banks = _bank_series(log, bank)
    n = len(t)
    h, sh, m, sm = (np.empty(n) for _ in range(4))
    for k in range(n):
        f.step(float(t[k]), z_all[k], float(banks[k]))
        h[k], sh[k], m[k], sm[k] = f.cg_height, f.cg_height_sigma, f.mass, f.mass_sigma
    axis = roll_axis_height(vehicle)
    low, high = cg_height_bounds(vehicle)
    out = pd.DataFrame(
        {
            "t": t,
            "cg_height": h,
            "cg_height_sigma": sh,
            "cg_height_above_roll_axis": h - axis,
            "roll_axis_height": np.full(n, axis),
            "ssf": vehicle.track / (2.0 * h),
            "excited": np.abs(np.nan_to_num(z_all[:, S.AY])) > EXCITED_LATERAL_ACCELERATION,
            "valid": (h >= low) & (h <= high),
            "mass": m,
            "mass_sigma": sm,
        }
    )
    out.attrs["roll_axis_source"] = "geometry"
    return out
