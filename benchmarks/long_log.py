"""Memory and time of estimating over an hour of 100 Hz sensor data, read in chunks.

Run: python benchmarks/long_log.py [--hours 1.0] [--observer dynamic | --monitor]

Writes a synthetic log (a simulated 60 s drive repeated with shifted time stamps) to a
temporary CSV, then runs ``rollover estimate``'s chunked path over it -- or, with
``--monitor``, the main job's (``rollover run``: the monitor with a 2 s prediction every
sample, statuses written a chunk at a time) -- and prints the peak resident memory and the
time.
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

from rollover import load_vehicle, reference_steer_angle, simulate
from rollover.estimation.runner import estimate_stream
from rollover.io.logs import iter_log
from rollover.io.tables import TableWriter
from rollover.maneuvers import standard as M
from rollover.physics.sensors import measure
from rollover.units import KMH


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--observer", default="dynamic")
    ap.add_argument("--monitor", action="store_true", help="Run the rollover monitor (the main job).")
    args = ap.parse_args()
    v = load_vehicle("thesis")
    a = reference_steer_angle(v)
    res = simulate(v, M.sine_with_dwell(2 * a, duration=60.0), 80 * KMH, record_every=10)
    block = measure(res.table, seed=1)
    block = block.iloc[:-1]
    period = float(block["t"].iloc[-1] - block["t"].iloc[0]) + 0.01
    repeats = int(np.ceil(args.hours * 3600 / period))
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "hour.csv"
        with TableWriter(log) as w:
            for r in range(repeats):
                w.write(block.assign(t=block["t"] + r * period))
        rows = repeats * len(block)
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        t0 = time.perf_counter()
        n = 0
        if args.monitor:
            from rollover.jobs.log_run import run_log

            summary, _ = run_log(iter_log(log), v, Path(tmp) / "run")
            n = summary["samples"]
        else:
            with TableWriter(Path(tmp) / "est.csv") as w:
                for est in estimate_stream(iter_log(log), args.observer, v):
                    w.write(est)
                    n += len(est)
        wall = time.perf_counter() - t0
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    what = "the monitor (2 s prediction every sample)" if args.monitor else args.observer
    print(f"{what} over {rows} samples ({rows / 100 / 3600:.2f} h at 100 Hz), read and written in chunks")
    print(f"  wall time {wall:.1f} s ({wall / n * 1e6:.1f} us a sample)")
    print(f"  peak resident memory {peak:.0f} MB (before the run {before:.0f} MB)")


if __name__ == "__main__":
    main()
