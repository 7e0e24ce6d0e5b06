"""The closed loop: truth, actuators, sensors, monitor and controller, sample by sample.

At every actuator step (``actuator_dt``, 2 ms by default) the loop advances the sensors'
lags with the truth and steps the actuators (``rollover.actuators``): the brake hydraulics
toward the controller's standing request, the engine toward the driver's throttle under the
controller's torque cap. At every sensor sample (the fastest sensor's rate) it takes the
readings, runs the monitor on them, and asks the controller for a request, which stands
from the next sample on (one sample of delay). The controller is handed the readings and
the monitor's status only: it cannot see the truth.

The driver's throttle: the maneuver's drive table (a torque at the wheels) turned into a
throttle share in the engaged gear, plus, when the maneuver holds its speed, the speed
hold of the full-car model (``drivetrain.speed_hold_gain``) on the speedometer's speed, now
through the engine's lag and torque curve instead of as a torque.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .. import command as C
from .._interp import table_at
from ..actuators import WHEELS, Actuators, BrakeHydraulics, Powertrain
from ..driver import SPEED_HOLD, SPEED_TARGET, Maneuver
from ..models import full_car as FC
from ..monitor import MonitorSettings, RolloverMonitor
from ..road import Road
from ..sensors import ImuMounting, SensorSpec
from ..simulate import SimulationResult, simulate
from ..units import KMH
from ..vehicle import Vehicle
from .controllers import RELEASED, Controller, ControlRequest, make_controller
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
    """

    result: SimulationResult
    log: pd.DataFrame
    controller: str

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

    def path_deviation(self, reference: SimulationResult) -> float:
        """Largest distance of this run's path from the uncontrolled run's path over the same
        time [m].

        Parameters
        ----------
        reference : SimulationResult
            The uncontrolled run.

        Returns
        -------
        float
        """
        if self.intervention_start is None:
            return 0.0
        a, b = self.result.table, reference.table
        t_end = min(a["t"].iloc[-1], b["t"].iloc[-1])
        pa = a.loc[a["t"] <= t_end + 1e-9, ["x", "y"]].to_numpy()[::5]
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
        out["path_deviation_m"] = None if reference is None else self.path_deviation(reference)
        if reference is not None:
            out["uncontrolled_rollover_s"] = reference.events["rollover"]
            out["uncontrolled_two_wheel_lift_s"] = reference.events["two_wheel_lift"]
        return out


def _common(a: pd.DataFrame, b: pd.DataFrame, col: str) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    t_end = min(a["t"].iloc[-1], b["t"].iloc[-1])
    t = a["t"].to_numpy()
    t = t[t <= t_end + 1e-9]
    return t, (np.interp(t, a["t"], a[col]), np.interp(t, b["t"], b[col]))


def _distance_to_polyline(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Distance of each point to the nearest segment of a polyline."""
    a, b = line[:-1], line[1:]
    ab = b - a
    length2 = np.maximum(np.sum(ab * ab, axis=1), 1e-12)
    rel = points[:, None, :] - a[None, :, :]
    s = np.clip(np.sum(rel * ab[None], axis=2) / length2[None], 0.0, 1.0)
    nearest = a[None] + s[..., None] * ab[None]
    return np.min(np.linalg.norm(points[:, None, :] - nearest, axis=2), axis=1)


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
        ``none``, ``rsc``, ``reactive`` or an object with ``step(t, sample, status)``.
    monitor_vehicle : Vehicle, optional
        The vehicle the monitor (and so the controller) believes in; the truth by default.
    monitor_settings : MonitorSettings, optional
        The monitor's settings; the defaults by default.
    monitor : bool, optional
        Run the monitor; by default only when a controller acts on it.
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

    Returns
    -------
    ClosedLoopResult
    """
    ctrl = make_controller(controller) if isinstance(controller, str) else controller
    duration = maneuver.duration if duration is None else float(duration)
    stream = SensorStream(duration, sensors, seed, mounting)
    dt = 1e-3 if dt is None else float(dt)
    sample_dt = 1.0 / stream.rate
    n_sub = int(round(sample_dt / actuator_dt))
    if n_sub < 1 or abs(n_sub * actuator_dt - sample_dt) > 1e-9:
        raise ValueError(f"actuator_dt ({actuator_dt:g} s) must divide the sensor interval ({sample_dt:g} s)")
    use_monitor = ctrl.name != "none" if monitor is None else bool(monitor)
    mon = RolloverMonitor(monitor_vehicle or vehicle, monitor_settings) if use_monitor else None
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
            row = {"t": t, **z}
            if status is not None:
                row.update(
                    level=status.level,
                    ttr=status.ttr,
                    time_to_lift=status.time_to_lift,
                    peak_ltr=status.peak_ltr,
                    ltr_estimate=status.ltr,
                )
            row.update({f"request_brake_{w}": applied.brake[i] for i, w in enumerate(WHEELS)})
            row["request_engine_limit"] = applied.engine_limit
            row.update({f"brake_{w}": act.brake_torque[i] for i, w in enumerate(WHEELS)})
            row.update(engine_torque=act.engine_torque, gear=act.gear, active=applied.active)
            rows.append(row)
        state["k"] += 1
        applied = state["applied"]
        demand = table_at(maneuver.drive, t)
        if hold:
            demand += hold_gain * (target - out[FC.AUX_VX])
        full = act.full_throttle_wheel_torque(wheels)
        throttle = min(max(demand / full, 0.0), 1.0) if full > 0 else 0.0
        act.step(wheels, throttle, applied.brake, applied.engine_limit, actuator_dt, cmd)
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
    log = pd.DataFrame(rows)
    log = log[log["t"] <= res.table["t"].iloc[-1] + 1e-9].reset_index(drop=True)
    if not math.isfinite(float(log["t"].iloc[-1])):
        raise ValueError("the closed loop produced a non-finite time")
    return ClosedLoopResult(res, log, ctrl.name)
