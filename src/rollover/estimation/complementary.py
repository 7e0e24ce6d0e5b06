"""Rajamani's roll observers: kinematic fusion (4)-(5) and the dynamic observer (16)-(17).

Both blend the integrated roll-rate gyro (right at high frequency) with a low-frequency roll
angle: the tilt sensor's (kinematic) or the roll-plane model's driven by the lateral
accelerometer (dynamic). With a gyro bias b the paper's form settles at an error b/k; the
option ``estimate_bias`` (ours, beyond the paper) adds integral action that learns the bias,
so the error returns to zero:

    phi_hat' = (gyro - b_hat) + k (phi_low - phi_hat),    b_hat' = -k_b (phi_low - phi_hat).

Kernels are compiled; the classes hold their state and parameters.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..models.roll_plane import RollPlaneParams
from ..runtime.jit import jit
from ..units import GRAVITY
from . import signals as S

# state slots
ROLL_HAT, BIAS_HAT, ROLL_MODEL, ROLL_RATE_MODEL = 0, 1, 2, 3
N_OBS = 4


@jit
def blend_step(state, dt, gyro, low, k, k_bias):
    """One step of (4)/(16) with the optional bias integrator; returns the roll-rate estimate.

    A missing gyro sample (NaN) holds the last rate; a missing low-frequency angle skips the
    correction.
    """
    rate = gyro - state[BIAS_HAT]
    if math.isnan(gyro):
        rate = 0.0
    err = low - state[ROLL_HAT]
    if math.isnan(low):
        err = 0.0
    # exact for a constant input over the step: first-order pull of gain k
    decay = 1.0 - math.exp(-k * dt)
    state[ROLL_HAT] += rate * dt + decay * err
    state[BIAS_HAT] -= k_bias * err * dt
    return rate


@jit
def roll_plane_step(state, dt, a_y, m, inertia, h, k_roll, c_roll, g, hg):
    """RK4 step of the model replica (17) with a_y held (g: normal gravity, hg: gravity arm)."""
    phi, dphi = state[ROLL_MODEL], state[ROLL_RATE_MODEL]
    j = inertia + m * h * h

    def acc(p, dp):
        return (
            m * a_y * h * math.cos(p)
            + m * g * hg * math.sin(p)
            - k_roll * math.sin(p)
            - c_roll * math.cos(p) * dp
        ) / j

    k1p, k1v = dphi, acc(phi, dphi)
    k2p, k2v = dphi + 0.5 * dt * k1v, acc(phi + 0.5 * dt * k1p, dphi + 0.5 * dt * k1v)
    k3p, k3v = dphi + 0.5 * dt * k2v, acc(phi + 0.5 * dt * k2p, dphi + 0.5 * dt * k2v)
    k4p, k4v = dphi + dt * k3v, acc(phi + dt * k3p, dphi + dt * k3v)
    state[ROLL_MODEL] = phi + dt / 6.0 * (k1p + 2 * k2p + 2 * k3p + k4p)
    state[ROLL_RATE_MODEL] = dphi + dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)


class _Blend:
    """Shared parts: state, time keeping, bias option."""

    def __init__(self, gain: float, estimate_bias: bool, bias_gain: float | None):
        if not (math.isfinite(gain) and gain > 0):
            raise InputError(f"observer gain must be positive, got {gain!r}")
        self.gain = float(gain)
        self.bias_gain = (
            (0.25 * gain * gain if bias_gain is None else float(bias_gain)) if estimate_bias else 0.0
        )
        self.state = np.zeros(N_OBS)
        self.t_last: float | None = None
        self.roll_rate = 0.0

    def _dt(self, t: float) -> float:
        if self.t_last is None:
            self.t_last = t
            return 0.0
        dt = t - self.t_last
        if not dt > 0:
            raise InputError(f"time must increase: {t} after {self.t_last}")
        self.t_last = t
        return min(dt, 0.5)  # a long gap: do not integrate across it

    @property
    def roll(self) -> float:
        """Current roll estimate [rad]."""
        return float(self.state[ROLL_HAT])

    @property
    def gyro_bias(self) -> float:
        """Current roll-rate gyro bias estimate [rad/s] (zero without bias estimation)."""
        return float(self.state[BIAS_HAT])


class KinematicObserver(_Blend):
    """Kinematic fusion of roll-rate gyro and tilt sensor, Rajamani (4)-(5).

    Parameters
    ----------
    gain : float
        k of (4) [1/s]: crossover between gyro and tilt sensor.
    estimate_bias : bool
        Learn the gyro bias (ours); False is the paper's form.
    bias_gain : float, optional
        Gain of the bias integrator [1/s^2]; default k^2/4 (critically damped).
    """

    name = "kinematic"

    def __init__(self, gain: float = 0.5, estimate_bias: bool = True, bias_gain: float | None = None):
        super().__init__(gain, estimate_bias, bias_gain)

    def step(self, t: float, z: np.ndarray, bank: float = 0.0) -> None:
        """Take one sample.

        Parameters
        ----------
        t : float
            Time [s].
        z : numpy.ndarray
            Measurement vector (``signals.MEAS_NAMES`` order).
        bank : float
            Known road bank [rad]: the tilt sensor reads roll + bank; 0 when unknown.
        """
        first = self.t_last is None
        dt = self._dt(t)
        tilt = z[S.TILT] - bank
        if first and not math.isnan(tilt):
            self.state[ROLL_HAT] = tilt  # start from the tilt sensor
        self.roll_rate = blend_step(self.state, dt, z[S.ROLL_RATE], tilt, self.gain, self.bias_gain)


class DynamicObserver(_Blend):
    """Nonlinear dynamic roll observer on lateral acceleration and roll-rate gyro, Rajamani (16)-(17).

    Parameters
    ----------
    params : RollPlaneParams
        Roll-plane model of the vehicle (from the vehicle, or Table I).
    gain : float
        k of (16) [1/s].
    estimate_bias : bool
        Learn the gyro bias (ours); False is the paper's form.
    bias_gain : float, optional
        Gain of the bias integrator [1/s^2]; default k^2/4.
    body_accelerometer : bool
        The accelerometer is on the body and reads g sin(roll) too (our sensor model):
        remove it with the current roll estimate before driving (17). False for an
        accelerometer on the unsprung mass, as in the paper.
    cg_height : float, optional
        h_R to use instead of the parameters' (the online CG-height estimate).
    """

    name = "dynamic"

    def __init__(
        self,
        params: RollPlaneParams,
        gain: float = 1.0,
        estimate_bias: bool = True,
        bias_gain: float | None = None,
        body_accelerometer: bool = True,
        cg_height: float | None = None,
    ):
        super().__init__(gain, estimate_bias, bias_gain)
        self.params = params
        self.body_accelerometer = body_accelerometer
        self.cg_height = params.cg_height if cg_height is None else float(cg_height)
        self.lateral_acceleration = 0.0

    def step(self, t: float, z: np.ndarray, bank: float = 0.0) -> None:
        """Take one sample.

        Parameters
        ----------
        t : float
            Time [s].
        z : numpy.ndarray
            Measurement vector (``signals.MEAS_NAMES`` order).
        bank : float
            Known road bank [rad]; 0 when unknown (then a bank looks like lateral
            acceleration: the thesis's Case IV failure).
        """
        dt = self._dt(t)
        a = z[S.AY]
        g_normal = GRAVITY * math.cos(bank)
        if not math.isnan(a):
            # the road-plane lateral specific force a_y - g_y that drives (17)
            if self.body_accelerometer:
                phi = self.state[ROLL_HAT]
                a = (a - g_normal * math.sin(phi)) / math.cos(phi)
            self.lateral_acceleration = a
        p = self.params
        if dt > 0:
            c_roll = 0.5 * p.damping * p.spring_spacing**2
            roll_plane_step(
                self.state,
                dt,
                self.lateral_acceleration,
                p.mass,
                p.roll_inertia,
                self.cg_height,
                p.roll_stiffness,
                c_roll,
                g_normal,
                p.weight_arm,
            )
        self.roll_rate = blend_step(
            self.state, dt, z[S.ROLL_RATE], self.state[ROLL_MODEL], self.gain, self.bias_gain
        )


class GyroIntegrator(_Blend):
    """Pure integration of the roll-rate gyro: the baseline that drifts with a bias.

    Parameters
    ----------
    start : float
        Initial roll [rad].
    """

    name = "integrator"

    def __init__(self, start: float = 0.0):
        super().__init__(1.0, False, None)
        self.state[ROLL_HAT] = start

    def step(self, t: float, z: np.ndarray, bank: float = 0.0) -> None:
        """Take one sample.

        Parameters
        ----------
        t : float
            Time [s].
        z : numpy.ndarray
            Measurement vector.
        bank : float
            Unused (the integrator sees roll rate only).
        """
        dt = self._dt(t)
        rate = z[S.ROLL_RATE]
        if not math.isnan(rate):
            self.state[ROLL_HAT] += rate * dt
            self.roll_rate = rate
