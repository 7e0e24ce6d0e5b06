"""Cost of RolloverMonitor.update with a 2 s prediction every sample (median and p99).

Run: python benchmarks/monitor.py [--json]

Over the bundled sample log (tall_suv fishhook at 50 mph, 100 Hz, tips up): every sample
runs the EKF, the bank estimate and the nominal 2 s full-car prediction; after a large steer
the nominal reversal continuation; near lift the ensemble's (member, continuation) pairs
(``sigma_per_update`` a sample, all of them when the gate opens: the max) and the
reachable-set family (``reachable.per_update`` a sample, 0.25 s, stopping at lift). Compile
time is excluded (one warm-up pass). Target: median <= 1 ms, p99 <= 3 ms.

Twice, alternating passes: as the sample runs (the online CG estimate is not in before the
fishhook, so the predictors take the file's CG), and with the estimate in from the first
sample (a monitor handed a CG prior, as after a lead-in): then the alerts are decided at the
CG's upper quantile and a second ensemble at the estimate reports the probabilities
(``cg_height_estimate.margin_sigmas``), which near lift doubles the ensemble's work. The
ratio of the two medians and p99s is measured in the same run.

A third case turns everything on (issue 25's cost target, median <= 1 ms, p99 <= 3 ms): the
CG estimate in from the first sample, the lift margin at 0.05 and the grip estimate
(``MonitorSettings.lift_margin``, ``grip_estimate``; both off by default), in the same
alternating passes.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from rollover import load_vehicle
from rollover.estimation import signals as S
from rollover.mainjob import SAMPLE_VEHICLE, read_sample
from rollover.monitor import MonitorSettings, RolloverMonitor

# issue 25's "everything on": the options that are off by default, at the values its notes measure
ALL_ON = MonitorSettings(lift_margin=0.05, grip_estimate=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    v = load_vehicle(SAMPLE_VEHICLE)
    log = read_sample()
    z_all = S.measurement_matrix(log)
    t_all = log["t"].to_numpy()
    prior = (v.body.cg_height, 0.02)  # an estimate in from the start: the file's CG, 2 cm sigma
    times: dict[str, list[float]] = {"file": [], "estimate_in": [], "all_on": []}
    for rep in range(args.repeat + 1):
        for case in times:
            mon = RolloverMonitor(
                v,
                ALL_ON if case == "all_on" else None,
                cg_height_prior=None if case == "file" else prior,
            )
            for t, z in zip(t_all, z_all, strict=True):
                t0 = time.perf_counter()
                mon.update(float(t), z)
                if rep:  # the first pass compiles
                    times[case].append(time.perf_counter() - t0)
    figures = {}
    for case, ts in times.items():
        ts.sort()
        figures[case] = {
            "median_ms": statistics.median(ts) * 1e3,
            "p99_ms": ts[int(0.99 * (len(ts) - 1))] * 1e3,
            "max_ms": ts[-1] * 1e3,
            "samples": len(ts),
        }
    out = dict(figures["file"])
    for case in ("estimate_in", "all_on"):
        out[case] = figures[case]
        for key in ("median_ms", "p99_ms"):
            out[case][f"{key[:-3]}_ratio"] = figures[case][key] / figures["file"][key]
    if args.json:
        print(json.dumps(out))
        return
    n = out["samples"]
    print(f"RolloverMonitor.update, 2 s prediction every sample ({n} samples of the sample log):")
    print(f"  median {out['median_ms']:.3f} ms, p99 {out['p99_ms']:.3f} ms, max {out['max_ms']:.3f} ms")
    print(f"  = {10.0 / out['median_ms']:.1f} x real time at 100 Hz (median)")
    e = out["estimate_in"]
    print(
        f"with the online CG estimate in (two ensembles near lift): median {e['median_ms']:.3f} ms "
        f"({e['median_ratio']:.2f} x), p99 {e['p99_ms']:.3f} ms ({e['p99_ratio']:.2f} x), "
        f"max {e['max_ms']:.3f} ms"
    )
    a = out["all_on"]
    print(
        f"everything on (CG estimate in, lift margin 0.05, grip estimate): median {a['median_ms']:.3f} ms "
        f"({a['median_ratio']:.2f} x), p99 {a['p99_ms']:.3f} ms ({a['p99_ratio']:.2f} x), "
        f"max {a['max_ms']:.3f} ms"
    )


if __name__ == "__main__":
    main()
