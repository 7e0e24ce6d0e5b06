"""Where the roll-plane equivalent softens with the roll: the full car's steady turns, term by term.

Run: python tools/analysis/roll_moment_terms.py [--vehicles thesis tall_suv] [--payload-change]

Prints, per vehicle: (1) steady turns of the file's car and of variants (``constant_steer`` at
60 km/h, the last 0.5 s, truth roll and a_y): the height the linear equivalent (k - m g h_m)
sin(phi) = m a_y h cos(phi) reads against the truth, and the height with the full car's roll-moment
curve of the nominal file at the variant's mass (``rollover.estimation.roll_moment``); (2) the
terms of the difference from the curve's equilibrium at 1.75-6 deg; (3) the roll inertia
``loaded_roll_inertia`` gives a variant whose CG moved more than its payload explains, with the
old and the bounded payload height, and the truth's. docs/estimation.md quotes these figures.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from rollover import load_vehicle, simulate
from rollover.estimation.cg_height import loaded_roll_inertia
from rollover.estimation.roll_moment import (
    N_Q,
    Q_HEAVE,
    Q_SPRING,
    _corner_xy,
    _equilibrium_args,
    _equilibrium_residual,
    _solve,
    cached_roll_moment_curve,
)
from rollover.estimation.roll_regression import cg_height_bounds, loaded_vehicle
from rollover.estimation.roll_sources import suspension_roll
from rollover.maneuvers import standard as M
from rollover.models import full_car as FC
from rollover.models.roll_plane import RollPlaneParams
from rollover.physics import params as P
from rollover.physics.mismatch import MismatchDraw
from rollover.units import DEG, GRAVITY, KMH
from rollover.vehicle.record import spring_force

CORNERS = ("fl", "fr", "rr", "rl")


def steady_turns(v0):
    print(f"\n## {v0.name}: steady turns at 60 km/h, height read against the truth [%]\n")
    print(
        "| variant | steer [deg] | roll [deg] | a_y [m/s^2] | linear | full-car curve | curve, suspension reading |"
    )
    print("|---|---|---|---|---|---|---|")
    variants = {
        "file": v0,
        "+300 kg roof": MismatchDraw(payload=300.0, payload_height=0.6).vehicle(v0),
        "CG +10 cm": MismatchDraw(cg_shift=0.1).vehicle(v0),
        "CG -10 cm": MismatchDraw(cg_shift=-0.1).vehicle(v0),
    }
    for name, v in variants.items():
        b = v.body
        told = loaded_vehicle(v0, b.mass)  # the nominal file at the variant's mass
        curve = cached_roll_moment_curve(told)
        rp = RollPlaneParams.from_vehicle(told)
        w_hm = b.mass * GRAVITY * rp.gravity_arm
        for steer in (20, 40, 60):
            last = simulate(v, M.constant_steer(steer * DEG, duration=12), 60 * KMH).table.iloc[-50:]
            phi, ay, r = last["roll"].mean(), last["ay"].mean(), last["yaw_rate"].mean()
            meas = last.rename(columns={f"susp_defl_{c}": f"meas_susp_{c}" for c in CORNERS})
            reading = float(curve.true_roll(suspension_roll(meas, told).mean()))

            def height(k, roll, b=b, ay=ay, w_hm=w_hm):
                return (k - w_hm) * math.sin(roll) / (b.mass * ay * math.cos(roll))

            cells = [
                height(rp.roll_stiffness, phi),
                height(float(curve.secant_stiffness(phi, ay, r, GRAVITY)), phi),
                height(float(curve.secant_stiffness(reading, ay, r, GRAVITY)), reading),
            ]
            print(
                f"| {name} | {steer} | {phi / DEG:.2f} | {ay:.2f} | "
                + " | ".join(f"{100 * (c / b.cg_height - 1):+.2f}" for c in cells)
                + " |"
            )


def terms(v):
    b, s = v.body, v.suspension
    p = P.pack(v)
    args = _equilibrium_args(p)
    k = RollPlaneParams.from_vehicle(v).roll_stiffness
    w_hm = b.mass * GRAVITY * b.mount_below_cg
    x = FC.initial_state(v, 10.0, p)
    aux, dx = np.zeros(FC.N_AUX), np.zeros(FC.N_STATES)
    q = np.zeros(N_Q)
    q[Q_SPRING : Q_SPRING + 4] = p[P.STATIC_COMPRESSION : P.STATIC_COMPRESSION + 4]
    print(f"\n## {v.name}: the linear equivalent's height error, term by term [%] (k = {k:.0f} N m/rad)\n")
    print(
        "| roll [deg] | springs' secant rate | rolled track | lateral forces at the ground | body rise z/h "
        "| sum | per deg^2 | heave [mm] | front / rear: mean compression [mm], local rate there, "
        "secant about it |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for deg in np.arange(0.25, 6.01, 0.25):
        x[FC.ROLL] = math.radians(deg)
        q = _solve(x, q, args, aux, dx)
        if round(deg * 100) not in (175, 350, 500, 600):
            continue
        _equilibrium_residual(x, q, args, aux, dx)
        phi = x[FC.ROLL]
        sf, cf = math.sin(phi), math.cos(phi)
        fz = aux[FC.AUX_FZ : FC.AUX_FZ + 4]
        transfer = -sum(_corner_xy(p, i)[1] * fz[i] for i in range(4))  # over the unrolled track
        base = k * sf - w_hm * sf
        parts = [(k * sf - transfer) / base, transfer * (1 - cf) / base, 1 - cf, q[Q_HEAVE] / b.cg_height]
        axles = []
        for (left, right), spring in (((0, 1), s.spring_front), ((3, 2), s.spring_rear)):
            h0 = p[P.STATIC_COMPRESSION + left]
            hl, hr = q[Q_SPRING + left], q[Q_SPRING + right]
            mean = 0.5 * (hl + hr)

            def rate(h, spring=spring):
                return (spring_force(spring, h + 1e-7) - spring_force(spring, h - 1e-7)) / 2e-7

            secant = (spring_force(spring, hl) - spring_force(spring, hr)) / (hl - hr)
            axles.append(
                f"{1000 * (mean - h0):+.1f}, {100 * (rate(mean) / rate(h0) - 1):+.1f} %, "
                f"{100 * (secant / rate(mean) - 1):+.1f} %"
            )
        total = sum(parts)
        print(
            f"| {deg:.2f} | "
            + " | ".join(f"{100 * t:+.2f}" for t in parts)
            + f" | {100 * total:+.2f} | {100 * total / deg**2:.3f} | {1000 * q[Q_HEAVE]:.1f} | "
            + " / ".join(axles)
            + " |"
        )


def inertia(v0):
    b = v0.body
    truth = MismatchDraw(payload=39.0, payload_height=0.6, cg_shift=0.095).vehicle(v0)
    low, high = cg_height_bounds(v0)
    t = truth.body
    old = loaded_roll_inertia(b.mass, b.cg_height, b.roll_inertia, t.mass, t.cg_height)
    # the old rule: the payload above the new CG clipped at 2 m, the parallel axes at the full rise
    dz = t.cg_height - b.cg_height
    arm = max(min(t.mass * dz / (t.mass - b.mass) - dz, 2.0), -2.0)
    before = b.roll_inertia + b.mass * dz**2 + (t.mass - b.mass) * arm**2
    bounded = loaded_roll_inertia(
        b.mass, b.cg_height, b.roll_inertia, t.mass, t.cg_height, (low - b.cg_height, high - b.cg_height)
    )
    print(
        f"\n## {v0.name}: 39 kg on the roof and the CG a further 9.5 cm up (truth {t.cg_height:.3f} m): "
        f"roll inertia [kg m^2] truth {t.roll_inertia:.0f}, old rule {before:.0f}, "
        f"payload within +-2 m {old:.0f}, within the estimate's bounds {bounded:.0f}"
    )


def payload_change():
    """The estimation report's payload change mid-drive, with the estimated and the true mass."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs"))  # tools/docs/
    from estimation_report import payload_change_log

    from rollover.estimation.cg_height import RlsSettings
    from rollover.estimation.mass import estimate_mass
    from rollover.estimation.roll_regression import estimate_cg_height

    v = load_vehicle("thesis")
    print("\n## thesis: payload change mid-drive (tools/docs/estimation_report.py's log), CG height [m]\n")
    loaded, log, shift = payload_change_log(v)  # the report's own log, built once there
    m = estimate_mass(log, v)
    t = log["t"].to_numpy()
    truth_m = np.where(t < shift, v.body.mass, loaded.body.mass)
    cases = (
        ("estimated mass", m["mass"].to_numpy(), None),
        ("true mass", truth_m, None),
        ("estimated mass, paper weighting", m["mass"].to_numpy(), "paper"),
        ("estimated mass, linear", m["mass"].to_numpy(), "linear"),
    )
    for name, mass, settings in cases:
        kw = {}
        if settings == "paper":
            kw["settings"] = RlsSettings(
                prior=v.body.cg_height, prior_covariance=0.01, residual_weighting=False
            )
        if settings == "linear":
            kw["roll_moment"] = "linear"
        est = estimate_cg_height(log, v, mass=mass, **kw)
        ex = est["excited"].to_numpy() & (t > shift)
        h = est["cg_height"].to_numpy()
        i2 = np.searchsorted(t, t[ex][0] + 2.0)  # 2 s after the second turn's first update
        before = h[np.searchsorted(t, shift) - 1]
        print(
            f"- {name}: {before:.3f} before, {h[i2]:.3f} 2 s into the second turn, {h[-1]:.3f} at its end "
            f"(truth {v.body.cg_height:.3f}, {loaded.body.cg_height:.3f})"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", nargs="+", default=["thesis", "tall_suv"])
    ap.add_argument("--payload-change", action="store_true", help="Also the payload change mid-drive.")
    args = ap.parse_args()
    for name in args.vehicles:
        v = load_vehicle(name)
        steady_turns(v)
        terms(v)
        inertia(v)
    if args.payload_change:
        payload_change()


if __name__ == "__main__":
    main()
