"""Cold compile cost: CPU time and peak memory of the first simulations in a fresh process.

Run: python benchmarks/compile.py [--case default|mf61|adaptive|rk4|switching ...] [--json]

Each case runs in its own Python process with an empty numba cache directory (a temporary
``NUMBA_CACHE_DIR``), so it measures what a fresh checkout pays before its first result: the
numba compilation of the kernels the case needs. CPU time (user + system) is reported, not
wall time, because it barely moves with the load of a shared machine.

- ``default``: a 10 s fishhook of the thesis sedan at the default setting (etdrk4, 5 ms);
- ``mf61``: the same sedan on the tests' MF 6.1 file (``tests/data/tires/sample_mf61.tir``);
- ``adaptive``: the default vehicle with scipy's LSODA around the compiled right-hand side;
- ``rk4``: the same fishhook by classical RK4 at 1 ms (the fixed-step runner);
- ``switching``: the same fishhook on the separated yaw-roll-pitch model (the switching scheme).

Every case's first run includes the reference steer angle's search (a slowly increasing
steer at the default setting), so the ``rk4`` and ``switching`` cases compile the default
runner and their own.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

SAMPLE_TIR = Path(__file__).resolve().parents[1] / "tests" / "data" / "tires" / "sample_mf61.tir"

CHILD = r"""
import json, resource, sys, time
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
t0 = cpu()
from rollover import load_vehicle, reference_steer_angle, simulate
from rollover import maneuvers as M
case = sys.argv[1]
vehicle = load_vehicle("thesis")
if case == "mf61":
    vehicle = vehicle.with_changes(tire={"model": "mf61", "file": sys.argv[2]})
t_import = cpu() - t0
kw = {"adaptive": {"adaptive": True}, "rk4": {"method": "rk4", "dt": 1e-3},
      "switching": {"model": "separated-pitch"}}.get(case, {})
t1 = cpu()
simulate(vehicle, M.fishhook(6.5 * reference_steer_angle(vehicle)), speed=22.0, **kw)
t_first = cpu() - t1
t2 = cpu()
simulate(vehicle, M.fishhook(6.5 * reference_steer_angle(vehicle)), speed=22.0, **kw)
t_again = cpu() - t2
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps({"case": case, "import_cpu_s": t_import, "first_run_cpu_s": t_first,
                  "second_run_cpu_s": t_again, "peak_memory_mb": peak}))
"""


CASES = ["default", "mf61", "adaptive", "rk4", "switching"]


def measure(case: str) -> dict:
    """One case in a fresh process with an empty numba cache.

    Parameters
    ----------
    case : str
        One of ``CASES``.

    Returns
    -------
    dict
        CPU seconds of the import, of the first run (compile included) and of a second run,
        and the peak resident memory in MB.
    """
    with tempfile.TemporaryDirectory(prefix="rollover-numba-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        out = subprocess.run(
            [sys.executable, "-c", CHILD, case, str(SAMPLE_TIR)],
            env=env,
            capture_output=True,
            text=True,
            check=False,
        )
    if out.returncode != 0:
        raise SystemExit(f"case {case!r} failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", nargs="+", default=["default"], choices=CASES)
    parser.add_argument("--json", action="store_true", help="print one JSON object a case")
    args = parser.parse_args()
    for case in args.case:
        row = measure(case)
        if args.json:
            print(json.dumps(row))
        else:
            print(
                f"{case:9s} first run {row['first_run_cpu_s']:6.1f} s CPU (compile included), "
                f"second {row['second_run_cpu_s']:5.2f} s, import {row['import_cpu_s']:4.1f} s, "
                f"peak memory {row['peak_memory_mb']:5.0f} MB"
            )


if __name__ == "__main__":
    main()
