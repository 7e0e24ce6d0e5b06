"""Actuators of the truth model: per-wheel brake hydraulics and a powertrain.

A stability controller does not set a brake torque: it asks for a pressure, which the
hydraulic unit builds up with a lag and at a limited rate. An engine does not deliver a
torque either: the throttle sets a share of the torque the engine can give at its speed,
which arrives with the engine's own lag and is multiplied by the gearbox and the final drive
(less the driveline's losses) on its way to the driven wheels.

Both models are discrete, advanced at the actuator step of the closed loop (a few
milliseconds, :func:`rollover.sim.simulate.simulate`'s ``control_dt``), and write the model's
command vector (``rollover.physics.command``): ``BRAKE`` takes the hydraulics' torques, ``DRIVE`` the
torque at the wheels. The full-car model then splits the drive torque over the driven axle
(``drivetrain.driven_axle`` of the vehicle: front, rear or all-wheel drive) and caps it at
``drivetrain.max_drive_torque``. The 21 states of the full-car model are untouched: the
actuator states (four brake torques, the engine torque, the gear) live here.

Defaults (argued in docs/control.md):

- brake: a first-order build-up with time constant 30 ms, rate-limited to 10 kN m/s per
  wheel (about 400 bar/s at 25 N m/bar, an ESC pump with pre-fill), at most 3 kN m a wheel;
- engine: 300 N m peak over a torque curve from idle to the red line, 150 ms lag;
- six-speed gearbox (3.5 ... 0.65), final drive 3.9, driveline efficiency 0.9, gear chosen
  by engine speed with hysteresis (up above 4000 rpm, down below 1500 rpm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import RolloverError
from . import command as C

RPM = 2.0 * math.pi / 60.0  # rad/s per rev/min
WHEELS = ("fl", "fr", "rr", "rl")


class ActuatorError(RolloverError, ValueError):
    """Invalid actuator parameters."""


@dataclass(frozen=True)
class BrakeHydraulics:
    """One wheel's brake actuator: a first-order pressure build-up with a rate limit.

    The torque T follows the request R as ``dT/dt = clip((R - T) / lag, -rate, rate)``,
    with R clipped to ``[0, max_torque]``.

    Parameters
    ----------
    lag : float
        Time constant of the build-up [s].
    rate : float
        Largest rate of change of the torque [N m/s].
    max_torque : float
        Largest torque a wheel's brake gives [N m].
    """

    lag: float = 0.03
    rate: float = 10000.0
    max_torque: float = 3000.0

    def __post_init__(self) -> None:
        for name in ("lag", "rate", "max_torque"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ActuatorError(f"brake hydraulics: {name} must be a positive number, got {value!r}")

    def step(self, torque: np.ndarray, request: np.ndarray, dt: float) -> np.ndarray:
        """The torques after one step ``dt`` toward the requests.

        Exact for the lag alone (the step of an exponential) and for the rate limit alone
        (a ramp); the step in which one hands over to the other takes the smaller change.

        Parameters
        ----------
        torque : numpy.ndarray
            Torques now [N m].
        request : numpy.ndarray
            Requested torques [N m], held over the step.
        dt : float
            Step [s].

        Returns
        -------
        numpy.ndarray
            The torques at the end of the step.
        """
        target = np.clip(np.asarray(request, dtype=float), 0.0, self.max_torque)
        change = (target - torque) * (1.0 - math.exp(-dt / self.lag))
        limit = self.rate * dt
        return torque + np.clip(change, -limit, limit)


def _default_curve() -> tuple[tuple[float, ...], tuple[float, ...]]:
    speeds = (800.0, 1500.0, 2500.0, 4000.0, 5500.0, 6500.0)  # rpm
    shares = (0.55, 0.8, 1.0, 1.0, 0.9, 0.7)  # of the peak torque
    return speeds, shares


@dataclass(frozen=True)
class Powertrain:
    """Throttle to engine torque to the driven wheels.

    Parameters
    ----------
    peak_torque : float
        Engine's peak torque [N m].
    curve_speeds : tuple of float
        Engine speeds of the full-load curve [rpm], increasing.
    curve_shares : tuple of float
        Full-load torque at those speeds, as shares of the peak.
    lag : float
        Time constant of the engine torque [s].
    gears : tuple of float
        Gearbox ratios, first gear first.
    final_drive : float
        Final-drive (differential) ratio.
    efficiency : float
        Driveline efficiency, engine to wheels.
    upshift_speed, downshift_speed : float
        Engine speeds [rpm] above which the box shifts up and below which it shifts down.
    idle_speed : float
        Engine speed [rpm] the clutch holds the engine at or above (launch).
    """

    peak_torque: float = 300.0
    curve_speeds: tuple = field(default_factory=lambda: _default_curve()[0])
    curve_shares: tuple = field(default_factory=lambda: _default_curve()[1])
    lag: float = 0.15
    gears: tuple = (3.5, 2.1, 1.4, 1.0, 0.8, 0.65)
    final_drive: float = 3.9
    efficiency: float = 0.9
    upshift_speed: float = 4000.0
    downshift_speed: float = 1500.0
    idle_speed: float = 800.0

    def __post_init__(self) -> None:
        for name in ("peak_torque", "lag", "final_drive", "upshift_speed", "downshift_speed", "idle_speed"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ActuatorError(f"powertrain: {name} must be a positive number, got {value!r}")
        if not 0.0 < self.efficiency <= 1.0:
            raise ActuatorError(f"powertrain: efficiency must be in (0, 1], got {self.efficiency!r}")
        if (
            not self.gears
            or any(not (g > 0) for g in self.gears)
            or list(self.gears) != sorted(self.gears)[::-1]
        ):
            raise ActuatorError(f"powertrain: gears must be positive and falling, got {self.gears!r}")
        if len(self.curve_speeds) != len(self.curve_shares) or len(self.curve_speeds) < 2:
            raise ActuatorError("powertrain: the torque curve needs as many shares as speeds, at least two")
        if any(b <= a for a, b in zip(self.curve_speeds, self.curve_speeds[1:], strict=False)):
            raise ActuatorError("powertrain: the torque curve's speeds must increase")
        if self.downshift_speed >= self.upshift_speed:
            raise ActuatorError("powertrain: downshift_speed must be below upshift_speed")

    def full_load_torque(self, engine_speed: float) -> float:
        """The engine's full-load torque at a speed [N m].

        Parameters
        ----------
        engine_speed : float
            Engine speed [rad/s].

        Returns
        -------
        float
            Interpolated on the curve, held at its ends.
        """
        rpm = engine_speed / RPM
        return self.peak_torque * float(np.interp(rpm, self.curve_speeds, self.curve_shares))

    def ratio(self, gear: int) -> float:
        """Overall ratio, engine to wheel, in a gear (1-based).

        Parameters
        ----------
        gear : int
            Gear, 1 for first.

        Returns
        -------
        float
            Gearbox ratio times final drive.
        """
        return self.gears[gear - 1] * self.final_drive

    def select_gear(self, gear: int, wheel_speed: float) -> int:
        """The gear after one look at the speed: up above ``upshift_speed``, down below
        ``downshift_speed``, one gear at a time.

        Parameters
        ----------
        gear : int
            Current gear (1-based).
        wheel_speed : float
            Mean spin rate of the driven wheels [rad/s].

        Returns
        -------
        int
        """
        rpm = wheel_speed * self.ratio(gear) / RPM
        if rpm > self.upshift_speed and gear < len(self.gears):
            return gear + 1
        if rpm < self.downshift_speed and gear > 1:
            return gear - 1
        return gear

    def gear_for(self, wheel_speed: float) -> int:
        """The gear a run starts in: the highest that keeps the engine above the middle of
        the shift band.

        Parameters
        ----------
        wheel_speed : float
            Mean spin rate of the driven wheels [rad/s].

        Returns
        -------
        int
        """
        middle = 0.5 * (self.upshift_speed + self.downshift_speed) * RPM
        usable = [g for g in range(1, len(self.gears) + 1) if wheel_speed * self.ratio(g) >= middle]
        return usable[-1] if usable else 1

    def engine_speed(self, gear: int, wheel_speed: float) -> float:
        """Engine speed [rad/s] with the clutch closed, held at idle below it.

        Parameters
        ----------
        gear : int
            Gear (1-based).
        wheel_speed : float
            Mean spin rate of the driven wheels [rad/s].

        Returns
        -------
        float
        """
        return max(wheel_speed * self.ratio(gear), self.idle_speed * RPM)

    def wheel_torque(self, engine_torque: float, gear: int) -> float:
        """Total torque at the driven wheels [N m]: engine torque x gear x final drive x
        efficiency.

        Parameters
        ----------
        engine_torque : float
            Engine torque [N m].
        gear : int
            Gear (1-based).

        Returns
        -------
        float
        """
        return engine_torque * self.ratio(gear) * self.efficiency

    def engine_step(self, torque: float, demand: float, dt: float) -> float:
        """Engine torque after one step ``dt`` of the first-order lag toward a demand.

        Parameters
        ----------
        torque : float
            Engine torque now [N m].
        demand : float
            Demanded engine torque [N m], held over the step.
        dt : float
            Step [s].

        Returns
        -------
        float
        """
        return torque + (demand - torque) * (1.0 - math.exp(-dt / self.lag))


def driven_wheels(driven_axle: str) -> tuple[int, ...]:
    """Indices (FL, FR, RR, RL order) of the wheels an axle choice drives.

    Parameters
    ----------
    driven_axle : str
        ``front``, ``rear`` or ``all``.

    Returns
    -------
    tuple of int
    """
    return {"front": (0, 1), "rear": (2, 3), "all": (0, 1, 2, 3)}[driven_axle]


class Actuators:
    """The actuator states of one run and their step: brakes, engine, gear.

    The closed loop calls :meth:`step` at every actuator step with the requests of the
    driver (throttle) and of the controller (brake torques, engine torque limit); it writes
    the command vector the full-car model reads over the next step.

    Parameters
    ----------
    brakes : BrakeHydraulics
        The four wheels' hydraulics.
    powertrain : Powertrain
        The engine, gearbox and final drive.
    driven_axle : str
        ``front``, ``rear`` or ``all`` (the vehicle's ``drivetrain.driven_axle``).
    wheel_speed : float
        Spin rate of the wheels at the start [rad/s] (chooses the starting gear).
    engine_torque : float
        Engine torque at the start [N m].
    """

    def __init__(
        self,
        brakes: BrakeHydraulics,
        powertrain: Powertrain,
        driven_axle: str,
        wheel_speed: float,
        engine_torque: float = 0.0,
    ):
        self.brakes = brakes
        self.powertrain = powertrain
        self.wheels = driven_wheels(driven_axle)
        self.brake_torque = np.zeros(4)
        self.engine_torque = float(engine_torque)
        self.gear = powertrain.gear_for(wheel_speed)

    def driven_speed(self, wheel_speeds: np.ndarray) -> float:
        """Mean spin rate of the driven wheels [rad/s].

        Parameters
        ----------
        wheel_speeds : numpy.ndarray
            The four wheel spin rates [rad/s].

        Returns
        -------
        float
        """
        return float(np.mean([wheel_speeds[i] for i in self.wheels]))

    def full_throttle_wheel_torque(self, wheel_speeds: np.ndarray) -> float:
        """Torque at the wheels at full throttle in the current gear, once the lag settles.

        Parameters
        ----------
        wheel_speeds : numpy.ndarray
            The four wheel spin rates [rad/s].

        Returns
        -------
        float
        """
        pt = self.powertrain
        omega = self.driven_speed(wheel_speeds)
        return pt.wheel_torque(pt.full_load_torque(pt.engine_speed(self.gear, omega)), self.gear)

    def step(
        self,
        wheel_speeds: np.ndarray,
        throttle: float,
        brake_request: np.ndarray,
        engine_limit: float,
        dt: float,
        command: np.ndarray,
    ) -> None:
        """Advance the actuators one step and write the command vector.

        Parameters
        ----------
        wheel_speeds : numpy.ndarray
            The four wheel spin rates now [rad/s] (truth: the engine is coupled to them).
        throttle : float
            Driver's throttle, 0 to 1.
        brake_request : numpy.ndarray
            The controller's four brake torque requests [N m] (FL, FR, RR, RL).
        engine_limit : float
            The controller's cap on the engine torque [N m] (``rollover.physics.command.NO_LIMIT``:
            none).
        dt : float
            Actuator step [s].
        command : numpy.ndarray
            The model's command vector (``rollover.physics.command`` slots), written in place.
        """
        pt = self.powertrain
        omega = self.driven_speed(wheel_speeds)
        self.gear = pt.select_gear(self.gear, omega)
        full = pt.full_load_torque(pt.engine_speed(self.gear, omega))
        demand = min(max(throttle, 0.0), 1.0) * full
        demand = max(min(demand, engine_limit), 0.0)
        self.engine_torque = pt.engine_step(self.engine_torque, demand, dt)
        self.brake_torque = self.brakes.step(self.brake_torque, brake_request, dt)
        command[C.DRIVE_ACTIVE] = 1.0
        command[C.DRIVE] = pt.wheel_torque(self.engine_torque, self.gear)
        command[C.BRAKE : C.BRAKE + 4] = self.brake_torque
        command[C.ENGINE_TORQUE] = self.engine_torque
        command[C.GEAR] = float(self.gear)
