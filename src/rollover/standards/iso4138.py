"""ISO 4138 steady-state circular driving, constant-radius method.

The driver holds a circle of constant radius (default 40 m) at a ladder of speeds, each
held until steady; at each speed the steady handwheel angle, lateral acceleration, roll
angle and sideslip are averaged over the last second. From them:

- understeer gradient [deg/g]: the slope of the mean front road-wheel angle against the
  lateral acceleration [g] (constant radius: the Ackermann angle is constant), fitted over
  the linear range (at most 0.4 g);
- roll gradient [deg/g]: the slope of the roll angle against the lateral acceleration over
  the same range;
- lateral acceleration limit [g]: the highest steady lateral acceleration at which the
  driver still holds the radius (lateral error under 0.5 m, speed within 2 % of target).

Each speed is an independent run (a task).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control.path_following import DriverSettings, PathFollower, circle_path
from ..errors import InputError
from ..maneuvers.standard import straight
from ..sim.simulate import simulate
from ..units import GRAVITY, KMH
from .tasks import run_tasks

RADIUS = 40.0  # m
ACCELERATIONS_G = tuple(round(0.05 * k, 2) for k in range(1, 21))  # targets 0.05 ... 1.0 g
LINEAR_RANGE_G = 0.4
SETTLE = 7.0  # s per speed
HOLD_ERROR = 0.5  # m
HOLD_SPEED = 0.02


def circle_point(vehicle, radius: float, target_g: float, dt: float = 1e-3) -> dict:
    """One steady state on the circle at the speed for ``target_g``.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    radius : float
        Circle radius [m].
    target_g : float
        Lateral acceleration the speed is chosen for, v^2 / R [g].
    dt : float
        Integration step [s].

    Returns
    -------
    dict
        ``target_ay_g``, ``speed_kmh``, ``ay_g``, ``road_wheel_deg``, ``handwheel_deg``,
        ``roll_deg``, ``sideslip_deg``, ``lateral_error_m``, ``held``.
    """
    speed = math.sqrt(target_g * GRAVITY * radius)
    turns = SETTLE * speed / (2 * math.pi * radius) + 0.5
    settings = DriverSettings(preview_time=0.6, lead_time=0.25, reaction_delay=0.0)  # steady: no hurry
    driver = PathFollower(vehicle, circle_path(radius, turns), speed, settings)
    run = simulate(
        vehicle, straight(SETTLE, speed_hold=False), speed, dt=dt, controller=driver, record_every=10
    )
    tab = run.table
    last = tab[tab["t"] >= tab["t"].iloc[-1] - 1.0]
    err = np.abs(driver.log["lateral_error"][-100:]).max()
    v = float(np.hypot(last["vx_road"], last["vy_road"]).mean())
    held = run.stopped is None and err < HOLD_ERROR and abs(v / speed - 1) < HOLD_SPEED
    return {
        "target_ay_g": float(target_g),
        "speed_kmh": v / KMH,
        "ay_g": float(last["ay"].mean() / GRAVITY),
        "road_wheel_deg": float(np.degrees(last["steer"].mean())),
        "handwheel_deg": float(np.degrees(last["handwheel"].mean())),
        "roll_deg": float(np.degrees(last["roll"].mean())),
        "sideslip_deg": float(np.degrees(np.arctan2(last["vy"], last["vx"]).mean())),
        "lateral_error_m": float(err),
        "held": bool(held),
    }


@dataclass
class Iso4138Result:
    """ISO 4138 on one vehicle.

    Attributes
    ----------
    vehicle : str
    radius : float
        [m]
    points : list of dict
        One steady state a speed.
    """

    vehicle: str
    radius: float
    points: list

    def _linear(self):
        pts = [p for p in self.points if p["held"] and p["ay_g"] <= LINEAR_RANGE_G + 1e-9]
        if len(pts) < 2:
            raise InputError("fewer than two steady points in the linear range")
        ay = np.array([p["ay_g"] for p in pts])
        return ay, pts

    @property
    def understeer_gradient(self) -> float:
        """Understeer gradient [deg/g] (road-wheel angle per lateral acceleration)."""
        ay, pts = self._linear()
        return float(np.polyfit(ay, [p["road_wheel_deg"] for p in pts], 1)[0])

    @property
    def roll_gradient(self) -> float:
        """Roll gradient [deg/g]."""
        ay, pts = self._linear()
        return float(np.polyfit(ay, [p["roll_deg"] for p in pts], 1)[0])

    @property
    def lateral_acceleration_limit(self) -> float:
        """The highest steady lateral acceleration the radius was held at [g]."""
        held = [p["ay_g"] for p in self.points if p["held"]]
        return max(held) if held else float("nan")

    def as_dict(self) -> dict:
        """JSON-ready summary.

        Returns
        -------
        dict
        """
        return {
            "procedure": "iso4138",
            "vehicle": self.vehicle,
            "radius_m": self.radius,
            "understeer_gradient_deg_g": self.understeer_gradient,
            "roll_gradient_deg_g": self.roll_gradient,
            "lateral_acceleration_limit_g": self.lateral_acceleration_limit,
            "linear_range_g": LINEAR_RANGE_G,
            "verdict": self.verdict(),
            "points": self.points,
        }

    def verdict(self) -> str:
        """One line with the numbers.

        Returns
        -------
        str
        """
        k = self.understeer_gradient
        kind = "understeer" if k > 0.05 else ("oversteer" if k < -0.05 else "near neutral steer")
        return (
            f"{kind}: understeer gradient {k:.2f} deg/g, roll gradient {self.roll_gradient:.2f} deg/g, "
            f"lateral acceleration limit {self.lateral_acceleration_limit:.2f} g on R = {self.radius:g} m"
        )


def run(
    vehicle, *, runner=run_tasks, radius: float = RADIUS, accelerations_g=ACCELERATIONS_G, dt: float = 1e-3
):
    """ISO 4138, constant radius.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    runner : callable
        Task runner.
    radius : float
        Circle radius [m].
    accelerations_g : sequence of float
        The speeds, as the lateral accelerations v^2/R they aim at [g].
    dt : float
        Integration step [s].

    Returns
    -------
    Iso4138Result
    """
    if not (math.isfinite(radius) and radius >= 10.0):
        raise InputError(f"the radius must be at least 10 m, got {radius!r}")
    points = runner(circle_point, [(vehicle, float(radius), float(a), dt) for a in accelerations_g])
    return Iso4138Result(vehicle.name, float(radius), points)
