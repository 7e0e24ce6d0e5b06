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
import templates  # tools/docs/templates.py: the page's prose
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
    return templates.fill("evaluation/no_rollover") if math.isinf(value) else f"{value:.2f} s"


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
    page = _page(summary_run, cases, battery, summary, runs, bench, checks, baseline)
    text = stamp.add_stamp(page, stamp.invocation()) + "\n"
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


def _page(run, cases, battery, s, runs, bench, checks, baseline=None) -> str:
    """The page (without its stamp and the other scripts' sections), from ``templates/evaluation/``:
    the sample's run summary, the thesis cases, the battery, its summary and runs, the benchmark,
    the design checks (:func:`design_checks`) and an earlier monitor's summary on the same battery."""
    sedan_cg = load_vehicle("thesis").body.cg_height
    estimator_rows = [
        f"| {name} model | {e[0]:.3f} | {math.degrees(e[1]):.2f} | {math.degrees(e[2]):.2f} | {math.degrees(e[3]):.3f} |"
        for name, e in checks["estimator_errors"].items()
    ]
    case_rows = [
        f"| {r.case} | {r.description} | {r.system} | {r.thesis_outcome} | {'yes' if r.rolled_over else 'no'} | "
        f"{'yes' if r.predicted_rollover else 'no'} | {r.verdict} | {r.estimation_rms_deg:.3f} | "
        f"{_f(r.prediction_rms_5_8s_deg)} | {r.bank_used_deg:.1f} |"
        for r in cases.itertuples()
    ]
    tip, cg, est, on = checks["tip_up_45mph"], checks["cg_online"], bench["estimate_in"], bench["all_on"]
    page = templates.fill(
        "evaluation/page",
        estimator_rows="\n".join(estimator_rows),
        fastest_modes=", ".join(f"{v:.0f}" for v in checks["fastest_modes"]),
        truth_ttr=f"{checks['truth_ttr']:.2f}",
        ttr_spin=_ttr(checks["ttr_spin_10ms"]),
        ttr_free=f"{checks['ttr_free_10ms']:.2f}",
        tip_up_lift=f"{tip['two_wheel_lift']:.2f}",
        warned_without=_yes(tip["warned_at_extrapolation_0"]),
        warned_with=_yes(tip["warned_at_extrapolation_0.2"]),
        sedan_cg=f"{sedan_cg:.2f}",
        cg_turn=f"{cg[0]:.3f}",
        cg_turn_higher=f"{cg[2]:.3f}",
        cg_sine=f"{cg[1]:.3f}",
        cg_sine_higher=f"{cg[3]:.3f}",
        bank_fishhook=f"{checks['flat_bank_error_deg'][0]:.2f}",
        bank_sample=f"{checks['flat_bank_error_deg'][1]:.2f}",
        samples=run["samples"],
        first_caution=_f(run["first_caution_s"]),
        alert_side=run["first_alert_side"],
        first_warning=_f(run["first_warning_s"]),
        predicted_lift=_f(run["predicted_two_wheel_lift_s"]),
        lift=_f(run["two_wheel_lift_s"]),
        lift_side=run["two_wheel_lift_side"],
        rollover=_f(run["rollover_s"]),
        lead_caution=_f(run["lead_time_caution_s"]),
        lead_warning=_f(run["lead_time_warning_s"]),
        episodes=", ".join(
            f"{e['level']} {e['start_s']:.2f}-{e['end_s']:.2f} s" for e in run["alert_episodes"]
        ),
        roll_rms=_f(run["rms_roll_error_deg"], "{:.3f}"),
        case_rows="\n".join(case_rows),
        battery=_battery_section(battery, s, runs, baseline),
        samples_timed=bench["samples"],
        median=f"{bench['median_ms']:.3f}",
        p99=f"{bench['p99_ms']:.3f}",
        max=f"{bench['max_ms']:.2f}",
        cg_median=f"{est['median_ms']:.3f}",
        cg_median_ratio=f"{est['median_ratio']:.2f}",
        cg_p99=f"{est['p99_ms']:.3f}",
        cg_p99_ratio=f"{est['p99_ratio']:.2f}",
        all_median=f"{on['median_ms']:.3f}",
        all_median_ratio=f"{on['median_ratio']:.2f}",
        all_p99=f"{on['p99_ms']:.3f}",
        all_p99_ratio=f"{on['p99_ratio']:.2f}",
    )
    return page + "\n"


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
        templates.fill("evaluation/nuisance_none")
        if not ltr
        else templates.fill(
            "evaluation/nuisance_runs",
            runs=len(ltr),
            low=f"{ltr[0]:.3f}",
            high=f"{ltr[-1]:.3f}",
            median=f"{ltr[len(ltr) // 2]:.3f}",
        )
    )
    if s.get("near_miss_runs") is not None:
        text += " " + templates.fill("evaluation/near_miss", alerted=len(near), runs=s["near_miss_runs"])
    return text


