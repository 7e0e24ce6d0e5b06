"""Speed of the full-car model: wall time per simulated second and the cost of one rhs.

Run: python benchmarks/simulate.py [--repeat N]

Prints, for a 10 s NHTSA fishhook at 80 km/h with a 1 ms RK4 step on one core:
the median wall time of the integration (compile excluded), the ratio to real time, and
the cost of one right-hand-side evaluation in microseconds (median of repeated batches).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

import numpy as np
from numba import njit

from rollover import Road, load_vehicle, reference_steer_angle, simulate
from rollover import maneuvers as M
from rollover import params as P
from rollover.driver import NEVER
from rollover.inputs import rhs_arguments
from rollover.integrate import RK4, run_fixed_step
from rollover.models import full_car as FC
from rollover.units import KMH


@njit(cache=False)
def _rhs_batch(n, t0, x, args, aux, dx):
    acc = 0.0
    for k in range(n):
        FC.full_car_rhs(t0 + 1e-4 * k, x, args, aux, dx)
        acc += dx[FC.ROLL_RATE]
    return acc


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--vehicle", default="thesis")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()

    vehicle = load_vehicle(args.vehicle)
    speed = 80 * KMH
    man = M.fishhook(6.5 * reference_steer_angle(vehicle), duration=10.0)
    p = P.pack(vehicle)
    road = Road.flat()
    x0 = FC.initial_state(vehicle, speed, p)
    rhs_args = rhs_arguments(p, road, man, speed)
    settings, switch = rhs_args.settings, rhs_args.switch
    n_steps = 10_000

    def integrate() -> float:
        switch[0] = NEVER
        t = time.perf_counter()
        run_fixed_step(
            FC.full_car_rhs,
            x0,
            0.0,
            1e-3,
            n_steps,
            RK4.a,
            RK4.b,
            RK4.c,
            rhs_args,
            switch,
            settings,
            FC.N_AUX,
            FC.ROLL,
            FC.ROLL_RATE,
            1.2,
            1,
        )
        return time.perf_counter() - t

    integrate()  # compile
    walls = [integrate() for _ in range(args.repeat)]
    wall = statistics.median(walls)

    aux = np.zeros(FC.N_AUX)
    dx = np.zeros(FC.N_STATES)
    x_mid = x0.copy()
    x_mid[FC.ROLL] = 0.05
    x_mid[FC.YAW_RATE] = 0.3
    x_mid[FC.VY_ROAD] = -0.5
    _rhs_batch(10, 1.2, x_mid, rhs_args, aux, dx)
    batch = 200_000
    per_call = []
    for _ in range(7):
        t = time.perf_counter()
        _rhs_batch(batch, 1.2, x_mid, rhs_args, aux, dx)
        per_call.append((time.perf_counter() - t) / batch)
    rhs_us = statistics.median(per_call) * 1e6

    # the whole user-facing call (table and events included), for reference
    t = time.perf_counter()
    simulate(vehicle, man, speed)
    api_wall = time.perf_counter() - t

    result = {
        "vehicle": vehicle.name,
        "maneuver": "fishhook 6.5 A, 80 km/h, 10 s, RK4 1 ms",
        "wall_s_per_simulated_s": wall / 10.0,
        "times_real_time": 10.0 / wall,
        "rhs_us": rhs_us,
        "step_us": wall / n_steps * 1e6,
        "simulate_call_s": api_wall,
        "target_times_real_time": 1000.0,
    }
    if args.json:
        print(json.dumps(result))
        return
    print(f"full-car model, {result['maneuver']}, vehicle {vehicle.name}")
    print(
        f"  integration wall time per simulated second: {result['wall_s_per_simulated_s'] * 1e3:.2f} ms "
        f"(median of {args.repeat})"
    )
    print(f"  faster than real time:                      {result['times_real_time']:.0f} x (target 1000 x)")
    print(f"  one RK4 step:                               {result['step_us']:.2f} us")
    print(f"  one right-hand side:                        {result['rhs_us']:.3f} us")
    print(f"  simulate() call incl. table and events:     {api_wall * 1e3:.1f} ms")
    assert math.isfinite(wall)


if __name__ == "__main__":
    main()
