"""How many updates the monitor's online CG gets in the battery's maneuvers (docs/estimation.md).

Run: python tools/analysis/cg_online_updates.py

The first 6 s of each default-battery maneuver at 60 km/h, nominal truth, sensor seed 1.
"""

from __future__ import annotations

from rollover import load_vehicle, simulate
from rollover.monitor import MonitorSettings, RolloverMonitor, run_over
from rollover.physics.sensors import with_measurements
from rollover.standards.procedures import build


def main() -> None:
    print(
        "| vehicle | maneuver | peak a_y [m/s^2] | RLS updates | CG used [m] | file [m] |\n|---|---|---|---|---|---|"
    )
    for name in ("tall_suv", "thesis"):
        v = load_vehicle(name)
        for maneuver in ("fishhook", "j-turn"):
            speed = 60 / 3.6
            res = simulate(v, build(maneuver, v, speed), speed, dt=1e-3, record_every=10)
            mon = RolloverMonitor(v, MonitorSettings(cg_height_online=True))
            run_over(mon, with_measurements(res.table.iloc[:600], seed=1))
            print(
                f"| {name} | {maneuver} | {res.table['ay'].abs().max():.1f} | {mon.cg_tracker.estimator.updates} "
                f"| {mon.cg_height:.3f} | {v.body.cg_height:.2f} |"
            )


if __name__ == "__main__":
    main()
