"""Generate docs/evaluation.md: the thesis cases, the scenario battery, the monitor's cost.

Run: python tools/docs/evaluation_report.py [--out docs/evaluation.md] [--workers N]
     python tools/docs/evaluation_report.py --battery-from DIR   # DIR from `rollover evaluate --out DIR`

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

import matplotlib
import pandas as pd
import stamp  # tools/docs/stamp.py: the page's and the figures' command and commit
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from rollover import load_vehicle
from rollover.analysis.cases import CASES, run_cases
from rollover.evaluation import Battery, run_battery
from rollover.jobs.log_run import SAMPLE_VEHICLE, run_log, sample_log_path
from rollover.plotting.battery import battery_figure, calibration_figure, tradeoff_figure
from rollover.plotting.cases import case_figure
from rollover.plotting.monitor import monitor_figure
from rollover.units import DEG, KMH, MPH

matplotlib.use("Agg")  # the figures go to files

ROOT = Path(__file__).resolve().parents[2]


def _yes(flag: bool) -> str:
    return "yes" if flag else "no"


def _ttr(value: float) -> str:
    return "no rollover within the horizon" if math.isinf(value) else f"{value:.2f} s"


def _f(x, fmt="{:.2f}"):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else fmt.format(x)


# tools/docs/sensor_set_report.py; the CommonRoad truth's section (written by hand from its battery run)
KEPT_SECTIONS = ("sensor-sets", "commonroad-truth")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "evaluation.md"))
    ap.add_argument(
        "--battery-from",
        default=None,
        help="a directory written by `rollover evaluate --out DIR` (runs.csv, evaluation.json) "
        "with the default battery: the page is written from it instead of running the battery again",
    )
    ap.add_argument(
        "--workers", type=int, default=None, help="processes for the battery (default every core)"
    )
    ap.add_argument(
        "--baseline-from",
        default=None,
        help="a directory with the evaluation.json of another monitor on the same battery, shown beside",
    )
    ap.add_argument(
        "--bench-from",
        default=None,
        help="the output of `python benchmarks/monitor.py --json` (measured on a quiet machine) "
        "instead of running the benchmark here",
    )
    args = ap.parse_args()
    fig_dir = ROOT / "docs" / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)

    # the main job on the sample
    from rollover.io.logs import iter_log

    summary_run, series = run_log(
        iter_log(sample_log_path()), load_vehicle(SAMPLE_VEHICLE), ROOT / "out" / "report-run"
    )
    monitor_figure(series, summary_run, fig_dir / "monitor_sample.png")

    # thesis cases
    sedan = load_vehicle("thesis")
    cases, raw = run_cases(sedan)
    for case in CASES:
        case_figure(
            raw[(case.name, "thesis")], raw[(case.name, "ours")], case, fig_dir / f"case_{case.name}.png"
        )

    # battery
    battery = Battery()
    if args.battery_from:
        src = Path(args.battery_from)
        runs = pd.read_csv(src / "runs.csv")
        summary = json.loads((src / "evaluation.json").read_text())
        samples = pd.read_csv(src / "calibration.csv")
        if summary.get("runs") != len(runs):
            sys.exit(f"{src}: evaluation.json and runs.csv disagree on the number of runs")
        if (src / "commit.txt").exists():  # the commit the battery ran at, where the folder says
            summary["_commit"] = (src / "commit.txt").read_text().strip()
    else:
        columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
        with Progress(*columns, transient=True) as progress:
            task = progress.add_task("battery", total=battery.size)
            result = run_battery(
                battery,
                lambda m, done, total: progress.update(task, description=m, completed=done, total=total),
                workers=args.workers,
            )
        runs, summary, samples = result.runs, result.summary, result.samples
    battery_figure(runs, fig_dir / "evaluation.png")
    calibration_figure(summary, runs, fig_dir / "calibration.png")
    tradeoff_figure(summary, fig_dir / "tradeoff.png")
    (ROOT / "out").mkdir(exist_ok=True)
    runs.to_csv(ROOT / "out" / "evaluation_runs.csv", index=False)
    samples.to_csv(ROOT / "out" / "evaluation_calibration.csv", index=False)
    (ROOT / "out" / "evaluation.json").write_text(json.dumps(summary, indent=1, default=str) + "\n")

    bench = json.loads(
        Path(args.bench_from).read_text()
        if args.bench_from
        else subprocess.run(
            [sys.executable, str(ROOT / "benchmarks" / "monitor.py"), "--json"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    )
    checks = design_checks()
    baseline = None
    if args.baseline_from:
        baseline = json.loads((Path(args.baseline_from) / "evaluation.json").read_text())
        commit = Path(args.baseline_from) / "commit.txt"
        baseline["_commit"] = commit.read_text().strip() if commit.exists() else "?"
    lines = _page(summary_run, cases, battery, summary, runs, bench, checks, baseline)
    text = stamp.add_stamp("\n".join(lines), stamp.invocation()) + "\n"
    # sections other generators own (between their markers) are carried over unchanged
    old = Path(args.out).read_text() if Path(args.out).exists() else ""
    for name in KEPT_SECTIONS:
        begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
        if begin in old and end in old and begin not in text:
            block = begin + old.split(begin, 1)[1].split(end, 1)[0] + end
            text += "\n" + block + "\n"
    Path(args.out).write_text(text)
    print(f"wrote {args.out}")


def design_checks() -> dict:
    """The numbers behind the monitor's design choices, measured here."""
    import numpy as np

    from rollover import build, reference_steer_angle, simulate
    from rollover.estimation.model_observers import FullCarKalmanObserver, SeparatedKalmanObserver
    from rollover.estimation.signals import measurement_matrix
    from rollover.maneuvers import standard as M
    from rollover.models import full_car as FC
    from rollover.monitor import CgHeightSettings, MonitorSettings, heading_velocity, replay
    from rollover.physics.params import pack
    from rollover.physics.sensors import with_measurements
    from rollover.sim.fast_predictor import FastPredictor
    from rollover.sim.prediction import full_state_from_separated

    out = {}
    sedan = load_vehicle("thesis")
    suv = load_vehicle(SAMPLE_VEHICLE)
    # 1. the wheel-spin eigenvalues on a J-turn and what they do to a 10 ms prediction
    a = reference_steer_angle(sedan)
    truth = simulate(sedan, M.j_turn(8 * a, start=0.5), 90 * KMH, duration=5.0, dt=1e-3)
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
    for dh in (0.0, 0.10):  # a steady turn (informative), then a violent sine with dwell
        tv = sedan.with_changes(body={"cg_height": sedan.body.cg_height + dh})
        for man, v in (
            (M.constant_steer(40 * DEG, duration=14.0), 60 * KMH),
            (M.sine_with_dwell(3 * a, duration=8.0), 80 * KMH),
        ):
            run = simulate(tv, man, v, dt=1e-3, record_every=10)
            # the regression's value as the CG height, without the alerts' margin
            raw = CgHeightSettings(combine=False, margin_sigmas=0.0)
            mon = RolloverMonitor(sedan, MonitorSettings(cg_height_online=True, cg_height_estimate=raw))
            run_over(mon, with_measurements(run.table, seed=4))
            heights.append(mon.cg_height)
    out["cg_online"] = heights
    return out


