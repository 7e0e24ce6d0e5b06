"""Work against precision of the monitor's predictor: which method and step a 2 s prediction needs.

Run: python tools/analysis/predictor_work_precision.py [--json] [--every 0.05]

The predictor (``rollover.sim.fast_predictor.FastPredictor``) integrates the full car from the
estimate with the handwheel held, by an explicit Runge-Kutta tableau at a fixed step; the
monitor runs it several times a sample, so its cost is the monitor's (``benchmarks/monitor.py``).
This measures, as ``benchmarks/integrators.py`` does for the simulator, what each (method,
step) costs and how far its answers move from a reference (RK4 at 1 ms, checked against
0.5 ms):

- the states: the truth of every bundled preset (but the thesis as printed) in fishhooks and J-turns across its
  two-wheel-lift threshold (speed and amplitude), every ``--every`` seconds from the start of
  the steer to the lift or the end, the handwheel held at its angle then (what the monitor's
  predictions start from, without the estimation error);
- per candidate: right-hand-side evaluations per prediction (stages x steps), the measured
  time of one prediction (median over the states), and against the reference: the share of
  states where the lift within the horizon is decided otherwise (lift / no lift), where the
  rollover is, the 95th percentile of |time to lift| difference where both lift, and of
  |peak LTR| difference.

The decision rule that uses these figures is written down in
docs/batteries/preregistration.md ("Predictor step, issue 28") before they are read.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from rollover import load_vehicle, preset_names, simulate
from rollover.maneuvers.standard import fishhook, j_turn
from rollover.models import full_car as FC
from rollover.sim.fast_predictor import PREDICTOR_METHODS, FastPredictor
from rollover.standards.procedures import reference_steer_angle
from rollover.units import KMH, MPH

REFERENCE = ("rk4", 0.001)
CHECK = ("rk4", 0.0005)
CANDIDATES = [
    ("heun", 0.005),
    ("heun", 0.01),
    ("heun", 0.015),
    ("heun", 0.02),
    ("kutta3", 0.015),
    ("kutta3", 0.02),
    ("kutta3", 0.025),
    ("rk4", 0.02),
    ("rk4", 0.025),
    ("rk4", 0.03),
    ("rk4", 0.04),
]
HORIZON = 2.0


def _states(every: float) -> list[tuple[object, np.ndarray, float]]:
    """(vehicle, full-car state, held handwheel) from the truth runs."""
    out = []
    for name in preset_names():
        if name.endswith("_as_printed"):
            continue  # the thesis's printed parameters are not a car (the design notes)
        v = load_vehicle(name)
        a_ref = reference_steer_angle(v, 50 * KMH)
        for make in (fishhook, j_turn):
            for factor in (4.0, 6.5):
                for mph in (35, 45, 55):
                    man = make(factor * a_ref)
                    run = simulate(v, man, mph * MPH, duration=man.duration)
                    tab = run.table
                    lift = run.events["two_wheel_lift"]
                    t = tab["t"].to_numpy()
                    end = lift if lift is not None else t[-1] - HORIZON
                    for ti in np.arange(1.0, end, every):
                        k = int(np.searchsorted(t, ti))
                        x = tab.iloc[k][list(FC.STATE_NAMES)].to_numpy(dtype=float)
                        out.append((v, x, float(tab["handwheel"].iloc[k])))
    return out


def _predict_all(states, method: str, dt: float) -> tuple[np.ndarray, float]:
    """(ttr, time to lift, peak LTR) per state, and the median time of one prediction [s]."""
    preds: dict[str, FastPredictor] = {}
    res = np.empty((len(states), 3))
    times = []
    for i, (v, x, hw) in enumerate(states):
        p = preds.get(v.name)
        if p is None:
            p = preds[v.name] = FastPredictor(v, horizon=HORIZON, dt=dt, method=method)
            p.predict(x, hw)  # compiled and warm
        t0 = time.perf_counter()
        res[i] = p.predict(x, hw)
        times.append(time.perf_counter() - t0)
    return res, float(np.median(times))


def _compare(res: np.ndarray, ref: np.ndarray) -> dict:
    lift, lift_ref = np.isfinite(res[:, 1]), np.isfinite(ref[:, 1])
    roll, roll_ref = np.isfinite(res[:, 0]), np.isfinite(ref[:, 0])
    both = lift & lift_ref
    dlift = np.abs(res[both, 1] - ref[both, 1])
    dpeak = np.abs(res[:, 2] - ref[:, 2])
    return {
        "lift_decided_otherwise": float(np.mean(lift != lift_ref)),
        "rollover_decided_otherwise": float(np.mean(roll != roll_ref)),
        "time_to_lift_p95_ms": float(np.quantile(dlift, 0.95) * 1e3) if len(dlift) else math.nan,
        "peak_ltr_p95": float(np.quantile(dpeak, 0.95)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--every", type=float, default=0.05, help="Seconds between the states taken [s].")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    states = _states(args.every)
    ref, _ = _predict_all(states, *REFERENCE)
    check, _ = _predict_all(states, *CHECK)
    rows = [{"method": "rk4", "dt_ms": CHECK[1] * 1e3, "role": "reference check", **_compare(check, ref)}]
    for method, dt in CANDIDATES:
        res, cost = _predict_all(states, method, dt)
        stages = PREDICTOR_METHODS[method].b.shape[0]
        rows.append(
            {
                "method": method,
                "dt_ms": dt * 1e3,
                "rhs_per_prediction": stages * int(math.ceil(HORIZON / dt - 1e-9)),
                "time_per_prediction_us": cost * 1e6,
                **_compare(res, ref),
            }
        )
    if args.json:
        print(json.dumps({"states": len(states), "rows": rows}, indent=1))
        return
    lifting = int(np.isfinite(ref[:, 1]).sum())
    print(f"{len(states)} states ({lifting} lift within {HORIZON:g} s by the reference, RK4 1 ms)")
    head = f"{'method':>7} {'dt ms':>6} {'rhs':>5} {'us':>7} {'lift≠':>7} {'roll≠':>7} {'t_lift p95 ms':>13} {'peak LTR p95':>12}"
    print(head)
    for r in rows:
        print(
            f"{r['method']:>7} {r['dt_ms']:6.1f} {r.get('rhs_per_prediction', 0):5d} "
            f"{r.get('time_per_prediction_us', math.nan):7.1f} {100 * r['lift_decided_otherwise']:6.2f}% "
            f"{100 * r['rollover_decided_otherwise']:6.2f}% {r['time_to_lift_p95_ms']:13.1f} {r['peak_ltr_p95']:12.4f}"
        )


if __name__ == "__main__":
    main()
