"""Quasi-steady cornering of CommonRoad's vehicles 1-3: our import against the multibody model.

Run: python benchmarks/commonroad_roll.py [--vehicle N ...] [--speed M_S] [--no-compliance]
[--mount {import,ms_hs_over_m,hcg_minus_rw}] [--weight-arm] [--j-turn RAD] [--json]

Needs the test-only dependency ``commonroad-vehicle-models``. Imports CommonRoad's
parameters_vehicleN.yaml with ``rollover.vehicle.importer.from_commonroad`` and compares, at
constant speed and constant front road-wheel angles (steady cornering):

- CommonRoad's multibody model (vehiclemodels.vehicle_dynamics_mb, 29 states): its steady
  turn solved directly, every state derivative zero except the positions and the yaw angle
  (scipy.optimize.root on the 24 free states and the acceleration input that holds the
  speed), continued from one road-wheel angle to the next;
- our full-car model on the imported vehicle: a constant-steer run (1 s ramp, then held,
  speed hold on) of ``HOLD`` seconds, the mean of its last ``TAIL`` seconds.

Printed per vehicle: the static wheel loads of both; the roll gradient (least-squares slope of
|roll| over |u r| / g for the points up to 0.35 g, through the origin's neighbourhood), in
deg/g; and the load-transfer ratio |LTR| = |right - left| / total at matched lateral
acceleration (ours interpolated at the multibody's u r), with the difference. The figures in
docs/tires.md come from this script (``--no-compliance`` sets ``tire.lateral_compliance`` to
0: the geometry fix alone; ``--mount`` tries another weight arm). It runs with any
checkout's ``PYTHONPATH`` (a checkout whose vehicle record has no ``lateral_compliance``
runs without it).

The multibody model's tire loads are linear in the tire deflection and go negative past lift
(no clamp), so the steady points stop below two-wheel lift.
"""

from __future__ import annotations

import argparse
import json
import math
from importlib import resources

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import root

from rollover import simulate
from rollover.maneuvers import standard as M
from rollover.units import GRAVITY
from rollover.vehicle.importer import from_commonroad

SPEED = 20.0  # [m/s]
# front road-wheel angles of the steady points [rad]: up to |LTR| of about 0.8 on vehicles 1-3
STEERS = (0.0, 0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.035, 0.04, 0.045)
# ours: further on, so that our (more understeering) car reaches the multibody's largest a_y
OUR_STEERS = (*STEERS, 0.05, 0.055, 0.06)
GRADIENT_BAND = 0.35  # [g]: the roll gradient is fitted on the points up to this
HOLD = 4.0  # [s] of held steer in our constant-steer runs (roll settles within about 1 s)
TAIL = 0.5  # [s] averaged at the end of each run
# multibody states that stay free in the steady turn: all but x, y, steer, speed, yaw angle
_FREE = [i for i in range(29) if i not in (0, 1, 2, 3, 4)]
# derivatives that vanish in the steady turn: the speed's and those of the free states
_STEADY = [3, *_FREE]


def commonroad_file(n: int):
    """The path of CommonRoad's ``parameters_vehicleN.yaml``."""
    return resources.files("vehiclemodels") / "parameters" / f"parameters_vehicle{n}.yaml"


def _multibody_loads(x: np.ndarray, p) -> np.ndarray:
    """Tire normal loads FL, FR, RL, RR of a multibody state (vehicle_dynamics_mb's F_z)."""
    out = []
    for z, phi, track in ((x[16], x[13], p.T_f), (x[21], x[18], p.T_r)):
        for side in (-1.0, 1.0):  # left, right
            out.append((z + p.R_w * (math.cos(phi) - 1.0) + side * 0.5 * track * math.sin(phi)) * p.K_zt)
    return np.array(out)