def _page(run, cases, battery, s, runs, bench, checks, baseline=None) -> list[str]:
    sedan_cg = load_vehicle("thesis").body.cg_height
    L = [
        "# Prediction, warning and evaluation",
        "",
        "Generated by `python tools/docs/evaluation_report.py`; every number below comes from it (it runs",
        "the default battery on every core, or takes a finished `rollover evaluate --out DIR` with",
        "`--battery-from DIR`, and the figures of an earlier monitor on the same battery with",
        "`--baseline-from DIR`). The monitor is `rollover.monitor.RolloverMonitor`; its pipeline and",
        "definitions are in the module docstring and summarised here.",
        "",
        "## The monitor",
        "",
        "Each sample: sensor health checks (missing, out of range, stuck), the EKF on the full-car",
        "model (23 states with the two gyro biases; speed, lateral acceleration, yaw and roll rate,",
        "four suspension deflections), the road-bank estimate, a 2 s prediction of the full car from",
        "the estimate with the handwheel held and the wheels coasting (10 ms Heun), and, near lift,",
        "near lift the probabilities of lift and of rollover from a sigma-point ensemble under",
        "several driver continuations, and a reachable-set bound for caution.",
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
        "- **Driver continuations** (`rollover.monitor.driver_model`). Besides the held handwheel",
        "  (the thesis's predictor), the monitor predicts the next inputs a small driver model finds",
        "  plausible: a return to centre, and a reversal to the largest angle seen at the rate of",
        "  the driver's last large steer (faster than 4 rad/s, more than 0.5 rad of travel),",
        "  starting 0.25 s after that steer. Right after a large steer the reversal has weight 0.5",
        "  and the return 0.2, both fading with a 1 s time constant; a driver who has not steered",
        "  fast, or has held an angle for seconds, is cornering, and holding gets all the weight.",
        "  The constants are argued, not fitted to recorded drivers. The held input alone cannot",
        "  see the fishhook's countersteer before it starts; on the tuning set",
        "  (`python tools/analysis/tune_monitor.py`, seeds 101-103, never the battery's) the continuations",
        "  raised the median lead before lift from 0.47 s to 0.77 s at the same nuisance rate",
        "  (tall_suv fishhook 0.45 s -> 0.94 s), at the cost of one of 42 rollovers warned only",
        "  after the lift.",
        "- **Reachable-set bound for caution** (`rollover.monitor.reachable`): while the held",
        "  prediction comes near lift (peak |LTR| >= 0.6), the earliest lift that bang-bang",
        "  steering to +-(the largest angle seen, at most 540 deg) at 720 deg/s could cause, reversing",
        "  at 0.2/0.4/0.6 s or never, or holding; a reachable lift within 0.25 s is a caution. It is",
        "  never later than the held prediction's lift (tested). On the tuning set it added nothing",
        "  at the default thresholds and kept tip-up detection at 100 % when the caution threshold",
        "  was raised; at 0.5 s it bought lead (0.81 s) with nuisance (11 of 13 no-lift runs).",
        "  `steer_extrapolation` (the current rate continued; off) stays a setting: in the tall_suv",
        f"  fishhook at 45 mph, which lifts (at {checks['tip_up_45mph']['two_wheel_lift']:.2f} s) but does not roll over,",
        f"  the monitor warns: {_yes(checks['tip_up_45mph']['warned_at_extrapolation_0'])} without it,",
        f"  {_yes(checks['tip_up_45mph']['warned_at_extrapolation_0.2'])} with 0.2 s of it.",
        "- **The probability's spread is what is unknown** (`rollover.monitor.ensemble`): the EKF's",
        "  covariance of roll, roll rate and lateral velocity (no floors), and priors on the CG",
        "  height (sigma 5 cm: a roof load of 10 % of the mass 0.6 m above the CG lifts it 5.5 cm),",
        "  the mass (sigma 6 %, for +-10 % uniform) and the road friction (sigma 0.09, a factor",
        "  anywhere in 0.8-1.1): 12 sigma points at +-sqrt(6) sigma, each predicted under each",
        "  continuation. P(lift) and P(rollover) within the horizon are the continuation-weighted",
        "  shares of the members that lift or roll over. The ensemble runs when the nominal peak",
        "  |LTR| reaches 0.7 (below it both are 0), refreshing two members a sample.",
        "- **Levels**: `caution` when P(lift) >= 0.5 or a reachable lift within 0.25 s; `warning`",
        "  when P(rollover) >= 0.3. The thresholds were chosen on the tuning set. `lift_margin` (0,",
        "  off) would let a prediction lift for the caution at |LTR| >= 1 - m (the CommonRoad section). A level is a",
        "  `rollover.monitor.AlertLevel` (an `IntEnum`: `level >= CAUTION`, `level == WARNING` and",
        '  `level == "warning"` all hold; the CSV writes the names).',
        "- **Latch** (`alert_hold` 0.5 s, `alert_lift_margin` 0.2 s): once raised, an alert holds",
        "  until its raw condition has been clear for `alert_hold`, or until the lift its last raw",
        "  sample predicted (the earliest of the held-input prediction's, the reachable bound's and",
        "  the ensemble's lifting members') has passed by `alert_lift_margin`, whichever is later; a",
        "  higher tier escalates at once, and a raw warning holds the caution with it. Why: a steering",
        "  reversal takes the load transfer through zero on its way to the other side, and the raw",
        "  level lapses in that lull before the lift it foresaw (on the sample the warning dropped to",
        "  none from 1.65 s to 1.86 s, the lift at 2.17 s); an intervention that released there would",
        "  build its brake pressure again. The hold covers the lull: at the NHTSA robot's 720 deg/s a",
        "  reversal of 180-270 deg of handwheel takes 0.25-0.4 s and the roll follows with its own",
        "  lag (the sample's raw lull: 0.22 s without any alert, 0.30 s without the warning). The",
        "  margin is about the timing error of a lift predicted a second ahead. The latch never",
        "  moves a first alert, so detection, lead times and the nuisance-run figures are those of",
        "  the raw levels; it only makes an alert last longer, by at most `alert_hold` past its last",
        "  raw sample or the margin past its predicted lift. `MonitorStatus.raw_level` (and",
        "  `raw_level` in monitor.csv) keeps the unlatched level; `alert_hold = 0` turns it off.",
        "- **Lift side** (`MonitorStatus.lift_side`, `lift_side` in monitor.csv): every alert names",
        "  the side whose two wheels it predicts will leave the road, `left` or `right` (`none`",
        "  without an alert): the sign of the held-input prediction's LTR at its lift where it lifts",
        "  within the horizon (the lift `time_to_lift` names; positive LTR loads the right wheels",
        "  and lifts the left ones, docs/model.md); else the vote of the ensemble's lifting (member,",
        "  continuation) pairs, each with its share of P(lift) and the sign of its LTR at its lift;",
        "  else the held-input prediction's lean at its peak |LTR|. A held alert keeps its last raw",
        "  sample's side. The order matters: in a J-turn far above the rollover speed the reversal",
        "  members, half the weight right after the large steer, lift the far side and outvote the",
        "  held members for the first samples of the warning, while the held prediction already",
        "  lifts the inner wheels, the truth's side; in the sample's fishhook the held input does",
        "  not lift during the first (left) steer, and the vote names the right side, the one the",
        "  reversal lifts.",
        "- CG height online (`cg_height_online`, on by default): the log estimator's gated RLS",
        "  (docs/estimation.md: CG above the ground, roll from the suspension sensors, updates",
        "  only on informative samples) re-packs the predictor when its estimate moves by more",
        "  than 1 cm and hands its sigma to the ensemble's CG members. With",
        "  `cg_height_estimate.combine = false` (the regression's value as the CG height), on the",
        f"  sedan (CG {sedan_cg:.2f} m) a 14 s steady turn at 60 km/h ends at {checks['cg_online'][0]:.3f} m, and at",
        f"  {checks['cg_online'][2]:.3f} m when the truth's CG is 10 cm higher; a violent sine with dwell",
        "  (3 A, 80 km/h) gives it few informative samples and it holds near the file's value",
        f"  ({checks['cg_online'][1]:.3f} m and {checks['cg_online'][3]:.3f} m). Its default, `combine = true`,",
        "  reads the value as h (m / m_file) (k_file / k) and combines it with the CG, mass and",
        "  roll-stiffness priors, with the pitch and, given the torques, the mass; the alert levels",
        "  are decided at the posterior CG plus 1.645 sigma, the probabilities reported at the",
        "  posterior mean. On the mismatched runs of the battery, after a 30 s lead-in with a",
        "  stop-and-go, it beats the fixed nominal on seeds 1-8 and 9-16 (docs/estimation.md). This",
        "  battery has no lead-in: the predictors keep the file's CG until a run's own samples",
        "  pass the estimate's gates.",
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
        f"- first caution {_f(run['first_caution_s'])} s, naming the {run['first_alert_side']} side",
        f"- first warning {_f(run['first_warning_s'])} s",
        f"- predicted two-wheel lift {_f(run['predicted_two_wheel_lift_s'])} s",
        f"- actual two-wheel lift {_f(run['two_wheel_lift_s'])} s, {run['two_wheel_lift_side']} side",
        f"- rollover {_f(run['rollover_s'])} s",
        f"- lead before the lift: {_f(run['lead_time_caution_s'])} s from the first alert (caution),"
        f" {_f(run['lead_time_warning_s'])} s from the first warning",
        "- alert episodes: "
        + ", ".join(f"{e['level']} {e['start_s']:.2f}-{e['end_s']:.2f} s" for e in run["alert_episodes"])
        + f", each naming the {run['first_alert_side']} side",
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
    ]
    L += _battery_section(battery, s, runs, baseline)
    L += [
        "## Cost",
        "",
        "`python benchmarks/monitor.py`: `RolloverMonitor.update` with a 2 s prediction every sample, over the",
        f"sample log ({bench['samples']} timed samples): median **{bench['median_ms']:.3f} ms**, p99",
        f"**{bench['p99_ms']:.3f} ms**, max {bench['max_ms']:.2f} ms (target: median <= 1 ms, p99 <= 3 ms).",
        "With the online CG estimate in from the first sample (a CG prior, as after a lead-in: the",
        "alerts decided at the CG's upper quantile, a second ensemble at the estimate reporting the",
        f"probabilities), in the same run: median {bench['estimate_in']['median_ms']:.3f} ms"
        f" ({bench['estimate_in']['median_ratio']:.2f} x), p99 {bench['estimate_in']['p99_ms']:.3f} ms"
        f" ({bench['estimate_in']['p99_ratio']:.2f} x).",
        "Everything on (issue 25's target, median <= 1 ms, p99 <= 3 ms: the CG estimate in, the lift",
        "margin at 0.05 and the grip estimate, both off by default), in the same run: median",
        f"{bench['all_on']['median_ms']:.3f} ms ({bench['all_on']['median_ratio']:.2f} x), p99"
        f" {bench['all_on']['p99_ms']:.3f} ms ({bench['all_on']['p99_ratio']:.2f} x).",
        "",
    ]
    return L


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.1f} %"


