"""Steady roll gradient of CommonRoad's vehicle 2: our import against CommonRoad's multibody model.

Run: python benchmarks/commonroad_roll.py [--vehicle N] [--speed M_S] [--json]

Needs the test-only dependency ``commonroad-vehicle-models``. Imports CommonRoad's
parameters_vehicleN.yaml with ``rollover.vehicle_import.from_commonroad``, then drives a
slow ramp steer (road-wheel angle 0.15 deg/s, quasi-steady) at constant speed on both:

- CommonRoad's multibody model (vehiclemodels.vehicle_dynamics_mb, 29 states),
  integrated with scipy's LSODA, zero longitudinal acceleration input;
- our full-car model on the imported vehicle, speed hold on.

The roll gradient is the slope of the body roll against the lateral acceleration
u r (speed times yaw rate) by least squares over 0.1-0.35 g, in deg/g. Prints both, the
difference, and the closed-form gradient m_s g h' / (K_phi - m_s g h') of a rigid body on
linear springs, anti-roll bars and tires (h' = the sprung CG above the roll axis at the
ground), the reference of docs/tires.md's explanation.
"""

from __future__ import annotations

import argparse
import json
import math
from importlib import resources

import numpy as np
from scipy.integrate import solve_ivp

from rollover import maneuvers as M
from rollover import simulate
from rollover.units import DEG, GRAVITY
from rollover.vehicle_import import from_commonroad

RATE = 0.15 * DEG  # road-wheel angle per second
DURATION = 16.0
BAND = (0.1, 0.35)  # lateral acceleration band of the fit [g]


def _gradient(roll: np.ndarray, ay: np.ndarray) -> float:
    g = np.abs(ay) / GRAVITY
    sel = (g >= BAND[0]) & (g <= BAND[1])
    if sel.sum() < 10:
        raise SystemExit(f"the ramp did not sweep {BAND} g (reached {g.max():.2f} g)")
    slope, _ = np.polyfit(g[sel], np.degrees(np.abs(roll[sel])), 1)
    return float(slope)


def commonroad_gradient(n: int, speed: float) -> float:
    from vehiclemodels.init_mb import init_mb
    from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb
    from vehiclemodels.vehicle_parameters import setup_vehicle_parameters

    p = setup_vehicle_parameters(vehicle_id=n)
    x0 = init_mb([0.0, 0.0, 0.0, speed, 0.0, 0.0, 0.0], p)

    def rhs(t, x):
        steer_rate = RATE if t > 1.0 else 0.0
        return vehicle_dynamics_mb(list(x), [steer_rate, 0.0], p)

    sol = solve_ivp(rhs, (0.0, DURATION), x0, method="LSODA", max_step=0.01, rtol=1e-7, atol=1e-9)
    x = sol.y
    return _gradient(x[6], x[3] * x[5])


def rollover_gradient(n: int, speed: float) -> tuple[float, object]:
    folder = resources.files("vehiclemodels") / "parameters"
    vehicle = from_commonroad(folder / f"parameters_vehicle{n}.yaml").vehicle
    man = M.ramp_steer(RATE * vehicle.steering.ratio, start=1.0, maximum=30 * DEG * vehicle.steering.ratio)
    r = simulate(vehicle, man, speed=speed, duration=DURATION)
    t = r.table
    return _gradient(t["roll"].to_numpy(), t["vx"].to_numpy() * t["yaw_rate"].to_numpy()), vehicle


def closed_form(vehicle) -> float:
    b, s, tire = vehicle.body, vehicle.suspension, vehicle.tire
    k_phi = 0.0
    for spring, bar, track in (
        (s.spring_front, s.anti_roll_front, b.track_front),
        (s.spring_rear, s.anti_roll_rear, b.track_rear),
    ):
        k_susp = 0.5 * spring[0] * track**2 + bar * track**2
        k_tire = 0.5 * tire.vertical_stiffness * track**2
        k_phi += k_susp * k_tire / (k_susp + k_tire)
    w = b.sprung_mass * GRAVITY * b.cg_height
    return math.degrees(w / (k_phi - w))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", type=int, default=2)
    ap.add_argument("--speed", type=float, default=20.0, help="[m/s]")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    ours, vehicle = rollover_gradient(args.vehicle, args.speed)
    theirs = commonroad_gradient(args.vehicle, args.speed)
    out = {
        "vehicle": args.vehicle,
        "speed_m_s": args.speed,
        "commonroad_mb_roll_gradient_deg_per_g": theirs,
        "rollover_roll_gradient_deg_per_g": ours,
        "difference_percent": 100.0 * (ours - theirs) / theirs,
        "closed_form_roll_gradient_deg_per_g": closed_form(vehicle),
    }
    if args.json:
        print(json.dumps(out))
        return
    for k, v in out.items():
        print(f"{k:42s} {v:.4g}")


if __name__ == "__main__":
    main()