def multibody_steady(
    n: int, speed: float = SPEED, steers=STEERS, tire_compliance: float | None = None
) -> list[dict[str, float]]:
    """Steady turns of CommonRoad's multibody model at constant speed and road-wheel angle.

    ``tire_compliance`` replaces the file's K_lt [m/N] when given. Returns one dict a steer
    angle: ``ay`` (u r, m/s^2), ``roll`` (sprung mass, rad),
    ``ltr`` ((right - left) / total; CommonRoad's axes are SAE, y to the right, so a positive
    steer turns right and loads the left tires), ``fz`` (FL, FR, RL, RR, N).
    """
    from vehiclemodels.init_mb import init_mb
    from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb
    from vehiclemodels.vehicle_parameters import setup_vehicle_parameters

    p = setup_vehicle_parameters(vehicle_id=n)
    if tire_compliance is not None:
        p.K_lt = tire_compliance
    guess = None
    points = []
    for steer in steers:
        x0 = np.array(init_mb([0.0, 0.0, steer, speed, 0.0, 0.0, 0.0], p), dtype=float)
        if guess is None:
            guess = np.concatenate([x0[_FREE], [0.0]])

        def residual(z, x0=x0):
            x = x0.copy()
            x[_FREE] = z[:-1]
            f = vehicle_dynamics_mb(list(x), [0.0, z[-1]], p)
            return np.array([f[i] for i in _STEADY])

        sol = root(residual, guess, method="hybr", options={"xtol": 1e-12})
        if not sol.success or np.max(np.abs(sol.fun)) > 1e-6:
            raise RuntimeError(f"vehicle {n}: no steady turn at {steer} rad: {sol.message}")
        guess = sol.x
        x = x0.copy()
        x[_FREE] = sol.x[:-1]
        fz = _multibody_loads(x, p)
        points.append(
            {
                "steer": steer,
                "ay": x[3] * x[5],
                "roll": x[6],
                "ltr": (fz[1] + fz[3] - fz[0] - fz[2]) / fz.sum(),
                "fz": tuple(fz),
            }
        )
    return points


def weight_arm_residuals(n: int, speed: float = SPEED) -> list[dict[str, float]]:
    """The multibody model's steady load-transfer moment against the two weight arms.

    With K_lt = 0, the tires' moment sum (T/2) (F_left - F_right) (SAE: a right turn loads the
    left) against (m_s h_s + m_u R_w) a_y + m_s g arm |phi| with arm = h_s (a roll axis at the
    ground for the sprung weight) and arm = h_s - R_w (the suspension forces' lateral
    components at the wheel centres): their relative errors, one dict a steady point.
    """
    from vehiclemodels.vehicle_parameters import setup_vehicle_parameters

    p = setup_vehicle_parameters(vehicle_id=n)
    g = 9.81  # vehicle_dynamics_mb's
    out = []
    for q in multibody_steady(n, speed, STEERS[1:], tire_compliance=0.0):
        fz = q["fz"]
        moment = 0.5 * p.T_f * (fz[0] - fz[1]) + 0.5 * p.T_r * (fz[2] - fz[3])
        inertial = (p.m_s * p.h_s + (p.m_uf + p.m_ur) * p.R_w) * q["ay"]
        phi = abs(q["roll"])
        row = {"ay_g": abs(q["ay"]) / g}
        for key, arm in (("h_s", p.h_s), ("h_s_minus_R_w", p.h_s - p.R_w)):
            row[key] = (inertial + p.m_s * g * arm * phi) / moment - 1.0
        out.append(row)
    return out


# the J-turn of --j-turn: road-wheel ramp at J_RATE from J_START to the amplitude, held
J_SPEED = 25.0  # [m/s]
J_RATE = 0.5  # [rad/s] of road-wheel angle
J_START = 0.5  # [s]
J_DURATION = 3.0  # [s]


def j_turn(n: int, steer: float, compliance: bool = True) -> dict[str, float | None]:
    """A J-turn of both models with the same road-wheel angle: lift times, our |LTR| at theirs.

    The multibody model (LSODA, its steering-rate limit lifted) stops at its two-wheel lift,
    both right tires' loads at zero (its loads go negative past it); ours runs with Ackermann
    off (CommonRoad steers both front wheels alike). Returns ``multibody_lift_s``,
    ``ours_lift_s`` (None without lift), ``ours_ltr_at_multibody_lift`` and both bodies' |roll|
    at the multibody's lift, ``multibody_roll_deg``, ``ours_roll_deg``.
    """
    from vehiclemodels.init_mb import init_mb
    from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb
    from vehiclemodels.vehicle_parameters import setup_vehicle_parameters

    p = setup_vehicle_parameters(vehicle_id=n)
    p.steering.v_max, p.steering.v_min = 10.0, -10.0
    x0 = init_mb([0.0, 0.0, 0.0, J_SPEED, 0.0, 0.0, 0.0], p)
    ramp_end = J_START + steer / J_RATE

    def rhs(t, x):
        return vehicle_dynamics_mb(list(x), [J_RATE if J_START <= t < ramp_end else 0.0, 0.0], p)

    def lift(t, x):  # SAE: a positive steer turns right and unloads the right tires
        fz = _multibody_loads(x, p)
        return max(fz[1], fz[3])

    lift.terminal = True
    lift.direction = -1
    sol = solve_ivp(
        rhs, (0.0, J_DURATION), x0, method="LSODA", rtol=1e-7, atol=1e-9, max_step=0.005, events=lift
    )
    theirs = float(sol.t_events[0][0]) if len(sol.t_events[0]) else None
    their_roll = abs(math.degrees(sol.y_events[0][0][6])) if theirs is not None else None

    vehicle = from_commonroad(commonroad_file(n)).vehicle.with_changes(steering={"ackermann": False})
    if not compliance and hasattr(vehicle.tire, "lateral_compliance"):
        vehicle = vehicle.with_changes(tire={"lateral_compliance": 0.0})
    ratio = vehicle.steering.ratio
    man = M.step_steer(steer * ratio, start=J_START, rate=J_RATE * ratio, duration=J_DURATION)
    res = simulate(vehicle, man, speed=J_SPEED, duration=J_DURATION)
    t = res.table
    at = float(np.interp(theirs, t["t"], t["ltr"].abs())) if theirs is not None else None
    return {
        "multibody_lift_s": theirs,
        "ours_lift_s": res.events["two_wheel_lift"],
        "ours_ltr_at_multibody_lift": at,
        "multibody_roll_deg": their_roll,
        "ours_roll_deg": abs(math.degrees(np.interp(theirs, t["t"], t["roll"])))
        if theirs is not None
        else None,
    }


