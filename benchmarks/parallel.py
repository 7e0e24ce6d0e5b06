"""Throughput of the run engine: many simulations on every core, and a battery's speed-up.

Run: python benchmarks/parallel.py [--sims 1000] [--battery-runs 240] [--workers 2] [--json]

1. ``--sims`` ten-second simulations without the monitor (tall_suv fishhooks over a grid of
   entry speed and handwheel amplitude, the sweep's runs: ``rollover.jobs.sweep``) on
   ``--workers`` processes; target: 1,000 in at most 60 s on 2 cores.
2. ``--battery-runs`` runs of the default battery with the monitor (every k-th run of its
   plan, so all vehicles and maneuvers are in), on 1 and on ``--workers`` processes, one
   after the other in this run; target: at least 1.7 x faster on 2 workers. The critical
   speeds are found once, before the timing.

Wall times and CPU times (this process and its children) are printed: on a shared machine
the wall-time speed-up is bounded by the cores the other work leaves free, so the load
average at the start and at the end is printed too. ``--skip-battery`` runs part 1 only.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import time

import numpy as np


def _cpu() -> float:
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _timed(fn):
    w, c = time.perf_counter(), _cpu()
    out = fn()
    return time.perf_counter() - w, _cpu() - c, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sims", type=int, default=1000)
    ap.add_argument("--battery-runs", type=int, default=240)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--skip-battery", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    from rollover.evaluation import Battery, plan, run_key, run_one
    from rollover.jobs.sweep import grid, sweep_table
    from rollover.runtime.engine import Task, run_many

    result: dict = {"load_average_start": os.getloadavg()[0], "workers": args.workers}
    n_speed = int(np.ceil(np.sqrt(args.sims)))
    n_amp = int(np.ceil(args.sims / n_speed))
    speeds = tuple(np.linspace(40.0, 100.0, n_speed).round(6))
    amps = tuple(np.linspace(100.0, 300.0, n_amp).round(6))
    runs = grid({"speed": speeds, "amplitude": amps})[: args.sims]
    wall, cpu, table = _timed(
        lambda: sweep_table("tall_suv", "fishhook", runs, duration=10.0, workers=args.workers)
    )
    result["sims"] = {
        "runs": len(table),
        "simulated_s_each": 10.0,
        "wall_s": wall,
        "cpu_s": cpu,
        "target_wall_s": 60.0,
        "rollovers": int(table["rollover"].sum()),
    }
    if not args.skip_battery:
        battery = Battery()
        specs, _ = plan(battery, workers=args.workers)
        step = max(1, len(specs) // args.battery_runs)
        chosen = specs[::step][: args.battery_runs]
        tasks = [Task(run_key(s, battery), run_one, (s, battery)) for s in chosen]
        timings = {}
        for w in (1, args.workers):
            wall, cpu, _ = _timed(lambda w=w: run_many(tasks, workers=w))
            timings[w] = (wall, cpu)
        (w1, c1), (w2, c2) = timings[1], timings[args.workers]
        result["battery"] = {
            "runs": len(tasks),
            "wall_s_1_worker": w1,
            "cpu_s_1_worker": c1,
            f"wall_s_{args.workers}_workers": w2,
            f"cpu_s_{args.workers}_workers": c2,
            "speedup_wall": w1 / w2,
            "target_speedup": 1.7,
        }
    result["load_average_end"] = os.getloadavg()[0]
    if args.json:
        print(json.dumps(result))
        return
    s = result["sims"]
    start, end = result["load_average_start"], result["load_average_end"]
    print(f"load average at the start {start:.1f}, at the end {end:.1f}")
    print(
        f"{s['runs']} ten-second simulations (no monitor) on {args.workers} workers: "
        f"{s['wall_s']:.1f} s wall, "
        f"{s['cpu_s']:.1f} s CPU (target <= 60 s wall); {s['rollovers']} roll over"
    )
    if "battery" in result:
        b = result["battery"]
        print(
            f"battery of {b['runs']} runs with the monitor: 1 worker {b['wall_s_1_worker']:.1f} s wall "
            f"({b['cpu_s_1_worker']:.1f} s CPU), {args.workers} workers "
            f"{b[f'wall_s_{args.workers}_workers']:.1f} s wall "
            f"({b[f'cpu_s_{args.workers}_workers']:.1f} s CPU): "
            f"{b['speedup_wall']:.2f} x faster (target 1.7 x)"
        )


if __name__ == "__main__":
    main()
