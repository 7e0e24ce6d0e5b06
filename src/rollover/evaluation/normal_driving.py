"""Normal driving: hard but safe runs on which a rollover monitor must never alert.

Each scenario is a maneuver, an entry speed and a road, with its steering sized from the
vehicle so that the run reaches a stated peak lateral acceleration (the design notes: lane changes
and slaloms up to about 0.6 g, highway curves with bank and grade, braking in a curve):

- ``double lane change``: one full sine of steer, 1 s straight, one full sine back (a lane
  change out and one back), 0.5 Hz, at 0.3 / 0.45 / 0.6 g, 60-100 km/h;
- ``slalom``: five cycles of sine steer at 0.5 Hz, at 0.3 / 0.45 / 0.6 g, 60-80 km/h;
- ``highway curve``: a 400 m radius curve at 110 km/h (0.24 g) on a road banked 4 % into
  the curve and climbing 4 %, and on a road with 2 % adverse camber falling 4 %;
- ``brake in curve``: a steady turn at 0.4 / 0.5 g, then 0.4 g of braking for 2 s.

The amplitude that gives the target peak lateral acceleration is found by bisection on
short simulations of the vehicle itself (:func:`amplitude_for_peak_ay`). Whether a run is
really safe is the truth's to say: a scenario whose truth lifts two wheels is not normal
driving, and the battery reports the truth's peak |LTR| beside every normal run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from ..errors import InputError
from ..maneuvers import standard as M
from ..maneuvers.record import profile
from ..physics.params import pack
from ..physics.road import Road
from ..physics.tire import effective_radius
from ..sim.simulate import simulate
from ..units import DEG, GRAVITY, KMH
from ..vehicle.record import Vehicle

FREQUENCY = 0.5  # Hz: a brisk lane change (2 s a full sine)


@dataclass(frozen=True)
class Scenario:
    """One normal-driving run.

    Parameters
    ----------
    name : str
        Label for reports.
    kind : str
        ``double lane change``, ``slalom``, ``highway curve`` or ``brake in curve``.
    speed : float
        Entry speed [m/s].
    target_ay : float
        Peak lateral acceleration the steering is sized for [m/s^2].
    road : Road
        The road.
    duration : float
        Run length [s].
    """

    name: str
    kind: str
    speed: float
    target_ay: float
    road: Road
    duration: float


def sine_steer(
    amplitude: float, cycles: float, start: float = 1.0, frequency: float = FREQUENCY, pause: float = 0.0
) -> M.Maneuver:
    """Sine steer: ``cycles`` full periods, optionally two groups with a pause (lane change out and back).

    Parameters
    ----------
    amplitude : float
        Handwheel amplitude [rad] (may be 0).
    cycles : float
        Full periods of the sine; with ``pause`` > 0 the first half of them, a pause, then the
        second half mirrored.
    start : float
        Start of steer [s].
    frequency : float
        Steer frequency [Hz].
    pause : float
        Straight driving between the two groups [s].

    Returns
    -------
    Maneuver
    """
    if not (math.isfinite(amplitude) and amplitude >= 0 and cycles > 0 and frequency > 0 and pause >= 0):
        raise M.ManeuverError("sine steer needs amplitude >= 0, cycles > 0, frequency > 0, pause >= 0")
    period = 1.0 / frequency
    if pause > 0:
        half = 0.5 * cycles * period
        t1 = np.linspace(0.0, half, 40 * max(1, int(math.ceil(cycles))) + 1)
        out = amplitude * np.sin(2 * math.pi * frequency * t1)
        # the second group starts from the centre after the pause (its first point at zero)
        t = np.concatenate([[0.0], start + t1, start + half + pause + t1])
        hw = np.concatenate([[0.0], out, -out])
        total = 2 * half + pause
    else:
        total = cycles * period
        t1 = np.linspace(0.0, total, 40 * max(1, int(math.ceil(cycles))) + 1)
        t = np.concatenate([[0.0], start + t1])
        hw = np.concatenate([[0.0], amplitude * np.sin(2 * math.pi * frequency * t1)])
    return M.Maneuver(
        "sine-steer",
        steer=profile(t, hw),
        speed_hold=True,
        duration=start + total + 3.0,
        description=f"{cycles:g} cycles of {math.degrees(amplitude):.1f} deg sine steer at {frequency:g} Hz",
    )


def brake_in_curve(
    amplitude: float, brake_torque: float, brake_at: float = 4.0, brake_for: float = 2.0
) -> M.Maneuver:
    """A steady turn (quick ramp to ``amplitude``), then constant brake torque for a while.

    Parameters
    ----------
    amplitude : float
        Handwheel angle [rad].
    brake_torque : float
        Total brake torque at the wheels [N m].
    brake_at : float
        Start of braking [s].
    brake_for : float
        Braking time [s].

    Returns
    -------
    Maneuver
    """
    turn = M.constant_steer(amplitude, start=1.0, duration=brake_at + brake_for + 2.0, speed_hold=False)
    t = [0.0, brake_at, brake_at + 0.2, brake_at + brake_for, brake_at + brake_for + 0.2]
    torque = [0.0, 0.0, brake_torque, brake_torque, 0.0]
    return replace(
        turn,
        name="brake-in-curve",
        brake=profile(t, torque),
        description=f"{turn.description}, {brake_torque:.0f} N m braking from {brake_at:g} s",
    )


def _build(kind: str, vehicle: Vehicle, amplitude: float, speed: float) -> M.Maneuver:
    if kind == "double lane change":
        return sine_steer(amplitude, 2.0, pause=1.0)
    if kind == "slalom":
        return sine_steer(amplitude, 5.0)
    if kind == "highway curve":
        m = M.constant_steer(amplitude, start=1.0, duration=8.0)
        return replace(m, steer=profile([0.0, 1.0, 3.0], [0.0, 0.0, amplitude]))  # eased in over 2 s
    if kind == "brake in curve":
        decel = 0.4 * GRAVITY
        return brake_in_curve(amplitude, vehicle.body.mass * decel * vehicle.tire.radius)
    raise ValueError(f"unknown normal-driving scenario kind {kind!r}")


def _peak_ay(vehicle: Vehicle, kind: str, amplitude: float, speed: float, road: Road) -> float:
    man = _build(kind, vehicle, amplitude, speed)
    # the steering is sized before the braking of a brake-in-curve run starts
    duration = 3.9 if kind == "brake in curve" else man.duration
    res = simulate(vehicle, man, speed, road, duration=duration, dt=2e-3, record_every=5)
    return float(np.max(np.abs(res.table["ay"].to_numpy())))


def amplitude_for_peak_ay(
    vehicle: Vehicle,
    kind: str,
    speed: float,
    target_ay: float,
    road: Road | None = None,
    iterations: int = 14,
) -> float:
    """Handwheel amplitude [rad] at which a scenario's peak lateral acceleration is ``target_ay``.

    Bisection between 0 and the largest amplitude that stays below the target's double; the
    peak grows monotonically with the amplitude below the tires' limit.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    kind : str
        Scenario kind.
    speed : float
        Entry speed [m/s].
    target_ay : float
        Peak lateral acceleration [m/s^2].
    road : Road, optional
        The road (flat by default).
    iterations : int
        Bisection steps.

    Returns
    -------
    float
    """
    return _amplitude_cached(
        vehicle.to_toml(), kind, float(speed), float(target_ay), road or Road.flat(), iterations
    )


@lru_cache(maxsize=256)
def _amplitude_cached(
    toml_text: str, kind: str, speed: float, target_ay: float, road: Road, iterations: int
) -> float:
    import tomllib

    from ..vehicle.record import vehicle_from_dict

    vehicle = vehicle_from_dict(tomllib.loads(toml_text))
    lo, hi = 0.0, 10.0 * DEG
    while _peak_ay(vehicle, kind, hi, speed, road) < target_ay:
        lo, hi = hi, 2.0 * hi
        if hi > 4 * math.pi:
            raise InputError(
                f"{vehicle.name} cannot reach {target_ay:.2f} m/s^2 in a {kind} at {speed / KMH:.0f} km/h"
            )
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if _peak_ay(vehicle, kind, mid, speed, road) < target_ay:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def scenarios() -> list[Scenario]:
    """The default normal-driving scenarios (the same for every vehicle).

    Returns
    -------
    list of Scenario
    """
    out = []
    for g_level, kmh in ((0.3, 100), (0.45, 80), (0.6, 60), (0.6, 80)):
        out.append(
            Scenario(
                f"double lane change {g_level:g} g {kmh} km/h",
                "double lane change",
                kmh * KMH,
                g_level * GRAVITY,
                Road.flat(),
                9.0,
            )
        )
    for g_level, kmh in ((0.3, 80), (0.45, 70), (0.6, 60)):
        out.append(
            Scenario(
                f"slalom {g_level:g} g {kmh} km/h", "slalom", kmh * KMH, g_level * GRAVITY, Road.flat(), 14.0
            )
        )
    v = 110 * KMH
    curve = 1.0 / 400.0
    for bank, grade, label in (
        (-0.04, 0.04, "banked 4 % into the curve, climbing 4 %"),
        (0.02, -0.04, "2 % adverse camber, falling 4 %"),
    ):
        out.append(
            Scenario(
                f"highway curve R 400 m 110 km/h, {label}",
                "highway curve",
                v,
                v**2 * curve,
                Road.constant(bank=bank, grade=grade, curvature=curve),
                8.0,
            )
        )
    for g_level in (0.4, 0.5):
        out.append(
            Scenario(
                f"brake in curve {g_level:g} g 80 km/h",
                "brake in curve",
                80 * KMH,
                g_level * GRAVITY,
                Road.flat(),
                8.0,
            )
        )
    return out


LEAD_IN_SPEED = 80 * KMH  # m/s: the lead-in drive's speed
# the lead-in's cycle: (what, start [s], length [s]); curves eased in and out over 2 s each
LEAD_IN_CYCLE = (
    ("curve 0.3 g left", 2.0, 9.0),
    ("curve 0.4 g right", 13.0, 9.0),
    ("lane change 0.3 g and back", 24.0, 5.0),
)
LEAD_IN_PERIOD = 31.0  # s: the cycle's length (2 s straight after the lane change)


def lead_in(vehicle: Vehicle, duration: float, speed: float = LEAD_IN_SPEED) -> M.Maneuver:
    """Ordinary driving before a critical maneuver: curves and lane changes at 0.3-0.4 g.

    A drive of ``duration`` seconds at constant speed that repeats a 31 s cycle: 2 s
    straight, a left curve at 0.3 g (eased in over 2 s, held 5 s, eased out over 2 s), 2 s
    straight, a right curve at 0.4 g, 2 s straight, a lane change at 0.3 g (one full sine at
    0.5 Hz), 1 s straight and the lane change back, 2 s straight. The steering is sized on
    ``vehicle`` (:func:`amplitude_for_peak_ay`: the curves' steady lateral acceleration, the
    lane change's peak), so the drive is the same for every payload the truth carries. An
    online CG-height estimator sees about 10 s of steady cornering a cycle.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle the steering is sized on (the monitor's nominal vehicle).
    duration : float
        Length of the drive [s] (> 0).
    speed : float
        Speed [m/s] (held).

    Returns
    -------
    Maneuver
    """
    if not (math.isfinite(duration) and duration > 0):
        raise M.ManeuverError(
            f"the lead-in's duration must be a positive number of seconds, got {duration!r}"
        )
    curve_03 = amplitude_for_peak_ay(vehicle, "highway curve", speed, 0.3 * GRAVITY)
    curve_04 = amplitude_for_peak_ay(vehicle, "highway curve", speed, 0.4 * GRAVITY)
    lane = amplitude_for_peak_ay(vehicle, "double lane change", speed, 0.3 * GRAVITY)
    sine_t = np.linspace(0.0, 1.0 / FREQUENCY, 41)
    sine = np.sin(2 * math.pi * FREQUENCY * sine_t)
    t_cycle = [0.0, 2.0, 4.0, 9.0, 11.0, 13.0, 15.0, 20.0, 22.0]
    hw_cycle = [0.0, 0.0, curve_03, curve_03, 0.0, 0.0, -curve_04, -curve_04, 0.0]
    t_cycle += list(24.0 + sine_t) + list(27.0 + sine_t)
    hw_cycle += list(lane * sine) + list(-lane * sine)
    t_cycle.append(LEAD_IN_PERIOD)
    hw_cycle.append(0.0)
    cycles = int(math.ceil(duration / LEAD_IN_PERIOD))
    t = np.concatenate(
        [np.asarray(t_cycle[:-1]) + k * LEAD_IN_PERIOD for k in range(cycles)] + [[cycles * LEAD_IN_PERIOD]]
    )
    hw = np.concatenate([np.asarray(hw_cycle[:-1]) for _ in range(cycles)] + [[0.0]])
    keep = np.concatenate([[True], np.diff(t) > 1e-9])  # one point where a segment meets the next
    return M.Maneuver(
        "lead-in",
        steer=profile(t[keep], hw[keep]),
        speed_hold=True,
        duration=float(duration),
        description=(
            f"{duration:g} s of ordinary driving at {speed / KMH:.0f} km/h:"
            " curves at 0.3 and 0.4 g, lane changes at 0.3 g"
        ),
    )


STOP_AND_GO_BRAKE = 3.0  # m/s^2: the stop-and-go drive's deceleration (about 0.3 g)
STOP_AND_GO_DRIVE = 2.0  # m/s^2: ... and its acceleration back
STOP_AND_GO_DROP = 7.5  # m/s: the speed it sheds and regains


def stop_and_go(vehicle: Vehicle) -> M.Maneuver:
    """A straight slow-down and speed-up: what a drive with braking and acceleration teaches.

    Straight ahead, no speed hold: 1 s coasting, the brakes applied over 0.3 s to decelerate
    the vehicle file's car at 3 m/s^2 until it has shed 7.5 m/s, 1 s coasting, then the drive
    torque applied over 0.3 s to accelerate it at 2 m/s^2 until the speed is back, 1.5 s
    coasting. The torques are sized on ``vehicle`` (the mass with the wheels' spin inertia), so
    a heavier truth slows and speeds up less. The pitch it causes separates the CG height from
    the roll stiffness (:class:`rollover.estimation.pitch.PitchCgHeight`).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle the torques are sized on (the monitor's nominal vehicle).

    Returns
    -------
    Maneuver
    """
    p = pack(vehicle)
    # the rolling radius at the static loads (the tire force is the torque over it)
    radius = float(np.mean([effective_radius(p, load) for load in vehicle.static_loads]))
    inertia = vehicle.body.mass * radius + 4.0 * vehicle.tire.wheel_inertia / radius  # torque per m/s^2
    ramp = 0.3
    brake_hold = STOP_AND_GO_DROP / STOP_AND_GO_BRAKE - ramp  # the ramps' halves make up for each other
    drive_hold = STOP_AND_GO_DROP / STOP_AND_GO_DRIVE - ramp
    b0 = 1.0
    b1 = b0 + ramp + brake_hold + ramp
    d0 = b1 + 1.0
    d1 = d0 + ramp + drive_hold + ramp
    brake = profile([0.0, b0, b0 + ramp, b1 - ramp, b1], [0.0, 0.0, 1.0, 1.0, 0.0]) * [
        [1.0],
        [inertia * STOP_AND_GO_BRAKE],
    ]
    drive = profile([0.0, d0, d0 + ramp, d1 - ramp, d1], [0.0, 0.0, 1.0, 1.0, 0.0]) * [
        [1.0],
        [inertia * STOP_AND_GO_DRIVE],
    ]
    return M.Maneuver(
        "stop-and-go",
        brake=profile(*brake),
        drive=profile(*drive),
        speed_hold=False,
        duration=float(d1 + 1.5),
        description=(
            f"straight: {STOP_AND_GO_BRAKE:g} m/s^2 braking, {STOP_AND_GO_DRIVE:g} m/s^2 back"
            f" ({STOP_AND_GO_DROP:g} m/s each way)"
        ),
    )


def build(vehicle: Vehicle, scenario: Scenario) -> M.Maneuver:
    """The scenario's maneuver for a vehicle, its steering sized to the target lateral acceleration.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle the steering is sized on (the monitor's nominal vehicle: the driver
        steers the same whatever the payload).
    scenario : Scenario
        The scenario.

    Returns
    -------
    Maneuver
    """
    # size the steering on a flat road: the bank and grade are what the run adds
    amplitude = amplitude_for_peak_ay(vehicle, scenario.kind, scenario.speed, scenario.target_ay)
    man = _build(scenario.kind, vehicle, amplitude, scenario.speed)
    return replace(
        man, name=scenario.kind.replace(" ", "-"), duration=scenario.duration, description=scenario.name
    )
