"""Write the bundled sample log: tall_suv, NHTSA fishhook at 50 mph (it tips up and rolls
over), 100 Hz default sensors (seed 7) plus the truth columns roll and ltr.

Run: python tools/docs/make_sample_log.py
"""

from __future__ import annotations

from rollover import build, load_vehicle, simulate
from rollover.jobs.log_run import SAMPLE_VEHICLE, sample_log_path
from rollover.physics.sensors import with_measurements
from rollover.units import MPH


def main() -> None:
    v = load_vehicle(SAMPLE_VEHICLE)
    speed = 50 * MPH
    res = simulate(v, build("fishhook", v, speed), speed, duration=6.0, dt=1e-3, record_every=10)
    log = with_measurements(res.table, seed=7)
    cols = ["t", *[c for c in log.columns if c.startswith("meas_")], "roll", "ltr"]
    path = sample_log_path()
    log[cols].to_csv(path, index=False, float_format="%.6g")
    print(
        f"{path}: {len(log)} rows; two-wheel lift {res.events['two_wheel_lift']:.3f} s, rollover {res.events['rollover']:.3f} s"
    )


if __name__ == "__main__":
    main()