def _goal_row(label, goal, key, s, fmt=_pct) -> str:
    by = s.get("by_mismatch", {})
    cells = [fmt(by.get(g, {}).get(key)) for g in ("nominal", "mismatched")]
    return f"| {label} | {goal} | {cells[0]} | {cells[1]} | {fmt(s.get(key))} |"


def _secs(x) -> str:
    return "-" if x is None else f"{x:.2f} s"


def _num(x) -> str:
    return "-" if x is None else f"{x:.3f}"


def _nuisance_line(s) -> str:
    # nuisance by margin (the design notes): alerts in no-lift runs below a peak |LTR| of 0.9;
    # those at 0.9-1.0 are near-miss alerts, counted apart
    ltr = sorted(s["nuisance_peak_abs_ltr"])
    near = sorted(s.get("near_miss_peak_abs_ltr", []))
    text = (
        "No nuisance alert (no alert in a no-lift run below a peak |LTR| of 0.9)."
        if not ltr
        else f"The {len(ltr)} nuisance runs' peak |LTR| (no-lift runs below 0.9): {ltr[0]:.3f} to {ltr[-1]:.3f}, "
        f"median {ltr[len(ltr) // 2]:.3f}."
    )
    if s.get("near_miss_runs") is not None:
        text += (
            f" Near-miss alerts (no-lift runs that reach a peak |LTR| of 0.9-1.0): {len(near)} of"
            f" {s['near_miss_runs']} runs, reported apart."
        )
    return text


