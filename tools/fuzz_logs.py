"""The fault and fuzz battery at full size (issue 15): prints the cases run and the crashes.

Run: python tools/fuzz_logs.py [--cases 10000] [--monitor-cases 100] [--seed 0]

Writes one short simulated drive as CSV, Parquet, MDF4, CAN traces (ASC, BLF, candump log,
TRC) with a DBC and a ROS 2 bag, then generates ``--cases`` broken variants (truncated,
bytes flipped, inserted, zeroed or deleted, duplicated and backward timestamps, NaN and inf,
unit slips, wrong DLCs, a bad DBC, a bag missing a topic, broken signal maps) and reads each
as ``rollover convert`` would; then ``--monitor-cases`` sensor faults (bias steps, stuck
values, dropouts, spikes, a sensor dying mid-run) through ``rollover run``'s job. A crash
is any outcome but a one-line error or a finite, flagged result (tests/_fuzz_cases.py);
the exit status is 1 when there is one. The cases are the same as tests/test_fuzz.py's,
drawn from ``--seed``.
"""

from __future__ import annotations

import argparse
import collections
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import _fuzz_cases as F  # noqa: E402
from rollover.mainjob import read_sample  # noqa: E402
from rollover.vehicle import load_vehicle  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=10000, help="reader and signal-map cases")
    ap.add_argument("--monitor-cases", type=int, default=100, help="sensor-fault cases through the monitor")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--keep", default=None, help="copy every crashing case's files into this directory")
    args = ap.parse_args()
    warnings.simplefilter("ignore")  # the writers of the broken files warn; the readers' output is checked
    rng = np.random.default_rng(args.seed)
    crashes: list[str] = []
    kinds: collections.Counter = collections.Counter()
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        bases = F.Bases(tmp / "base", F.short_drive())
        for i in range(args.cases):
            case = F.make_case(bases, rng, tmp / "case")
            kinds[case.name.split(":")[0].split()[0]] += 1
            problem = F.check_reader_case(case)
            if problem:
                crashes.append(problem)
                print(f"crash: {problem}", flush=True)
                if args.keep:
                    import shutil

                    dst = Path(args.keep) / f"case_{i}"
                    dst.mkdir(parents=True, exist_ok=True)
                    for src in (case.log, case.signals, case.dbc):
                        if src is not None and src.is_dir():
                            shutil.copytree(src, dst / src.name, dirs_exist_ok=True)
                        elif src is not None:
                            shutil.copy(src, dst / src.name)
            if (i + 1) % 1000 == 0:
                print(
                    f"{i + 1} reader cases, {len(crashes)} crashes, {time.perf_counter() - t0:.0f} s",
                    flush=True,
                )
        vehicle = load_vehicle("tall_suv")
        drive = read_sample()
        for _ in range(args.monitor_cases):
            log, what, channel, flagged = F.sensor_fault(drive, rng)
            kinds[f"monitor {what.split()[0]}"] += 1
            problem = F.check_monitor_case(log, channel, flagged, vehicle, tmp / "run", what)
            if problem:
                crashes.append(problem)
                print(f"crash: {problem}", flush=True)
    total = args.cases + args.monitor_cases
    print(f"cases by kind: {dict(sorted(kinds.items()))}")
    print(
        f"{total} cases ({args.cases} reader, {args.monitor_cases} monitor) in {time.perf_counter() - t0:.0f} s: "
        f"{len(crashes)} crashes"
    )
    sys.exit(1 if crashes else 0)


if __name__ == "__main__":
    main()
