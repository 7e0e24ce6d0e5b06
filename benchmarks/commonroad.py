"""Our full car against CommonRoad's multi-body model (29 states) on the same fishhook.

Run: pip install commonroad-vehicle-models   (a test-only dependency)
     python benchmarks/commonroad.py [--repeat N] [--json]

Both models drive the same 10 s NHTSA fishhook at 80 km/h: the road-wheel angle of our run
(thesis vehicle, ``--factor`` x the 0.3 g reference angle, default 2.5: at the standard's
6.5 x CommonRoad's model stops with a zero wheel speed in a division; countersteer at our
roll-rate trigger)
is fed to CommonRoad's ``vehicle_dynamics_mb`` (their BMW 320i, ``parameters_vehicle2``,
its steering-rate limit lifted so it follows the maneuver) as the steering rate it takes as
input, zero longitudinal acceleration. CommonRoad ships the right-hand side only; it is
integrated with ``scipy.integrate.solve_ivp``: LSODA at rtol 1e-8 (its own tests use
LSODA through ``odeint``) and RK45 at rtol 1e-6. Ours runs at the simulator's default
(``rollover.sim.simulate.simulate``, exponential RK4, 5 ms), the whole call timed (table and
events included). All in one process, one after the other, so the ratios are measured in
the same run; wall and CPU times are printed (the CPU ratio is the fairer one on a shared
machine).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from rollover import load_vehicle, reference_steer_angle, simulate
from rollover.maneuvers import standard as M
from rollover.units import KMH

DURATION = 10.0
SPEED = 80 * KMH


def _timed(fn, repeat: int):
    walls, cpus, out = [], [], None
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="timing repetitions of our model")
    ap.add_argument("--factor", type=float, default=2.5, help="fishhook amplitude / reference angle")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    from scipy.integrate import solve_ivp
    from vehiclemodels.init_mb import init_mb
    from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
    from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb

    vehicle = load_vehicle("thesis")
    man = M.fishhook(args.factor * reference_steer_angle(vehicle), duration=DURATION)
    simulate(vehicle, man, SPEED)  # compile / load the kernels
    ours_wall, ours_cpu, res = _timed(lambda: simulate(vehicle, man, SPEED), args.repeat)

    # the same road-wheel angle, as CommonRoad's steering-rate input
    t_tab = res.table["t"].to_numpy()
    steer = res.table["steer"].to_numpy()
    rate = np.gradient(steer, t_tab)

    p = parameters_vehicle2()
    p.steering.v_max = 10.0  # rad/s: let it follow the maneuver's steering rate
    p.steering.v_min = -10.0
    x0 = np.asarray(init_mb([0.0, 0.0, 0.0, SPEED, 0.0, 0.0, 0.0], p), dtype=float)
    n_states = len(x0)

    def f(t, x):
        u = [float(np.interp(t, t_tab, rate)), 0.0]
        return vehicle_dynamics_mb(x, u, p)

    t_out = np.arange(0.0, DURATION + 1e-9, 0.01)
    cr = {}
    for name, method, rtol in (("solve_ivp_lsoda", "LSODA", 1e-8), ("solve_ivp_rk45", "RK45", 1e-6)):
        w, c = time.perf_counter(), time.process_time()
        sol = solve_ivp(f, (0.0, DURATION), x0, method=method, rtol=rtol, atol=rtol * 1e-2, t_eval=t_out)
        wall, cpu = time.perf_counter() - w, time.process_time() - c
        ok = sol.success and bool(np.all(np.isfinite(sol.y)))
        cr[name] = (wall, cpu, np.degrees(np.abs(sol.y[6]).max()) if ok else float("nan"), sol.nfev, ok)

    result = {
        "maneuver": f"NHTSA fishhook {args.factor:g} A, 10 s, 80 km/h",
        "ours": {
            "model": "rollover full car (21 states), etdrk4 5 ms, simulate() call",
            "wall_s": ours_wall,
            "cpu_s": ours_cpu,
            "times_real_time": DURATION / ours_wall,
            "peak_roll_deg": float(np.degrees(np.abs(res.table["roll"]).max())),
        },
        "commonroad_states": n_states,
        "commonroad": {
            name: {
                "wall_s": wall,
                "cpu_s": cpu,
                "peak_roll_deg": float(peak),
                "rhs_calls": int(nfev),
                "completed": ok,
                "wall_ratio": wall / ours_wall,
                "cpu_ratio": cpu / ours_cpu,
            }
            for name, (wall, cpu, peak, nfev, ok) in cr.items()
        },
        "target_ratio": 30.0,
    }
    if args.json:
        print(json.dumps(result))
        return
    o = result["ours"]
    print(f"{result['maneuver']}; CommonRoad multi-body model: {n_states} states")
    print(
        f"  ours: {o['wall_s'] * 1e3:.1f} ms wall, {o['cpu_s'] * 1e3:.1f} ms CPU "
        f"({o['times_real_time']:.0f} x real time), peak roll {o['peak_roll_deg']:.1f} deg"
    )
    for name, r in result["commonroad"].items():
        print(
            f"  CommonRoad MB, {name}: {r['wall_s']:.2f} s wall, {r['cpu_s']:.2f} s CPU, "
            f"{r['rhs_calls']} rhs, peak roll {r['peak_roll_deg']:.1f} deg"
            f"{'' if r['completed'] else ' (FAILED)'} -> ours is {r['wall_ratio']:.0f} x faster "
            f"(wall), {r['cpu_ratio']:.0f} x (CPU); target 30 x"
        )


if __name__ == "__main__":
    main()