def rollover_steady(vehicle, speed: float = SPEED, steers=STEERS) -> list[dict[str, float]]:
    """Steady turns of our full car: constant-steer runs, the mean of their last ``TAIL`` s.

    Returns dicts as :func:`multibody_steady` (``fz`` in our order FL, FR, RR, RL; a positive
    steer turns left and loads the right tires).
    """
    points = []
    for steer in steers:
        handwheel = steer * vehicle.steering.ratio
        man = M.constant_steer(handwheel, start=0.5) if steer > 0 else M.straight()
        t = simulate(vehicle, man, speed=speed, duration=1.5 + HOLD).table
        tail = t[t["t"] >= t["t"].iloc[-1] - TAIL]
        points.append(
            {
                "steer": steer,
                "ay": float((tail["vx"] * tail["yaw_rate"]).mean()),
                "roll": float(tail["roll"].mean()),
                "ltr": float(tail["ltr"].mean()),
                "fz": tuple(float(tail[f"fz_{w}"].mean()) for w in ("fl", "fr", "rr", "rl")),
            }
        )
    return points


def roll_gradient(points) -> float:
    """Least-squares slope of |roll| [deg] over |a_y| [g] of the points up to GRADIENT_BAND."""
    g = np.array([abs(q["ay"]) / GRAVITY for q in points])
    roll = np.array([abs(math.degrees(q["roll"])) for q in points])
    sel = g <= GRADIENT_BAND
    return float(np.polyfit(g[sel], roll[sel], 1)[0])


def ltr_at(points, ay: float) -> float:
    """|LTR| of a set of steady points, interpolated linearly in |a_y| (nan beyond them)."""
    g = np.array([abs(q["ay"]) for q in points])
    ltr = np.array([abs(q["ltr"]) for q in points])
    if abs(ay) > g.max() + 1e-9:
        return math.nan
    return float(np.interp(abs(ay), g, ltr))


# alternative weight arms (mount_below_cg) from the file, for --mount
MOUNTS = {
    "import": None,
    "ms_hs_over_m": lambda p: p.m_s * p.h_s / p.m,  # the sprung mass about a roll axis at the ground
    "hcg_minus_rw": lambda p: p.h_cg - p.R_w,  # the import before issue 25
}


