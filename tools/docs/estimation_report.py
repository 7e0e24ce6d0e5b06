"""Generate docs/estimation.md: observers against the simulated truth, and CG height.

Run: python tools/docs/estimation_report.py [--out docs/estimation.md]

Every number and figure on the page comes from this script.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import stamp  # noqa: E402  (tools/docs/stamp.py: the page's and the figures' command and commit)
import templates  # noqa: E402  (tools/docs/templates.py: the page's prose, templates/estimation/)

from rollover import Road, load_vehicle, reference_steer_angle, simulate  # noqa: E402
from rollover.estimation.cg_height import RlsSettings  # noqa: E402
from rollover.estimation.mass import estimate_mass  # noqa: E402
from rollover.estimation.roll_regression import estimate_cg_height  # noqa: E402
from rollover.estimation.runner import estimate  # noqa: E402
from rollover.evaluation.normal_driving import amplitude_for_peak_ay, sine_steer  # noqa: E402
from rollover.maneuvers import standard as M  # noqa: E402
from rollover.maneuvers.record import Maneuver, profile  # noqa: E402
from rollover.physics.mismatch import MismatchDraw  # noqa: E402
from rollover.physics.sensors import sensor_table, with_measurements  # noqa: E402
from rollover.units import DEG, KMH  # noqa: E402

OBSERVERS = ("integrator", "kinematic", "dynamic", "ekf", "iekf", "ukf", "thesis")


def cases(v):
    a = reference_steer_angle(v)
    bank_road = Road.piecewise([0.0, 30.0], bank=[0.0, 25 * DEG])
    return [
        ("constant steer 1.5 A", M.constant_steer(1.5 * a, duration=10.0), 80 * KMH, None, 0.0),
        (
            "ramp steer 10 deg/s to 3 A",
            M.ramp_steer(10 * DEG, maximum=3 * a, duration=10.0),
            80 * KMH,
            None,
            0.0,
        ),
        ("swept steer 13.5 deg/s to 3 A", M.swept_steer(maximum=3 * a, duration=10.0), 80 * KMH, None, 0.0),
        ("double lane change, 60 km/h", M.double_lane_change(v, 60 * KMH), 60 * KMH, None, 0.0),
        ("sine with dwell 3 A", M.sine_with_dwell(3 * a), 80 * KMH, None, 0.0),
        (
            "turn on a 25 deg bank (known)",
            M.constant_steer(a, start=2.0, duration=8.0),
            80 * KMH,
            bank_road,
            25 * DEG,
        ),
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/estimation.md")
    ap.add_argument("--cg-only", action="store_true", help="Write only the variants' CG section (to --out).")
    args = ap.parse_args()
    out = Path(args.out)
    figs = out.parent / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    v = load_vehicle("thesis")
    if args.cg_only:
        out.write_text(
            stamp.add_stamp(cg_variants_section(v, figs), stamp.invocation()) + "\n", encoding="utf-8"
        )
        return
    obs_rows, best = [], []
    for name, man, speed, road, bank in cases(v):
        res = simulate(v, man, speed, road)
        log = with_measurements(res.table, seed=7)
        truth = log["roll"].to_numpy()
        cells = []
        rms_all = {}
        for obs in OBSERVERS:
            # a bank ramping in over the first 30 m: the known bank follows the log's distance
            banks = np.interp(log["x"], [0.0, 30.0], [0.0, bank]) if bank else None
            data = log.drop(columns=["roll"])
            if banks is not None:
                data = data.assign(road_bank=banks)
            est = estimate(data, obs, v)
            err = est["roll"].to_numpy() - truth
            rms, peak = math.degrees(np.sqrt(np.mean(err**2))), math.degrees(np.max(np.abs(err)))
            rms_all[obs] = rms
            cells.append(f"{rms:.3f} / {peak:.2f}")
        b = min(rms_all, key=rms_all.get)
        best.append((name, b, rms_all[b]))
        obs_rows.append(f"| {name} | " + " | ".join(cells) + " |")
        print(name, "done")
    page = render(obs_rows, best, cg_section(v, figs), cg_variants_section(v, figs), sensor_table())
    lines = [stamp.add_stamp(page, stamp.invocation())]
    # kept as they are: tools/docs/cg_method_report.py's section and the monitor's battery comparison
    old = out.read_text(encoding="utf-8") if out.exists() else ""
    for marker in ("cg-method-comparison", "cg-online-monitor", "cg-log-coverage"):  # other sections
        begin, end = f"<!-- {marker} -->", f"<!-- /{marker} -->"
        if begin in old and end in old:
            lines.append("\n" + old[old.index(begin) : old.index(end) + len(end)])
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {out}")


def render(obs_rows: list[str], best: list, cg: str, cg_variants: str, sensors: list[dict]) -> str:
    """The page (without its stamp and the other scripts' sections): the observers' table rows,
    (maneuver, best observer, its RMS [deg]) per maneuver, the two CG sections and the sensor table."""
    observer_table = [
        "| maneuver | " + " | ".join(f"`{o}`" for o in OBSERVERS) + " |",
        "|---|" + "---|" * len(OBSERVERS),
        *obs_rows,
    ]
    best_rows = [f"| {name} | `{b}` | {r:.3f} | {'yes' if r <= 0.3 else 'no'} |" for name, b, r in best]
    sensor_rows = [
        f"| `{row['sensor']}` | `{row['truth']}` | {row['rate']:g} | {row['noise']:.3g} | {row['bias']:.3g} "
        f"| {row['bias_walk']:.3g} | {row['lag']:g} | {row['quantization']:g} |"
        for row in sensors
    ]
    page = templates.fill(
        "estimation/page",
        observer_table="\n".join(observer_table),
        best_rows="\n".join(best_rows),
        cg_paper=cg,
        cg_variants=cg_variants,
        sensor_rows="\n".join(sensor_rows),
    )
    return page + "\n"


def _convergence(t, h, true, t_start):
    sel = t >= t_start
    t, h = t[sel], h[sel]
    start = h[0]
    reach = np.flatnonzero(np.abs(h - start) >= 0.9 * abs(true - start))
    t90 = t[reach[0]] - t_start if reach.size else math.nan
    bad = np.flatnonzero(np.abs(h - true) > 0.03 * true)
    within = t[bad[-1]] - t_start if bad.size and bad[-1] + 1 < len(t) else (math.nan if bad.size else 0.0)
    return t90, within


def cg_section(v, figs):
    a = reference_steer_angle(v)
    true = v.body.cg_height
    res = simulate(v, M.constant_steer(1.5 * a, start=1.0, duration=20.0), 80 * KMH)
    log = with_measurements(res.table, seed=3)
    t = log["t"].to_numpy()
    forgetting_rows, formulation_rows = [], []
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2), constrained_layout=True)
    for lam, style in ((0.995, "-"), (0.9, "--"), ("variable", "-.")):
        est = estimate_cg_height(
            log, v, RlsSettings(formulation=1, forgetting=lam, residual_weighting=False), roll_source="ekf"
        )
        h = est["cg_height"].to_numpy()
        t0 = float(est.loc[est["updating"], "t"].iloc[0])
        t90, within = _convergence(t, h, true, t0)
        tail = h[t > t[-1] - 5.0]
        forgetting_rows.append(f"| {lam} | {t90:.2f} | {within:.2f} | {h[-1]:.3f} | {np.std(tail):.4f} |")
        axes[0].plot(t, h, style, label=f"lambda = {lam}")
    est = estimate_cg_height(
        log,
        v,
        RlsSettings(formulation=1, forgetting="variable", residual_weighting=False),
        roll_source="kinematic",
    )
    h = est["cg_height"].to_numpy()
    t0 = float(est.loc[est["updating"], "t"].iloc[0])
    t90, within = _convergence(t, h, true, t0)
    tail = h[t > t[-1] - 5.0]
    kinematic_row = f"| kinematic | {t90:.2f} | {within:.2f} | {h[-1]:.3f} | {np.std(tail):.4f} |"
    axes[0].plot(t, h, ":", label="variable, kinematic roll")
    axes[0].axhline(true, color="k", lw=0.8)
    axes[0].set_title("constant steer (Rajamani Figs. 15-17)")
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("estimated CG height [m]")
    axes[0].legend()
    # formulation 1 vs 2 in swept steer
    res = simulate(v, M.swept_steer(maximum=3 * a, duration=14.0), 80 * KMH)
    log = with_measurements(res.table, seed=4)
    for form, style in ((1, "-"), (2, "--")):
        est = estimate_cg_height(
            log,
            v,
            RlsSettings(formulation=form, forgetting="variable", residual_weighting=False),
            roll_source="ekf",
        )
        sel = est["t"] > est["t"].iloc[-1] - 6.0
        h = est.loc[sel, "cg_height"].to_numpy()
        formulation_rows.append(
            f"| {form} | {h.mean():.3f} | {h.min():.3f} / {h.max():.3f} | {np.sqrt(np.mean((h - true) ** 2)):.4f} |"
        )
        axes[1].plot(est["t"], est["cg_height"], style, label=f"formulation {form}")
    axes[1].axhline(true, color="k", lw=0.8)
    axes[1].set_title("swept steer (Rajamani Figs. 19-20)")
    axes[1].set_xlabel("time [s]")
    axes[1].legend()
    fig.savefig(figs / "cg_height.png", dpi=110)
    plt.close(fig)
    return cg_render(true, forgetting_rows, kinematic_row, formulation_rows)


def cg_render(
    true: float, forgetting_rows: list[str], kinematic_row: str, formulation_rows: list[str]
) -> str:
    """The paper's CG section: the true height [m] and the three tables' rows."""
    section = templates.fill(
        "estimation/cg_paper",
        true_height=f"{true:.2f}",
        forgetting_rows="\n".join(forgetting_rows),
        kinematic_row=kinematic_row,
        formulation_rows="\n".join(formulation_rows),
    )
    return "\n" + section + "\n"


def _repeat(man, n, gap, name):
    """A steering program driven ``n`` times, ``gap`` seconds apart, speed held."""
    t, val = man.steer
    period = t[-1] + gap
    times = np.concatenate([t + period * i for i in range(n)])
    times, idx = np.unique(times, return_index=True)
    return Maneuver(
        name, steer=profile(times, np.tile(val, n)[idx]), duration=n * period + 2.0, speed_hold=True
    )


def _variant(seed):
    """A truth the estimator is not told about: 0-300 kg on the roof (0.6 m above the CG), CG +-10 cm."""
    rng = np.random.default_rng([seed, 12])
    return MismatchDraw(payload=rng.uniform(0, 300), payload_height=0.6, cg_shift=rng.uniform(-0.1, 0.1))


LANE_CHANGE_KMH = 80.0
LANE_CHANGE_AY = 4.5  # m/s^2: the peak a brisk lane change of ordinary driving asks


def _lane_change(v):
    """The double lane change of ordinary driving, sized on the file's car (the driver steers the same
    whatever the payload): one full sine of steer at 0.5 Hz out, 1 s straight, one back
    (``rollover.evaluation.normal_driving``), its amplitude found by bisection to a peak |a_y| of 4.5 m/s^2 at
    80 km/h; a full sine of lateral acceleration of peak A over T = 2 s moves the car by
    A T^2 / (2 pi) = 2.9 m, a lane."""
    amplitude = amplitude_for_peak_ay(v, "double lane change", LANE_CHANGE_KMH * KMH, LANE_CHANGE_AY)
    return sine_steer(amplitude, 2.0, pause=1.0), amplitude


def _variant_cases(v):
    lane_change, _ = _lane_change(v)
    return [
        ("steady cornering, 40 deg, 60 km/h", lambda tv: (M.constant_steer(40 * DEG, duration=14), 60 * KMH)),
        (
            f"double lane change x3, {LANE_CHANGE_AY:g} m/s^2 peak, {LANE_CHANGE_KMH:.0f} km/h",
            lambda tv: (_repeat(lane_change, 3, 1.0, "lane-change-x3"), LANE_CHANGE_KMH * KMH),
        ),
        (
            "sine with dwell x4, 40 deg, 70 km/h",
            lambda tv: (_repeat(M.sine_with_dwell(40 * DEG, duration=4), 4, 0.5, "swd-x4"), 70 * KMH),
        ),
        (
            "ISO 3888-2 double lane change x3, 50 km/h (wheels lift)",
            lambda tv: (_repeat(M.double_lane_change(tv, 50 * KMH), 3, 1.0, "dlc-x3"), 50 * KMH),
        ),
    ]


def _mass_drive(v, seed):
    tv = _variant(seed).vehicle(v)
    drive = with_measurements(simulate(tv, M.accelerate_brake(), 60 * KMH).table, seed=seed)
    return tv, estimate_mass(drive, v)


def _variant_rows(v, cases_, seeds, axes=None):
    """One table row per maneuver over ``seeds``; the error against time drawn on ``axes``."""
    drives = {seed: _mass_drive(v, seed) for seed in seeds}
    rows = []
    for k, (label, build) in enumerate(cases_):
        worst, finals, covers, informative, nominal_err, sigmas = 0.0, [], [], [], [], []
        for seed in seeds:
            tv, m = drives[seed]
            man, speed = build(tv)
            log = with_measurements(simulate(tv, man, speed).table, seed=seed)
            h = tv.body.cg_height
            est = estimate_cg_height(log, v, mass=float(m["mass"].iloc[-1]))
            nominal = estimate_cg_height(log, v)
            t = log["t"].to_numpy()
            sec = np.cumsum(np.diff(t, prepend=t[0]) * (np.abs(log["ay"].to_numpy()) > 2.0))
            e = (est["cg_height"].to_numpy() - h) / h
            if (sec >= 5.0).any():
                worst = max(worst, float(np.abs(e[sec >= 5.0]).max()))
            finals.append(e[-1])
            ex = est["excited"].to_numpy()
            sig = est["cg_height_sigma"].to_numpy()
            covers.append(float(np.mean(np.abs(e * h)[ex] <= 3 * sig[ex])) if ex.any() else float("nan"))
            informative.append(ex.sum() * 0.01)
            nominal_err.append((nominal["cg_height"].iloc[-1] - h) / h)
            sigmas.append(100 * sig[-1])
            if axes is not None and k < len(axes):
                axes[k].plot(t, 100 * e, lw=0.9)
        rows.append(
            f"| {label} | {100 * worst:.1f} | {100 * np.mean(finals):+.1f} ({100 * min(finals):+.1f} .. "
            f"{100 * max(finals):+.1f}) | {min(covers):.2f} | {np.mean(informative):.1f} | "
            f"{np.mean(sigmas):.1f} | {100 * np.mean(nominal_err):+.1f} |"
        )
        if axes is not None and k < len(axes):
            ax = axes[k]
            ax.axhspan(-3, 3, color="0.9")
            ax.set_title(label, fontsize=9)
            ax.set_xlabel("time [s]")
            ax.set_ylim(-25, 25)
        print(label, seeds, "done")
    return rows, drives


def payload_change_log(v):
    """The payload change mid-drive: the empty car drives (accelerate and brake), stops and
    turns; then 300 kg go on the roof and it does the same again.

    Parameters
    ----------
    v : Vehicle
        The empty car (the file the estimators are told).

    Returns
    -------
    tuple
        The loaded truth vehicle, the joined sensor log (a 5 s stop, no rows, between the
        pieces) and the time at which the payload goes on [s].
    """
    loaded = MismatchDraw(payload=300.0, payload_height=0.6).vehicle(v)
    program = M.constant_steer(40 * DEG, duration=14)
    pieces = []
    for k, tv in enumerate((v, loaded)):
        drive = with_measurements(simulate(tv, M.accelerate_brake(), 60 * KMH).table, seed=20 + k)
        turn = with_measurements(simulate(tv, program, 60 * KMH).table, seed=30 + k)
        offset = drive["t"].iloc[-1] + 5.0  # a stop of 5 s between the pieces (no rows)
        pieces.append(pd.concat([drive, turn.assign(t=turn["t"] + offset)], ignore_index=True))
    shift = pieces[0]["t"].iloc[-1] + 5.0
    log = pd.concat([pieces[0], pieces[1].assign(t=pieces[1]["t"] + shift)], ignore_index=True)
    return loaded, log, shift


def cg_variants_section(v, figs, seeds=(1, 2, 3, 4, 5, 6), check_seeds=(7, 8, 9, 10, 11, 12)):
    """CG height above the ground and the mass on vehicle variants, the nominal file told."""
    cases_ = _variant_cases(v)
    _, amplitude = _lane_change(v)
    fig, axes = plt.subplots(1, 5, figsize=(21, 4.0), constrained_layout=True)
    panels = [axes[0], axes[1], axes[2], axes[4]]
    body, drives = _variant_rows(v, cases_, seeds, panels)
    check, _ = _variant_rows(v, cases_, check_seeds)
    mass_rows = []
    for seed in seeds:
        tv, m = drives[seed]
        t = m["t"].to_numpy()
        first = t[m["mass_excited"].to_numpy()][0]
        after = t >= first + 10.0
        err = np.abs(m["mass"].to_numpy()[after] - tv.body.mass) / tv.body.mass
        mass_rows.append((seed, tv.body.mass, float(m["mass"].iloc[-1]), 100 * err.max()))
    axes[0].set_ylabel("CG height error [%]")
    # a payload change mid-drive: the empty car, then the same drive loaded with 300 kg on the roof
    ax = axes[3]
    loaded, log, shift = payload_change_log(v)
    m = estimate_mass(log, v)
    est = estimate_cg_height(log, v, mass=m["mass"].to_numpy())
    t = log["t"].to_numpy()
    truth_h = np.where(t < shift, v.body.cg_height, loaded.body.cg_height)
    truth_m = np.where(t < shift, v.body.mass, loaded.body.mass)
    ax.plot(t, 100 * (est["cg_height"] - truth_h) / truth_h, label="CG height")
    ax.plot(t, 100 * (m["mass"] - truth_m) / truth_m, label="mass")
    ax.axvline(shift, color="k", lw=0.8)
    ax.axhspan(-3, 3, color="0.9")
    ax.set_ylim(-25, 25)
    ax.set_title("payload +300 kg at the black line (drive, stop, turn; drive, stop, turn)", fontsize=9)
    ax.set_xlabel("time [s]")
    ax.legend(fontsize=8)
    fig.savefig(figs / "cg_variants.png", dpi=100)
    plt.close(fig)
    end1 = np.searchsorted(t, shift) - 1
    payload = {
        "shift": shift,
        "height_before": est["cg_height"].iloc[end1],
        "true_height_before": v.body.cg_height,
        "height_end": est["cg_height"].iloc[-1],
        "true_height_end": loaded.body.cg_height,
        "mass_before": m["mass"].iloc[end1],
        "true_mass_before": v.body.mass,
        "mass_end": m["mass"].iloc[-1],
        "true_mass_end": loaded.body.mass,
    }
    return cg_variants_render(amplitude, seeds, check_seeds, body, check, payload, mass_rows)


def cg_variants_render(amplitude, seeds, check_seeds, body, check, payload: dict, mass_rows) -> str:
    """The variants' CG section: the lane change's handwheel amplitude [rad], the seeds, the
    two tables' rows, the payload change's figures (:func:`cg_variants_section`) and the mass
    rows (seed, truth, final estimate [kg], max error [%])."""
    p = payload
    section = templates.fill(
        "estimation/cg_variants",
        amplitude=f"{math.degrees(amplitude):.1f}",
        lane_change_ay=f"{LANE_CHANGE_AY:g}",
        lane_change_kmh=f"{LANE_CHANGE_KMH:.0f}",
        seeds=", ".join(map(str, seeds)),
        seed_rows="\n".join(body),
        check_seeds=", ".join(map(str, check_seeds)),
        check_rows="\n".join(check),
        shift=f"{p['shift']:.1f}",
        height_before=f"{p['height_before']:.3f}",
        true_height_before=f"{p['true_height_before']:.3f}",
        height_end=f"{p['height_end']:.3f}",
        true_height_end=f"{p['true_height_end']:.3f}",
        mass_before=f"{p['mass_before']:.0f}",
        true_mass_before=f"{p['true_mass_before']:.0f}",
        mass_end=f"{p['mass_end']:.0f}",
        true_mass_end=f"{p['true_mass_end']:.0f}",
        mass_rows="\n".join(
            f"| {seed} | {truth:.0f} | {final:.0f} | {err:.1f} |" for seed, truth, final, err in mass_rows
        ),
    )
    return "\n" + section + "\n"


if __name__ == "__main__":
    with stamp.stamped_figures(stamp.invocation()):
        main()
