"""Cost of RolloverMonitor.update with a 2 s prediction every sample (median and p99).

Run: python benchmarks/monitor.py [--json] [--repeat N] [--against REF]

Over the bundled sample log (tall_suv fishhook at 50 mph, 100 Hz, tips up): every sample
runs the EKF, the bank estimate and the nominal 2 s full-car prediction; after a large steer
the nominal reversal continuation; near lift the ensemble's (member, continuation) pairs
(``sigma_per_update`` a sample, all of them when the gate opens: the max) and the
reachable-set family (``reachable.per_update`` a sample, 0.25 s, stopping at lift). Compile
time is excluded (one warm-up pass).

Three cases, in alternating passes:

- ``file``: as the sample runs (the online CG estimate is not in before the fishhook, so the
  predictors take the file's CG);
- ``estimate_in``: the estimate in from the first sample (a monitor handed a CG prior, as
  after a lead-in): the alerts are decided at the CG's upper quantile and a second ensemble at
  the estimate reports the probabilities (``cg_height_estimate.margin_sigmas``), which near
  lift doubles the ensemble's work;
- ``all_on``: everything on: the estimate in, the lift margin at 0.05 and the grip estimate
  (``MonitorSettings.lift_margin``, ``grip_estimate``). Targets: median <= 1 ms and p99 <= 3 ms
  (issue 25), median <= 0.5 ms and p99 <= 1.5 ms (issue 28).

Two figures a case: over every timed call (``median_ms``, ``p99_ms``, ``max_ms``: what a
sample costs on this machine as it is, other work included), and over each sample's least
time across the passes (``cost_median_ms``, ``cost_p99_ms``: the monitor's own cost, with the
machine's preemptions filtered out; the monitor is deterministic, so a sample does the same
work in every pass).

``--against REF`` measures a git revision of this repository in the same run: a detached
worktree of REF is made in a temporary directory, and the measurement runs in turn on this
tree and on REF's sources (each in its own process, ``--rounds`` times), so the ratio of the
two is taken under the same machine load. REF's first round compiles its kernels (kept in
its worktree only for the run).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASES = ("file", "estimate_in", "all_on")


def measure(repeat: int) -> dict:
    """Every case's per-call times, ``repeat`` passes after a warm-up: {case: [[ms a sample]]}."""
    from rollover import load_vehicle
    from rollover.estimation import signals as S
    from rollover.jobs.log_run import SAMPLE_VEHICLE, read_sample
    from rollover.monitor import MonitorSettings, RolloverMonitor

    # issue 25's "everything on": the options that are off by default, at the values its notes measure
    all_on = MonitorSettings(lift_margin=0.05, grip_estimate=True)
    v = load_vehicle(SAMPLE_VEHICLE)
    log = read_sample()
    z_all = S.measurement_matrix(log)
    t_all = log["t"].to_numpy()
    prior = (v.body.cg_height, 0.02)  # an estimate in from the start: the file's CG, 2 cm sigma
    passes: dict[str, list[list[float]]] = {case: [] for case in CASES}
    for rep in range(repeat + 1):
        for case in CASES:
            mon = RolloverMonitor(
                v,
                all_on if case == "all_on" else None,
                cg_height_prior=None if case == "file" else prior,
            )
            times = []
            for t, z in zip(t_all, z_all, strict=True):
                t0 = time.perf_counter()
                mon.update(float(t), z)
                times.append((time.perf_counter() - t0) * 1e3)
            if rep:  # the first pass compiles
                passes[case].append(times)
    return passes


def figures(passes: dict[str, list[list[float]]]) -> dict:
    """Median, p99 and max over every call, and over each sample's least time [ms]."""
    out = {}
    for case, runs in passes.items():
        every = sorted(t for run in runs for t in run)
        least = np.min(np.array(runs), axis=0)
        out[case] = {
            "median_ms": statistics.median(every),
            "p99_ms": every[int(0.99 * (len(every) - 1))],
            "max_ms": every[-1],
            "cost_median_ms": float(np.median(least)),
            "cost_p99_ms": float(np.quantile(least, 0.99)),
            "samples": len(least),
            "passes": len(runs),
        }
    return out


