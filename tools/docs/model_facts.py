"""Print the model figures quoted in docs/model.md and docs/errata.md.

Run: python tools/docs/model_facts.py

Every number it prints is computed here from the presets and the model, so the docs can be
checked against it.
"""

from __future__ import annotations

import math

import numpy as np

from rollover import Road, load_vehicle, reference_steer_angle, simulate
from rollover.integration.records import rhs_arguments
from rollover.maneuvers import standard as M
from rollover.models import full_car as FC
from rollover.physics import params as P
from rollover.physics.tire import cornering_stiffness, lateral_curve
from rollover.units import DEG, GRAVITY, KMH, MPH
from rollover.vehicle.record import spring_force


def jacobian_eigenvalues(vehicle, speed):
    p = P.pack(vehicle)
    man = M.straight(speed_hold=False)
    x0 = FC.initial_state(vehicle, speed, p)
    args = rhs_arguments(p, Road.flat(), man, speed)
    aux, dx = np.zeros(FC.N_AUX), np.zeros(FC.N_STATES)

    def f(x):
        FC.full_car_rhs(0.0, x, args, aux, dx)
        return dx.copy()

    jac = np.zeros((FC.N_STATES, FC.N_STATES))
    for j in range(FC.N_STATES):
        e = np.zeros(FC.N_STATES)
        e[j] = 1e-7
        jac[:, j] = (f(x0 + e) - f(x0 - e)) / 2e-7
    return np.linalg.eigvals(jac)


def roll_gradient(vehicle):
    a = reference_steer_angle(vehicle)
    r = simulate(vehicle, M.constant_steer(a, start=0.5), speed=80 * KMH, duration=8.0, record_every=10)
    last = r.table.iloc[-20:]
    return math.degrees(last["roll"].mean()) / (last["ay"].mean() / GRAVITY)


def main() -> None:
    printed, sedan = load_vehicle("thesis_as_printed"), load_vehicle("thesis")
    print("== springs (E3)")
    for v in (printed, sedan):
        h = v.static_compressions[0]
        s = v.suspension.spring_front
        rate = (spring_force(s, h + 1e-6) - spring_force(s, h - 1e-6)) / 2e-6
        print(
            f"  {v.name:18s} C2 = {s[1]:g}: static compression {h * 1000:.1f} mm, local rate {rate / 1000:.1f} kN/m"
        )
    print("== lateral tire (E1, E2)")
    alphas = np.radians(np.linspace(0, 25, 501))
    for v in (printed, sedan):
        for fz in (2000, 3000, 4500, 6000, 9000, 10000):
            peak = lateral_curve(v, fz, alphas).max()
            print(
                f"  {v.name:18s} Fz {fz:5d} N: peak {peak:7.0f} N (mu {peak / fz:.2f}), "
                f"cornering stiffness {cornering_stiffness(v, fz) / 1000:6.1f} kN/rad"
            )
    print("== roll gradient at 0.3 g, 80 km/h (E4)")
    no_bars = sedan.with_changes(suspension={"anti_roll_front": 0.0, "anti_roll_rear": 0.0})
    for v, label in ((no_bars, "thesis without anti-roll bars"), (sedan, "thesis")):
        print(f"  {label:32s} {roll_gradient(v):.1f} deg/g")
    print("== rolling radius with the instantaneous load (T10), 90 km/h")
    for share in (1.0, 0.0):
        v = printed.with_changes(tire={"rolling_radius_load_share": share})
        ev = jacobian_eigenvalues(v, 25.0)
        worst = ev[np.argsort(-ev.real)[:4:2]]
        print(
            f"  load share {share:.0f}: largest real parts "
            + ", ".join(f"{z.real:+.3f}{z.imag:+.1f}j" for z in worst)
        )
    print("== tilt table (1 deg/s)")
    for name in ("thesis", "tall_suv", "rajamani_suv"):
        v = load_vehicle(name)
        road = Road.tilt_table(rate=-1.0 * DEG, max_bank=60 * DEG, start=0.5)
        r = simulate(v, M.Maneuver("tilt"), speed=0.0, road=road, duration=62.0, record_every=5)
        t2 = r.events["two_wheel_lift"]
        static = math.degrees(v.critical_roll)
        if t2 is None:
            slide = r.table.loc[r.table["y"].abs() > 0.5, "bank"]
            at = math.degrees(abs(slide.iloc[0])) if len(slide) else float("nan")
            print(
                f"  {name:14s} no tip-up: slides off the table (0.5 m) at bank {at:.1f} deg, "
                f"before atan(T/2h) = {static:.2f} deg (SSF above the tire friction)"
            )
            continue
        bank = math.degrees(abs(np.interp(t2, r.table["t"], r.table["bank"])))
        print(
            f"  {name:14s} two-wheel lift at bank {bank:.2f} deg; atan(T/2h) = {static:.2f} deg "
            f"({bank / static * 100:.1f} %)"
        )
    print("== fishhook 6.5 A, coasting, by entry speed")
    for name in ("thesis", "tall_suv", "rajamani_suv"):
        v = load_vehicle(name)
        a = reference_steer_angle(v)
        print(f"  {name} (A = {math.degrees(a):.1f} deg)")
        for mph in (35, 40, 45, 47.5, 50):
            r = simulate(v, M.fishhook(6.5 * a), speed=mph * MPH)
            e = r.events
            fmt = lambda t: "-" if t is None else f"{t:.2f} s"  # noqa: E731
            print(
                f"    {mph:4.1f} mph: first wheel lift {fmt(e['first_wheel_lift']):>7s}, two-wheel lift "
                f"{fmt(e['two_wheel_lift']):>7s}, rollover {fmt(e['rollover']):>7s}, "
                f"peak |LTR| {r.table['ltr'].abs().max():.2f}"
            )


if __name__ == "__main__":
    main()
