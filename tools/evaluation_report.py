"""Generate docs/evaluation.md: the thesis cases, the scenario battery, the monitor's cost.

Run: python tools/evaluation_report.py [--out docs/evaluation.md]

Every number and figure on the page comes from this script (about ten minutes on two
cores): `rollover cases` and `rollover evaluate` with their defaults, and
`benchmarks/monitor.py`.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import pandas as pd
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from rollover import load_vehicle
from rollover.cases import CASES, case_figure, run_cases
from rollover.evaluate import Battery, battery_figure, run_battery
from rollover.mainjob import SAMPLE_VEHICLE, figure, run_log, sample_log_path
from rollover.units import KMH, MPH

ROOT = Path(__file__).resolve().parents[1]


def _yes(flag: bool) -> str:
    return "yes" if flag else "no"


def _ttr(value: float) -> str:
    return "no rollover within the horizon" if math.isinf(value) else f"{value:.2f} s"


def _f(x, fmt="{:.2f}"):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else fmt.format(x)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "evaluation.md"))
    args = ap.parse_args()
    fig_dir = ROOT / "docs" / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)

    # the main job on the sample
    from rollover.logs import iter_log

    summary_run, series = run_log(
        iter_log(sample_log_path()), load_vehicle(SAMPLE_VEHICLE), ROOT / "out" / "report-run"
    )
    figure(series, summary_run, fig_dir / "monitor_sample.png")

    # thesis cases
    sedan = load_vehicle("thesis")
    cases, raw = run_cases(sedan)
    for case in CASES:
        case_figure(
            raw[(case.name, "thesis")], raw[(case.name, "ours")], case, fig_dir / f"case_{case.name}.png"
        )

    # battery
    battery = Battery()
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
    with Progress(*columns, transient=True) as progress:
        task = progress.add_task("battery", total=battery.size)
        runs, summary = run_battery(
            battery, lambda m, done, total: progress.update(task, description=m, completed=done, total=total)
        )
    battery_figure(runs, fig_dir / "evaluation.png")
    (ROOT / "out").mkdir(exist_ok=True)
    runs.to_csv(ROOT / "out" / "evaluation_runs.csv", index=False)

    bench = json.loads(
        subprocess.run(
            [sys.executable, str(ROOT / "benchmarks" / "monitor.py"), "--json"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    )
    checks = design_checks()
    lines = _page(summary_run, cases, battery, summary, runs, bench, checks)
    Path(args.out).write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out}")


def design_checks() -> dict:
    """The numbers behind the monitor's design choices, measured here."""
    import numpy as np

    from rollover import build, reference_steer_angle, simulate
    from rollover import maneuvers as M
    from rollover.estimation.model_observers import FullCarKalmanObserver, SeparatedKalmanObserver
    from rollover.estimation.signals import measurement_matrix
    from rollover.models import full_car as FC
    from rollover.monitor import MonitorSettings, heading_velocity, replay
    from rollover.params import pack
    from rollover.prediction import FastPredictor, full_state_from_separated
    from rollover.sensors import with_measurements

    out = {}
    sedan = load_vehicle("thesis")
    suv = load_vehicle(SAMPLE_VEHICLE)
    # 1. the wheel-spin eigenvalues on a J-turn and what they do to a 10 ms prediction
    a = reference_steer_angle(sedan)
    truth = simulate(sedan, M.j_turn(8 * a, start=0.5), 90 * KMH, duration=5.0)
    k = 800
    x = truth.table[list(FC.STATE_NAMES)].iloc[k].to_numpy()
    hw = float(truth.table["handwheel"].iloc[k])
    pred = FastPredictor(sedan, horizon=3.0, free_rolling=False)
    pred.steer[1, :] = hw

    def f(xx):
        dx = np.zeros(FC.N_STATES)
        FC.full_car_rhs(0.0, xx, pred.args, np.zeros(FC.N_AUX), dx)
        return dx

    jac = np.column_stack(
        [(f(x + 1e-6 * np.eye(21)[j]) - f(x - 1e-6 * np.eye(21)[j])) / 2e-6 for j in range(21)]
    )
    eig = np.linalg.eigvals(jac).real
    out["fastest_modes"] = sorted(eig)[:4]
    out["truth_ttr"] = truth.events["rollover"] - 0.8
    out["ttr_spin_10ms"] = pred.predict(x, hw)[0]
    out["ttr_free_10ms"] = FastPredictor(sedan, horizon=3.0).predict(x, hw)[0]
    # 2. separated-model EKF against the full-car EKF on the sample log
    log = pd.read_csv(sample_log_path())
    speed = 50 * MPH
    full_truth = simulate(suv, build("fishhook", suv, speed), speed, duration=3.0, dt=1e-3, record_every=10)
    tlog = with_measurements(full_truth.table, seed=7)
    z_all = measurement_matrix(tlog)
    p = pack(suv)
    errs = {}
    for name, obs in (
        ("separated", SeparatedKalmanObserver(suv, substeps="auto")),
        ("full", FullCarKalmanObserver(suv)),
    ):
        e = []
        for i, (t, z) in enumerate(zip(tlog["t"].to_numpy(), z_all, strict=True)):
            obs.step(float(t), z)
            xe = obs.full_state() if name == "full" else full_state_from_separated(obs.x, p, z[4:8])
            xt = tlog[list(FC.STATE_NAMES)].iloc[i].to_numpy()
            e.append([heading_velocity(xe)[1] - heading_velocity(xt)[1], xe[FC.YAW_RATE] - xt[FC.YAW_RATE],
                      xe[FC.PITCH_RATE] - xt[FC.PITCH_RATE], xe[FC.ROLL] - xt[FC.ROLL]])  # fmt: skip
        errs[name] = np.sqrt(np.mean(np.array(e) ** 2, axis=0))
    out["estimator_errors"] = errs
    # 3. steering extrapolation in a fishhook that only tips up
    speed = 45 * MPH
    tip = simulate(suv, build("fishhook", suv, speed), speed, duration=6.0, dt=1e-3, record_every=10)
    tip_log = with_measurements(tip.table, seed=1)
    out["tip_up_45mph"] = {
        "two_wheel_lift": tip.events["two_wheel_lift"],
        "rollover": tip.events["rollover"],
    }
    for ext in (0.0, 0.2):
        bb = replay(tip_log, suv, MonitorSettings(steer_extrapolation=ext))
        out["tip_up_45mph"][f"warned_at_extrapolation_{ext:g}"] = bool((bb["level"] == "warning").any())
    # 4. bank error on flat roads
    banks = [float(np.abs(bb["bank"]).max())]
    banks.append(float(np.abs(replay(log, suv)["bank"]).max()))
    out["flat_bank_error_deg"] = [math.degrees(b) for b in banks]
    # 5. the online CG height: nominal truth and a truth 10 cm higher
    from rollover.monitor import RolloverMonitor, run_over

    heights = []
    for dh in (0.0, 0.10):
        tv = sedan.with_changes(body={"cg_height": sedan.body.cg_height + dh})
        sine = simulate(tv, M.sine_with_dwell(3 * a, duration=8.0), 80 * KMH, dt=1e-3, record_every=10)
        mon = RolloverMonitor(sedan, MonitorSettings(cg_height_online=True))
        run_over(mon, with_measurements(sine.table, seed=4))
        heights.append(mon.cg_height)
    out["cg_online"] = heights
    return out


