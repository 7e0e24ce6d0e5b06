"""The IMU's mounting: its rotation (and the accelerometer's lever arm) into ISO 8855.

A signal map may feed the raw three-axis IMU, in the sensor's own frame, to
:data:`IMU_COLUMNS` (``imu_ax``, ``imu_ay``, ``imu_az`` [m/s^2], ``imu_roll_rate``,
``imu_pitch_rate``, ``imu_yaw_rate`` [rad/s] after the unit and the ``[frame]`` flip), and
say how the sensor sits in a ``[mounting]`` table::

    [mounting]
    rotation_deg = [roll, pitch, yaw]   # the sensor frame is the body's turned by yaw about z,
                                        # then roll about x, then pitch about y
    lever_arm_m = [x, y, z]             # where the accelerometer is, from the CG (ISO 8855)
    # or, instead of rotation_deg:
    calibrate = true                    # from the log: gravity in its first still second (roll,
                                        # pitch), the first straight speed change (yaw)

The body-frame readings are ``v_body = Rz(yaw) Rx(roll) Ry(pitch) v_sensor`` (with yaw 0
the convention of :class:`rollover.physics.sensors.ImuMounting`); the accelerometer's reading is
moved to the CG, ``a_cg = a - w' x r - w x (w x r)`` with ``w'`` the backward difference of
the body rates. The result feeds ``meas_ay``, ``meas_roll_rate`` and ``meas_yaw_rate``.
Calibration assumes a level road while still and a straight run while the speed changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Annotated, Any

import numpy as np
import pandas as pd
from pydantic import Field, model_validator

from ...config import ConfigModel, validate
from ...units import GRAVITY
from ..logs import LogError

IMU_ACCEL = ("imu_ax", "imu_ay", "imu_az")
IMU_GYRO = ("imu_roll_rate", "imu_pitch_rate", "imu_yaw_rate")
IMU_COLUMNS = IMU_ACCEL + IMU_GYRO
IMU_YZ_RAW = ("imu_ay", "imu_az", "imu_pitch_rate", "imu_yaw_rate")  # flipped by frame = "frd"
STILL_S = 1.0  # s of stillness the calibration needs
CALIBRATION_WINDOW_S = 120.0  # s of log searched for the still and the straight segments


def rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Body <- sensor rotation ``Rz(yaw) Rx(roll) Ry(pitch)``.

    Parameters
    ----------
    roll, pitch, yaw : float
        Mounting angles [rad].

    Returns
    -------
    numpy.ndarray
        3 x 3.
    """
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    return rz @ rx @ ry


