"""Cost of each observer per sample at 100 Hz (median over a 10 s sine-with-dwell log).

Run: python benchmarks/estimate.py [--json]

Compile time is excluded: each observer runs once before it is timed.
"""

from __future__ import annotations

import argparse
import json
import time

from rollover import load_vehicle, reference_steer_angle, simulate
from rollover.estimation.runner import estimate
from rollover.maneuvers import standard as M
from rollover.physics.sensors import with_measurements
from rollover.units import KMH

OBSERVERS = ("integrator", "kinematic", "dynamic", "ekf", "iekf", "ukf", "ekf-full", "thesis")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    v = load_vehicle("thesis")
    a = reference_steer_angle(v)
    res = simulate(v, M.sine_with_dwell(3 * a, duration=10.0), 80 * KMH)
    log = with_measurements(res.table, seed=1).drop(columns=["roll"])
    out = {}
    for obs in OBSERVERS:
        estimate(log.iloc[:50], obs, v)  # compile
        best = []
        for _ in range(args.repeat):
            t = time.perf_counter()
            estimate(log, obs, v)
            best.append((time.perf_counter() - t) / len(log) * 1e6)
        out[obs] = sorted(best)[len(best) // 2]
    if args.json:
        print(json.dumps({"us_per_sample": out, "samples": len(log), "rate_hz": 100}))
        return
    print(f"observer cost per sample at 100 Hz ({len(log)} samples, median of {args.repeat} runs)")
    for obs, us in out.items():
        print(f"  {obs:10s} {us:9.1f} us   ({10000 / us:7.1f} x real time)")


if __name__ == "__main__":
    main()
