"""The closed loop: truth, actuators, sensors, monitor and controller, sample by sample.

At every actuator step (``actuator_dt``, 2 ms by default) the loop advances the sensors'
lags with the truth and steps the actuators (``rollover.physics.actuators``): the brake hydraulics
toward the controller's standing request, the engine toward the driver's throttle under the
controller's torque cap. At every sensor sample (the fastest sensor's rate) it takes the
readings, runs the monitor on them, and asks the controller for a request, which stands
from the next sample on (one sample of delay). The controller is handed the readings and
the monitor's status only: it cannot see the truth.

The driver's throttle: the maneuver's drive table (a torque at the wheels) turned into a
throttle share in the engaged gear, plus, when the maneuver holds its speed, the speed
hold of the full-car model (``drivetrain.speed_hold_gain``) on the speedometer's speed, now
through the engine's lag and torque curve instead of as a torque.

A path-following driver (``rollover.control.path_following.PathFollower``, ``driver=``) may steer in
place of the maneuver's steering program: it is called every ``driver_dt`` (10 ms, the
interval the standards' procedures run it at), its handwheel goes to the truth, its speed
loop's positive wheel-torque demand through the throttle like the drive table, its negative
one to the wheel brakes directly (the pedal, like the maneuver's brake table). With a driver
the path deviation is measured from the driver's intended path; without, from the
uncontrolled run's path (the maneuver is an open-loop steering program: nobody steers back).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..errors import InputError
from ..maneuvers.record import SPEED_HOLD, SPEED_TARGET, Maneuver
from ..models import full_car as FC
from ..monitor import MonitorSettings, RolloverMonitor
from ..physics import command as C
from ..physics.actuators import WHEELS, Actuators, BrakeHydraulics, Powertrain
from ..physics.road import Road
from ..physics.sensors import ImuMounting, SensorSpec
from ..runtime.interp import table_at
from ..sim.results import SimulationResult
from ..sim.simulate import simulate
from ..units import KMH
from ..vehicle.record import Vehicle
from .controllers import make_controller
from .path_following import Path, PathFollower
from .request import RELEASED, Controller, ControlRequest
from .sensing import SensorStream


@dataclass
class ClosedLoopResult:
    """A closed-loop run.

    Attributes
    ----------
    result : SimulationResult
        The truth (its table at the recorded steps, events, summary).
    log : pandas.DataFrame
        One row a sensor sample: ``t``, the readings (``meas_*``), the monitor's ``level``,
        ``ttr``, ``time_to_lift``, ``peak_ltr`` and ``ltr_estimate``, the request standing
        over the sample (``request_brake_fl`` ... ``request_engine_limit``), the actuators'
        ``brake_fl`` ... ``brake_rl`` [N m], ``engine_torque`` [N m], ``gear`` and
        ``throttle``, and ``active`` (a request brakes or cuts).
    controller : str
        The controller's name.
    path : rollover.control.path_following.Path or None
        The intended path of the path-following driver that steered, None when the maneuver's
        open-loop steering program did.
    """

    result: SimulationResult
    log: pd.DataFrame
    controller: str
    path: Path | None = None

    @property
    def path_reference(self) -> str:
        """What :meth:`path_deviation` measures from: ``intended`` or ``uncontrolled``."""
        return "uncontrolled" if self.path is None else "intended"

    @property
    def intervention_start(self) -> float | None:
        """Time the first request that acts takes effect [s], None when none."""
        active = self.log["active"].to_numpy()
        return float(self.log["t"].to_numpy()[np.argmax(active)]) if active.any() else None

    @property
    def max_brake_torque(self) -> float:
        """Largest brake torque the actuators gave a wheel [N m]."""
        return float(self.log[[f"brake_{w}" for w in WHEELS]].to_numpy().max())

    def speed_loss(self, reference: SimulationResult) -> float:
        """Largest shortfall of the speed against an uncontrolled run over the same time [m/s].

        Parameters
        ----------
        reference : SimulationResult
            The uncontrolled run.

        Returns
        -------
        float
            Zero when the controller never acted.
        """
        if self.intervention_start is None:
            return 0.0
        t, vx = _common(self.result.table, reference.table, "vx")
        return float(max(np.max(vx[1] - vx[0]), 0.0)) if len(t) else 0.0

    def path_deviation(self, reference: SimulationResult | None = None) -> float:
        """Largest lateral distance of this run's path from the intended path, where a
        path-following driver steered, else from the uncontrolled run's path, over the same
        time [m].

        Parameters
        ----------
        reference : SimulationResult, optional
            The uncontrolled run: its path is the reference without a driver, and its end
            bounds the time compared in both cases. Needed without a driver.

        Returns
        -------
        float
            Without a driver, zero when the controller never acted. With one, the distance
            from the intended path whatever the controller did (the driver's own tracking
            error included: the uncontrolled run's figure is the baseline), over the points
            whose nearest point on the path lies inside it (not beyond its ends).
        """
        a = self.result.table
        t_end = a["t"].iloc[-1] if reference is None else min(a["t"].iloc[-1], reference.table["t"].iloc[-1])
        pa = a.loc[a["t"] <= t_end + 1e-9, ["x", "y"]].to_numpy()[::5]
        if self.path is not None:
            line = np.column_stack([self.path.x, self.path.y])
            dist, inside = _distance_to_polyline(pa, line, inside=True)
            return float(np.max(dist[inside])) if inside.any() else 0.0
        if reference is None:
            raise ValueError("the path deviation without a path-following driver needs the uncontrolled run")
        if self.intervention_start is None:
            return 0.0
        b = reference.table
        pb = b.loc[b["t"] <= t_end + 1e-9, ["x", "y"]].to_numpy()[::5]
        if len(pa) == 0 or len(pb) < 2:
            return 0.0
        return float(np.max(_distance_to_polyline(pa, pb)))

    def summary(self, reference: SimulationResult | None = None) -> dict:
        """The truth's summary and the intervention's figures, JSON-ready.

        Parameters
        ----------
        reference : SimulationResult, optional
            The uncontrolled run (for the speed loss and the path deviation; null without).

        Returns
        -------
        dict
            ``rollover_s`` is null when the rollover was prevented.
        """
        out = self.result.summary()
        out["controller"] = self.controller
        out["intervention_start_s"] = self.intervention_start
        out["max_brake_torque_nm"] = self.max_brake_torque
        out["speed_loss_kmh"] = None if reference is None else self.speed_loss(reference) / KMH
        out["path_deviation_m"] = (
            None if reference is None and self.path is None else self.path_deviation(reference)
        )
        out["path_reference"] = self.path_reference
        if reference is not None:
            out["uncontrolled_rollover_s"] = reference.events["rollover"]
            out["uncontrolled_two_wheel_lift_s"] = reference.events["two_wheel_lift"]
        return out


def _common(a: pd.DataFrame, b: pd.DataFrame, col: str) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    t_end = min(a["t"].iloc[-1], b["t"].iloc[-1])
    t = a["t"].to_numpy()
    t = t[t <= t_end + 1e-9]
    return t, (np.interp(t, a["t"], a[col]), np.interp(t, b["t"], b[col]))


def _distance_to_polyline(points: np.ndarray, line: np.ndarray, inside: bool = False):
    """Distance of each point to the nearest segment of a polyline; with ``inside``, also
    whether that nearest point lies inside the line (not at an end the point is beyond)."""
    a, b = line[:-1], line[1:]
    ab = b - a
    length2 = np.maximum(np.sum(ab * ab, axis=1), 1e-12)
    rel = points[:, None, :] - a[None, :, :]
    raw = np.sum(rel * ab[None], axis=2) / length2[None]
    s = np.clip(raw, 0.0, 1.0)
    nearest = a[None] + s[..., None] * ab[None]
    dist = np.linalg.norm(points[:, None, :] - nearest, axis=2)
    k = np.argmin(dist, axis=1)
    best = dist[np.arange(len(points)), k]
    if not inside:
        return best
    r = raw[np.arange(len(points)), k]
    beyond = ((k == 0) & (r < 0.0)) | ((k == len(ab) - 1) & (r > 1.0))
    return best, ~beyond


def run_closed_loop(
    vehicle: Vehicle,
    maneuver: Maneuver,
    speed: float,
    road: Road | None = None,
    *,
    controller: str | Controller = "none",
    monitor_vehicle: Vehicle | None = None,
    monitor_settings: MonitorSettings | None = None,
    monitor: bool | None = None,
    sensors: dict[str, SensorSpec] | None = None,
    seed: int = 0,
    mounting: ImuMounting | None = None,
    duration: float | None = None,
    dt: float = 1e-3,
    actuator_dt: float = 0.002,
    record_every: int = 2,
    brakes: BrakeHydraulics | None = None,
    powertrain: Powertrain | None = None,
    driver: PathFollower | None = None,
    driver_dt: float = 0.01,
) -> ClosedLoopResult:
    """Run truth, actuators, sensors, monitor and controller together.

    Parameters
    ----------
    vehicle : Vehicle
        The truth vehicle.
    maneuver : Maneuver
        The driver's inputs (the steer and brake tables; the drive table and the speed hold
        go through the throttle).
    speed : float
        Entry speed [m/s].
    road : Road, optional
        The road; flat by default.
    controller : str or Controller
        ``none``, ``rsc``, ``reactive``, ``esc``, ``esc+rsc`` (``CONTROLLERS``) or an object
        with ``step(t, sample, status)``; a controller by name is built on
        ``monitor_vehicle``.
    monitor_vehicle : Vehicle, optional
        The vehicle the monitor (and so the controller) believes in; the truth by default.
    monitor_settings : MonitorSettings, optional
        The monitor's settings; the defaults by default.
    monitor : bool, optional
        Run the monitor; by default only for a controller that reads it (its
        ``needs_monitor``, True when it has none): not for ``none`` nor ``esc``, whose
        controller is then handed no status.
    sensors : dict, optional
        Sensor specs; the defaults by default.
    seed : int
        Sensor-noise seed.
    mounting : ImuMounting, optional
        IMU misalignment and scale error.
    duration : float, optional
        Simulated time [s]; the maneuver's by default.
    dt : float, optional
        Integration step [s] (RK4); None takes 1 ms, which the 2 ms actuator step divides.
    actuator_dt : float
        Actuator step [s]: a whole number of ``dt``, dividing the sensor interval.
    record_every : int
        Keep every n-th integration step in the truth table (dividing ``actuator_dt / dt``).
    brakes : BrakeHydraulics, optional
        The brake actuators; the defaults by default.
    powertrain : Powertrain, optional
        The engine and gearbox; the defaults by default.
    driver : rollover.control.path_following.PathFollower, optional
        A path-following driver steering instead of the maneuver's steering program (the
        maneuver's drive and brake tables still act). Its ``actuator`` is replaced: its wheel
        torque demand goes through the throttle (positive) or the wheel brakes (negative).
        Give a fresh driver to each run (it keeps its state).
    driver_dt : float
        Interval the driver is called at [s]: a whole number of ``actuator_dt``.

    Returns
    -------
    ClosedLoopResult
    """
    believed = monitor_vehicle or vehicle
    ctrl = make_controller(controller, believed) if isinstance(controller, str) else controller
    duration = maneuver.duration if duration is None else float(duration)
    stream = SensorStream(duration, sensors, seed, mounting)
    dt = 1e-3 if dt is None else float(dt)
    n_sub = _actuator_steps_per_sample(1.0 / stream.rate, actuator_dt)
    mon = RolloverMonitor(believed, monitor_settings) if _uses_monitor(ctrl, monitor) else None
    settings = maneuver.settings(speed)
    hold = settings[SPEED_HOLD] > 0.5
    target = float(settings[SPEED_TARGET])
    hold_gain = vehicle.drivetrain.speed_hold_gain * vehicle.body.mass * vehicle.tire.radius
    wheel_speed0 = speed / vehicle.tire.radius
    act = Actuators(
        brakes or BrakeHydraulics(),
        powertrain or Powertrain(),
        vehicle.drivetrain.driven_axle,
        wheel_speed0,
    )
    n_driver = _actuator_steps_per_driver_call(driver, driver_dt, actuator_dt)
    pedal = _DriverDemand(driver.actuator.brake_front_share) if driver is not None else None
    if driver is not None:
        driver.actuator = pedal
    state = {"pending": RELEASED, "applied": RELEASED, "k": 0}
    rows: list[dict] = []

    def loop(t: float, x: np.ndarray, out: np.ndarray, cmd: np.ndarray) -> None:
        stream.follow(t, x, out)
        wheels = x[FC.WHEEL_SPEED : FC.WHEEL_SPEED + 4]
        if state["k"] % n_sub == 0:
            z = stream.sample(t)
            status = mon.update(t, z) if mon is not None else None
            applied: ControlRequest = state["pending"]  # the previous sample's request
            state["applied"] = applied
            state["pending"] = ctrl.step(t, dict(z), status)
            rows.append(_sample_row(t, z, status, applied, act))
        if driver is not None and state["k"] % n_driver == 0:
            driver(t, x, out, cmd)  # handwheel into cmd; the torque demand into the pedal
        state["k"] += 1
        applied = state["applied"]
        demand = table_at(maneuver.drive, t)
        if hold:
            demand += hold_gain * (target - out[FC.AUX_VX])
        if pedal is not None:
            demand += pedal.drive
        full = act.full_throttle_wheel_torque(wheels)
        throttle = min(max(demand / full, 0.0), 1.0) if full > 0 else 0.0
        act.step(wheels, throttle, applied.brake, applied.engine_limit, actuator_dt, cmd)
        if pedal is not None:
            cmd[C.BRAKE : C.BRAKE + 4] += pedal.brake
        cmd[C.THROTTLE] = throttle
        if rows and rows[-1]["t"] == t:
            rows[-1]["throttle"] = throttle

    res = simulate(
        vehicle,
        maneuver,
        speed,
        road,
        duration=duration,
        dt=dt,
        record_every=record_every,
        controller=loop,
        control_dt=actuator_dt,
    )
    log = _sample_log(rows, res.table["t"].iloc[-1])
    return ClosedLoopResult(res, log, ctrl.name, None if driver is None else driver.path)


def _actuator_steps_per_sample(sample_dt: float, actuator_dt: float) -> int:
    """Actuator steps in a sensor interval; refused unless ``actuator_dt`` divides it."""
    n_sub = int(round(sample_dt / actuator_dt))
    if n_sub < 1 or abs(n_sub * actuator_dt - sample_dt) > 1e-9:
        raise InputError(f"actuator_dt ({actuator_dt:g} s) must divide the sensor interval ({sample_dt:g} s)")
    return n_sub


def _uses_monitor(ctrl: Controller, monitor: bool | None) -> bool:
    """Whether the run steps the monitor: as asked, else only for a controller that reads it."""
    if monitor is None:
        # the monitor costs most of a closed-loop run: only for a controller that reads it
        return ctrl.name != "none" and bool(getattr(ctrl, "needs_monitor", True))
    return bool(monitor)


def _actuator_steps_per_driver_call(driver: PathFollower | None, driver_dt: float, actuator_dt: float) -> int:
    """Actuator steps between the driver's calls; refused for a driver unless whole."""
    n_driver = int(round(driver_dt / actuator_dt))
    if driver is not None and (n_driver < 1 or abs(n_driver * actuator_dt - driver_dt) > 1e-9):
        raise InputError(
            f"driver_dt ({driver_dt:g} s) must be a whole number of actuator_dt ({actuator_dt:g} s)"
        )
    return n_driver


