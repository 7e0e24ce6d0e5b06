"""NHTSA's dynamic rollover test (NCAP): the fishhook with roll-rate countersteer timing.

As published by NHTSA for the NCAP rollover resistance rating: the reference angle A is the
handwheel angle for 0.3 g from slowly increasing steer at 50 mph (three runs each way); the
fishhook steers 6.5 A at 720 deg/s, countersteers when the roll rate falls to 1.5 deg/s
(``rollover.maneuvers.standard.fishhook``), throttle released; entry speeds 35, 40, 45, 47.5 and 50 mph
in each direction, a direction stopped at its first tip-up. Tip-up: both wheels of one side at
least 2 in (51 mm) off the ground at the same time.

The rating itself (stars, chance of rollover) comes from NHTSA's risk model of SSF and the
tip-up result; that formula is not reproduced here (docs/procedures.md): the result gives SSF
and the tip-up, what the rating is computed from.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..maneuvers.standard import fishhook
from ..sim.simulate import simulate
from ..units import DEG, INCH, MPH
from .common import reference_steer, two_wheel_lift_height
from .tasks import run_tasks

SPEEDS_MPH = (35.0, 40.0, 45.0, 47.5, 50.0)
REFERENCE_SPEED = 50 * MPH
AMPLITUDE_FACTOR = 6.5
TIP_UP_LIFT = 2 * INCH  # m


def fishhook_run(vehicle, amplitude: float, direction: str, speed_mph: float, dt: float = 1e-3) -> dict:
    """One fishhook run and its tip-up figures.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    amplitude : float
        Handwheel amplitude [rad].
    direction : {"left", "right"}
        First steer.
    speed_mph : float
        Entry speed [mph].
    dt : float
        Integration step [s].

    Returns
    -------
    dict
        ``speed_mph``, ``direction``, ``tip_up``, ``max_roll_deg``, ``max_two_wheel_lift_mm``,
        ``tip_up_s`` (first time both wheels of a side are 2 in up, null when never),
        ``countersteer_s``, ``rolled_over`` and the trajectory under ``_table``.
    """
    run = simulate(vehicle, fishhook(amplitude, direction=direction), speed_mph * MPH, dt=dt, record_every=10)
    table = run.table
    lift = two_wheel_lift_height(table)
    up = np.flatnonzero(lift >= TIP_UP_LIFT)
    return {
        "speed_mph": float(speed_mph),
        "direction": direction,
        "tip_up": bool(len(up)),
        "tip_up_s": float(table["t"].iloc[up[0]]) if len(up) else None,
        "max_roll_deg": float(np.degrees(table["roll"].abs().max())),
        "max_two_wheel_lift_mm": float(lift.max() * 1000.0),
        "countersteer_s": run.events["countersteer"],
        "rolled_over": run.events["rollover"] is not None,
        "_table": table[["t", "handwheel", "roll", "roll_rate", "ay"]].assign(two_wheel_lift_height=lift),
    }


@dataclass
class NcapFishhookResult:
    """The fishhook test of one vehicle.

    Attributes
    ----------
    vehicle : str
    ssf : float
        Static stability factor T / 2h.
    reference_runs : list of dict
        The slowly-increasing-steer runs (direction, 0.3 g angle).
    reference_angle : float
        A [rad], the mean of the runs.
    runs : list of dict
        The fishhook runs, each direction's ladder to its first tip-up.
    """

    vehicle: str
    ssf: float
    reference_runs: list
    reference_angle: float
    runs: list = field(default_factory=list)

    @property
    def tip_up(self) -> bool:
        """Whether any run tipped up."""
        return any(r["tip_up"] for r in self.runs)

    @property
    def lowest_tip_up_speed_mph(self) -> float | None:
        """The lowest entry speed that tipped up [mph], None when none did."""
        speeds = [r["speed_mph"] for r in self.runs if r["tip_up"]]
        return min(speeds) if speeds else None

    def as_dict(self) -> dict:
        """JSON-ready summary.

        Returns
        -------
        dict
        """
        return {
            "procedure": "ncap-fishhook",
            "vehicle": self.vehicle,
            "ssf": self.ssf,
            "reference_speed_mph": REFERENCE_SPEED / MPH,
            "reference_runs": self.reference_runs,
            "reference_angle_deg": self.reference_angle / DEG,
            "amplitude_deg": AMPLITUDE_FACTOR * self.reference_angle / DEG,
            "tip_up_lift_mm": TIP_UP_LIFT * 1000.0,
            "runs": [{k: v for k, v in r.items() if not k.startswith("_")} for r in self.runs],
            "tip_up": self.tip_up,
            "lowest_tip_up_speed_mph": self.lowest_tip_up_speed_mph,
            "verdict": self.verdict(),
        }

    def verdict(self) -> str:
        """One line: tip-up or not, with the numbers.

        Returns
        -------
        str
        """
        if self.tip_up:
            first = min((r for r in self.runs if r["tip_up"]), key=lambda r: r["speed_mph"])
            return (
                f"tips up at {first['speed_mph']:g} mph (first steer {first['direction']}): both "
                f"wheels of a side {first['max_two_wheel_lift_mm']:.0f} mm up (limit "
                f"{TIP_UP_LIFT * 1000:.0f} mm), peak roll {first['max_roll_deg']:.1f} deg; SSF {self.ssf:.2f}"
            )
        worst = max(self.runs, key=lambda r: r["max_two_wheel_lift_mm"])
        return (
            f"no tip-up up to {max(r['speed_mph'] for r in self.runs):g} mph either way: at most "
            f"{worst['max_two_wheel_lift_mm']:.0f} mm "
            f"lift of both wheels of a side (tip-up at {TIP_UP_LIFT * 1000:.0f} mm), peak roll "
            f"{max(r['max_roll_deg'] for r in self.runs):.1f} deg; SSF {self.ssf:.2f}"
        )


def run(vehicle, *, runner=run_tasks, speeds_mph=SPEEDS_MPH, repeats: int = 3, dt: float = 1e-3):
    """The NCAP fishhook test.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    runner : callable
        Task runner (``rollover.standards.tasks.run_tasks`` or a parallel one).
    speeds_mph : sequence of float
        The speed ladder [mph].
    repeats : int
        Slowly-increasing-steer runs each side.
    dt : float
        Integration step [s].

    Returns
    -------
    NcapFishhookResult
    """
    reference_runs, angle = reference_steer(vehicle, REFERENCE_SPEED, repeats, runner, dt)
    tasks = [(vehicle, AMPLITUDE_FACTOR * angle, d, s, dt) for d in ("left", "right") for s in speeds_mph]
    results = runner(fishhook_run, tasks)
    runs = []
    for direction in ("left", "right"):
        for r in (r for r in results if r["direction"] == direction):
            runs.append(r)
            if r["tip_up"]:
                break  # a direction stops at its first tip-up
    return NcapFishhookResult(vehicle.name, vehicle.static_stability_factor, reference_runs, angle, runs)
