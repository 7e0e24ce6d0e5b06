"""CommonRoad's multibody model read in our axes: its state slots, its initial state, its tire
loads and a run's table.

The slots are those of ``vehiclemodels.vehicle_dynamics_mb``'s 29 states that the truth
reads or sets, in CommonRoad's SAE axes (x forward, y right, z down); :func:`truth_table`
turns a run's states into our ISO 8855 axes (the conventions: :mod:`rollover.sim.commonroad`),
with the body-frame IMU signals, the four tire normal loads and the LTR. The run itself is
:func:`rollover.sim.commonroad.simulate_commonroad`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..maneuvers.record import Maneuver, handwheel_at
from ..physics.indices import load_transfer_ratio

N_STATES = 29
# the slots of vehicle_dynamics_mb's state this module reads or sets (CommonRoad's SAE axes)
STEER = 2  # front road-wheel angle, positive right [rad]
VX = 3  # sprung-mass longitudinal speed [m/s]
YAW_RATE = 5  # positive turning right [rad/s]
ROLL = 6  # sprung-mass roll, positive right side down [rad]
ROLL_RATE = 7  # [rad/s]
PITCH = 8  # [rad]
VY = 10  # sprung-mass lateral speed, positive right [m/s]
VZ = 12  # sprung-mass vertical speed, positive down [m/s]
ROLL_FRONT = 13  # front unsprung mass roll [rad]
Z_FRONT = 16  # front unsprung mass vertical position, positive down [m]
ROLL_REAR = 18  # rear unsprung mass roll [rad]
Z_REAR = 21  # rear unsprung mass vertical position, positive down [m]
WHEEL_SPEED_FL, WHEEL_SPEED_FR, WHEEL_SPEED_RL, WHEEL_SPEED_RR = 23, 24, 25, 26  # [rad/s]
GRAVITY_CR = 9.81  # m/s^2: CommonRoad's gravity (vehicle_dynamics_mb hard-codes it)


def initial_state(p, speed: float) -> np.ndarray:
    """CommonRoad's own initial state (``init_mb``): straight ahead at ``speed``, at rest on its
    springs.

    Parameters
    ----------
    p : VehicleParameters
        The vehicle.
    speed : float
        Speed [m/s].

    Returns
    -------
    numpy.ndarray
        (29,)
    """
    from vehiclemodels.init_mb import init_mb

    return np.asarray(init_mb([0.0, 0.0, 0.0, float(speed), 0.0, 0.0, 0.0], p), dtype=float)


def normal_loads(states: np.ndarray, p) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The four tires' normal loads of the multibody model (negative when a wheel would lift).

    The tire is a linear spring between its unsprung mass and the road: load = (axle
    deflection + the wheel's share of the axle roll) x ``K_zt``.

    Parameters
    ----------
    states : numpy.ndarray
        (29,) or (29, n) states.
    p : VehicleParameters
        The vehicle.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, numpy.ndarray, numpy.ndarray)
        Front left, front right, rear left, rear right [N].
    """
    x = np.asarray(states, dtype=float)
    out = []
    for z, roll, track in ((x[Z_FRONT], x[ROLL_FRONT], p.T_f), (x[Z_REAR], x[ROLL_REAR], p.T_r)):
        deflection = z + p.R_w * (np.cos(roll) - 1.0)
        side = 0.5 * track * np.sin(roll)  # positive roll (right side down) unloads the left tire
        out.append(p.K_zt * (deflection - side))
        out.append(p.K_zt * (deflection + side))
    fl, fr, rl, rr = out
    return fl, fr, rl, rr


def side_margins(x: np.ndarray, p) -> tuple[float, float]:
    """The larger normal load of each side: a side is off the road when its margin is <= 0.

    Parameters
    ----------
    x : numpy.ndarray
        (29,) state.
    p : VehicleParameters
        The vehicle.

    Returns
    -------
    (float, float)
        The left and the right side's margin [N].
    """
    fl, fr, rl, rr = normal_loads(x, p)
    return float(max(fl, rl)), float(max(fr, rr))


