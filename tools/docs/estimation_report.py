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
    lines = [
        HEADER,
        "| maneuver | " + " | ".join(f"`{o}`" for o in OBSERVERS) + " |",
        "|---|" + "---|" * len(OBSERVERS),
    ]
    best = []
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
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
        print(name, "done")
    lines.append(
        "\nRMS / peak roll-angle error [deg] against the full-car truth (roll relative to the road), "
        "default sensors (below), seed 7, thesis sedan.\n"
    )
    lines.append("| maneuver | best observer | its RMS error [deg] | goal 0.3 deg met |\n|---|---|---|---|")
    for name, b, r in best:
        lines.append(f"| {name} | `{b}` | {r:.3f} | {'yes' if r <= 0.3 else 'no'} |")
    lines.append(OBSERVERS_NOTE)
    lines.append(cg_section(v, figs))
    lines.append(cg_variants_section(v, figs))
    lines.append(SENSORS_HEAD)
    for row in sensor_table():
        lines.append(
            f"| `{row['sensor']}` | `{row['truth']}` | {row['rate']:g} | {row['noise']:.3g} | {row['bias']:.3g} "
            f"| {row['bias_walk']:.3g} | {row['lag']:g} | {row['quantization']:g} |"
        )
    lines.append(SENSORS_NOTE)
    lines = [stamp.add_stamp("\n".join(lines), stamp.invocation())]
    # kept as they are: tools/docs/cg_method_report.py's section and the monitor's battery comparison
    old = out.read_text(encoding="utf-8") if out.exists() else ""
    for marker in ("cg-method-comparison", "cg-online-monitor", "cg-log-coverage"):  # other sections
        begin, end = f"<!-- {marker} -->", f"<!-- /{marker} -->"
        if begin in old and end in old:
            lines.append("\n" + old[old.index(begin) : old.index(end) + len(end)])
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {out}")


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
    rows = [
        "\n## Centre-of-gravity height (Rajamani section V)\n",
        "Constant steer 1.5 A at 80 km/h, thesis sedan (true CG height "
        f"{true:.2f} m), prior 0.5 m, formulation 1, roll from the `ekf` observer; updates while "
        "|a_y| > 0.5 m/s^2. (The paper feeds the RLS from tilt sensor + gyro: see the second table.)\n",
        "| forgetting | time to 90 % [s] | within 3 % for good after [s] | final [m] | std over the last 5 s [m] |",
        "|---|---|---|---|---|",
    ]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2), constrained_layout=True)
    for lam, style in ((0.995, "-"), (0.9, "--"), ("variable", "-.")):
        est = estimate_cg_height(
            log, v, RlsSettings(formulation=1, forgetting=lam, residual_weighting=False), roll_source="ekf"
        )
        h = est["cg_height"].to_numpy()
        t0 = float(est.loc[est["updating"], "t"].iloc[0])
        t90, within = _convergence(t, h, true, t0)
        tail = h[t > t[-1] - 5.0]
        rows.append(f"| {lam} | {t90:.2f} | {within:.2f} | {h[-1]:.3f} | {np.std(tail):.4f} |")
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
    rows.append("\nThe same with the paper's roll source (kinematic observer), variable forgetting:\n")
    rows.append(
        "| roll source | time to 90 % [s] | within 3 % for good after [s] | final [m] | std over the last 5 s [m] |"
    )
    rows.append("|---|---|---|---|---|")
    rows.append(f"| kinematic | {t90:.2f} | {within:.2f} | {h[-1]:.3f} | {np.std(tail):.4f} |")
    axes[0].plot(t, h, ":", label="variable, kinematic roll")
    axes[0].axhline(true, color="k", lw=0.8)
    axes[0].set_title("constant steer (Rajamani Figs. 15-17)")
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("estimated CG height [m]")
    axes[0].legend()
    # formulation 1 vs 2 in swept steer
    res = simulate(v, M.swept_steer(maximum=3 * a, duration=14.0), 80 * KMH)
    log = with_measurements(res.table, seed=4)
    rows.append(
        "\nSwept steer 13.5 deg/s to 3 A, variable forgetting: formulation 1 (steady state) against "
        "formulation 2 (with roll rate and filtered roll acceleration), over the last 6 s:\n"
    )
    rows.append("| formulation | mean [m] | min / max [m] | RMS error [m] |\n|---|---|---|---|")
    for form, style in ((1, "-"), (2, "--")):
        est = estimate_cg_height(
            log,
            v,
            RlsSettings(formulation=form, forgetting="variable", residual_weighting=False),
            roll_source="ekf",
        )
        sel = est["t"] > est["t"].iloc[-1] - 6.0
        h = est.loc[sel, "cg_height"].to_numpy()
        rows.append(
            f"| {form} | {h.mean():.3f} | {h.min():.3f} / {h.max():.3f} | {np.sqrt(np.mean((h - true) ** 2)):.4f} |"
        )
        axes[1].plot(est["t"], est["cg_height"], style, label=f"formulation {form}")
    axes[1].axhline(true, color="k", lw=0.8)
    axes[1].set_title("swept steer (Rajamani Figs. 19-20)")
    axes[1].set_xlabel("time [s]")
    axes[1].legend()
    fig.savefig(figs / "cg_height.png", dpi=110)
    plt.close(fig)
    rows.append("\n![CG height](figures/cg_height.png)\n")
    rows.append(CG_NOTE)
    return "\n".join(rows)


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


