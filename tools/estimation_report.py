"""Generate docs/estimation.md: observers against the simulated truth, and CG height.

Run: python tools/estimation_report.py [--out docs/estimation.md]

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

from rollover import Road, load_vehicle, reference_steer_angle, simulate  # noqa: E402
from rollover import maneuvers as M  # noqa: E402
from rollover.estimation.cg_height import RlsSettings  # noqa: E402
from rollover.estimation.runner import estimate, estimate_cg_height  # noqa: E402
from rollover.sensors import sensor_table, with_measurements  # noqa: E402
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
    args = ap.parse_args()
    out = Path(args.out)
    figs = out.parent / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    v = load_vehicle("thesis")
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
    lines.append(SENSORS_HEAD)
    for row in sensor_table():
        lines.append(
            f"| `{row['sensor']}` | `{row['truth']}` | {row['rate']:g} | {row['noise']:.3g} | {row['bias']:.3g} "
            f"| {row['bias_walk']:.3g} | {row['lag']:g} | {row['quantization']:g} |"
        )
    lines.append(SENSORS_NOTE)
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
        est = estimate_cg_height(log, v, RlsSettings(formulation=1, forgetting=lam), roll_source="ekf")
        h = est["cg_height"].to_numpy()
        t0 = float(est.loc[est["updating"], "t"].iloc[0])
        t90, within = _convergence(t, h, true, t0)
        tail = h[t > t[-1] - 5.0]
        rows.append(f"| {lam} | {t90:.2f} | {within:.2f} | {h[-1]:.3f} | {np.std(tail):.4f} |")
        axes[0].plot(t, h, style, label=f"lambda = {lam}")
    est = estimate_cg_height(
        log, v, RlsSettings(formulation=1, forgetting="variable"), roll_source="kinematic"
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
            log, v, RlsSettings(formulation=form, forgetting="variable"), roll_source="ekf"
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


HEADER = """# Estimation against the simulated truth

Generated by `python tools/estimation_report.py`; do not edit by hand.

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
remaining bias of a few centimetres is the roll-plane equivalent's mismatch with the full car.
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
SI units (m/s, m/s^2, rad, rad/s, m). The defaults follow DESIGN.md: a 0.05 m/s^2 accelerometer
with up to 0.1 m/s^2 of bias, 0.2 deg/s gyros with up to 1 deg/s of bias drifting as a random
walk (Rajamani II's time-varying bias), 0.5 mm suspension sensors, 0.1 m/s wheel-speed noise.
The tilt sensor removes the centripetal term vx * yaw rate from the lateral specific force and
takes asin(. / g), low-passed at 0.3 s: right at rest and in steady turns, wrong while the
sideslip changes. A sensor config TOML overrides any field: `[ay] noise = 0.1`, or removes a
sensor: `[tilt] enabled = false`.
"""


if __name__ == "__main__":
    main()