def truth_table(t, y, p, maneuver: Maneuver, ratio: float, t_switch: float, mb) -> pd.DataFrame:
    """The run's samples in our axes, with the body-frame IMU signals and the loads.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times [s]; an event time may repeat a grid time (one sample is kept).
    y : numpy.ndarray
        (29, n) states at those times.
    p : VehicleParameters
        The vehicle.
    maneuver : Maneuver
        The driver program (handwheel positive left).
    ratio : float
        Steering ratio from handwheel to road wheel.
    t_switch : float
        Time the countersteer fired [s] (``NEVER`` when it did not).
    mb : callable
        CommonRoad's ``vehicle_dynamics_mb``.

    Returns
    -------
    pandas.DataFrame
        The columns of :attr:`rollover.sim.commonroad.CommonRoadRun.table`.
    """
    # one sample per grid time (an event time may repeat a grid time)
    t, keep = np.unique(np.round(t, 9), return_index=True)
    y = y[:, keep]
    handwheel = np.array([handwheel_at(ti, t_switch, maneuver.steer, maneuver.steer_after) for ti in t])
    # the sprung mass's specific force: horizontal lateral (SAE) and vertical (up), from the rhs
    lateral_sae = np.empty(len(t))
    vertical_up = np.empty(len(t))
    with np.errstate(all="ignore"):
        for k in range(len(t)):
            xs = y[:, k].copy()
            xs[STEER] = -handwheel[k] / ratio
            f = mb(xs, [0.0, 0.0], p)
            lateral_sae[k] = f[VY] + xs[YAW_RATE] * xs[VX]  # dv_y/dt + r v_x = sum of Y / m_s
            vertical_up[k] = GRAVITY_CR - f[VZ]  # dv_z/dt = g - sum of Z / m_s (z down)
    roll = y[ROLL]
    pitch = y[PITCH]
    ay = -lateral_sae  # ISO: y left
    # an accelerometer on the body reads the specific force along the rolled body y axis
    ay_body = ay * np.cos(roll) + vertical_up * np.sin(roll)
    yaw_rate = -y[YAW_RATE]
    fl, fr, rl, rr = normal_loads(y, p)
    left = np.maximum(fl, 0.0) + np.maximum(rl, 0.0)
    right = np.maximum(fr, 0.0) + np.maximum(rr, 0.0)
    return pd.DataFrame(
        {
            "t": t,
            "handwheel": handwheel,
            "steer": handwheel / ratio,
            "vx": y[VX],
            "vy": -y[VY],
            "yaw_rate": yaw_rate,
            "roll": roll,
            "roll_rate": y[ROLL_RATE],
            "pitch": -pitch,
            "ay": ay,
            "ay_body": ay_body,
            # body-frame gyros: the yaw rate turned by the roll (pitch coupling left out: under 2 deg)
            "yaw_rate_body": yaw_rate * np.cos(roll),
            "roll_rate_body": y[ROLL_RATE],
            "wheel_speed_fl": _held_off_the_road(y[WHEEL_SPEED_FL], fl),
            "wheel_speed_fr": _held_off_the_road(y[WHEEL_SPEED_FR], fr),
            "wheel_speed_rr": _held_off_the_road(y[WHEEL_SPEED_RR], rr),
            "wheel_speed_rl": _held_off_the_road(y[WHEEL_SPEED_RL], rl),
            "fz_fl": fl,
            "fz_fr": fr,
            "fz_rr": rr,
            "fz_rl": rl,
            "ltr": load_transfer_ratio(left, right),
        }
    )


def _held_off_the_road(wheel_speed: np.ndarray, load: np.ndarray) -> np.ndarray:
    """A wheel's speed, held at its last value while its normal load is zero or negative.

    On a negative load the model's tire force changes sign and spins the wheel up (several
    m/s of surface speed in a tenth of a second); a real wheel in the air, unbraked and
    undriven, spins on at its speed. The wheel-speed sensor reads the held value.
    """
    out = np.asarray(wheel_speed, dtype=float).copy()
    for k in range(1, len(out)):
        if load[k] <= 0.0:
            out[k] = out[k - 1]
    return out