LTR_BANDS = (0.0, 0.9, 0.95, 0.98, 1.0)


def _nuisance_by_ltr(runs) -> str:
    """Alerts of the no-lift threshold runs by how close their truth came to the lift (below a
    peak |LTR| of 0.9 nuisance, from 0.9 near-miss alerts); empty without no-lift runs."""
    thr = runs[(runs["kind"] == "threshold") & runs["two_wheel_lift"].isna()]
    if thr.empty:
        return ""
    rows = []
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
        rows.append(f"| {lo:.2f}-{hi:.2f} | " + " | ".join(cells) + " |")
    # the block ends with a blank line before what follows it
    return templates.fill("evaluation/nuisance_by_ltr", rows="\n".join(rows)) + "\n\n"


def _of_nominal(rate) -> str:
    # where no nominal no-lift run stays below the margin there is no rate to give
    return templates.fill("evaluation/of_nominal_none") if rate is None else _pct(rate)


def _frontier(s, by, runs) -> str:
    """Where the goals are out of reach: the best each threshold gives, and why, in numbers."""
    rows = [r for r in s["tradeoff"] if r["nuisance_rate"] is not None]
    detect = [r for r in rows if (r["tip_up_detection_rate"] or 0) >= 0.99]
    best = min(detect, key=lambda r: r["nuisance_rate"]) if detect else None
    low = min(rows, key=lambda r: r["nuisance_rate"]) if rows else None
    nom, mis = by.get("nominal", {}), by.get("mismatched", {})
    nuisance = ""
    if best is not None:
        nuisance = (
            templates.fill(
                "evaluation/frontier_nuisance",
                rate=_pct(best["nuisance_rate"]),
                threshold=f"{best['threshold']:g}",
                lead=_secs(best["lead_time_median_s"]),
                lowest=_pct(low["nuisance_rate"]),
                lowest_threshold=f"{low['threshold']:g}",
                lowest_detection=_pct(low["tip_up_detection_rate"]),
                near_miss=_pct(s.get("near_miss_alert_rate")),
            )
            + "\n"
        )
    thr = runs[runs["kind"] == "threshold"]
    nl_mis = thr[thr["two_wheel_lift"].isna() & thr["mismatched"]]
    mis_all = thr[thr["mismatched"]]
    nl_nom = thr[thr["two_wheel_lift"].isna() & ~thr["mismatched"]]
    informed_nom = (
        nl_nom[nl_nom["informed_oracle_first_lift"].notna()]
        if "informed_oracle_first_lift" in nl_nom
        else nl_nom.iloc[:0]
    )
    nom_alerts = len(informed_nom)
    close_alerts = int((informed_nom["peak_abs_ltr"] >= 0.98).sum())
    informed = ""
    if mis.get("informed_oracle_nuisance_rate") is not None:
        informed = (
            templates.fill(
                "evaluation/frontier_informed",
                nominal=_of_nominal(nom.get("informed_oracle_nuisance_rate")),
                nominal_all=_pct(
                    (nl_nom["informed_oracle_first_lift"].notna()).mean() if len(nl_nom) else None
                ),
                nominal_lead=_secs(nom.get("informed_oracle_lead_time_median_s")),
                close=close_alerts,
                alerted=nom_alerts,
                mismatched=_pct(mis.get("informed_oracle_nuisance_rate")),
                mismatched_lead=_secs(mis.get("informed_oracle_lead_time_median_s")),
                mismatched_detection=_pct(mis.get("informed_oracle_tip_up_detection_rate")),
                roll_error_nominal=_pct(
                    nom.get("informed_oracle_roll_prediction_error_1000ms_rollover_runs_median")
                ),
                roll_error_mismatched=_pct(
                    mis.get("informed_oracle_roll_prediction_error_1000ms_rollover_runs_median")
                ),
            )
            + "\n"
        )
    miss = thr[thr["rollover"].notna() & (thr["rollover_warned_before_lift"] == False)]  # noqa: E712
    short = thr[thr["two_wheel_lift"].notna() & (thr["lead_time"] < 0.3)]

    def where(df) -> str:
        g = df.groupby(["vehicle", "maneuver", "mismatched"]).size()
        return ", ".join(f"{n} {v} {m}{' mismatched' if mm else ' nominal'}" for (v, m, mm), n in g.items())

    return templates.fill(
        "evaluation/frontier",
        nuisance=nuisance,
        oracle_nominal=_of_nominal(nom.get("oracle_nuisance_rate")),
        oracle_mismatched=_pct(mis.get("oracle_nuisance_rate")),
        friction_no_lift=f"{nl_mis['mismatch_friction'].mean():.2f}",
        friction_all=f"{mis_all['mismatch_friction'].mean():.2f}",
        informed=informed,
        warned_nominal=_pct(nom.get("rollover_warned_before_lift_rate")),
        warned_mismatched=_pct(mis.get("rollover_warned_before_lift_rate")),
        misses=len(miss),
        misses_where=where(miss) or "none",
        misses_low=f"{miss['speed_factor'].min() if len(miss) else 0:g}",
        misses_high=f"{miss['speed_factor'].max() if len(miss) else 0:g}",
        lead_median=_secs(s.get("lead_time_median_s")),
        lead_p5=_secs(s.get("lead_time_p5_s")),
        lead_p5_nominal=_secs(nom.get("lead_time_p5_s")),
        short=len(short),
        short_where=where(short) or "none",
        roll_error_nominal=_pct(nom.get("roll_prediction_error_1000ms_rollover_runs_median")),
        roll_error_mismatched=_pct(mis.get("roll_prediction_error_1000ms_rollover_runs_median")),
    )


