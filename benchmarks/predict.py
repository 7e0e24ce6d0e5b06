"""Cost of one prediction of the monitor's predictor (full car, 2 s horizon, 10 ms Heun).

Run: python benchmarks/predict.py [--horizon 2.0] [--dt 0.01] [--method heun]

The streaming monitor (issue 5) calls this once a sample; the figure bounds its cost.
"""

from __future__ import annotations

import argparse
import statistics
import time

from rollover import load_vehicle
from rollover.models import full_car as FC
from rollover.sim.fast_predictor import FastPredictor


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizon", type=float, default=2.0)
    ap.add_argument("--dt", type=float, default=1e-2)
    ap.add_argument("--method", default="heun")
    ap.add_argument("--repeat", type=int, default=200)
    args = ap.parse_args()
    v = load_vehicle("thesis")
    fast = FastPredictor(v, horizon=args.horizon, dt=args.dt, method=args.method)
    x = FC.initial_state(v, 22.0)
    x[FC.ROLL] = 0.05
    x[FC.YAW_RATE] = 0.3
    fast.predict(x, 0.5)  # compile
    times = []
    for _ in range(args.repeat):
        t = time.perf_counter()
        fast.predict(x, 0.5)
        times.append(time.perf_counter() - t)
    times.sort()
    p99 = times[int(0.99 * (len(times) - 1))]
    print(f"fast predictor, {args.horizon:g} s horizon, {args.dt * 1000:g} ms {args.method}, full-car model:")
    print(f"  median {statistics.median(times) * 1e3:.2f} ms, p99 {p99 * 1e3:.2f} ms ({args.repeat} calls)")


if __name__ == "__main__":
    main()