TABLE_HEAD = [
    "| maneuver | max error after [%] (worst seed) | final error [%] (range) | cover (min) | "
    "informative [s] (mean) | final sigma [cm] (mean) | file's mass, as height [%] |",
    "|---|---|---|---|---|---|---|",
]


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
    rows = [
        "\n## CG height above the ground and the mass on variants (issue 12)\n",
        "Generated by `python tools/docs/estimation_report.py`. Truth: the thesis sedan with 0-300 kg on the "
        "roof (0.6 m above the CG) and a further CG shift of +-10 cm, drawn per seed; the estimators are "
        "told the nominal file (1740 kg, 0.70 m). First an accelerate-and-brake drive "
        "(`rollover.maneuvers.standard.accelerate_brake`: 1500 N m for 3 s, 2000 N m braking for 2 s, twice) gives "
        "the mass (`rollover.estimation.mass`); then each maneuver's log is run through "
        "`estimate_cg_height(log, vehicle, mass=...)` (suspension-deflection roll, the default settings). "
        "`after` counts from 5 s of |a_y| > 2 m/s^2; `cover` is the share of informative samples with the "
        "truth within 3 sigma. The double lane change of ordinary driving is "
        f"`rollover.evaluation.normal_driving.sine_steer(A, 2, pause=1)` with A = {math.degrees(amplitude):.1f} deg of "
        f"handwheel, the amplitude that gives a peak of {LANE_CHANGE_AY:g} m/s^2 on the file's car at "
        f"{LANE_CHANGE_KMH:.0f} km/h (`amplitude_for_peak_ay`), driven three times 1 s apart.\n",
        f"Seeds {', '.join(map(str, seeds))} (the seeds the estimator's changes were examined on):\n",
        *TABLE_HEAD,
    ]
    fig, axes = plt.subplots(1, 5, figsize=(21, 4.0), constrained_layout=True)
    panels = [axes[0], axes[1], axes[2], axes[4]]
    body, drives = _variant_rows(v, cases_, seeds, panels)
    rows += body
    check, _ = _variant_rows(v, cases_, check_seeds)
    rows.append(
        f"\nCheck seeds {', '.join(map(str, check_seeds))} (not looked at while changing the estimator):\n"
    )
    rows += TABLE_HEAD + check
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
    rows.append(
        f"\nPayload change mid-drive (300 kg on the roof at t = {shift:.1f} s): CG height "
        f"{est['cg_height'].iloc[end1]:.3f} m before (truth {v.body.cg_height:.3f}), "
        f"{est['cg_height'].iloc[-1]:.3f} m at the end (truth {loaded.body.cg_height:.3f}); mass "
        f"{m['mass'].iloc[end1]:.0f} kg before (truth {v.body.mass:.0f}), {m['mass'].iloc[-1]:.0f} kg at "
        f"the end (truth {loaded.body.mass:.0f}).\n"
    )
    rows.append("\n![CG height and mass on variants](figures/cg_variants.png)\n")
    rows.append("Mass after 10 s of the accelerate-and-brake drive:\n")
    rows.append("| seed | truth [kg] | final estimate [kg] | max error 10 s after the first update [%] |")
    rows.append("|---|---|---|---|")
    for seed, truth, final, err in mass_rows:
        rows.append(f"| {seed} | {truth:.0f} | {final:.0f} | {err:.1f} |")
    rows.append(CG_VARIANTS_NOTE)
    return "\n".join(rows)