def _sample_row(t: float, z, status, applied: ControlRequest, act: Actuators) -> dict:
    """One sensor sample's row of the log: the readings, the monitor's status, the request
    applied and the actuators' state."""
    row = {"t": t, **z}
    if status is not None:
        row.update(
            level=str(status.level),  # the name, as the tables write it
            ttr=status.ttr,
            time_to_lift=status.time_to_lift,
            peak_ltr=status.peak_ltr,
            ltr_estimate=status.ltr,
        )
    row.update({f"request_brake_{w}": applied.brake[i] for i, w in enumerate(WHEELS)})
    row["request_engine_limit"] = applied.engine_limit
    row.update({f"brake_{w}": act.brake_torque[i] for i, w in enumerate(WHEELS)})
    row.update(engine_torque=act.engine_torque, gear=act.gear, active=applied.active)
    return row


def _sample_log(rows: list[dict], t_end: float) -> pd.DataFrame:
    """The samples' log, cut at the truth's last time; refused with a non-finite time."""
    log = pd.DataFrame(rows)
    log = log[log["t"] <= t_end + 1e-9].reset_index(drop=True)
    if not math.isfinite(float(log["t"].iloc[-1])):
        raise ValueError("the closed loop produced a non-finite time")
    return log


class _DriverDemand:
    """Takes a path-following driver's wheel-torque demand (``WheelTorque.apply``) for the
    loop: the positive part for the throttle, the negative part as wheel brake torques."""

    def __init__(self, brake_front_share: float) -> None:
        self.brake_front_share = float(brake_front_share)
        self.drive = 0.0
        self.brake = np.zeros(4)

    def apply(self, command: np.ndarray, torque: float, coast: bool = False) -> None:
        """Keep the demand (``command`` is left to the loop's actuators).

        Parameters
        ----------
        command : numpy.ndarray
            The command vector (unused).
        torque : float
            Total wheel torque demand [N m], negative to brake.
        coast : bool
            Throttle released and no brake.
        """
        torque = 0.0 if coast else float(torque)
        self.drive = max(torque, 0.0)
        brake = max(-torque, 0.0)
        front = 0.5 * self.brake_front_share * brake
        rear = 0.5 * (1.0 - self.brake_front_share) * brake
        self.brake[:] = (front, front, rear, rear)
