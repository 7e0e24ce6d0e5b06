"""Per-tire loop for deterministic instruction counts under valgrind (no wall time).

Run: python benchmarks/tire_instructions.py {thesis,every_term} K

Runs the per-tire loop of benchmarks/tire.py (hot-path flags, 2000 evaluations over the same
spread of loads and slips) once to compile, then K times. The loops are cached on disk
(``rollover.runtime.jit.jit``), so a run under valgrind loads them instead of compiling; valgrind
reports a different CPU, so its first run per source tree compiles once for it. Instructions
per evaluation are the difference of two runs that differ in K only::

    for k in 1 11; do valgrind --tool=callgrind --callgrind-out-file=/dev/null \\
        python benchmarks/tire_instructions.py every_term $k; done
    # (Collected(k=11) - Collected(k=1)) / (10 * 2000)

``thesis`` is the thesis tire (rollover.physics.tire.tire_forces_mu), ``every_term`` the MF 6.1 tire
of tests/data/tires/sample_mf61.tir through the corner dispatch (aligning torque off).
"""

from __future__ import annotations

import sys

# the loops of benchmarks/tire.py (this script's folder is on the path), compiled and cached
from tire import SAMPLE, _dispatch_loop, _thesis_loop, tire_inputs  # noqa: E402

from rollover import load_vehicle
from rollover.physics import params as P
from rollover.runtime.jit import jit

_thesis_batch = jit(model=True)(_thesis_loop)
_dispatch_batch = jit(model=True)(_dispatch_loop)


def main() -> None:
    which, repeat = sys.argv[1], int(sys.argv[2])
    thesis = load_vehicle("tall_suv")
    if which == "thesis":
        p, batch = P.pack(thesis), _thesis_batch
    else:
        p, batch = P.pack(thesis.with_changes(tire={"model": "mf61", "file": str(SAMPLE)})), _dispatch_batch
    fz, lam, alpha, camber = tire_inputs(2000)
    batch(p, fz, lam, alpha, camber)
    for _ in range(repeat):
        batch(p, fz, lam, alpha, camber)


if __name__ == "__main__":
    main()
