"""The settings of electronic stability control (``rollover.control.esc``): one validated record.

Every threshold, gain and time constant of the ESC is a field of :class:`EscSettings`, with
its unit; the defaults are argued in the record's docstring (and in docs/control.md), from
first principles and the project's own sensor and actuator defaults (no source of a
production ESC's calibration was at hand). The record loads from a mapping or from the
``[esc]`` table of a TOML file, unknown keys refused in one line that names them::

    [esc]
    yaw_rate_threshold = 0.05
    side_slip_limit = 0.087
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from pydantic import Field

from ..config import ConfigModel, validate
from ..errors import InputError
from ..units import KMH


class EscSettingsError(InputError):
    """Invalid ESC settings (a ``ValueError``: bad input)."""


@dataclass(frozen=True)
class EscSettings:
    """Thresholds, gains and time constants of :class:`rollover.control.esc.Esc`.

    Parameters
    ----------
    speed_floor : float
        Speed below which the ESC does nothing [m/s]: 10 km/h. FMVSS 126 asks for ESC over
        the full speed range except at low speed and in reverse (S5.1; the regulation's own
        low-speed figure was not checked against its text here, so the floor is set lower than
        any a reader would expect there); below 10 km/h a car hardly spins on a road, and the
        wheel-speed reading that is the speed here is least accurate.
    nominal_friction : float
        The friction the yaw-rate reference assumes before the car shows more: 0.85, a dry
        road's. The reference is bounded by the grip, ``|r_ref| <= mu g / v``, with
        ``mu = max(nominal_friction, peak |a_y| / g)``; the bound must not bite on a dry road
        before the lateral acceleration has built up (at a turn-in the yaw rate leads
        ``a_y / v`` by ``v d(beta)/dt``), which a low nominal value would read as oversteer;
        above the car's own limit it asks a yaw rate the tires cannot give, an understeer
        intervention where no driver could do better.
    grip_memory : float
        Time constant [s] over which the peak lateral acceleration the car showed decays back
        to the nominal grip: 3 s, a few maneuvers on the same road surface.
    yaw_rate_threshold : float
        Fixed part of the yaw-rate error that engages the ESC [rad/s]: 3 deg/s. The yaw-rate
        gyro's bias is up to 1 deg/s (the design notes' sensor defaults; nothing here
        estimates it) and its white noise 0.2 deg/s RMS, 0.1 deg/s after the error's filter:
        a peak of four sigmas and the largest bias stay below 1.5 deg/s; the fixed part is
        twice that, because where the reference is small (a steering reversal crosses zero)
        the proportional part below vanishes while the car's own error does not (the
        reference's rate term, ``delay_uncertainty``, covers the delay, not the level).
    yaw_rate_threshold_share : float
        Part of the engaging error proportional to |r_ref|: 0.2. The
        reference is the linear single-track model at the static loads; the car's own
        response departs from it with the lateral acceleration (the tires' force saturates
        with slip and with the load transferred to the outer wheels) and in transients (its
        second-order response about the reference's first-order lag); a mismatched truth
        (mass, CG height, cornering stiffness, the road's friction drawn: ``rollover.physics.mismatch``,
        +-15 % on the cornering stiffness) moves the gain by several percent more, and the
        speed estimate's error (below) enters in proportion. With 20 % hard but safe driving
        (lane changes, slaloms and braked curves up to about 0.6 g, nominal and mismatched
        truths, at levels and speeds the battery does not have: the development check named in
        docs/batteries/preregistration.md) engaged nothing; a spin (the yaw rate far beyond the
        reference) is many times the band.
    delay_uncertainty : float
        Part of the engaging error proportional to the reference's rate of change [s]: 50 ms,
        how far the car's yaw rate may lag the reference's first-order delay (the linear
        model's, 0.12-0.16 s at 70-80 km/h on the presets). The linear model leaves out the
        roll mode, the tires' relaxation (some 0.5 m of rolling: 25 ms at 20 m/s) and the
        suspension's lateral compliance, and a mismatched truth's cornering stiffness (+-15 %)
        moves the delay by some 15 ms; at a brisk reversal (60-70 deg/s^2 of yaw
        acceleration) 50 ms are 3 deg/s. Where the steer stands still (a dwell, the end of
        a steering program: what FMVSS 126 measures) the term vanishes.
    slip_rate_gate : float
        Rate at which the side slip must grow in the spin's sense for a yaw-rate error in the
        sense of the rotation (faster than asked) to engage the ESC [rad/s]: 4 deg/s. A car
        braked in a curve tightens its line (the load moved to the front axle; in this truth,
        which has no ABS, a locked inner rear too): its yaw rate rises 50-80 % above the
        steer's on a stable slip, which grows by a degree a second at most; a car whose rear
        lets go builds its slip at 8-10 deg/s from the start (the sine with dwell's first
        half-wave on the presets and the CommonRoad vehicles), and a lane change at 0.6 g
        turns in at 3-4 deg/s with its yaw rate on the reference.
    ungated_error_factor : float
        A yaw-rate error beyond this many bands engages whatever the slip does: 2 (a yaw rate
        that carries on after the steer is back at zero, the sine with dwell's failure,
        is many bands).
    exit_fraction : float
        The ESC lets go when the error is below this fraction of the engaging band (and the
        side slip is within its limit): 0.5, the hysteresis that keeps it from chattering
        on a noisy error at the threshold.
    kinematic_speed_yaw_rate : float
        Yaw rate above which the turn's kinematic speed ``a_y / r`` (gravity's share of
        ``a_y`` out) may raise the speed estimate above the wheel-speed reading [rad/s]:
        5 deg/s (below, ``a_y / r`` is the ratio of two small, noisy numbers). The reading is
        the mean of the four wheel speeds; the truth has no ABS, so a braked wheel can lock
        (an inner rear in a braked curve does) and the mean then under-reads by up to a
        quarter, which reads as oversteer. In a quasi-steady turn ``a_y = v (r + dbeta/dt)``
        gives the speed to the slip's rate (a few percent); in a spin ``a_y / r`` is below
        the speed and the reading stands. The kinematic speed never raises the estimate
        above its last value (it stops a locked wheel's fall, it does not invent speed).
    kinematic_speed_filter : float
        Low-pass time constant of the kinematic speed [s]: 0.3 s (a steering transient's
        ``dbeta/dt`` averages out, a locked wheel lasts).
    error_filter : float
        Time constant of the first-order low-pass on the yaw-rate error [s]: 20 ms, two
        samples at 100 Hz (halves the gyro's white noise), short against the yaw mode.
    side_slip_limit : float
        Side slip beyond the bicycle model's that engages the ESC [rad]: 5 deg. The bicycle
        model's slip at the measured yaw rate and lateral acceleration is what a car whose
        rear tires still grip shows (kinematic plus the linear rear slip angle); 5 deg more
        means the rear axle runs beyond its tire's peak (a car tire peaks at 4-8 deg of slip),
        where the car does not come back by itself. Measured against the model, not zero:
        at low speed in a tight turn the kinematic slip ``b r / v`` is large and harmless.
    side_slip_leak : float
        Time constant [s] with which the integrated side slip is pulled toward the bicycle
        model's: 1 s. The kinematic integration ``dv_y/dt = a_y - g sin(phi) - r v`` drifts
        with the sensors' biases (up to 0.1 m/s^2 and 1 deg/s: 0.02 rad/s at 80 km/h), which
        the leak bounds to about 1.3 deg; a spin builds its slip in a few tenths of a
        second, which the integration follows (75 % of it over 0.3 s).
    response_time : float
        Time [s] in which the yaw moment asked for would close the yaw-rate error on its own:
        the proportional gain is ``I_z / response_time``; 0.1 s, about the yaw mode's own time
        constant at highway speed, so the controller is as fast as the car and no faster than
        its brakes (30 ms lag, 10 kN m/s).
    derivative_time : float
        Derivative time of the yaw-rate error [s]: 30 ms, the brake hydraulics' time constant
        (the phase lead makes up for the actuator's lag).
    side_slip_time : float
        The side slip beyond the limit is asked to go in this time [s], as an extra yaw-rate
        error of ``excess / side_slip_time``: 0.5 s.
    max_torque : float
        Largest brake torque the ESC asks of a wheel [N m]: 3000, the hydraulics' limit
        (``rollover.physics.actuators.BrakeHydraulics``).
    friction_cap : bool
        Also cap a wheel's torque at what its tire can transmit, ``mu F_z r`` (``mu`` the grip
        above, ``F_z`` the static load plus the lateral load transfer the measured ``a_y``
        gives): a brake beyond it locks the wheel, which then steers no more and spoils the
        speed reading (the mean wheel speed). On by default.
    engine_limit : float
        Engine torque cap while the ESC corrects an oversteer or a side slip [N m]: 0 (a
        drive torque on the driven wheels takes grip the tires need laterally).
    """

    speed_floor: float = 10.0 * KMH
    nominal_friction: float = 0.85
    grip_memory: float = 3.0
    yaw_rate_threshold: float = math.radians(3.0)
    yaw_rate_threshold_share: float = 0.2
    delay_uncertainty: float = 0.05
    slip_rate_gate: float = math.radians(4.0)
    ungated_error_factor: float = 2.0
    exit_fraction: float = 0.5
    kinematic_speed_yaw_rate: float = math.radians(5.0)
    kinematic_speed_filter: float = 0.3
    error_filter: float = 0.02
    side_slip_limit: float = math.radians(5.0)
    side_slip_leak: float = 1.0
    response_time: float = 0.1
    derivative_time: float = 0.03
    side_slip_time: float = 0.5
    max_torque: float = 3000.0
    friction_cap: bool = True
    engine_limit: float = 0.0

    def __post_init__(self) -> None:
        validate(_EscSchema, asdict(self), "", EscSettingsError, "esc")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "") -> EscSettings:
        """Settings from a mapping (the ``[esc]`` table), absent keys at their defaults.

        Parameters
        ----------
        data : Mapping
            Field name to value.
        source : str, optional
            The file named first in a message.

        Returns
        -------
        EscSettings

        Raises
        ------
        EscSettingsError
            An unknown key or a bad value, in one line.
        """
        if not isinstance(data, Mapping):
            raise EscSettingsError(f"{source + ': ' if source else ''}[esc] must be a table, got {data!r}")
        validate(_EscSchema, {**asdict(cls()), **dict(data)}, source, EscSettingsError, "esc")
        return cls(**dict(data))

    @classmethod
    def from_toml(cls, path: str | Path) -> EscSettings:
        """Settings from the ``[esc]`` table of a TOML file (the defaults without one).

        Parameters
        ----------
        path : str or Path
            The file.

        Returns
        -------
        EscSettings

        Raises
        ------
        EscSettingsError
            An unreadable file, an unknown key or a bad value, in one line naming the file.
        """
        try:
            with open(path, "rb") as fh:
                data = tomllib.load(fh)
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise EscSettingsError(f"{path}: {exc}") from None
        return cls.from_dict(data.get("esc", {}), str(path))

    def to_dict(self) -> dict[str, Any]:
        """The settings as a TOML table (``from_dict`` reads it back).

        Returns
        -------
        dict
        """
        return asdict(self)


def _positive(hi: float) -> Any:
    return Field(gt=0.0, le=hi)


class _EscSchema(ConfigModel):
    """The schema of :class:`EscSettings` (``[esc]``)."""

    speed_floor: float = Field(ge=0.0, le=50.0)
    nominal_friction: float = _positive(2.0)
    grip_memory: float = _positive(600.0)
    yaw_rate_threshold: float = _positive(1.0)
    yaw_rate_threshold_share: float = Field(ge=0.0, le=1.0)
    delay_uncertainty: float = Field(ge=0.0, le=1.0)
    slip_rate_gate: float = Field(ge=0.0, le=10.0)
    ungated_error_factor: float = Field(ge=1.0, le=100.0)
    exit_fraction: float = Field(ge=0.0, lt=1.0)
    kinematic_speed_yaw_rate: float = _positive(10.0)
    kinematic_speed_filter: float = _positive(10.0)
    error_filter: float = Field(ge=0.0, le=1.0)
    side_slip_limit: float = _positive(1.0)
    side_slip_leak: float = _positive(60.0)
    response_time: float = _positive(10.0)
    derivative_time: float = Field(ge=0.0, le=1.0)
    side_slip_time: float = _positive(10.0)
    max_torque: float = _positive(1e5)
    friction_cap: bool
    engine_limit: float = Field(ge=0.0, le=1e5)