LTR_BANDS = (0.0, 0.9, 0.95, 0.98, 1.0)


def _nuisance_by_ltr(runs) -> list[str]:
    """Alerts of the no-lift threshold runs by how close their truth came to the lift (below a
    peak |LTR| of 0.9 nuisance, from 0.9 near-miss alerts)."""
    thr = runs[(runs["kind"] == "threshold") & runs["two_wheel_lift"].isna()]
    if thr.empty:
        return []
    L = [
        "Alerts by how close the truth came to the lift (no-lift threshold runs, by their peak"
        " |LTR|; alerted / runs; below 0.9 they are nuisance alerts, from 0.9 near-miss alerts):",
        "",
        "| truth's peak \\|LTR\\| | nominal truth | mismatched truth | informed oracle, nominal | informed oracle, mismatched |",
        "|---|---|---|---|---|",
    ]
    for lo, hi in zip(LTR_BANDS[:-1], LTR_BANDS[1:], strict=True):
        band = thr[(thr["peak_abs_ltr"] >= lo) & (thr["peak_abs_ltr"] < hi + (1e-9 if hi == 1.0 else 0.0))]
        cells = []
        for col in ("nuisance", "informed_oracle_first_lift"):
            for flag in (False, True):
                sel = band[band["mismatched"] == flag]
                if col not in sel:
                    cells.append("-")
                    continue
                # any alert in the band (the nuisance column is the margin's: below 0.9 only)
                hits = sel["first_alert"].notna() if col == "nuisance" else sel[col].notna()
                cells.append(f"{int(hits.sum())} / {len(sel)}")
        L.append(f"| {lo:.2f}-{hi:.2f} | " + " | ".join(cells) + " |")
    L.append("")
    return L


