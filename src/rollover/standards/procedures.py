"""Standard test procedures that need a simulation: the 0.3 g reference handwheel angle
(FMVSS 126, NHTSA) and the named maneuvers built with their standards' default amplitudes.

The pure maneuver builders (:mod:`rollover.maneuvers.standard`) take their amplitudes as arguments;
the standards give them as multiples of the handwheel angle that gives 0.3 g in a
slowly-increasing-steer run of the same vehicle (:func:`reference_steer_angle`), which needs
:func:`rollover.sim.simulate.simulate`. This module sits above the simulator for that reason.
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from functools import lru_cache

import numpy as np

from ..maneuvers import standard as M
from ..maneuvers.record import Maneuver, ManeuverError
from ..maneuvers.standard import DEG, KMH
from ..maneuvers.user_table import from_csv
from ..registries import Registry
from ..sim.simulate import simulate
from ..vehicle.record import GRAVITY, vehicle_from_dict

REFERENCE_SPEED = 80 * KMH
REFERENCE_ACCEL = 0.3 * GRAVITY


def reference_steer_angle(
    vehicle, speed: float = REFERENCE_SPEED, rate: float = 13.5 * DEG, dt: float = 1e-3
) -> float:
    """Handwheel angle giving 0.3 g, from slowly-increasing-steer runs (FMVSS 126).

    Runs the swept steer (13.5 deg/s) at ``speed`` to the left and to the right, fits a line
    to handwheel angle against lateral acceleration between 0.1 g and 0.375 g, takes the
    angle at 0.3 g and averages the two sides. As in the standard, the response lags the
    ramp, so the angle is somewhat larger than the steady-state angle for 0.3 g.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    speed : float
        Test speed [m/s].
    rate : float
        Handwheel rate of the ramp [rad/s].
    dt : float
        Integration step [s].

    Returns
    -------
    float
        The reference handwheel angle A [rad], positive.
    """
    return _reference_cached(vehicle.to_toml(), float(speed), float(rate), float(dt))


@lru_cache(maxsize=64)
def _reference_cached(toml_text: str, speed: float, rate: float, dt: float) -> float:
    vehicle = vehicle_from_dict(tomllib.loads(toml_text))
    return float(np.mean([reference_angle_one_side(vehicle, d, speed, rate, dt) for d in ("left", "right")]))


def reference_angle_one_side(
    vehicle, direction: str, speed: float = REFERENCE_SPEED, rate: float = 13.5 * DEG, dt: float = 1e-3
) -> float:
    """The 0.3 g handwheel angle of one slowly-increasing-steer run to one side.

    A line fitted to handwheel angle against lateral acceleration between 0.1 g and
    0.375 g, evaluated at 0.3 g (FMVSS 126 S7.6; NHTSA's fishhook uses the same run).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    direction : {"left", "right"}
        Side of the ramp.
    speed : float
        Test speed [m/s].
    rate : float
        Handwheel rate of the ramp [rad/s].
    dt : float
        Integration step [s].

    Returns
    -------
    float
        The handwheel angle [rad], positive.
    """
    # ramp long enough to pass 0.375 g with margin for an understeering vehicle
    duration = 0.5 + min(max(8.0, 1.5 / rate), 600.0)
    m = M.swept_steer(start=0.5, rate=rate, direction=direction, maximum=rate * (duration - 0.5))
    res = simulate(vehicle, m, speed=speed, duration=duration, dt=dt, record_every=10)
    df = res.table
    ay = np.abs(df["ay"].to_numpy())
    hw = np.abs(df["handwheel"].to_numpy())
    sel = (ay >= 0.1 * GRAVITY) & (ay <= 0.375 * GRAVITY) & (df["t"].to_numpy() > 0.5)
    if sel.sum() < 5:
        raise ManeuverError(
            f"{vehicle.name}: the slowly increasing steer never reached 0.375 g; no reference angle"
        )
    slope, intercept = np.polyfit(ay[sel], hw[sel], 1)
    return float(slope * REFERENCE_ACCEL + intercept)


def _standard_amplitude(amplitude: float | None, multiple: float, vehicle) -> float:
    # the standards' amplitude: a multiple of the 0.3 g reference angle A (a simulation, so
    # only when the user gave none)
    return amplitude if amplitude is not None else multiple * reference_steer_angle(vehicle)


def _rate(rate: float | None) -> dict:
    return {"rate": rate} if rate else {}


def _maximum(amplitude: float | None) -> dict:
    return {"maximum": amplitude} if amplitude is not None else {}


# each builder: (vehicle, speed, amplitude, direction, start, rate, table) -> Maneuver


def _straight(vehicle, speed, amplitude, direction, start, rate, table) -> Maneuver:
    return M.straight()


def _step(vehicle, speed, amplitude, direction, start, rate, table) -> Maneuver:
    return M.step_steer(
        _standard_amplitude(amplitude, 1.0, vehicle), start, **_rate(rate), direction=direction
    )


def _constant(vehicle, speed, amplitude, direction, start, rate, table) -> Maneuver:
    return M.constant_steer(_standard_amplitude(amplitude, 1.0, vehicle), start, direction=direction)


def _ramp(vehicle, speed, amplitude, direction, start, rate, table) -> Maneuver:
    return M.ramp_steer(rate or 50 * DEG, start, direction=direction, **_maximum(amplitude))


def _swept(vehicle, speed, amplitude, direction, start, rate, table) -> Maneuver:
    return M.swept_steer(start, rate or 13.5 * DEG, direction=direction, **_maximum(amplitude))


def _j_turn(vehicle, speed, amplitude, direction, start, rate, table) -> Maneuver:
    return M.j_turn(_standard_amplitude(amplitude, 8.0, vehicle), start, **_rate(rate), direction=direction)


def _sine_with_dwell(vehicle, speed, amplitude, direction, start, rate, table) -> Maneuver:
    return M.sine_with_dwell(_standard_amplitude(amplitude, 5.0, vehicle), start, direction=direction)


def _fishhook(vehicle, speed, amplitude, direction, start, rate, table) -> Maneuver:
    return M.fishhook(_standard_amplitude(amplitude, 6.5, vehicle), start, **_rate(rate), direction=direction)


def _double_lane_change(vehicle, speed, amplitude, direction, start, rate, table) -> Maneuver:
    return M.double_lane_change(vehicle, speed, start, direction=direction)


def _table(vehicle, speed, amplitude, direction, start, rate, table) -> Maneuver:
    if table is None:
        raise ManeuverError("maneuver 'table' needs a CSV file (--table FILE)")
    return from_csv(table, vehicle.steering.ratio)


MANEUVERS: Registry[Callable[..., Maneuver]] = Registry("maneuver", ManeuverError)
"""The named maneuvers (``--maneuver``) by name, in ``rollover.maneuvers.standard.MANEUVER_NAMES``'s order:
``builder(vehicle, speed, amplitude, direction, start, rate, table) -> Maneuver``, the
amplitude None for the standard's default."""
for _name, _builder in zip(
    M.MANEUVER_NAMES,
    (
        _straight,
        _step,
        _constant,
        _ramp,
        _swept,
        _j_turn,
        _sine_with_dwell,
        _fishhook,
        _double_lane_change,
        _table,
    ),
    strict=True,
):
    MANEUVERS.register(_name, _builder)
del _name, _builder


def build(
    name: str,
    vehicle,
    speed: float,
    *,
    amplitude: float | None = None,
    direction: str = "left",
    start: float = 1.0,
    rate: float | None = None,
    table: str | None = None,
) -> Maneuver:
    """Build a named maneuver with the defaults of its standard.

    Parameters
    ----------
    name : str
        A registered maneuver (``MANEUVERS``; the built-in ones are ``M.MANEUVER_NAMES``).
    vehicle : Vehicle
        The vehicle (for the 0.3 g reference angle, ratio and width).
    speed : float
        Entry speed [m/s].
    amplitude : float, optional
        Handwheel amplitude [rad]; default a multiple of the 0.3 g reference angle A:
        6.5 A fishhook, 8 A J-turn, 5 A sine with dwell, 1 A step and constant.
    direction : {"left", "right"}
        Direction of the first steer.
    start : float
        Start of steer [s].
    rate : float, optional
        Handwheel rate [rad/s] for ramp/step/J-turn/fishhook/swept.
    table : str, optional
        CSV path for ``table``.

    Returns
    -------
    Maneuver

    Raises
    ------
    ManeuverError
        For an unknown name (naming the known ones) or ``table`` without a file.
    """
    builder = MANEUVERS[name]
    return builder(vehicle, speed, amplitude, direction, start, rate, table)
