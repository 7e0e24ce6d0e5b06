"""Work against precision of the full-car solvers: roll error RMS against wall time.

Run: python benchmarks/work_precision.py [--plot docs/figures/work_precision.png] [--json]

The case is a 10 s NHTSA fishhook (6.5 x the 0.3 g reference angle, thesis vehicle,
80 km/h). The reference is scipy's Radau and LSODA at rtol 1e-10 (their roll agrees to
far below the errors measured here; the script prints by how much). Every fixed-step solver
of the project (explicit Euler, Heun, RK3, RK4 and the exponential RK4 ``etdrk4``) runs over
a range of steps, and LSODA at looser tolerances; for each it prints the wall time of the
integration (median of ``--repeat``, compile excluded, table building excluded), its CPU
time (the figure's axis: on a shared machine the fair one-core measure), and the RMS over
the run of the roll difference to the reference on the reference's
1 ms grid. A step whose run goes non-finite is shown as unstable. The default of
``rollover.simulate`` is marked.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

import numpy as np

from rollover import load_vehicle, reference_steer_angle, simulate
from rollover.integration.records import rhs_arguments
from rollover.integration.solvers import EXPONENTIAL, METHODS
from rollover.maneuvers import standard as M
from rollover.maneuvers.record import NEVER
from rollover.physics import params as P
from rollover.physics.road import Road
from rollover.sim.model_specs import get_model
from rollover.sim.step_size import FAST_DT
from rollover.units import DEG, KMH

DURATION = 10.0
STEPS = {
    "euler": (2.5e-4, 5e-4, 1e-3),
    "heun": (5e-4, 1e-3, 2e-3, 2.5e-3, 3e-3),
    "rk3": (1e-3, 2e-3, 2.5e-3, 3e-3, 4e-3),
    "rk4": (5e-4, 1e-3, 2e-3, 2.5e-3, 3e-3, 4e-3, 5e-3),
    EXPONENTIAL: (1e-3, 2e-3, 2.5e-3, 4e-3, 5e-3, 6.25e-3, 8e-3, 1e-2),
}
LSODA_RTOL = (1e-4, 1e-5, 1e-6, 1e-8)
TOLERANCE_DEG = 0.01


def case():
    """The vehicle, maneuver and entry speed [m/s] of the benchmark."""
    vehicle = load_vehicle("thesis")
    man = M.fishhook(6.5 * reference_steer_angle(vehicle), duration=DURATION)
    return vehicle, man, 80 * KMH


def _runner(vehicle, man, speed, method: str, dt: float):
    """A closure running the integration alone (no table), returning (t, roll, status)."""
    spec = get_model("full")
    p = P.pack(vehicle)
    x0 = spec.initial_state(vehicle, speed, p)
    args = rhs_arguments(p, Road.flat(), man, speed, spec.options(vehicle))
    n = int(round(DURATION / dt))

    def run():
        args.switch[0] = NEVER
        if method == EXPONENTIAL:
            t, x, _, status = spec.run_exponential(x0, 0.0, dt, n, args, 1.2)
        else:
            t, x, _, status = spec.run_fixed(x0, 0.0, dt, n, METHODS[method], args, 1.2)
        return t, x[:, spec.roll_slot], status

    return run


def rms_error_deg(t, roll, t_ref, roll_ref, status: int = 0) -> float:
    """RMS over the reference grid of the roll difference [deg] (inf when the run stopped
    early or went non-finite); a run whose last step ends short of the reference's end (a
    step that does not divide 10 s) is compared over the time it covers."""
    if status != 0 or not np.all(np.isfinite(roll)):
        return math.inf
    sel = t_ref <= t[-1] + 1e-12
    return float(np.sqrt(np.mean((np.interp(t_ref[sel], t, roll) - roll_ref[sel]) ** 2)) / DEG)


def timed(fn, repeat: int):
    """Median wall and CPU time [s] of ``fn()`` and its last result."""
    walls, cpus = [], []
    out = None
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus), out


def measure(repeat: int = 5) -> dict:
    """Run the reference and every solver setting; the points of the work-precision plot.

    Parameters
    ----------
    repeat : int
        Timing repetitions of each fixed-step setting.

    Returns
    -------
    dict
        ``reference`` (both tight solvers and their mutual RMS difference) and ``points``
        (method, step or rtol, wall and CPU time, RMS roll error, whether it is the default).
    """
    vehicle, man, speed = case()
    refs = {}
    for solver in ("Radau", "LSODA"):
        w, c = time.perf_counter(), time.process_time()
        res = simulate(
            vehicle, man, speed, adaptive=True, adaptive_method=solver, rtol=1e-10, atol=1e-12, dt=1e-3
        )
        refs[solver] = {
            "t": res.table["t"].to_numpy(),
            "roll": res.table["roll"].to_numpy(),
            "wall_s": time.perf_counter() - w,
            "cpu_s": time.process_time() - c,
        }
    t_ref, roll_ref = refs["Radau"]["t"], refs["Radau"]["roll"]
    agreement = rms_error_deg(refs["LSODA"]["t"], refs["LSODA"]["roll"], t_ref, roll_ref)
    points = []
    for method, steps in STEPS.items():
        for dt in steps:
            run = _runner(vehicle, man, speed, method, dt)
            run()  # compile
            wall, cpu, (t, roll, status) = timed(run, repeat)
            points.append(
                {
                    "method": method,
                    "dt_s": dt,
                    "wall_s": wall,
                    "cpu_s": cpu,
                    "roll_rms_error_deg": rms_error_deg(t, roll, t_ref, roll_ref, status),
                    "default": method == EXPONENTIAL and dt == FAST_DT,
                }
            )
    for rtol in LSODA_RTOL:
        w, c = time.perf_counter(), time.process_time()
        res = simulate(vehicle, man, speed, adaptive=True, rtol=rtol, atol=rtol * 1e-2, dt=1e-3)
        wall, cpu = time.perf_counter() - w, time.process_time() - c
        points.append(
            {
                "method": "lsoda",
                "rtol": rtol,
                "wall_s": wall,
                "cpu_s": cpu,
                "roll_rms_error_deg": rms_error_deg(
                    res.table["t"].to_numpy(), res.table["roll"].to_numpy(), t_ref, roll_ref
                ),
                "default": False,
            }
        )
    reference = {s: {"wall_s": r["wall_s"], "cpu_s": r["cpu_s"]} for s, r in refs.items()} | {
        "radau_lsoda_roll_rms_difference_deg": agreement
    }
    return {"reference": reference, "points": points}


def plot(result: dict, path: str) -> None:
    """The work-precision figure: roll RMS error against wall time, one line a method."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5))
    methods = dict.fromkeys(p["method"] for p in result["points"])
    for method in methods:
        pts = [p for p in result["points"] if p["method"] == method]
        err = [min(p["roll_rms_error_deg"], 10.0) for p in pts]
        ax.loglog([p["cpu_s"] for p in pts], err, "o-", label=method)
        for p, e in zip(pts, err, strict=True):
            label = f"{p['dt_s'] * 1e3:g} ms" if "dt_s" in p else f"rtol {p['rtol']:g}"
            ax.annotate(label, (p["cpu_s"], e), fontsize=6, xytext=(3, 3), textcoords="offset points")
    for p in result["points"]:
        if p["default"]:
            ax.loglog(p["cpu_s"], p["roll_rms_error_deg"], "k*", ms=14, label="default")
    ax.axhline(TOLERANCE_DEG, color="grey", ls="--", lw=1, label="0.01 deg")
    ax.axvline(DURATION / 1000.0, color="grey", ls=":", lw=1, label="1000 x real time")
    ax.set_xlabel("CPU time of a 10 s run [s] (one core, integration only)")
    ax.set_ylabel("roll error RMS [deg] (10 = unstable)")
    ax.set_title("full car, 10 s fishhook at 80 km/h: reference Radau rtol 1e-10")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--plot", help="write the figure here (PNG)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()
    result = measure(args.repeat)
    if args.plot:
        plot(result, args.plot)
    if args.json:
        print(json.dumps(result))
        return
    ref = result["reference"]
    print("full car, 10 s fishhook (6.5 A, 80 km/h, thesis); reference Radau rtol 1e-10")
    print(
        f"  Radau {ref['Radau']['wall_s']:.1f} s, LSODA {ref['LSODA']['wall_s']:.1f} s wall; "
        f"their roll differs by {ref['radau_lsoda_roll_rms_difference_deg']:.1e} deg RMS"
    )
    head = ("method", "step/rtol", "wall ms", "cpu ms", "x real", "x real cpu", "roll RMS deg")
    widths = (8, 10, 9, 8, 8, 10, 13)
    print(
        "  "
        + " ".join(
            f"{h:>{w}s}" if i else f"{h:{w}s}" for i, (h, w) in enumerate(zip(head, widths, strict=True))
        )
    )
    for p in result["points"]:
        setting = f"{p['dt_s'] * 1e3:g} ms" if "dt_s" in p else f"{p['rtol']:g}"
        err = p["roll_rms_error_deg"]
        err_s = "unstable" if not math.isfinite(err) else f"{err:.2e}"
        mark = "  <- default" if p["default"] else ""
        print(
            f"  {p['method']:8s} {setting:>10s} {p['wall_s'] * 1e3:9.2f} {p['cpu_s'] * 1e3:8.2f} "
            f"{DURATION / p['wall_s']:8.0f} {DURATION / p['cpu_s']:10.0f} {err_s:>13s}{mark}"
        )


if __name__ == "__main__":
    main()
