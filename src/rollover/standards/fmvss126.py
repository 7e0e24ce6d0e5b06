"""FMVSS 126 (49 CFR 571.126): the sine-with-dwell test of lateral stability and responsiveness.

Slowly increasing steer at 80 km/h gives A, the handwheel angle for 0.3 g (three runs each
way). Then sine with dwell (0.7 Hz, 500 ms dwell at the second peak, throttle released) from
1.5 A in steps of 0.5 A to 6.5 A or 270 deg, whichever is greater (300 deg at most), to the
left first and to the right first. Per run:

- the yaw rate 1.00 s after the completion of steer (COS) is at most 35 % of the first yaw
  rate peak after the steering reverses, and at 1.75 s after COS at most 20 % (S5.2.1, S5.2.2);
- for runs of 5 A or more, the CG's lateral displacement 1.07 s after the beginning of steer
  (BOS) is at least 1.83 m (vehicles up to 3500 kg; 1.52 m above) (S5.2.3).

FMVSS 126 tests an ESC system. Without a controller (``controller="none"``) the runs are the
bare vehicle's, open loop (``rollover.sim.simulate.simulate``), and the verdict says no ESC is
fitted. With one (``esc``, ``esc+rsc``: ``rollover.control.CONTROLLERS``) every run of the
ladder is a closed loop (``rollover.control.run_closed_loop``: sensors, actuators, the monitor
when the controller reads it, the controller on the vehicle itself), the throttle released
(the maneuver has no drive table and no speed hold: the powertrain's throttle is 0 from the
start, as the regulation's coasting), and the verdict is a pass or a fail per S5.2 when the
controller contains ESC. The yaw rate of the ratios is the truth's, the test's instrumentation
(the regulation uses the vehicle's measured yaw rate), not the ESC's own gyro; the lateral
displacement is the truth CG's, as in open loop.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..control import make_controller, run_closed_loop
from ..maneuvers.standard import sine_with_dwell
from ..sim.simulate import simulate
from ..units import DEG, KMH
from .common import reference_steer, value_at
from .tasks import run_tasks

TEST_SPEED = 80 * KMH
FREQUENCY = 0.7  # Hz
DWELL = 0.5  # s
START = 1.0  # s, beginning of steer
YAW_RATIO_1S = 0.35
YAW_RATIO_175S = 0.20
DISPLACEMENT_TIME = 1.07  # s after BOS
HEAVY_MASS = 3500.0  # kg (GVWR); the vehicle's mass stands in for it
MIN_DISPLACEMENT = {"light": 1.83, "heavy": 1.52}  # m


def amplitude_ladder(reference: float) -> list[float]:
    """The handwheel amplitudes of one series [rad].

    Parameters
    ----------
    reference : float
        A [rad].

    Returns
    -------
    list of float
        1.5 A, 2 A, ... up to the last, max(6.5 A, 270 deg), capped at 300 deg.
    """
    last = max(6.5 * reference, 270 * DEG)
    cap = 300 * DEG
    amplitudes = []
    k = 1.5
    while k * reference < last - 1e-9 and k * reference <= cap:
        amplitudes.append(k * reference)
        k += 0.5
    amplitudes.append(min(last, cap))
    return amplitudes


def completion_of_steer() -> float:
    """Time of the completion of steer [s] (BOS + one period + dwell).

    Returns
    -------
    float
    """
    return START + 1.0 / FREQUENCY + DWELL


def swd_run(
    vehicle,
    amplitude: float,
    reference: float,
    direction: str,
    dt: float = 1e-3,
    controller: str = "none",
    seed: int = 0,
) -> dict:
    """One sine-with-dwell run and its figures against the limits.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    amplitude : float
        Handwheel amplitude [rad].
    reference : float
        A [rad] (to name the run's multiple and apply the displacement rule).
    direction : {"left", "right"}
        First half-wave.
    dt : float
        Integration step [s].
    controller : str
        ``none`` (open loop, the bare vehicle) or a controller's name: the run in closed loop
        with it, on the vehicle itself.
    seed : int
        Sensor-noise seed of a closed-loop run.

    Returns
    -------
    dict
        ``amplitude_deg``, ``amplitude_factor``, ``direction``, ``peak_yaw_rate_deg_s``,
        ``yaw_ratio_1s`` and ``yaw_ratio_1_75s`` (fractions of the peak), ``lateral_displacement_m``,
        ``displacement_applies``, ``two_wheel_lift_s``, ``pass`` and ``reason``; with a
        controller also ``intervention_start_s`` (null when it never acted) and
        ``max_brake_torque_nm``.
    """
    sign = 1.0 if direction == "left" else -1.0
    cos = completion_of_steer()
    man = sine_with_dwell(amplitude, START, FREQUENCY, DWELL, direction, duration=cos + 2.0)
    closed = None
    if controller == "none":
        run = simulate(vehicle, man, TEST_SPEED, dt=dt, record_every=5)
    else:
        # the actuators step every 2 ms: a 1 ms step kept every second (open loop: every fifth)
        closed = run_closed_loop(
            vehicle, man, TEST_SPEED, controller=controller, dt=dt, record_every=2, seed=seed
        )
        run = closed.result
    tab = run.table
    t = tab["t"].to_numpy()
    reversed_rate = -sign * tab["yaw_rate"].to_numpy()  # the yaw rate of the second half-wave
    after = t >= START + 0.5 / FREQUENCY
    r = np.where(after, reversed_rate, -np.inf)
    # the first local peak after the steering reverses
    peaks = np.flatnonzero((r[1:-1] > 0) & (r[1:-1] >= r[:-2]) & (r[1:-1] > r[2:])) + 1
    peak = float(r[peaks[0]]) if len(peaks) else float(np.max(r))
    rate_1s = -sign * value_at(tab, "yaw_rate", cos + 1.0)
    rate_175s = -sign * value_at(tab, "yaw_rate", cos + 1.75)
    y0 = value_at(tab, "y", START)
    displacement = sign * (value_at(tab, "y", START + DISPLACEMENT_TIME) - y0)
    factor = amplitude / reference
    applies = factor >= 5.0 - 1e-9
    limit = MIN_DISPLACEMENT["heavy" if vehicle.body.mass > HEAVY_MASS else "light"]
    ratio_1s = rate_1s / peak if peak > 0 else float("nan")
    ratio_175s = rate_175s / peak if peak > 0 else float("nan")
    reasons = []
    if run.stopped or run.events["rollover"] is not None:
        reasons.append("rolled over")
    if not (np.isfinite(ratio_1s) and np.isfinite(ratio_175s)):
        # no yaw-rate peak after the reversal: the ratios mean nothing (not "nan % > 35 %")
        reasons.append("no yaw-rate peak after the steer reversed (the car spun or rolled over)")
    else:
        if ratio_1s > YAW_RATIO_1S:
            reasons.append(f"yaw rate at COS+1 s {100 * ratio_1s:.0f} % > 35 %")
        if ratio_175s > YAW_RATIO_175S:
            reasons.append(f"yaw rate at COS+1.75 s {100 * ratio_175s:.0f} % > 20 %")
    if applies and not displacement >= limit:
        reasons.append(f"lateral displacement {displacement:.2f} m < {limit:.2f} m")
    nan_to_none = lambda v: None if not np.isfinite(v) else float(v)  # noqa: E731
    control = {}
    if closed is not None:
        control = {
            "intervention_start_s": closed.intervention_start,
            "max_brake_torque_nm": closed.max_brake_torque,
        }
    return {
        "amplitude_deg": amplitude / DEG,
        "amplitude_factor": round(factor, 3),
        "direction": direction,
        "peak_yaw_rate_deg_s": peak / DEG,
        "yaw_ratio_1s": nan_to_none(ratio_1s),
        "yaw_ratio_1_75s": nan_to_none(ratio_175s),
        "lateral_displacement_m": nan_to_none(displacement),
        "displacement_applies": bool(applies),
        "two_wheel_lift_s": run.events["two_wheel_lift"],
        "pass": not reasons,
        "reason": "; ".join(reasons) if reasons else "within the limits",
        **control,
        "_table": tab[["t", "handwheel", "yaw_rate", "y", "roll"]],
    }


@dataclass
class Fmvss126Result:
    """The FMVSS 126 test of one vehicle.

    Attributes
    ----------
    vehicle : str
    mass : float
        Vehicle mass [kg] (stands in for the GVWR in the displacement rule).
    reference_runs : list of dict
    reference_angle : float
        A [rad].
    runs : list of dict
        The sine-with-dwell runs, both series.
    esc_fitted : bool
        The controller of the runs contains ESC (the test applies).
    controller : str
        The controller the runs were driven with (``none``: open loop, the bare vehicle).
    """

    vehicle: str
    mass: float
    reference_runs: list
    reference_angle: float
    runs: list = field(default_factory=list)

    esc_fitted: bool = False
    controller: str = "none"

    @property
    def passed(self) -> bool:
        """Every run within every limit that applies to it."""
        return all(r["pass"] for r in self.runs)

    @property
    def applicable(self) -> bool:
        """FMVSS 126 tests an ESC system: without one fitted there is nothing to pass or fail
        (the bare vehicle, ``controller="none"``); with a controller that contains ESC
        (``esc``, ``esc+rsc``) the verdict is a pass or a fail."""
        return self.esc_fitted

    def as_dict(self) -> dict:
        """JSON-ready summary.

        Returns
        -------
        dict
        """
        return {
            "procedure": "fmvss126",
            "vehicle": self.vehicle,
            "applicable": self.applicable,
            "esc_fitted": self.esc_fitted,
            "controller": self.controller,
            "pass": self.passed,
            "verdict": self.verdict(),
            "reference_speed_kmh": TEST_SPEED / KMH,
            "reference_runs": self.reference_runs,
            "reference_angle_deg": self.reference_angle / DEG,
            "limits": {
                "yaw_ratio_1s": YAW_RATIO_1S,
                "yaw_ratio_1_75s": YAW_RATIO_175S,
                "lateral_displacement_m": MIN_DISPLACEMENT["heavy" if self.mass > HEAVY_MASS else "light"],
            },
            "runs": [{k: v for k, v in r.items() if not k.startswith("_")} for r in self.runs],
        }

    def verdict(self) -> str:
        """One line: pass or the failing runs, with the numbers.

        Returns
        -------
        str
        """
        measured = [
            r for r in self.runs if r["yaw_ratio_1s"] is not None and r["yaw_ratio_1_75s"] is not None
        ]
        lost = len(self.runs) - len(measured)
        figures = f"A = {self.reference_angle / DEG:.1f} deg"
        if measured:
            worst_1s = max(measured, key=lambda r: r["yaw_ratio_1s"])
            worst_175 = max(measured, key=lambda r: r["yaw_ratio_1_75s"])
            figures += (
                f"; worst yaw-rate ratio at COS+1 s {round(100 * worst_1s['yaw_ratio_1s'])} % (limit 35 %, "
                f"{worst_1s['amplitude_deg']:.0f} deg {worst_1s['direction']}), at COS+1.75 s "
                f"{round(100 * worst_175['yaw_ratio_1_75s'])} % (limit 20 %)"
            )
        else:
            figures += "; no run had a yaw-rate peak to measure the ratios against (limits 35 % and 20 %)"
        if lost:
            figures += f"; in {lost} of {len(self.runs)} runs the car spun or rolled over, so no ratio"
        disp = [r for r in self.runs if r["displacement_applies"] and r["lateral_displacement_m"] is not None]
        if disp:
            least = min(disp, key=lambda r: r["lateral_displacement_m"])
            figures += (
                f"; least lateral displacement at 1.07 s {least['lateral_displacement_m']:.2f} m "
                f"(at least {MIN_DISPLACEMENT['heavy' if self.mass > HEAVY_MASS else 'light']:.2f} m)"
            )
        if self.passed:
            outcome = f"within the limits: {figures}"
        else:
            failed = [r for r in self.runs if not r["pass"]]
            first = failed[0]
            outcome = (
                f"{len(failed)} of {len(self.runs)} runs outside the limits, first at "
                f"{first['amplitude_deg']:.0f} deg {first['direction']} ({first['reason']}); {figures}"
            )
        if not self.applicable:
            return f"not applicable: no ESC fitted (FMVSS 126 tests an ESC); without one, {outcome}"
        return f"pass: {figures}" if self.passed else f"fail: {outcome}"


def run(
    vehicle,
    *,
    runner=run_tasks,
    repeats: int = 3,
    dt: float = 1e-3,
    controller: str = "none",
    factors: Sequence[float] | None = None,
) -> Fmvss126Result:
    """The FMVSS 126 test.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    runner : callable
        Task runner.
    repeats : int
        Slowly-increasing-steer runs each side.
    dt : float
        Integration step [s].
    controller : str
        ``none`` (the bare vehicle, open loop) or a controller of ``rollover.control.CONTROLLERS``
        driving every run in closed loop.
    factors : sequence of float, optional
        Run these multiples of A only, instead of the regulation's ladder (:func:`amplitude_ladder`;
        a check of a few amplitudes, not the test).

    Returns
    -------
    Fmvss126Result
    """
    # a controller that does not exist fails here, before the reference runs
    esc = bool(getattr(make_controller(controller, vehicle), "esc_fitted", False))
    reference_runs, angle = reference_steer(vehicle, TEST_SPEED, repeats, runner, dt)
    amplitudes = amplitude_ladder(angle) if factors is None else [f * angle for f in factors]
    tasks = [(vehicle, a, angle, d, dt, controller) for d in ("left", "right") for a in amplitudes]
    runs = runner(swd_run, tasks)
    return Fmvss126Result(
        vehicle.name, vehicle.body.mass, reference_runs, angle, runs, esc_fitted=esc, controller=controller
    )