def _child(src: Path, repeat: int) -> dict:
    """The measurement on the sources under ``src``, in a process of its own."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    out = subprocess.run(
        [sys.executable, __file__, "--measure-only", "--repeat", str(repeat)],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if out.returncode != 0:
        sys.exit(f"the measurement on {src} failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout)


def against(ref: str, repeat: int, rounds: int) -> dict:
    """This tree and REF measured in turn; each tree's passes pooled over the rounds."""
    with tempfile.TemporaryDirectory(prefix="rollover-baseline-") as tmp:
        base = Path(tmp) / "tree"
        made = subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(base), ref],
            capture_output=True,
            text=True,
        )
        if made.returncode != 0:  # an unknown revision: say so in one line, no traceback
            sys.exit(
                f"--against {ref}: not a revision of this repository ({made.stderr.strip().splitlines()[-1]})"
            )
        try:
            pooled = {"this": {c: [] for c in CASES}, "baseline": {c: [] for c in CASES}}
            for r in range(rounds):
                for name, src in (("this", ROOT / "src"), ("baseline", base / "src")):
                    print(f"round {r + 1}/{rounds}: {name}", file=sys.stderr)
                    for case, runs in _child(src, repeat).items():
                        pooled[name][case].extend(runs)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base)], check=False)
    this, baseline = figures(pooled["this"]), figures(pooled["baseline"])
    for case in CASES:
        for key in ("median_ms", "p99_ms", "cost_median_ms", "cost_p99_ms"):
            this[case][f"{key[:-3]}_ratio_to_baseline"] = this[case][key] / baseline[case][key]
    return {"ref": ref, "this": this, "baseline": baseline}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeat", type=int, default=3, help="Timed passes after the warm-up.")
    ap.add_argument("--against", metavar="REF", help="A git revision measured in turn in the same run.")
    ap.add_argument(
        "--rounds", type=int, default=2, help="Alternations of this tree and REF (with --against)."
    )
    ap.add_argument("--measure-only", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.measure_only:
        print(json.dumps(measure(args.repeat)))
        return
    if args.against:
        out = against(args.against, args.repeat, args.rounds)
        if args.json:
            print(json.dumps(out))
            return
        print(f"RolloverMonitor.update on the sample log, this tree against {out['ref']} in the same run:")
        for case in CASES:
            a, b = out["this"][case], out["baseline"][case]
            print(
                f"  {case:12s} median {a['median_ms']:.3f} ms "
                f"({a['median_ratio_to_baseline']:.2f} x {b['median_ms']:.3f}), "
                f"p99 {a['p99_ms']:.3f} ms ({a['p99_ratio_to_baseline']:.2f} x {b['p99_ms']:.3f}); "
                f"own cost median {a['cost_median_ms']:.3f} ms ({a['cost_median_ratio_to_baseline']:.2f} x), "
                f"p99 {a['cost_p99_ms']:.3f} ms ({a['cost_p99_ratio_to_baseline']:.2f} x)"
            )
        return
    out = figures(measure(args.repeat))
    for case in ("estimate_in", "all_on"):
        for key in ("median_ms", "p99_ms"):
            out[case][f"{key[:-3]}_ratio"] = out[case][key] / out["file"][key]
    if args.json:
        # the file case's figures at the top level, as before, the others under their names
        print(json.dumps({**out["file"], "estimate_in": out["estimate_in"], "all_on": out["all_on"]}))
        return
    f = out["file"]
    print(f"RolloverMonitor.update, 2 s prediction every sample ({f['samples']} samples of the sample log):")
    print(f"  median {f['median_ms']:.3f} ms, p99 {f['p99_ms']:.3f} ms, max {f['max_ms']:.3f} ms")
    print(f"  = {10.0 / f['median_ms']:.1f} x real time at 100 Hz (median)")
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
    print(
        "own cost (each sample's least time over the passes): "
        + ", ".join(
            f"{c} median {out[c]['cost_median_ms']:.3f} / p99 {out[c]['cost_p99_ms']:.3f} ms" for c in CASES
        )
    )


if __name__ == "__main__":
    main()