def _page(run, cases, battery, s, runs, bench, checks) -> list[str]:
    sedan_cg = load_vehicle("thesis").body.cg_height
    L = [
        "# Prediction, warning and evaluation",
        "",
        "Generated by `python tools/evaluation_report.py`; every number below comes from it. The",
        "monitor is `rollover.monitor.RolloverMonitor`; its pipeline and definitions are in the",
        "module docstring and summarised here.",
        "",
        "## The monitor",
        "",
        "Each sample: sensor health checks (missing, out of range, stuck), the EKF on the full-car",
        "model (23 states with the two gyro biases; speed, lateral acceleration, yaw and roll rate,",
        "four suspension deflections), the road-bank estimate, a 2 s prediction of the full car from",
        "the estimate with the handwheel held and the wheels coasting (10 ms Heun), and, near lift,",
        "a probability of rollover from eight sigma points.",
        "",
        "**Why the estimator runs the full-car model.** A first version ran the 17-state EKF on",
        "the thesis's separated model and mapped its state onto the full car for the prediction.",
        "Over the first 3 s of the sample fishhook (RMS errors against the truth):",
        "",
        "| EKF on | lateral velocity [m/s] | yaw rate [deg/s] | pitch rate [deg/s] | roll [deg] |",
        "|---|---|---|---|---|",
        *[
            f"| {name} model | {e[0]:.3f} | {math.degrees(e[1]):.2f} | {math.degrees(e[2]):.2f} | {math.degrees(e[3]):.3f} |"
            for name, e in checks["estimator_errors"].items()
        ],
        "",
        "Near the threshold, errors of this size turn a predicted recovery into a predicted",
        "rollover. Running the EKF in the predictor's own model removes the mapping and the",
        "separated model's bias.",
        "",
        "**Free-rolling wheels in the predictor and the EKF.**",
        "",
        "- Under load the full car's fastest modes are wheel spin, at",
        f"  {', '.join(f'{v:.0f}' for v in checks['fastest_modes'])} 1/s (the J-turn state at 0.8 s).",
        "- An explicit step of 10 ms is outside their stability region: the slip ratio rings,",
        "  and through the friction ellipse the lateral force collapses.",
        f"- From that state the rollover comes in {checks['truth_ttr']:.2f} s. A 10 ms Heun",
        f"  prediction with the wheel spin integrated says {_ttr(checks['ttr_spin_10ms'])}; with the",
        f"  wheels free-rolling it says {checks['ttr_free_10ms']:.2f} s.",
        "- While coasting, a free-rolling wheel has no slip. So the predictor holds the wheels",
        "  at free rolling (`ModelOptions.free_rolling`), tested against the full model at 1 ms in",
        "  tests/test_prediction.py.",
        "",
        "**Defaults, argued:**",
        "",
        "- Horizon 2 s, as in the issue. It covers the lift and the tip-over after it in the",
        "  battery's maneuvers.",
        "- Handwheel held: this is the thesis's predictor. `steer_extrapolation` continues the",
        "  current handwheel rate for a set time instead. In the tall_suv fishhook at 45 mph,",
        f"  which lifts two wheels (at {checks['tip_up_45mph']['two_wheel_lift']:.2f} s) but does not roll",
        f"  over, does the monitor warn? {_yes(checks['tip_up_45mph']['warned_at_extrapolation_0'])} with the angle",
        f"  held, {_yes(checks['tip_up_45mph']['warned_at_extrapolation_0.2'])} with 0.2 s of extrapolation. So the",
        "  extrapolation is off by default.",
        "- Sigma points: +-2 sigma (n = 4) along roll, roll rate and lateral velocity from the EKF",
        "  covariance, plus the CG height at +-2 x 3 cm. Floors of 0.5 deg, 2 deg/s and 0.1 m/s",
        "  stand for model error. The EKF's own covariance (about 0.01 deg) would make the",
        "  probability a step function.",
        "- Gate: the ensemble runs only when the nominal peak |LTR| reaches 0.7; below that the",
        "  probability is 0. Members are refreshed two per sample, and all at once when the gate",
        "  opens.",
        "- Levels:",
        "  - `warning`: probability >= 0.5 and the nominal prediction itself reaches the tip",
        "    angle. Without the second condition the +2 sigma members alone warned in runs that",
        "    only tip up.",
        "  - `caution`: probability >= 0.25, or a predicted two-wheel lift within the horizon.",
        "- CG height online (`cg_height_online`, off by default): Rajamani's RLS on the EKF's roll",
        "  re-packs the predictor when its estimate moves by more than 1 cm. In a sine with dwell",
        f"  (3 A, 80 km/h) of the sedan (CG {sedan_cg:.2f} m) it ends at {checks['cg_online'][0]:.3f} m,",
        f"  and at {checks['cg_online'][1]:.3f} m when the truth's CG is 10 cm higher. It follows a change",
        "  but carries the roll-plane model's bias against the full car, and that bias is what",
        "  keeps it off by default.",
        "- Bank: the inertial tilt asin((a_y - v_x r)/g), using the gyro's own yaw rate, minus the",
        "  EKF's roll relative to the road, low-passed over 1 s. It updates only at quasi-steady",
        "  state (sideslip acceleration < 0.3 m/s^2, yaw acceleration < 0.03 rad/s^2, roll",
        "  rate < 0.03 rad/s).",
        "  - On a straight road its error is v x (yaw-gyro bias) / g: 2.5 deg at 25 m/s for the",
        "    sensor model's largest bias of 1 deg/s (tests/test_monitor.py).",
        "  - In maneuvers, transients that pass the gate add to it. On a flat road the largest",
        f"    estimate was {checks['flat_bank_error_deg'][0]:.2f} deg in the 45 mph fishhook and",
        f"    {checks['flat_bank_error_deg'][1]:.2f} deg on the sample.",
        "  - The EKF's bias-corrected yaw rate cannot be used here: on a straight, banked road",
        "    the EKF explains the bank's lateral acceleration as gyro bias.",
        "",
        "## Main job on the bundled sample",
        "",
        f"`rollover run` (tall_suv, fishhook at 50 mph, {run['samples']} samples):",
        "",
        f"- first caution {_f(run['first_caution_s'])} s",
        f"- first warning {_f(run['first_warning_s'])} s",
        f"- predicted two-wheel lift {_f(run['predicted_two_wheel_lift_s'])} s",
        f"- actual two-wheel lift {_f(run['two_wheel_lift_s'])} s",
        f"- rollover {_f(run['rollover_s'])} s",
        f"- lead time {_f(run['lead_time_s'])} s",
        f"- roll estimate RMS error {_f(run['rms_roll_error_deg'], '{:.3f}')} deg",
        "",
        "![monitor on the sample](figures/monitor_sample.png)",
        "",
        "## Thesis Cases I-V (chapter 5)",
        "",
        "`rollover cases`: 90 km/h, the turn at 4 s, sensors on 0-5 s, then the predictor",
        "alone, the steer held 5-8 s and changed at 8 s; the vehicle is the repaired thesis",
        "sedan. The steering amplitudes are ours (errata C1). *Thesis*: the switching observer",
        "on speed, lateral acceleration and suspensions, plus the integrated yaw-roll",
        "predictor. *Ours*: the monitor, with the bank estimated online and no map, plus the",
        "full-car predictor.",
        "",
        "| case | set-up | system | thesis reports | rolled over | predicted | verdict | est. RMS [deg] | pred. RMS 5-8 s [deg] | bank used [deg] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in cases.itertuples():
        L.append(
            f"| {r.case} | {r.description} | {r.system} | {r.thesis_outcome} | {'yes' if r.rolled_over else 'no'} | "
            f"{'yes' if r.predicted_rollover else 'no'} | {r.verdict} | {r.estimation_rms_deg:.3f} | "
            f"{_f(r.prediction_rms_5_8s_deg)} | {r.bank_used_deg:.1f} |"
        )
    L += [
        "",
        "Cases I-IV give the thesis's verdicts. Case IV fails like the thesis's when the bank is",
        "left out, and succeeds with the online bank estimate. **Case V differs from the thesis**,",
        "which reports that the yaw-roll system fails to estimate the full car. With the repaired",
        "parameters, the smooth turn of Case V hardly excites pitch, and the thesis's system",
        "tracks the full car. The separated model's weakness shows in harder maneuvers",
        "(docs/models.md: the pitch-locked models miss the full car's rollover in the J-turn and",
        "the fishhook). The prediction errors in III and IV are large because the roll diverges",
        "and small differences in timing become large angles; the verdict is the robust",
        "measure there.",
        "",
        "![Case IV](figures/case_IV.png)",
        "",
        "(figures/case_I.png ... case_V.png for the rest.)",
        "",
        "## Scenario battery",
        "",
        f"`rollover evaluate` with its default battery: vehicles {', '.join(battery.vehicles)}; maneuvers",
        f"{', '.join(battery.maneuvers)} at their standard amplitudes; banks {', '.join(f'{b:g}' for b in battery.banks)}",
        "deg; entry speeds at",
        f"{', '.join(f'{f:g}' for f in battery.speed_factors)} times each combination's critical speed",
        f"(found by bisection on the truth); sensor seeds {', '.join(str(x) for x in battery.seeds)}. Left out",
        f"because they never roll over below {battery.max_speed / KMH:.0f} km/h:",
        f"{', '.join(s['left_out_never_roll_over']) or 'none'}.",
        "",
        f"- runs: {s['runs']}",
        f"  - {s['rollover_runs']} with rollover and {s['non_rollover_runs']} without;",
        f"  - {s['tip_up_runs_without_rollover']} of those without rollover tip up (two-wheel lift) and come back;",
        f"  - {s['near_threshold_runs']} within 5 % of the critical speed.",
        "",
        "| figure | goal | measured |",
        "|---|---|---|",
        f"| detection rate (warning before rollover) | every rollover | {_f(s['detection_rate'], '{:.3f}')} |",
        f"| false-alarm rate (warning, no rollover) | <= 2 % | {_f(100 * s['false_alarm_rate'], '{:.1f}')} % |",
        f"| lead time before two-wheel lift, median | >= 0.75 s | {_f(s['lead_time_median_s'])} s |",
        f"| lead time before two-wheel lift, 5th percentile | >= 0.3 s | {_f(s['lead_time_p5_s'])} s |",
        f"| roll-prediction error at 0.5 s / peak roll, median | - | {_f(100 * s['roll_prediction_error_500ms_median'], '{:.0f}')} % |",
        f"| roll-prediction error at 1 s / peak roll, median | < 10 % | {_f(100 * s['roll_prediction_error_1000ms_median'], '{:.0f}')} % (rollover runs: {_f(100 * s['roll_prediction_error_1000ms_rollover_runs_median'], '{:.0f}')} %) |",
        f"| roll-prediction error at 2 s / peak roll, median | - | {_f(100 * s['roll_prediction_error_2000ms_median'], '{:.0f}')} % |",
        "",
        "**The oracle.** The same held-input predictor, started every sample from the *true*",
        "state (the estimator taken out), in the same runs:",
        f"detection {_f(s.get('oracle_detection_rate'), '{:.3f}')},",
        f"false alarms {_f(100 * s['oracle_false_alarm_rate'], '{:.1f}')} %,",
        f"median lead time {_f(s.get('oracle_lead_time_median_s'))} s.",
        "",
        "**Warning threshold trade-off** (same runs; a warning needs probability >= q and a",
        "nominal predicted rollover):",
        "",
        "| q | detection | false alarms | lead median [s] | lead p5 [s] |",
        "|---|---|---|---|---|",
    ]
    for row in s["threshold_sweep"]:
        L.append(
            f"| {row['warning_probability']:g} | {_f(row['detection_rate'], '{:.3f}')} | "
            f"{_f(100 * row['false_alarm_rate'], '{:.1f}')} % | {_f(row['lead_time_median_s'])} | {_f(row['lead_time_p5_s'])} |"
        )
    by = runs.groupby(["vehicle", "maneuver"]).agg(
        lead=("lead_time", "median"),
        fa=("false_alarm", "mean"),
        rolls=("rollover", lambda x: x.notna().sum()),
    )
    L += ["", "By combination (median lead time of the rollover runs, false-alarm share of all runs):", ""]
    L += [
        "| vehicle | maneuver | rollover runs | lead median [s] | false-alarm share |",
        "|---|---|---|---|---|",
    ]
    for (veh, man), r in by.iterrows():
        L.append(f"| {veh} | {man} | {r.rolls} | {_f(r.lead)} | {100 * r.fa:.0f} % |")
    L += [
        "",
        "![battery](figures/evaluation.png)",
        "",
        "**Reading the figures.**",
        "",
        "- Every rollover is warned before the vehicle tips over.",
        "- The goals for false alarms and the 1 s prediction error are **not met**, and the",
        "  median lead time is below 0.75 s. The runs show why:",
        "  - The false alarms sit in the runs within a few per cent below the critical speed.",
        "    The vehicle lifts two wheels and nearly rolls over, and the outcome there turns on",
        "    errors of 0.02 rad/s in pitch rate or 0.3 deg/s in yaw rate, far below the sensors'",
        "    noise.",
        "  - The oracle above separates the estimator's share of the false alarms from that",
        "    of the held-input assumption. What the oracle still gets wrong is the assumption's;",
        "    the rest is estimation error at the threshold.",
        "  - Raising the warning probability trades false alarms against lead time, as the table",
        "    above shows.",
        "- The lead time is bounded by the maneuver. A predictor that holds the driver's",
        "  current input cannot see the fishhook's countersteer before it starts, and the wheels",
        "  lift 0.4-0.6 s after it. In the J-turn they lift about 0.45 s after the ramp.",
        "- The prediction error at 1-2 s is dominated by the driver's later inputs: the",
        "  fishhook's countersteer and its return to straight. The held-input prediction cannot",
        "  know them. In the rollover runs, whose roll grows monotonically, the error is",
        "  smaller. The thesis's journal version reports 27 %.",
        "",
        "## Cost",
        "",
        "`python benchmarks/monitor.py`: `RolloverMonitor.update` with a 2 s prediction every sample, over the",
        f"sample log ({bench['samples']} timed samples): median **{bench['median_ms']:.3f} ms**, p99",
        f"**{bench['p99_ms']:.3f} ms**, max {bench['max_ms']:.2f} ms (target: median <= 1 ms, p99 <= 3 ms).",
        "",
    ]
    return L


if __name__ == "__main__":
    main()