CG_VARIANTS_NOTE = """
What changed against the first CG estimator, and why (derived on seeds 1-2 and a few
diagnostic runs, checked on seeds 3-6 and on the tests' own draw; the residual weighting and the
new double lane change examined on seeds 1-6, checked on seeds 7-12, the second table):

- **The payload reads as height.** The roll moment is m a_y h: told the file's mass, a 200 kg
  roof load (+11.6 % mass) reads as an 11-13 % higher CG in steady cornering (last column).
  Only the product m h is observable in roll; the mass comes from the longitudinal dynamics.
  The mass RLS regresses the wheels' force (drive and brake torque over each axle's effective
  rolling radius, r - F_z / K_vertical; the unloaded radius reads 10 % low) on the wheel-speed
  derivative, with the grade as a second parameter. Two corrections matter: the wheel speed is
  the wheels' surface speed, v (1 + slip), so the slip each torque asks (force over the magic
  formula's slip stiffness) is taken out; and the speed is differentiated through two lags in
  series (s / (tau s + 1)^2), because noise on the regressor biases a least-squares slope low
  (one lag left 0.5 m/s^2 of noise on the derivative and the mass 5 % low). It updates only
  driving straight (handwheel, a_y and yaw rate small): in a slide the tires' cornering drag
  decelerates the car without brake torque (the README's sine with dwell read 1400 kg before
  that gate). Braking harder than about 5 m/s^2 slips the wheels beyond the linear slip model.
- **The payload stiffens the springs.** The thesis springs are progressive; the estimated mass
  compresses them (`loaded_vehicle`), raising the roll stiffness and the suspension's share of
  the roll by 2-4 % at 300 kg.
- **The transients broke the roll, not the regression.** With the simulated roll and the true
  mass the sine with dwell is within 2-4 %; with the tilt-sensor roll it was 13-24 % low. The
  tilt sensor is the lateral specific force less vx r, over g: it reads roll + dvy/dt / g, and
  the sideslip's rate is large in exactly these maneuvers (1.2-1.6 deg RMS roll error in the DLC
  and the sine with dwell against 0.25-0.5 deg in a steady turn). The default roll source is
  now the suspension-deflection sensors: each axle's (left - right) / track, times
  1 + K_susp / K_tire for the tires in series (0.03-0.06 deg RMS against the truth in all
  three maneuvers).
- **The damping term of formulation 2 was twice too large.** Regressing the full car's roll
  moment residual on the roll rate and acceleration (simulated truth, gated samples) finds a
  damping of 2400 N m s/rad against the model's 4940, and an inertia of 460-500 kg m^2 against
  the model's 500 (the CG's, as Rajamani writes it with a_y at the CG). A damper in parallel
  with K_s and in series with the tires' K_t acts as C_s / (1 + K_s / K_t)^2 = 0.48 C_s
  (`effective_roll_damping`). With it, formulation 2 beats formulation 1 in the sine with dwell.
- **The roll inertia moves with the payload**: `loaded_roll_inertia` places the payload where
  it moves the CG from the file's height to the estimate, as `rollover.physics.mismatch` builds a truth,
  but no higher than the estimate's bounds allow (below).
- **Gates for the regime**: besides |a_y| in 1.5-6 m/s^2, |roll| > 0.5 deg and |roll rate| <
  20 deg/s, no update while any suspension uses more than 70 % of its bump or rebound travel
  (the stops) or while the filtered roll acceleration exceeds 2 rad/s^2: in a violent reversal
  the roll rate crosses zero (and passes its gate) while a_y has already swapped sign.
- **A payload change mid-drive** (the figure's last panel: the empty car drives, stops, turns;
  then 300 kg go on the roof and it drives, stops and turns again) is followed by the mass
  within the second drive (forgetting 0.998 per updating sample: about 5 s of excitation; it ends
  2 % low, having had 10 s) and by the CG height within the second turn, slowly: the residual
  weighting below takes the a-priori residuals, which right after the change carry the parameter's
  error and read as noise, so the estimate needs about 10 s of the turn where the paper's weighting
  needs 4 (0.716 m against 0.769 m 2 s into the turn, 0.812 m and 0.814 m at its end;
  `python tools/analysis/roll_moment_terms.py --payload-change`). The end is 3 % high: 1.5 % with the true
  mass too (0.800 m against 0.788 m), the rest from the mass (before the full car's roll moment below:
  0.826 m, 5 % high). The logs are joined with a 5 s gap, which restarts the mass's
  derivative filters (`MassSettings.max_gap`).
- **The data weigh against the prior by their own residual variance** (`RlsSettings.residual_weighting`,
  on by default since this change). Rajamani's RLS takes a unit noise variance: in the normalised
  regression (psi about a_y / g, some 0.3) one sample then carries 0.09 of information against the
  prior's 1 / (0.1 m)^2 = 100, so the prior of +-10 cm is worth about 1000 samples and goes only as
  the factor 0.995 forgets it. That was the sine with dwell's worst seed (4: 0.81 m against the
  file's 0.70): after 5 s of excitation the estimate was still 2.9 % low and climbing by about 1 %
  per informative second (1.4 % low with the true mass: the rest is the mass, below). The
  gain now uses R_hat N_c, the variance the sigma reports, once one correlation length (50 updates)
  has been taken (before that no residual variance can be estimated): the estimate is the posterior
  mean under the noise its sigma claims. The paper's section above keeps the paper's weighting.
- **Sigma** is the prior's variance (forgotten) combined with R_hat N_c / sum(psi^2) (the running
  residual variance, inflated by the residuals' correlation length of 50 samples) and a 2 %
  model-error floor. It covers the truth in all informative samples above: conservative rather
  than tight.

**The double lane change.** The must-show is about a double lane change a car drives in ordinary
use: the table's is `rollover.evaluation.normal_driving`'s (a full sine of steer out, 1 s straight, one back,
0.5 Hz), sized to 4.5 m/s^2 on the file's car: about 2.9 m of lateral offset per change, a lane,
with the truth's peak |LTR| at 0.46-0.59 on the variants; three of them give 9.5-9.7 s of
|a_y| > 2 m/s^2 and about 11 s of informative samples. The package's ISO 3888-2 course driven open
loop (the last row) is a severe test, not ordinary driving: it asks 7.4-7.7 m/s^2 at 40-60 km/h
alike, lifts wheels on the higher variants and hits the stops, so per pass it carries well under a
second inside the regime (|a_y| 1.5-6 m/s^2, roll rate < 20 deg/s, roll acceleration < 2 rad/s^2,
suspension off its stops). No estimator of the roll-plane regression can use a wheel-lifting
maneuver (the linear roll model does not hold there): the estimate stays at the prior, the file's
0.70 m, its error is the prior's (up to 19 % on a variant 16 cm above the file) and its sigma of
about 10 cm says so (the truth within 3 sigma in every informative sample).

**The mass read 0.5-2.5 % high, and the height as much low** (h is m h over m). With the true
speed and no slip at all the mass RLS still read +2.6 %: its speed derivative, (v1 - v2) / tau from
the two discrete lags, has a DC gain of w dt / (tau (1 - w)) = 0.975 at 100 Hz and tau = 0.2 s
against the force's 1 (w = exp(-dt / tau)); it is now (v1 - v2) (1 - w) / (w dt), the same L^2 as
the force's. Then the effective rolling radius: `wheel_force` took the file's static loads, and a
payload compresses the tires (1 % low per 150 kg); each sample's force now goes through the radius
at the mass estimated so far (`effective_radii`, `MassSettings.loaded_radius`). On two seeds each,
the empty car, 150 kg and 300 kg on the roof read -0.5 to -0.1 % (before: +2.6 to +0.1 %).
This fix removed an error that had cancelled part of the next one: steady cornering's worst seed
went from 2.4 % to 3.4 % (the softening, below, since corrected).

**The roll-plane equivalent softened with the roll; the estimator now takes the full car's own
roll moment** (`python tools/analysis/roll_moment_terms.py`). In steady turns of the file's car (truth roll and
a_y, `constant_steer` 20, 40, 60 deg at 60 km/h) the linear equivalent's (k - m g h_m) sin(phi)
overstated the full car's m a_y h cos(phi) and read the height high by +0.27, +1.03 and +2.07 % at
1.8, 3.6 and 5.1 deg of roll: 0.085 % per deg^2 on the sedan, 0.116 % on `tall_suv`, the same on the
variants. The full car's steady roll balance is m a_y (h + z) = R(phi), R = -sum_i (cos(phi) y_i +
sin(phi) h_m) F_z,i (the patches follow the mounts, h_m below the CG; z the CG's rise). Against the
equivalent it differs by four terms; at 5 deg on the sedan:

- **the springs' secant rate, +0.80 %**: the body rises in the turn (the compressed side's
  progressive spring stiffens, the extended one's softens, and the loads must still sum to the
  weight: the CG 3.7 mm up, the springs' mean compression 4.3 mm less in front, 5.6 mm at the rear),
  and there the springs' local rate is 2.2-2.8 % below the static one; the secant about that mean
  gives back 0.6-0.8 %; the bars and the tires in series dilute the rest;
- **the rolled track, +0.40 %**: the load transfer acts over cos(phi) T;
- **the lateral forces at the ground, +0.38 %**: the tires push at the road, h below the CG at any
  roll, where the equivalent's pendulum about a roll centre has the arm h cos(phi);
- **the body's rise, +0.53 %**: z lengthens the lateral forces' arm to h + z.

Their sum, +2.11 %, is the measured +2.07 %. The other candidates are absent from this full car or
the same in both: its roll axis lies on the ground and its patches follow the mounts (no roll-centre
migration, no lateral tire compliance: the track changes only as cos(phi)); the weight shifts by
m g h_m sin(phi) in both; the tires are linear in series until a wheel lifts; no jacking force (the
lateral forces do not enter the heave); the bump stops are beyond the 70 % travel gate. Euler's
(I_z - I_y) r^2 sin(phi) cos(phi) reads the height 0.1 % low at 6.5 m/s^2 and 60 km/h.
`rollover.estimation.roll_moment` solves the nominal file's full car's vertical equilibrium (each
spring against its tire through the model's own right-hand side, the loads summing to the weight,
no pitch moment) at 0.25 deg steps until a wheel lifts, once per vehicle and 10 kg of estimated mass
(about 0.1 s each, cached); the RLS takes, per sample, the secant stiffness that turns its
regression into that balance (the gyroscopic term included), and the suspension reading is mapped
to the body roll through the same curve (`estimate_cg_height(..., roll_moment="full-car")`, the
default; `"linear"` keeps the equivalent). In the steady turns above the height then reads within
0.02 % of the truth on both cars, file and variants alike.

**Then the inertia of a CG moved without a payload showed.** With the softening gone, the double
lane change and the sine with dwell read 1-2.5 % low on the variants whose CG moved more than their
payload explains (seed 4: 39 kg more and 11 cm higher): `loaded_roll_inertia` put the 39 kg 4.8 m
above the CG (clipped at 2 m above the new one) and the inertia at 596 kg m^2 against the truth's
434, and the inertia term of formulation 2 took the difference. The payload now sits within the
estimate's bounds (the wheel centre, the file's CG + 1 m) and the rest of the CG's change is a shift
of the body that leaves its inertia about the CG as it is (458 kg m^2 there; `tall_suv`: 938
against the truth's 914, where the old rule gave 1079).
What is left is mostly the accelerometer: its bias of up to 0.1 m/s^2 is 2 % of 4.5 m/s^2, the
spread of the steady rows' final errors.

Not done (issue 12): the monitor's online CG and mass on by default (another helper's: the
monitor's section below).
"""