def compare(n: int, speed: float = SPEED, compliance: bool = True, mount: str = "import") -> dict:
    """Both models' steady cornering of vehicle ``n``: the numbers this script prints.

    ``compliance=False`` sets ``tire.lateral_compliance`` to 0; ``mount`` replaces the
    import's ``mount_below_cg`` by one of ``MOUNTS``.
    """
    vehicle = from_commonroad(commonroad_file(n)).vehicle
    if not compliance and hasattr(vehicle.tire, "lateral_compliance"):
        vehicle = vehicle.with_changes(tire={"lateral_compliance": 0.0})
    if MOUNTS[mount] is not None:
        from vehiclemodels.vehicle_parameters import setup_vehicle_parameters

        arm = MOUNTS[mount](setup_vehicle_parameters(vehicle_id=n))
        vehicle = vehicle.with_changes(body={"mount_below_cg": arm})
    theirs = multibody_steady(n, speed)
    ours = rollover_steady(vehicle, speed, OUR_STEERS)
    # static loads: CommonRoad FL, FR, RL, RR; ours FL, FR, RR, RL
    fz_mb = theirs[0]["fz"]
    fz_ours = ours[0]["fz"]
    rows = []
    for q in theirs[1:]:
        mine = ltr_at(ours, q["ay"])
        rows.append({"ay_g": abs(q["ay"]) / GRAVITY, "ltr_mb": abs(q["ltr"]), "ltr_ours": mine})
    return {
        "vehicle": n,
        "speed_m_s": speed,
        "lateral_compliance_m_per_n": getattr(vehicle.tire, "lateral_compliance", 0.0),
        "mount_below_cg_m": vehicle.body.mount_below_cg,
        "static_front_wheel_n": {
            "multibody": 0.5 * (fz_mb[0] + fz_mb[1]),
            "ours": 0.5 * (fz_ours[0] + fz_ours[1]),
        },
        "static_rear_wheel_n": {
            "multibody": 0.5 * (fz_mb[2] + fz_mb[3]),
            "ours": 0.5 * (fz_ours[2] + fz_ours[3]),
        },
        "roll_gradient_deg_per_g": {"multibody": roll_gradient(theirs), "ours": roll_gradient(ours)},
        "ltr_at_matched_ay": rows,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", type=int, nargs="*", default=[1, 2, 3])
    ap.add_argument("--speed", type=float, default=SPEED, help="[m/s]")
    ap.add_argument("--no-compliance", action="store_true", help="tire.lateral_compliance = 0")
    ap.add_argument("--mount", choices=list(MOUNTS), default="import", help="mount_below_cg")
    ap.add_argument(
        "--weight-arm", action="store_true", help="only the multibody model's weight-arm check (K_lt = 0)"
    )
    ap.add_argument(
        "--j-turn", type=float, metavar="RAD", help="only a J-turn to this road-wheel angle (both models)"
    )
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    if args.j_turn is not None:
        print(f"J-turn at {J_SPEED:g} m/s, road wheels to {args.j_turn:g} rad at {J_RATE:g} rad/s, held")
        for n in args.vehicle:
            r = j_turn(n, args.j_turn, not args.no_compliance)
            lift = "none" if r["ours_lift_s"] is None else f"{r['ours_lift_s']:.3f} s"
            if r["multibody_lift_s"] is None:
                print(f"  vehicle {n}: the multibody model does not lift; ours: {lift}")
                continue
            print(
                f"  vehicle {n}: multibody lift {r['multibody_lift_s']:.3f} s, ours {lift};"
                f" our |LTR| at the multibody's lift {r['ours_ltr_at_multibody_lift']:.3f};"
                f" |roll| then {r['multibody_roll_deg']:.2f} deg (multibody), {r['ours_roll_deg']:.2f} (ours)"
            )
        return
    if args.weight_arm:
        for n in args.vehicle:
            print(f"vehicle {n}: multibody moment, K_lt = 0; relative error of the weight arm")
            print("  a_y [g]   h_s      h_s - R_w")
            for row in weight_arm_residuals(n, args.speed):
                print(
                    f"  {row['ay_g']:6.3f}  {100 * row['h_s']:+6.2f} %  {100 * row['h_s_minus_R_w']:+6.2f} %"
                )
        return
    results = [compare(n, args.speed, not args.no_compliance, args.mount) for n in args.vehicle]
    if args.json:
        print(json.dumps(results))
        return
    for r in results:
        compliance = r["lateral_compliance_m_per_n"]
        print(
            f"vehicle {r['vehicle']} at {r['speed_m_s']:g} m/s, lateral compliance {compliance:.3g} m/N,"
            f" mount_below_cg {r['mount_below_cg_m']:.4f} m"
        )
        for key in ("static_front_wheel_n", "static_rear_wheel_n", "roll_gradient_deg_per_g"):
            mb, ours = r[key]["multibody"], r[key]["ours"]
            print(f"  {key:26s} multibody {mb:8.4g}  ours {ours:8.4g}  ({100 * (ours - mb) / mb:+.1f} %)")
        print("  a_y [g]  |LTR| multibody  |LTR| ours  difference")
        for row in r["ltr_at_matched_ay"]:
            mb, ours = row["ltr_mb"], row["ltr_ours"]
            print(f"  {row['ay_g']:6.3f}  {mb:14.3f}  {ours:10.3f}  {ours - mb:+.3f}")


if __name__ == "__main__":
    main()
