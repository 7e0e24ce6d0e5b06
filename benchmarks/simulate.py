"""Speed of the full-car model: wall time per simulated second and the cost of one rhs.

Run: python benchmarks/simulate.py [--repeat N] [--json]

Prints, for a 10 s NHTSA fishhook at 80 km/h on one core, at the default setting of
``rollover.simulate`` (the exponential RK4 ``etdrk4`` at 5 ms) and, measured in the same run
for comparison, at the old default (RK4 at 1 ms): the median wall and CPU time of the
integration (compile excluded), the ratio to real time, the whole ``simulate()`` call (table
and events included), and the cost of one right-hand-side evaluation in microseconds (median
of repeated batches). The roll error of each setting against a tight reference is
``benchmarks/work_precision.py``'s job.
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
from rollover.integration.records import rhs_arguments
from rollover.integration.solvers import EXPONENTIAL, RK4
from rollover.maneuvers import standard as M
from rollover.maneuvers.record import NEVER
from rollover.models import full_car as FC
from rollover.physics import params as P
from rollover.sim.model_specs import get_model
from rollover.sim.step_size import FAST_DT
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
    spec = get_model("full")
    x0 = spec.initial_state(vehicle, speed, p)
    rhs_args = rhs_arguments(p, road, man, speed, spec.options(vehicle))
    duration = 10.0

    def runner(method: str, dt: float):
        n = int(round(duration / dt))

        def run() -> None:
            rhs_args.switch[0] = NEVER
            if method == EXPONENTIAL:
                spec.run_exponential(x0, 0.0, dt, n, rhs_args, 1.2)
            else:
                spec.run_fixed(x0, 0.0, dt, n, RK4, rhs_args, 1.2)

        return run

    def timed(fn) -> tuple[float, float]:
        fn()  # compile
        walls, cpus = [], []
        for _ in range(args.repeat):
            w, c = time.perf_counter(), time.process_time()
            fn()
            walls.append(time.perf_counter() - w)
            cpus.append(time.process_time() - c)
        return statistics.median(walls), statistics.median(cpus)

    settings_timed = {}
    for label, method, dt in (("default", EXPONENTIAL, FAST_DT), ("rk4_1ms", "rk4", 1e-3)):
        wall, cpu = timed(runner(method, dt))
        settings_timed[label] = {"method": method, "dt_s": dt, "wall_s": wall, "cpu_s": cpu}

    def api_call() -> None:
        simulate(vehicle, man, speed)

    api_wall, api_cpu = timed(api_call)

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

    default = settings_timed["default"]
    result = {
        "vehicle": vehicle.name,
        "maneuver": "fishhook 6.5 A, 80 km/h, 10 s",
        "default_method": default["method"],
        "default_dt_s": default["dt_s"],
        "wall_s_per_simulated_s": default["wall_s"] / duration,
        "times_real_time": duration / default["wall_s"],
        "times_real_time_cpu": duration / default["cpu_s"],
        "rk4_1ms_times_real_time": duration / settings_timed["rk4_1ms"]["wall_s"],
        "default_over_rk4_1ms_speedup": settings_timed["rk4_1ms"]["wall_s"] / default["wall_s"],
        "simulate_call_s": api_wall,
        "simulate_call_times_real_time": duration / api_wall,
        "rhs_us": rhs_us,
        "target_times_real_time": 1000.0,
    }
    if args.json:
        print(json.dumps(result))
        return
    print(f"full-car model, {result['maneuver']}, vehicle {vehicle.name}, one core, median of {args.repeat}")
    for label, st in settings_timed.items():
        name = f"{st['method']} {st['dt_s'] * 1e3:g} ms" + (" (default)" if label == "default" else "")
        print(
            f"  {name:<24} integration {st['wall_s'] * 1e3:7.2f} ms wall, {st['cpu_s'] * 1e3:7.2f} ms CPU: "
            f"{duration / st['wall_s']:6.0f} x real time (wall), {duration / st['cpu_s']:6.0f} x (CPU)"
        )
    print(f"  default against RK4 1 ms, same run:   {result['default_over_rk4_1ms_speedup']:.2f} x faster")
    print(
        f"  simulate() call at the default, table and events included: {api_wall * 1e3:.1f} ms "
        f"({result['simulate_call_times_real_time']:.0f} x real time); target 1000 x"
    )
    print(f"  one right-hand side:                        {result['rhs_us']:.3f} us")
    assert math.isfinite(api_wall)


if __name__ == "__main__":
    main()
