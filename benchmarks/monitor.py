"""Cost of RolloverMonitor.update with a 2 s prediction every sample (median and p99).

Run: python benchmarks/monitor.py [--json]

Over the bundled sample log (tall_suv fishhook at 50 mph, 100 Hz, tips up): every sample
runs the EKF, the bank estimate and the nominal 2 s full-car prediction; after a large steer
the nominal reversal continuation; near lift the ensemble's (member, continuation) pairs
(``sigma_per_update`` a sample, all of them when the gate opens: the max) and the
reachable-set family (``reachable.per_update`` a sample, 0.25 s, stopping at lift). Compile
time is excluded (one warm-up pass). Target: median <= 1 ms, p99 <= 3 ms.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from rollover import load_vehicle
from rollover.estimation import signals as S
from rollover.mainjob import SAMPLE_VEHICLE, read_sample
from rollover.monitor import RolloverMonitor


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    v = load_vehicle(SAMPLE_VEHICLE)
    log = read_sample()
    z_all = S.measurement_matrix(log)
    t_all = log["t"].to_numpy()
    times = []
    for rep in range(args.repeat + 1):
        mon = RolloverMonitor(v)
        for t, z in zip(t_all, z_all, strict=True):
            t0 = time.perf_counter()
            mon.update(float(t), z)
            if rep:  # the first pass compiles
                times.append(time.perf_counter() - t0)
    times.sort()
    median = statistics.median(times) * 1e3
    p99 = times[int(0.99 * (len(times) - 1))] * 1e3
    out = {"median_ms": median, "p99_ms": p99, "max_ms": times[-1] * 1e3, "samples": len(times)}
    if args.json:
        print(json.dumps(out))
        return
    print(f"RolloverMonitor.update, 2 s prediction every sample ({len(times)} samples of the sample log):")
    print(f"  median {median:.3f} ms, p99 {p99:.3f} ms, max {out['max_ms']:.3f} ms")
    print(f"  = {10.0 / median:.1f} x real time at 100 Hz (median)")


if __name__ == "__main__":
    main()