def _baseline_rows(b) -> str:
    """The same figures for the monitor before the change (held input), when given; the block
    ends with a blank line before what follows it."""
    if not b:
        return ""
    rows = [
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
    ]
    return templates.fill("evaluation/baseline", commit=b.get("_commit", "?"), rows="\n".join(rows)) + "\n\n"


def _battery_section(battery, s, runs, baseline=None) -> str:
    from rollover.evaluation import NEAR_HIGH, NEAR_LOW
    from rollover.physics.mismatch import MismatchSpec

    spec = MismatchSpec.from_dict(dict(battery.mismatch_factors))
    thr = runs[runs["kind"] == "threshold"]
    normal = runs[runs["kind"] == "normal"]
    by = s.get("by_mismatch", {})
    figure_rows = [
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
    ]
    reliability_rows = []
    for key, label in (("reliability_rollover", "rollover"), ("reliability_lift", "lift")):
        for group in ("nominal", "mismatched"):
            for r in by.get(group, {}).get(key, []):
                if r["runs"] < 10 or r["observed"] is None:
                    continue
                ok = abs(r["observed"] - r["mean_predicted"]) <= 0.1
                reliability_rows.append(
                    f"| {label} | {group} | {r['low']:.1f}-{r['high']:.1f} | {r['samples']} | {r['runs']} | "
                    f"{r['mean_predicted']:.3f} | {r['observed']:.3f} | {'yes' if ok else '**no**'} |"
                )
    tradeoff_rows = [
        f"| {r['threshold']:g} | {_pct(r['tip_up_detection_rate'])} | {_secs(r['lead_time_median_s'])} | "
        f"{_secs(r['lead_time_p5_s'])} | {_pct(r['nuisance_rate'])} | {_pct(r['rollover_warned_before_lift_rate'])} | "
        f"{_pct(r['warning_nuisance_rate'])} |"
        for r in s["tradeoff"]
    ]
    combo = thr.groupby(["vehicle", "maneuver", "mismatched"]).agg(
        runs=("index", "size"),
        lifts=("two_wheel_lift", lambda x: x.notna().sum()),
        rolls=("rollover", lambda x: x.notna().sum()),
        lead=("lead_time", "median"),
        nuisance=("nuisance", "sum"),
    )
    combination_rows = [
        f"| {veh} | {man} | {'mismatched' if mism else 'nominal'} | {int(r.runs)} | {int(r.lifts)} | {int(r.rolls)} | "
        f"{_secs(None if math.isnan(r.lead) else float(r.lead))} | {int(r.nuisance)} |"
        for (veh, man, mism), r in combo.iterrows()
    ]
    alerts = normal[normal["first_alert"].notna()]
    no_lift_ltr = thr.loc[thr["two_wheel_lift"].isna(), "peak_abs_ltr"]
    return templates.fill(
        "evaluation/battery",
        runs=s["runs"],
        commit=templates.fill("evaluation/battery_commit", commit=s["_commit"]) if s.get("_commit") else "",
        threshold_runs=s["threshold_runs"],
        vehicles=", ".join(battery.vehicles),
        maneuvers=", ".join(battery.maneuvers),
        banks=", ".join(f"{b:g}" for b in battery.banks),
        speed_factors=", ".join(f"{f:g}" for f in battery.speed_factors),
        seeds=", ".join(str(x) for x in battery.seeds),
        max_speed=f"{battery.max_speed / KMH:.0f}",
        left_out=", ".join(s["left_out_never_roll_over"]) or "none",
        lift_runs=s["lift_runs"],
        rollover_runs=s["rollover_runs"],
        no_lift_runs=s["no_lift_runs"],
        near_runs=s["no_lift_runs_near_threshold"],
        near_low=f"{NEAR_LOW:g}",
        near_high=f"{NEAR_HIGH:g}",
        no_lift_ltr_low=f"{no_lift_ltr.min():.2f}",
        no_lift_ltr_high=f"{no_lift_ltr.max():.2f}",
        normal_runs=s["normal_driving_runs"],
        normal_seeds=", ".join(str(x) for x in battery.normal_seeds),
        normal_peak_ltr=_num(s["normal_driving_peak_abs_ltr"]),
        payload=f"{100 * spec.mass:.0f}",
        payload_height=f"{spec.payload_height:.1f}",
        cg_height=f"{100 * spec.cg_height:.0f}",
        roll_inertia=f"{100 * spec.roll_inertia:.0f}",
        roll_stiffness=f"{100 * spec.roll_stiffness:.0f}",
        roll_damping=f"{100 * spec.roll_damping:.0f}",
        cornering=f"{100 * spec.cornering_stiffness:.0f}",
        friction_low=f"{spec.friction[0]:g}",
        friction_high=f"{spec.friction[1]:g}",
        accel_scale=f"{100 * spec.accel_scale:.0f}",
        mount=f"{math.degrees(spec.mount_roll):.0f}",
        figure_rows="\n".join(figure_rows),
        nuisance=_nuisance_line(s),
        nuisance_by_ltr=_nuisance_by_ltr(runs),
        frontier=_frontier(s, by, runs),
        baseline=_baseline_rows(baseline),
        # one line per row, each with its newline: no bin of 10 runs leaves the table empty
        reliability_rows="".join(row + "\n" for row in reliability_rows),
        tradeoff_rows="\n".join(tradeoff_rows),
        combination_rows="\n".join(combination_rows),
        alerted=len(alerts),
        normal_checked=len(normal),
        alerts=(
            ": "
            + "; ".join(
                f"{r.vehicle} {r.maneuver} ({'mismatched' if r.mismatched else 'nominal'}, peak |LTR| {r.peak_abs_ltr:.2f})"
                for r in alerts.itertuples()
            )
            if len(alerts)
            else ""
        ),
    )


if __name__ == "__main__":
    with stamp.stamped_figures(stamp.invocation()):
        main()