HEADER = """# Estimation against the simulated truth

Generated by `python tools/docs/estimation_report.py`; do not edit by hand.

Observers (`rollover estimate LOG --observer NAME`):

| name | sensors | what |
|---|---|---|
| `integrator` | roll-rate gyro | pure integration: the baseline that drifts with the gyro bias |
| `kinematic` | roll-rate gyro, tilt sensor | Rajamani (4)-(5), with a bias integrator (ours) |
| `dynamic` | roll-rate gyro, lateral accelerometer | Rajamani (16)-(17) on the vehicle's roll-plane equivalent, with a bias integrator (ours) and the body accelerometer's gravity share removed |
| `ekf`, `iekf`, `ukf` | speed, lateral accelerometer, yaw and roll gyros, suspension deflections, handwheel | one (iterated / unscented) Kalman filter on the separated yaw-roll model plus both gyro biases (17 states) |
| `thesis` | speed, lateral accelerometer, suspension deflections, handwheel | thesis 4.2-4.4: a yaw-model EKF and a roll-model EKF run alternately every sample |

## Roll angle
"""

OBSERVERS_NOTE = """
What the table says:

- The model-based filters with suspension-deflection sensors (`ekf`, `iekf`, `ukf`, `thesis`)
  meet the 0.3 deg goal on every maneuver with a wide margin: the deflections measure roll
  relative to the road almost directly, which is the thesis's argument for them (4.3.2).
- The dynamic observer, with only an accelerometer and a gyro, comes near the goal; its error is
  the model mismatch between the roll-plane equivalent and the full car, plus the lag of the
  bias integrator.
- The kinematic observer suffers where the sideslip changes fast (ramp, lane change, sine with
  dwell): there the tilt sensor is wrong (Rajamani Figs. 3-4), and only the gyro carries it.
- On the bank the inertial observers need the bank: here it is given (known input). Without it
  they read roll + bank, the thesis's Case IV failure; the bank estimate is issue 5's.
"""

