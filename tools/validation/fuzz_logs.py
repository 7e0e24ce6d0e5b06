"""The fault and fuzz battery at full size (issue 15): prints the cases run and the crashes.

Run: python tools/validation/fuzz_logs.py [--cases 10000] [--monitor-cases 100] [--slip-cases 1000]
[--run-cases 10] [--seed 0]; ``--cases 0 --monitor-cases 0`` runs the slips alone (issue 26).

Writes one short simulated drive as CSV, Parquet, MDF4, CAN traces (ASC, BLF, candump log,
TRC) with a DBC and a ROS 2 bag, then generates ``--cases`` broken variants (truncated,
bytes flipped, inserted, zeroed or deleted, duplicated and backward timestamps, NaN and inf,
unit slips, wrong DLCs, a bad DBC, a bag missing a topic, broken signal maps) and reads each
as ``rollover convert`` would; then ``--monitor-cases`` sensor faults (bias steps, stuck
values, dropouts, spikes, a sensor dying mid-run) through ``rollover run``'s job. A crash
is any outcome but a one-line error or a finite, flagged result (tests/_fuzz_cases.py);
the exit status is 1 when there is one. The cases are the same as tests/test_fuzz.py's,
drawn from ``--seed``.

Then (issue 26) ``--slip-cases`` unit and clock slips of the bundled sample (a fishhook:
it corners) written as CSV, MDF4 and CAN traces with a DBC: a clock in ms or us, a clock
stretched or made absolute, a speed in km/h or mph, an acceleration in g, deg/s against
rad/s, sign flips, an FRD IMU read as FLU, a suspension in mm, one slip or two at once.
Each must be refused with its cause or flagged; the counts (refused / flagged / silent)
are printed and any silent case (or a refusal naming another cause) exits 1.
``--run-cases`` of them go end to end through ``rollover run``.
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

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
import _fuzz_cases as F  # noqa: E402
from rollover.jobs.log_run import read_sample  # noqa: E402
from rollover.vehicle.record import load_vehicle  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=10000, help="reader and signal-map cases")
    ap.add_argument("--monitor-cases", type=int, default=100, help="sensor-fault cases through the monitor")
    ap.add_argument("--slip-cases", type=int, default=1000, help="unit and clock slips (issue 26)")
    ap.add_argument("--run-cases", type=int, default=10, help="slips through `rollover run` end to end")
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
        silent = slips(args, rng, tmp, read_sample())
    total = args.cases + args.monitor_cases
    print(f"cases by kind: {dict(sorted(kinds.items()))}")
    print(
        f"{total} cases ({args.cases} reader, {args.monitor_cases} monitor) in {time.perf_counter() - t0:.0f} s: "
        f"{len(crashes)} crashes"
    )
    sys.exit(1 if crashes or silent else 0)


def slips(args, rng, tmp: Path, drive) -> int:
    """The unit and clock slips; returns the number of silent (or wrongly explained) cases."""
    from click.testing import CliRunner

    from rollover.cli import main as cli

    t0 = time.perf_counter()
    outcomes: collections.Counter = collections.Counter()
    by_format: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    bad = 0
    for _ in range(args.slip_cases):
        case = F.make_slip_case(drive, rng, tmp / "slip")
        outcome, said = F.check_slip_case(case)
        outcomes[outcome] += 1
        by_format[case.kind][outcome] += 1
        if outcome not in ("refused", "flagged", "absorbed"):
            bad += 1
            print(f"{outcome}: {case.name}: {said}", flush=True)
    runner = CliRunner()
    run_outcomes: collections.Counter = collections.Counter()
    for _ in range(args.run_cases):
        case = F.make_slip_case(drive, rng, tmp / "slip")
        extra = [] if case.signals is None else ["--signals", str(case.signals)]
        extra += [] if case.dbc is None else ["--dbc", str(case.dbc)]
        out = tmp / "runout"
        res = runner.invoke(
            cli,
            ["run", str(case.log), "--vehicle", "tall_suv", *extra, "--out", str(out), "--no-plot", "--json"],
        )
        if res.exit_code == 1 and "Traceback" not in res.output:
            outcome = "refused"
        elif res.exit_code == 0:
            import json

            summary = json.loads(res.stdout)
            flagged = summary.get("plausibility_warnings") or summary.get("clock_start_s")
            outcome = "flagged" if flagged else "silent"
        else:
            outcome = "crash"
        run_outcomes[outcome] += 1
        if outcome not in ("refused", "flagged"):
            bad += 1
            print(f"rollover run {outcome}: {case.name}: {res.output[-400:]}", flush=True)
    print(f"slip cases by format: { {k: dict(v) for k, v in sorted(by_format.items())} }")
    print(
        f"{args.slip_cases} slip cases in {time.perf_counter() - t0:.0f} s: "
        f"refused {outcomes['refused']}, flagged {outcomes['flagged']}, silent {outcomes['silent']}, "
        f"refused for another cause {outcomes['wrong cause']}, crashes {outcomes['crash']}; "
        f"absorbed {outcomes['absorbed']} (an absolute clock the ASC reader reads from 0: right as read)"
    )
    print(
        f"{args.run_cases} through rollover run: refused {run_outcomes['refused']}, flagged "
        f"{run_outcomes['flagged']}, silent {run_outcomes['silent']}, crashes {run_outcomes['crash']}"
    )
    print(f"not generated, undetectable from the log alone: {', '.join(F.UNDETECTABLE)}")
    return bad


if __name__ == "__main__":
    main()