def angles(rot: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) [rad] of a body <- sensor rotation (the inverse of :func:`rotation`).

    Parameters
    ----------
    rot : numpy.ndarray
        3 x 3.

    Returns
    -------
    tuple of float
    """
    roll = math.asin(max(-1.0, min(1.0, rot[2, 1])))
    pitch = math.atan2(-rot[2, 0], rot[2, 2])
    yaw = math.atan2(-rot[0, 1], rot[1, 1])
    return roll, pitch, yaw


def _vector(limit: float, default: list[float] | None) -> Any:
    """Three finite numbers within +-``limit``."""
    return Field(
        default,
        min_length=3,
        max_length=3,
        json_schema_extra={"allowed": f"three finite numbers within +-{limit:g}"},
    )


class MountingTable(ConfigModel):
    """The schema of a signal map's ``[mounting]`` table (see the module docstring).

    Parameters
    ----------
    rotation_deg : list of float, optional
        Roll, pitch, yaw of the sensor [deg].
    lever_arm_m : list of float
        The accelerometer's position from the CG [m].
    calibrate : bool
        Find the rotation from the log instead.
    """

    rotation_deg: list[Annotated[float, Field(ge=-180.0, le=180.0)]] | None = _vector(180.0, None)
    lever_arm_m: list[Annotated[float, Field(ge=-10.0, le=10.0)]] = _vector(10.0, [0.0, 0.0, 0.0])
    calibrate: bool = False

    @model_validator(mode="after")
    def _rotation_or_calibrate(self) -> MountingTable:
        if self.calibrate == (self.rotation_deg is not None):
            raise ValueError("takes either rotation_deg or calibrate = true")
        return self


@dataclass
class Mounting:
    """How the IMU sits: the rotation into the body frame and the accelerometer's lever arm.

    Attributes
    ----------
    rot : numpy.ndarray or None
        Body <- sensor rotation; None until calibrated.
    lever_arm : numpy.ndarray
        Accelerometer position from the CG [m], ISO 8855.
    calibrate : bool
        Find ``rot`` from the log.
    report : dict
        The angles used [deg], how they were found, the still and straight segments.
    """

    rot: np.ndarray | None = None
    lever_arm: np.ndarray = field(default_factory=lambda: np.zeros(3))
    calibrate: bool = False
    report: dict = field(default_factory=dict)
    _last: tuple | None = None  # (t, body rates) of the previous sample, for w'

    @classmethod
    def from_dict(cls, data: dict, source: str) -> Mounting:
        """A mounting from the signal map's ``[mounting]`` table.

        Parameters
        ----------
        data : dict
            The table.
        source : str
            Name for messages.

        Returns
        -------
        Mounting
        """
        return cls.from_table(validate(MountingTable, data, source, LogError, table="mounting"))

    @classmethod
    def from_table(cls, table: MountingTable) -> Mounting:
        """A mounting from its validated table.

        Parameters
        ----------
        table : MountingTable
            The table.

        Returns
        -------
        Mounting
        """
        lever = np.array(table.lever_arm_m, dtype=float)
        rot = None
        report: dict = {"source": "calibrated from the log" if table.calibrate else "signal map"}
        if not table.calibrate:
            r, p, y = np.radians(np.array(table.rotation_deg, dtype=float))
            rot = rotation(r, p, y)
            report.update(roll_deg=math.degrees(r), pitch_deg=math.degrees(p), yaw_deg=math.degrees(y))
        report["lever_arm_m"] = [float(v) for v in lever]
        return cls(rot=rot, lever_arm=lever, calibrate=table.calibrate, report=report)

    def find(self, head: pd.DataFrame) -> None:
        """Calibrate the rotation from the log's beginning (``imu_*`` columns, SI, on the clock).

        Parameters
        ----------
        head : pandas.DataFrame
            The first aligned rows (up to :data:`CALIBRATION_WINDOW_S`).

        Raises
        ------
        LogError
            No still second (gravity) in the window.
        """
        t = head["t"].to_numpy(dtype=float)
        acc = head[list(IMU_ACCEL)].to_numpy(dtype=float)
        gyro = head[list(IMU_GYRO)].to_numpy(dtype=float)
        dt = float(np.median(np.diff(t))) if t.size > 1 else 0.01
        n_still = max(int(round(STILL_S / dt)), 2)
        still = np.isfinite(acc).all(axis=1) & np.isfinite(gyro).all(axis=1)
        still &= np.linalg.norm(np.nan_to_num(gyro), axis=1) < 0.02
        still &= np.abs(np.linalg.norm(np.nan_to_num(acc), axis=1) - GRAVITY) < 0.3
        start = _first_run(still, n_still)
        if start is None:
            raise LogError(
                f"cannot calibrate the IMU mounting: no still second in the first {CALIBRATION_WINDOW_S:g} s "
                "(give [mounting] rotation_deg instead)"
            )
        up = acc[start : start + n_still].mean(axis=0)
        z_b = up / np.linalg.norm(up)
        self.report["still_from_s"] = float(t[start])
        # straight speed change: no rotation, a horizontal specific force of 0.5 m/s^2 or more
        horizontal = acc - np.outer(acc @ z_b, z_b)
        straight = np.linalg.norm(np.nan_to_num(gyro), axis=1) < 0.02
        straight &= np.linalg.norm(np.nan_to_num(horizontal), axis=1) > 0.5
        go = _first_run(straight, max(int(round(0.5 / dt)), 2))
        if go is None:
            x_guess = np.array([1.0, 0.0, 0.0])
            x_b = x_guess - (x_guess @ z_b) * z_b
            self.report["yaw_from"] = "none found: the sensor's x axis taken as forward"
        else:
            h = horizontal[go : go + max(int(round(0.5 / dt)), 2)].mean(axis=0)
            sign = 1.0
            if "meas_vx" in head.columns:
                v = head["meas_vx"].to_numpy(dtype=float)
                seg = v[go : go + max(int(round(0.5 / dt)), 2)]
                seg = seg[np.isfinite(seg)]
                if seg.size > 1 and seg[-1] < seg[0]:
                    sign = -1.0  # braking: the force points backwards
            x_b = sign * h
            self.report["yaw_from"] = (
                f"straight {'braking' if sign < 0 else 'acceleration'} from {t[go]:.2f} s"
            )
        x_b = x_b / np.linalg.norm(x_b)
        y_b = np.cross(z_b, x_b)
        self.rot = np.vstack([x_b, y_b, z_b])
        r, p, y = angles(self.rot)
        self.report.update(roll_deg=math.degrees(r), pitch_deg=math.degrees(p), yaw_deg=math.degrees(y))

    def apply(self, chunk: pd.DataFrame) -> pd.DataFrame:
        """The chunk with ``meas_ay``, ``meas_roll_rate``, ``meas_yaw_rate`` from the raw IMU.

        Parameters
        ----------
        chunk : pandas.DataFrame
            Aligned rows with the ``imu_*`` columns.

        Returns
        -------
        pandas.DataFrame
            Without the ``imu_*`` columns.
        """
        t = chunk["t"].to_numpy(dtype=float)
        acc = chunk[list(IMU_ACCEL)].to_numpy(dtype=float) @ self.rot.T
        w = chunk[list(IMU_GYRO)].to_numpy(dtype=float) @ self.rot.T
        r = self.lever_arm
        if np.any(r != 0.0):
            t_prev = np.concatenate([[self._last[0] if self._last else np.nan], t[:-1]])
            w_prev = np.vstack([self._last[1] if self._last else np.full(3, np.nan), w[:-1]])
            with np.errstate(invalid="ignore"):
                w_dot = np.nan_to_num((w - w_prev) / (t - t_prev)[:, None])
            acc = acc - np.cross(w_dot, r) - np.cross(w, np.cross(w, r))
            self._last = (float(t[-1]), w[-1].copy())
        out = chunk.drop(columns=list(IMU_COLUMNS))
        out["meas_ay"] = acc[:, 1]
        out["meas_roll_rate"] = w[:, 0]
        out["meas_yaw_rate"] = w[:, 2]
        return out


def _first_run(mask: np.ndarray, n: int) -> int | None:
    """Start of the first run of ``n`` True values."""
    run = 0
    for i, m in enumerate(mask):
        run = run + 1 if m else 0
        if run >= n:
            return i - n + 1
    return None