CG_NOTE = """
Against Rajamani's findings: with lambda = 0.995 the estimate is smooth but takes seconds to
forget the prior; with 0.9 it converges within about a second but is noisier; the variable
factor (alarm d = 0.02 m, h = 0.05 m) converges as fast as 0.9 and settles the smoothest, the
pattern of Figs. 15-17. In swept steer formulation 2, which keeps the roll rate and the filtered
roll acceleration, has the smaller error (Figs. 19-20), though here the margin is modest. The
estimate takes the full car's own roll moment (the last paragraphs of the next section); what is
left of the bias is under a centimetre.
The regression uses the roll model's gravity arm: in the thesis's full car the weight shifts
with the suspension mounts, not with the whole CG height, so the arm is the mounts' depth below
the CG (errata R3); with the paper's arm (h_R) the estimate comes out about 5 % low. Fed by the
paper's tilt-sensor observer instead, the estimate inherits the tilt sensor's transient errors
(the dip at the start of the turn) and converges far more slowly.
"""

SENSORS_HEAD = """
## Sensor models (defaults)

`rollover simulate --sensors [--sensor-config FILE]` writes these as `meas_*` columns.

| sensor | truth | rate [Hz] | noise | bias bound | bias walk [/sqrt(s)] | lag [s] | step |
|---|---|---|---|---|---|---|---|"""

SENSORS_NOTE = """
SI units (m/s, m/s^2, rad, rad/s, m). The defaults follow the design notes: a 0.05 m/s^2 accelerometer
with up to 0.1 m/s^2 of bias, 0.2 deg/s gyros with up to 1 deg/s of bias drifting as a random
walk (Rajamani II's time-varying bias), 0.5 mm suspension sensors, 0.1 m/s wheel-speed noise.
The tilt sensor removes the centripetal term vx * yaw rate from the lateral specific force and
takes asin(. / g), low-passed at 0.3 s: right at rest and in steady turns, wrong while the
sideslip changes. A sensor config TOML overrides any field: `[ay] noise = 0.1`, or removes a
sensor: `[tilt] enabled = false`.
"""


if __name__ == "__main__":
    with stamp.stamped_figures(stamp.invocation()):
        main()