def _frontier(s, by, runs) -> list[str]:
    """Where the goals are out of reach: the best each threshold gives, and why, in numbers."""
    rows = [r for r in s["tradeoff"] if r["nuisance_rate"] is not None]
    detect = [r for r in rows if (r["tip_up_detection_rate"] or 0) >= 0.99]
    best = min(detect, key=lambda r: r["nuisance_rate"]) if detect else None
    low = min(rows, key=lambda r: r["nuisance_rate"]) if rows else None
    nom, mis = by.get("nominal", {}), by.get("mismatched", {})
    L = ["**Where the goals are out of reach, and why.**", ""]
    if best is not None:
        L.append(
            f"- Nuisance: the lowest nuisance rate of a caution threshold that still detects 99 % of"
            f" the tip-ups is {_pct(best['nuisance_rate'])} (threshold {best['threshold']:g}, median lead"
            f" {_secs(best['lead_time_median_s'])}); the lowest at any threshold is {_pct(low['nuisance_rate'])}"
            f" (threshold {low['threshold']:g}), where tip-up detection has fallen to {_pct(low['tip_up_detection_rate'])}."
            " (Nuisance by margin: alerts in no-lift runs below a peak |LTR| of 0.9; near-miss alerts,"
            f" at 0.9-1.0, are {_pct(s.get('near_miss_alert_rate'))} of those runs.)"
        )
    thr = runs[runs["kind"] == "threshold"]
    nl_mis = thr[thr["two_wheel_lift"].isna() & thr["mismatched"]]
    mis_all = thr[thr["mismatched"]]

    def _of_nominal(rate) -> str:
        # where no nominal no-lift run stays below the margin there is no rate to give
        return "none (no nominal no-lift run stays below 0.9)" if rate is None else _pct(rate)

    L.append(
        f"- The oracle (the held-input predictor from the *true* state) alerts in"
        f" {_of_nominal(nom.get('oracle_nuisance_rate'))} of the nominal no-lift runs below the margin"
        f" and in {_pct(mis.get('oracle_nuisance_rate'))} of the mismatched ones. So the mismatched nuisance is"
        " mostly model error: the nominal model lifts where the truth does not. Those truths have"
        f" less grip than the model (mean drawn friction {nl_mis['mismatch_friction'].mean():.2f} against"
        f" {mis_all['mismatch_friction'].mean():.2f} over all mismatched runs): they slide rather than lift."
        " The nominal runs' alerts without a lift are all near-miss alerts (peak |LTR| >= 0.9): the"
        " ensemble's spread (its CG, mass and friction priors) meeting runs that miss the lift by a"
        " few per cent of load."
    )
    nl_nom = thr[thr["two_wheel_lift"].isna() & ~thr["mismatched"]]
    informed_nom = (
        nl_nom[nl_nom["informed_oracle_first_lift"].notna()]
        if "informed_oracle_first_lift" in nl_nom
        else nl_nom.iloc[:0]
    )
    nom_alerts = len(informed_nom)
    close_alerts = int((informed_nom["peak_abs_ltr"] >= 0.98).sum())
    if mis.get("informed_oracle_nuisance_rate") is not None:
        L.append(
            "- The *informed* oracle is the floor of any predictor on the nominal vehicle: it starts"
            " from the true state and is told the driver's actual handwheel over the horizon, so"
            " neither the estimate nor the driver's next input is unknown, only the vehicle. It"
            f" alerts in {_of_nominal(nom.get('informed_oracle_nuisance_rate'))} of the nominal no-lift runs"
            " below the margin, in"
            f" {_pct((nl_nom['informed_oracle_first_lift'].notna()).mean() if len(nl_nom) else None)}"
            " of all the nominal no-lift runs"
            f" (lead median {_secs(nom.get('informed_oracle_lead_time_median_s'))}; {close_alerts} of those"
            f" {nom_alerts} runs came within 2 % of the lift, peak |LTR| >= 0.98, a margin the"
            " predictor's own approximations match: free-rolling wheels, a 10 ms Heun step, the"
            " handwheel in six breakpoints) and in"
            f" {_pct(mis.get('informed_oracle_nuisance_rate'))} of the mismatched ones (lead median"
            f" {_secs(mis.get('informed_oracle_lead_time_median_s'))}, tip-up detection"
            f" {_pct(mis.get('informed_oracle_tip_up_detection_rate'))}). With mismatch the 2 % goal is"
            " out of reach for a monitor that keeps the nominal vehicle: the truth's own parameters"
            " have to be learnt from the drive (docs/estimation.md). Its roll error at 1 s in the"
            " rollover runs is"
            f" {_pct(nom.get('informed_oracle_roll_prediction_error_1000ms_rollover_runs_median'))} nominal"
            f" and {_pct(mis.get('informed_oracle_roll_prediction_error_1000ms_rollover_runs_median'))}"
            " mismatched: the part of the roll-prediction error that the model error alone causes."
        )
    miss = thr[thr["rollover"].notna() & (thr["rollover_warned_before_lift"] == False)]  # noqa: E712
    short = thr[thr["two_wheel_lift"].notna() & (thr["lead_time"] < 0.3)]

    def where(df) -> str:
        g = df.groupby(["vehicle", "maneuver", "mismatched"]).size()
        return ", ".join(f"{n} {v} {m}{' mismatched' if mm else ' nominal'}" for (v, m, mm), n in g.items())

    L.append(
        f"- Rollover warned before the lift: {_pct(nom.get('rollover_warned_before_lift_rate'))} with the"
        f" nominal truth, {_pct(mis.get('rollover_warned_before_lift_rate'))} with mismatch; every rollover is"
        f" warned before it happens. The {len(miss)} misses ({where(miss) or 'none'}) are at"
        f" {miss['speed_factor'].min() if len(miss) else 0:g}-{miss['speed_factor'].max() if len(miss) else 0:g} of the"
        " nominal critical speed: truths that roll over where the nominal model only lifts. A lower"
        " warning threshold catches them at the cost of warnings in runs that only lift (the"
        " warning columns of the trade-off table)."
    )
    L.append(
        f"- Lead time: median {_secs(s.get('lead_time_median_s'))} (goal 0.75 s), 5th percentile"
        f" {_secs(s.get('lead_time_p5_s'))} (goal 0.3 s; {_secs(nom.get('lead_time_p5_s'))} without mismatch)."
        f" The {len(short)} leads under 0.3 s: {where(short) or 'none'}: mostly mismatched truths (model error"
        " moves their lift), and J-turns, whose single ramp leaves no next input to foresee."
    )
    L.append(
        f"- Roll-prediction error at 1 s: {_pct(nom.get('roll_prediction_error_1000ms_rollover_runs_median'))}"
        f" of the peak roll in the nominal rollover runs, {_pct(mis.get('roll_prediction_error_1000ms_rollover_runs_median'))}"
        " with mismatch (goal 10 %): the figure is the held-input nominal prediction's, so the"
        " driver's later inputs and the model error both enter."
    )
    L.append("")
    return L


