"""The CG-height RLS against the joint state-and-parameter EKF, on the same runs.

Run: python tools/docs/cg_method_report.py [--out docs/estimation.md] [--seeds 1 2 3]

Writes (or replaces) the section between the markers below in docs/estimation.md;
``tools/docs/estimation_report.py`` keeps that section when it regenerates the page.
"""

from __future__ import annotations

import argparse
import re
import time
from pathlib import Path

import numpy as np
import stamp  # tools/docs/stamp.py: the page's and the figures' command and commit
import templates  # tools/docs/templates.py: the page's prose (templates/estimation/cg_method.md)

from rollover import load_vehicle, simulate
from rollover.estimation.joint import estimate_cg_height_joint
from rollover.estimation.mass import estimate_mass
from rollover.estimation.roll_regression import estimate_cg_height
from rollover.maneuvers import standard as M
from rollover.maneuvers.record import Maneuver, profile
from rollover.physics.mismatch import MismatchDraw
from rollover.physics.sensors import with_measurements
from rollover.units import DEG, KMH

BEGIN, END = "<!-- cg-method-comparison -->", "<!-- /cg-method-comparison -->"


def _repeat(man, n, gap, name):
    t, val = man.steer
    period = t[-1] + gap
    times = np.concatenate([t + period * i for i in range(n)])
    times, idx = np.unique(times, return_index=True)
    return Maneuver(
        name, steer=profile(times, np.tile(val, n)[idx]), duration=n * period + 2.0, speed_hold=True
    )


def _variant(seed):
    """As tools/docs/estimation_report.py: 0-300 kg on the roof (0.6 m above the CG), CG +-10 cm."""
    rng = np.random.default_rng([seed, 12])
    return MismatchDraw(payload=rng.uniform(0, 300), payload_height=0.6, cg_shift=rng.uniform(-0.1, 0.1))


CASES = (
    ("steady cornering, 40 deg, 60 km/h", lambda: (M.constant_steer(40 * DEG, duration=14), 60 * KMH)),
    (
        "sine with dwell x4, 40 deg, 70 km/h",
        lambda: (_repeat(M.sine_with_dwell(40 * DEG, duration=4), 4, 0.5, "swd-x4"), 70 * KMH),
    ),
)


def figures(est, log, h, informative):
    """Max |error| after 5 s of |a_y| > 2 m/s^2, final error, 3-sigma coverage on ``informative``."""
    t = log["t"].to_numpy()
    sec = np.cumsum(np.diff(t, prepend=t[0]) * (np.abs(log["ay"].to_numpy()) > 2.0))
    e = (est["cg_height"].to_numpy() - h) / h
    after = float(np.abs(e[sec >= 5.0]).max()) if (sec >= 5.0).any() else float("nan")
    sig = est["cg_height_sigma"].to_numpy()
    cover = (
        float(np.mean(np.abs(e * h)[informative] <= 3 * sig[informative]))
        if informative.any()
        else float("nan")
    )
    return after, float(e[-1]), cover


def section(seeds) -> str:
    v = load_vehicle("thesis")
    rows = {}
    cost = {"rls": [0.0, 0], "joint-ekf": [0.0, 0]}
    for seed in seeds:
        tv = _variant(seed).vehicle(v)
        drive = with_measurements(simulate(tv, M.accelerate_brake(), 60 * KMH).table, seed=seed)
        m = estimate_mass(drive, v)
        mass, mass_sigma = float(m["mass"].iloc[-1]), float(m["mass_sigma"].iloc[-1])
        for label, build in CASES:
            man, speed = build()
            log = with_measurements(simulate(tv, man, speed).table, seed=seed)
            h = tv.body.cg_height
            t0 = time.perf_counter()
            rls = estimate_cg_height(log, v, mass=mass)
            cost["rls"][0] += time.perf_counter() - t0
            cost["rls"][1] += len(log)
            estimate_cg_height_joint(log.iloc[:20], v)  # compile outside the clock
            t0 = time.perf_counter()
            joint = estimate_cg_height_joint(log, v, mass=mass, mass_sigma=mass_sigma)
            cost["joint-ekf"][0] += time.perf_counter() - t0
            cost["joint-ekf"][1] += len(log)
            informative = rls["excited"].to_numpy()
            for name, est in (("rls", rls), ("joint-ekf", joint)):
                rows.setdefault((label, name), []).append(figures(est, log, h, informative))
            mass_err = (joint["mass"].iloc[-1] - tv.body.mass) / tv.body.mass
            rows.setdefault((label, "joint-ekf mass"), []).append(mass_err)
            print(seed, label, "done", flush=True)
    return render(seeds, rows, cost)


def render(seeds, rows: dict, cost: dict) -> str:
    """The section from :func:`section`'s figures: ``rows[(maneuver, method)]`` a list of
    :func:`figures` per seed (``rows[(maneuver, "joint-ekf mass")]`` the mass errors),
    ``cost[method]`` the seconds and the samples."""
    method_rows = []
    for label, _ in CASES:
        for name in ("rls", "joint-ekf"):
            r = np.array(rows[(label, name)])
            method_rows.append(
                f"| {label} | `{name}` | {100 * np.nanmax(r[:, 0]):.1f} | {100 * r[:, 1].mean():+.1f} "
                f"({100 * r[:, 1].min():+.1f} .. {100 * r[:, 1].max():+.1f}) | {np.nanmin(r[:, 2]):.2f} |"
            )
    me = np.array([x for (lab, n), xs in rows.items() if n == "joint-ekf mass" for x in xs])
    cost_rows = [f"| `{name}` | {1e6 * sec / n:.0f} |" for name, (sec, n) in cost.items()]
    body = templates.fill(
        "estimation/cg_method",
        seeds=" ".join(map(str, seeds)),
        method_rows="\n".join(method_rows),
        mass_error_worst=f"{100 * np.abs(me).max():.1f}",
        cost_rows="\n".join(cost_rows),
    )
    return f"{BEGIN}\n\n{body}\n\n{END}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/estimation.md")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    args = ap.parse_args()
    out = Path(args.out)
    text = out.read_text(encoding="utf-8") if out.exists() else ""
    block = stamp.add_stamp(section(args.seeds), stamp.invocation())  # the section carries its own
    pattern = re.compile(re.escape(BEGIN) + ".*?" + re.escape(END), re.S)
    text = pattern.sub(lambda _: block, text) if pattern.search(text) else text.rstrip("\n") + "\n\n" + block
    out.write_text(text.rstrip("\n") + "\n", encoding="utf-8")
    print(f"wrote {out}")


if __name__ == "__main__":
    with stamp.stamped_figures(stamp.invocation()):
        main()
