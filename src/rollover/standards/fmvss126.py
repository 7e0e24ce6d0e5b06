"""FMVSS 126 (49 CFR 571.126): the sine-with-dwell test of lateral stability and responsiveness.

Slowly increasing steer at 80 km/h gives A, the handwheel angle for 0.3 g (three runs each
way). Then sine with dwell (0.7 Hz, 500 ms dwell at the second peak, throttle released) from
1.5 A in steps of 0.5 A to 6.5 A or 270 deg, whichever is greater (300 deg at most), to the
left first and to the right first. Per run:

- the yaw rate 1.00 s after the completion of steer (COS) is at most 35 % of the first yaw
  rate peak after the steering reverses, and at 1.75 s after COS at most 20 % (S5.2.1, S5.2.2);
- for runs of 5 A or more, the CG's lateral displacement 1.07 s after the beginning of steer
  (BOS) is at least 1.83 m (vehicles up to 3500 kg; 1.52 m above) (S5.2.3).

The model has no stability controller: the verdict is the bare vehicle's.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..maneuvers import sine_with_dwell
from ..simulate import simulate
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


def swd_run(vehicle, amplitude: float, reference: float, direction: str, dt: float = 1e-3) -> dict:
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

    Returns
    -------
    dict
        ``amplitude_deg``, ``amplitude_factor``, ``direction``, ``peak_yaw_rate_deg_s``,
        ``yaw_ratio_1s`` and ``yaw_ratio_1_75s`` (fractions of the peak), ``lateral_displacement_m``,
        ``displacement_applies``, ``pass`` and ``reason``.
    """
    sign = 1.0 if direction == "left" else -1.0
    cos = completion_of_steer()
    man = sine_with_dwell(amplitude, START, FREQUENCY, DWELL, direction, duration=cos + 2.0)
    run = simulate(vehicle, man, TEST_SPEED, dt=dt, record_every=5)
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
    """

    vehicle: str
    mass: float
    reference_runs: list
    reference_angle: float
    runs: list = field(default_factory=list)

    esc_fitted: bool = False

    @property
    def passed(self) -> bool:
        """Every run within every limit that applies to it."""
        return all(r["pass"] for r in self.runs)

    @property
    def applicable(self) -> bool:
        """FMVSS 126 tests an ESC system: without one fitted there is nothing to pass or fail
        (the model has no ESC yet, so this is False for every vehicle today)."""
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
                f"; worst yaw-rate ratio at COS+1 s {100 * worst_1s['yaw_ratio_1s']:.0f} % (limit 35 %, "
                f"{worst_1s['amplitude_deg']:.0f} deg {worst_1s['direction']}), at COS+1.75 s "
                f"{100 * worst_175['yaw_ratio_1_75s']:.0f} % (limit 20 %)"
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


def run(vehicle, *, runner=run_tasks, repeats: int = 3, dt: float = 1e-3) -> Fmvss126Result:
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

    Returns
    -------
    Fmvss126Result
    """
    reference_runs, angle = reference_steer(vehicle, TEST_SPEED, repeats, runner, dt)
    tasks = [(vehicle, a, angle, d, dt) for d in ("left", "right") for a in amplitude_ladder(angle)]
    runs = runner(swd_run, tasks)
    # the model has no ESC yet: a vehicle that carries one would say so here
    esc = bool(getattr(vehicle, "esc", None))
    return Fmvss126Result(vehicle.name, vehicle.body.mass, reference_runs, angle, runs, esc_fitted=esc)