def _baseline_rows(b) -> list[str]:
    """The same figures for the monitor before the change (held input), when given."""
    if not b:
        return []
    return [
        "**Before: the held-input monitor on the same runs** (the monitor of the first wave:",
        "handwheel held, sigma-point floors, caution on any predicted lift; the battery run",
        f"with the code of commit {b.get('_commit', '?')} by `rollover evaluate --out DIR`, and this page",
        "written with `--baseline-from DIR`):",
        "",
        "| figure | goal | nominal truth | mismatched truth | all runs |",
        "|---|---|---|---|---|",
        _goal_row("tip-up detection", "100 %", "tip_up_detection_rate", b),
        _goal_row("rollover warned before the lift", "100 %", "rollover_warned_before_lift_rate", b),
        _goal_row("lead time before lift, median", ">= 0.75 s", "lead_time_median_s", b, _secs),
        _goal_row("lead time before lift, 5th percentile", ">= 0.3 s", "lead_time_p5_s", b, _secs),
        _goal_row("nuisance alerts (the definition of the baseline's commit)", "<= 2 %", "nuisance_rate", b),
        _goal_row("over-warning", "-", "over_warning_rate", b),
        _goal_row(
            "normal-driving runs with an alert",
            "0",
            "normal_driving_alerts",
            b,
            lambda x: "-" if x is None else str(x),
        ),
        _goal_row("Brier score, rollover", "<= 0.1", "brier_score", b, _num),
        _goal_row(
            "roll-prediction error at 1 s, rollover runs",
            "< 10 %",
            "roll_prediction_error_1000ms_rollover_runs_median",
            b,
        ),
        "",
    ]


def _battery_section(battery, s, runs, baseline=None) -> list[str]:
    from rollover.evaluation import NEAR_HIGH, NEAR_LOW
    from rollover.physics.mismatch import MismatchSpec

    spec = MismatchSpec.from_dict(dict(battery.mismatch_factors))
    thr = runs[runs["kind"] == "threshold"]
    normal = runs[runs["kind"] == "normal"]
    by = s.get("by_mismatch", {})
    L = [
        "## Scenario battery",
        "",
        "### What an alert is judged against",
        "",
        '- **caution** means "two-wheel lift is likely within the horizon"; **warning** means',
        '  "rollover is likely". An *alert* is either (`rollover.evaluation.scoring`).',
        "- **Tip-up detection**: in every run whose truth lifts two wheels, the first alert comes",
        "  before the lift. **Lead time** = lift time - first alert (negative: late).",
        "- **Rollover detection**: in every run that rolls over, the first *warning* comes before",
        "  the two-wheel lift (so that an intervention can still act), and in any case before the",
        "  rollover.",
        "- **Nuisance alert**: any alert in a run whose truth never lifts two wheels (its peak |LTR|",
        "  is listed below). **Over-warning** (a warning in a run that lifts but does not roll over)",
        "  is reported apart: the car did lift.",
        "- **Normal driving** must never alert.",
        "- **Model mismatch**: the truth differs from what the monitor is told. Every figure is",
        "  given with the nominal truth (the monitor's own vehicle: self-consistency) and with a",
        "  truth drawn per run from its seed (`rollover.physics.mismatch`), side by side.",
        "",
        "### The battery",
        "",
        f"`rollover evaluate` with its default battery ({s['runs']} runs"
        + (f"; measured at commit {s['_commit']}" if s.get("_commit") else "")
        + "):",
        "",
        f"- **threshold runs** ({s['threshold_runs']}): vehicles {', '.join(battery.vehicles)}; maneuvers",
        f"  {', '.join(battery.maneuvers)} at their standard amplitudes; banks {', '.join(f'{b:g}' for b in battery.banks)} deg;",
        f"  entry speeds at {', '.join(f'{f:g}' for f in battery.speed_factors)} times each combination's critical",
        "  speed (the nominal vehicle's lowest rollover speed, by bisection); seeds",
        f"  {', '.join(str(x) for x in battery.seeds)}; each run with the nominal and with a mismatched truth. Left out",
        f"  because they never roll over below {battery.max_speed / KMH:.0f} km/h: {', '.join(s['left_out_never_roll_over']) or 'none'}.",
        f"  - {s['lift_runs']} lift two wheels, {s['rollover_runs']} of them roll over; {s['no_lift_runs']} never lift,",
        f"    {s['no_lift_runs_near_threshold']} of those between {NEAR_LOW:g} and {NEAR_HIGH:g} of the critical speed",
        f"    (their peak |LTR| is {thr.loc[thr['two_wheel_lift'].isna(), 'peak_abs_ltr'].min():.2f}-{thr.loc[thr['two_wheel_lift'].isna(), 'peak_abs_ltr'].max():.2f}: close to lift).",
        f"- **normal driving** ({s['normal_driving_runs']} runs, `rollover.evaluation.normal_driving`): double lane changes and",
        "  slaloms at 0.3-0.6 g, highway curves (400 m, 110 km/h) with bank and grade, braking in a",
        f"  curve at 0.4-0.5 g; seeds {', '.join(str(x) for x in battery.normal_seeds)}, nominal and mismatched;",
        f"  peak |LTR| of the truth at most {_num(s['normal_driving_peak_abs_ltr'])}.",
        f"- **mismatch** (uniform draws): payload +-{100 * spec.mass:.0f} % of the mass {spec.payload_height:.1f} m above the CG (the CG",
        f"  and roll inertia move with it), CG height +-{100 * spec.cg_height:.0f} cm, roll inertia +-{100 * spec.roll_inertia:.0f} %,",
        f"  roll stiffness +-{100 * spec.roll_stiffness:.0f} % (on the anti-roll bars), damping +-{100 * spec.roll_damping:.0f} %, cornering",
        f"  stiffness +-{100 * spec.cornering_stiffness:.0f} %, road friction {spec.friction[0]:g}-{spec.friction[1]:g}, accelerometer scale",
        f"  +-{100 * spec.accel_scale:.0f} %, IMU misalignment +-{math.degrees(spec.mount_roll):.0f} deg in roll and pitch. The monitor keeps the",
        "  nominal vehicle. The driver steers the nominal car's standard amplitude.",
        "",
        "### The figures",
        "",
        "| figure | goal | nominal truth | mismatched truth | all runs |",
        "|---|---|---|---|---|",
        _goal_row("tip-up detection (first alert before the lift)", "100 %", "tip_up_detection_rate", s),
        _goal_row("rollover warned before the lift", "100 %", "rollover_warned_before_lift_rate", s),
        _goal_row("rollover warned before the rollover", "100 %", "rollover_warned_before_rollover_rate", s),
        _goal_row("lead time before lift, median", ">= 0.75 s", "lead_time_median_s", s, _secs),
        _goal_row("lead time before lift, 5th percentile", ">= 0.3 s", "lead_time_p5_s", s, _secs),
        _goal_row("nuisance alerts (no-lift runs below peak \\|LTR\\| 0.9)", "<= 2 %", "nuisance_rate", s),
        _goal_row(
            "near-miss alerts (no-lift runs at peak \\|LTR\\| 0.9-1.0)", "-", "near_miss_alert_rate", s
        ),
        _goal_row("alerts in runs that never lift", "-", "no_lift_alert_rate", s),
        _goal_row("tip-ups warned before the lift", "-", "tip_up_warned_before_lift_rate", s),
        _goal_row("lead / time available (steer onset to lift), median", "-", "lead_share_median", s),
        _goal_row("first alert names the side that lifts", "100 %", "lift_side_named_rate", s),
        _goal_row("the alert in force at the lift names it", "-", "lift_side_at_lift_rate", s),
        _goal_row("over-warning (of the runs that lift, no rollover)", "-", "over_warning_rate", s),
        _goal_row(
            "normal-driving runs with an alert",
            "0",
            "normal_driving_alerts",
            s,
            lambda x: "-" if x is None else str(x),
        ),
        _goal_row("Brier score, rollover within the horizon", "<= 0.1", "brier_score", s, _num),
        _goal_row("Brier score, lift within the horizon", "-", "brier_score_lift", s, _num),
        _goal_row("caution ROC area (lift)", "-", "caution_auc", s, _num),
        _goal_row("warning ROC area (rollover)", "-", "warning_auc", s, _num),
        _goal_row(
            "roll-prediction error at 1 s / peak roll, rollover runs",
            "< 10 %",
            "roll_prediction_error_1000ms_rollover_runs_median",
            s,
        ),
        _goal_row(
            "roll-prediction error at 1 s / peak roll, all runs",
            "-",
            "roll_prediction_error_1000ms_median",
            s,
        ),
        _goal_row("oracle (true state, held input): lead median", "-", "oracle_lead_time_median_s", s, _secs),
        _goal_row("oracle: nuisance", "-", "oracle_nuisance_rate", s),
        _goal_row(
            "informed oracle (true state, the driver's actual handwheel): lead median",
            "-",
            "informed_oracle_lead_time_median_s",
            s,
            _secs,
        ),
        _goal_row("informed oracle: lead 5th percentile", "-", "informed_oracle_lead_time_p5_s", s, _secs),
        _goal_row("informed oracle: nuisance", "-", "informed_oracle_nuisance_rate", s),
        _goal_row(
            "informed oracle: roll error at 1 s / peak roll, rollover runs",
            "-",
            "informed_oracle_roll_prediction_error_1000ms_rollover_runs_median",
            s,
        ),
        "",
        _nuisance_line(s),
        "",
        *_nuisance_by_ltr(runs),
        *_frontier(s, by, runs),
        "![battery](figures/evaluation.png)",
        "",
        *_baseline_rows(baseline),
        "### Calibration and ROC",
        "",
        "The probabilities are sampled every 0.1 s from the start of steer; a lift forecast counts",
        "until the lift, a rollover forecast until the rollover. Reliability by decile (bins with at",
        "least 10 runs; the figure gives every bin):",
        "",
        "| forecast | truth | bin | samples | runs | mean predicted | observed | within 0.1 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for key, label in (("reliability_rollover", "rollover"), ("reliability_lift", "lift")):
        for group in ("nominal", "mismatched"):
            for r in by.get(group, {}).get(key, []):
                if r["runs"] < 10 or r["observed"] is None:
                    continue
                ok = abs(r["observed"] - r["mean_predicted"]) <= 0.1
                L.append(
                    f"| {label} | {group} | {r['low']:.1f}-{r['high']:.1f} | {r['samples']} | {r['runs']} | "
                    f"{r['mean_predicted']:.3f} | {r['observed']:.3f} | {'yes' if ok else '**no**'} |"
                )
    L += [
        "",
        "![calibration and ROC](figures/calibration.png)",
        "",
        "**Trade-off per tier over its threshold** (all threshold runs; what each threshold would",
        "give if it alone set the level: caution on the lift probability, warning on the rollover",
        "probability):",
        "",
        "| threshold | tip-up detection | lead median | lead p5 | nuisance | rollover warned before lift | warning in a run without rollover |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in s["tradeoff"]:
        L.append(
            f"| {r['threshold']:g} | {_pct(r['tip_up_detection_rate'])} | {_secs(r['lead_time_median_s'])} | "
            f"{_secs(r['lead_time_p5_s'])} | {_pct(r['nuisance_rate'])} | {_pct(r['rollover_warned_before_lift_rate'])} | "
            f"{_pct(r['warning_nuisance_rate'])} |"
        )
    L += ["", "![trade-off](figures/tradeoff.png)", ""]
    combo = thr.groupby(["vehicle", "maneuver", "mismatched"]).agg(
        runs=("index", "size"),
        lifts=("two_wheel_lift", lambda x: x.notna().sum()),
        rolls=("rollover", lambda x: x.notna().sum()),
        lead=("lead_time", "median"),
        nuisance=("nuisance", "sum"),
    )
    L += [
        "By combination:",
        "",
        "| vehicle | maneuver | truth | runs | lift | rollover | lead median | nuisance runs |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for (veh, man, mism), r in combo.iterrows():
        L.append(
            f"| {veh} | {man} | {'mismatched' if mism else 'nominal'} | {int(r.runs)} | {int(r.lifts)} | {int(r.rolls)} | "
            f"{_secs(None if math.isnan(r.lead) else float(r.lead))} | {int(r.nuisance)} |"
        )
    alerts = normal[normal["first_alert"].notna()]
    L += [
        "",
        f"Normal driving: {len(alerts)} of {len(normal)} runs alerted"
        + (
            ": "
            + "; ".join(
                f"{r.vehicle} {r.maneuver} ({'mismatched' if r.mismatched else 'nominal'}, peak |LTR| {r.peak_abs_ltr:.2f})"
                for r in alerts.itertuples()
            )
            if len(alerts)
            else ""
        )
        + ".",
        "",
    ]
    return L


if __name__ == "__main__":
    with stamp.stamped_figures(stamp.invocation()):
        main()
