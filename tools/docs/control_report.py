"""Write docs/control.md: roll stability control against the reactive baseline on the default
battery's runs with model mismatch, and the bundled sample controlled against uncontrolled.

    python tools/docs/control_report.py --seeds 1 2 3 4 --normal-seeds 1 2 --workers 1
                                              # the page as committed: the threshold runs with
                                              # the mismatched truth on seeds 1-4, every
                                              # normal-driving run (seeds 1 and 2, nominal and
                                              # mismatched truth: the default battery's 88)
    python tools/docs/control_report.py --from DIR/control_runs.csv   # the page from a finished run

The battery's table goes to DIR/control_runs.csv (``--out DIR``, default build/control); the
figure docs/figures/control_sample.png is drawn by the same command (``sample_figure``).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from rollover.actuators import BrakeHydraulics, Powertrain  # noqa: E402
from rollover.control import run_closed_loop  # noqa: E402
from rollover.evaluation import Battery, control_summary, run_control_battery  # noqa: E402
from rollover.procedures import build  # noqa: E402
from rollover.units import DEG, KMH  # noqa: E402
from rollover.vehicle import load_vehicle  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "control.md"
FIG = ROOT / "docs" / "figures"
# the bundled sample (tools/docs/make_sample_log.py): tall SUV, fishhook, 50 mph
SAMPLE = {"vehicle": "tall_suv", "maneuver": "fishhook", "speed_mph": 50.0, "duration": 6.0, "seed": 1}


def sample_figure(path: Path) -> dict:
    car = load_vehicle(SAMPLE["vehicle"])
    speed = SAMPLE["speed_mph"] * 0.44704
    man = build(SAMPLE["maneuver"], car, speed)
    runs = {
        name: run_closed_loop(
            car, man, speed, controller=name, duration=SAMPLE["duration"], seed=SAMPLE["seed"]
        )
        for name in ("none", "rsc", "reactive")
    }
    ref = runs["none"].result
    fig, axes = plt.subplots(5, 1, figsize=(8, 13))
    for name, run in runs.items():
        tab, log = run.result.table, run.log
        axes[0].plot(tab["t"], tab["roll"] / DEG, label=name)
        axes[1].plot(tab["t"], tab["ltr"], label=name)
        axes[3].plot(tab["t"], tab["vx"] / KMH, label=name)
        axes[4].plot(tab["x"], tab["y"], label=name)
        if name != "none":
            for w, style in (("fl", "-"), ("fr", "--"), ("rr", ":"), ("rl", "-.")):
                if log[f"brake_{w}"].max() > 1.0:
                    axes[2].plot(log["t"], log[f"brake_{w}"], style, label=f"{name} {w.upper()}")
    for ax, label in zip(
        axes,
        ("roll [deg]", "LTR", "brake torque [N m]", "speed [km/h]", "y [m] over x [m]"),
        strict=True,
    ):
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    axes[1].axhline(1.0, color="k", lw=0.5)
    axes[1].axhline(-1.0, color="k", lw=0.5)
    for ax in axes[:4]:
        ax.set_xlabel("t [s]")
    fig.suptitle("tall SUV, fishhook at 50 mph: uncontrolled, rsc and reactive")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return {name: run.summary(ref) for name, run in runs.items()}


def notes(table: pd.DataFrame) -> list[str]:
    """Facts read off the table, for the page's discussion."""
    thr = table[table["kind"] == "threshold"]
    both = thr.pivot_table(
        index=["vehicle", "maneuver", "bank_deg", "speed_factor", "seed"],
        columns="controller",
        values="intervention_start",
        aggfunc="first",
    )
    out = ["### Reading the figures", ""]
    if {"rsc", "reactive"} <= set(both.columns):
        sel = both.dropna(subset=["rsc", "reactive"])
        if len(sel):
            gap = (sel["reactive"] - sel["rsc"]).to_numpy()
            med = float(np.median(gap))
            share = float(np.mean(gap > 0))
            out += [
                f"- On the {len(sel)} lifting runs both controllers act on, the reactive baseline acts "
                f"{abs(med) * 1e3:.0f} ms {'after' if med > 0 else 'before'} `rsc` (median; range "
                f"{gap.min() * 1e3:.0f} to {gap.max() * 1e3:.0f} ms, `rsc` first in {share:.0%} of them).",
                "  Both brake the outer wheel of the turn in hand (the sample below); the LTR threshold",
                "  of 0.8 is reached on the first steer of most of these maneuvers, so the baseline is",
                "  not late by construction: it acts on any turn that loads the outer wheels that far,",
                "  the predictor only where a lift is coming.",
            ]
    for c in ("rsc", "reactive"):
        r = thr[(thr["controller"] == c) & thr["uncontrolled_rollover"].notna() & thr["rollover"].notna()]
        if len(r):
            cols = ["vehicle", "maneuver", "bank_deg", "speed_factor", "seed"]
            where = ", ".join(
                f"{v} {m} bank {b:g} deg x{f:g} seed {int(sd)}"
                for v, m, b, f, sd in r[cols].itertuples(index=False)
            )
            out.append(f"- `{c}` did not prevent: {where}.")
        else:
            out.append(f"- `{c}` prevented every rollover.")
    out += [
        "- The speed loss is large (the outer front brake at up to 2500 N m over one to two",
        "  seconds, and the engine cut): it is the price of a rollover prevented on maneuvers that",
        "  exceed the critical speed by up to 20 %. The path deviation is measured from the",
        "  *uncontrolled* path (the battery's maneuvers are open-loop steering programs; no",
        "  path-following driver steers back), so it includes the whole understeer of a braked",
        "  car over the rest of the 6-s run.",
        "",
    ]
    return out


def lead_stats(rows: pd.DataFrame) -> tuple[float, float, float, int]:
    """Median, smallest and largest time from the intervention to the uncontrolled two-wheel
    lift [s], and the count, over the runs that lift uncontrolled and see an intervention."""
    sel = rows[rows["intervention_start"].notna() & rows["uncontrolled_two_wheel_lift"].notna()]
    lead = (sel["uncontrolled_two_wheel_lift"] - sel["intervention_start"]).to_numpy(dtype=float)
    if not lead.size:
        return (float("nan"),) * 3 + (0,)
    return float(np.median(lead)), float(lead.min()), float(lead.max()), int(lead.size)


def seeds(table: pd.DataFrame, kind: str) -> str:
    return ", ".join(str(int(s)) for s in sorted(table.loc[table["kind"] == kind, "seed"].unique())) or "none"


def fmt(x, spec=".2f") -> str:
    return "-" if x is None or (isinstance(x, float) and np.isnan(x)) else format(x, spec)


def write(
    table: pd.DataFrame, battery: Battery, command: str, elapsed: float | None = None, workers: int = 1
) -> None:
    FIG.mkdir(parents=True, exist_ok=True)
    sample = sample_figure(FIG / "control_sample.png")
    sums = {c: control_summary(table, c) for c in ("rsc", "reactive")}
    brakes, pt = BrakeHydraulics(), Powertrain()
    lines = [
        "# Rollover prevention: roll stability control in closed loop",
        "",
        f"Generated by `{command}` (tools/docs/control_report.py); the numbers and the figure below",
        "come from that command.",
        "",
        "## What runs",
        "",
        "The closed loop (`rollover.control.run_closed_loop`) runs, sample by sample at the",
        "sensor rate (100 Hz), the truth (the 21-state full car), the sensor models of",
        "`rollover.sensors` (the same noise, bias, quantisation and dropouts a log of the run",
        "with the same seed carries: `rollover.control.SensorStream`), the monitor",
        "(`rollover.monitor.RolloverMonitor`, on the *nominal* vehicle) and a controller. The",
        "controller is handed the sensor sample and the monitor's status only, never the",
        "truth; its request (four brake torques, an engine torque cap) takes effect one sample",
        "later, through the actuators of `rollover.actuators`, which the loop steps every 2 ms:",
        "",
        f"- **brake hydraulics**, per wheel: a first-order build-up, time constant {brakes.lag * 1e3:.0f} ms,",
        f"  rate-limited to {brakes.rate / 1e3:.0f} kN m/s, at most {brakes.max_torque:.0f} N m. An ESC pump",
        "  builds some 100 bar in 200-300 ms from rest (pre-fill shortens it); at about 25 N m/bar",
        "  on a front disc that is 10 kN m/s, and the valves' and the caliper's own lag is tens",
        "  of milliseconds: an RSC brake is neither instantaneous nor slower than the roll mode",
        "  (a fishhook builds its roll in 0.3-0.5 s);",
        f"- **powertrain**: throttle -> engine torque ({pt.peak_torque:.0f} N m peak over a torque curve",
        f"  from idle to the red line, first-order lag {pt.lag * 1e3:.0f} ms: manifold filling and the",
        f"  torque path) -> a {len(pt.gears)}-speed box ({', '.join(f'{g:g}' for g in pt.gears)}), shifting up",
        f"  above {pt.upshift_speed:.0f} rpm and down below {pt.downshift_speed:.0f} rpm -> final drive {pt.final_drive:g},",
        f"  efficiency {pt.efficiency:g} -> the driven wheels of the vehicle's `drivetrain.driven_axle`",
        "  (front, rear or all; every bundled preset is front-driven, as the thesis). The",
        "  full-car model's 21 states are unchanged: the actuator states live in the loop.",
        "- **driver throttle**: the maneuver's drive table and, when the maneuver holds its",
        "  speed (`--hold-speed`), the full car's speed hold turned into a throttle. The driver's",
        "  own brake (the maneuver's brake table) acts on the wheels directly, as in open loop:",
        "  the hydraulics model the controller's path (the ESC pump), not the pedal's.",
        "- **path-following driver** (optional, `run_closed_loop(..., driver=)`; `rollover simulate",
        "  --maneuver double-lane-change --path-driver` gives it the ISO 3888-2 course and the",
        "  procedure's driver): it steers every 10 ms instead of the steering program, its speed",
        "  loop's torque demand goes through the throttle (positive) or the wheel brakes",
        "  (negative, as the pedal). The path deviation is then measured from its intended path.",
        "- The full-car model (`rollover.models.full_car`) is not edited: it reads the brake",
        "  torques and the total drive torque from the command vector (`rollover.command`:",
        "  `BRAKE`, `DRIVE_ACTIVE` / `DRIVE`, `DRIVE_LIMIT`), split over the driven axle and",
        "  capped at `drivetrain.max_drive_torque` as before; `THROTTLE`, `ENGINE_TORQUE` and",
        "  `GEAR` are new slots at the end, for the record.",
        "",
        "Controllers (`rollover.control.controllers`):",
        "",
        "- `rsc`: engages on a monitor warning, or a caution with a predicted two-wheel lift or",
        "  rollover within 1 s; brakes the outer front wheel (the side the estimated roll, 0.3 s",
        "  ahead, leans to) with 50-100 % of 2500 N m, rising with the predicted peak |LTR| from",
        "  0.8 to 1, the outer rear with 40 % of that, and cuts the engine torque to zero; lets go",
        "  after the prediction is clear (no alert, no lift within the horizon, peak |LTR| < 0.85)",
        "  for 0.3 s.",
        "- `reactive` (the baseline): the same actuation at full torque, engaged when the",
        "  monitor's estimate of the present |LTR| reaches 0.8, released below 0.6 for 0.3 s. No",
        "  prediction.",
        "",
        "## The battery",
        "",
        "The default battery's threshold runs with the model mismatch (truth drawn from",
        f"`rollover.mismatch`; seeds {seeds(table, 'threshold')}) and its normal-driving runs, with the",
        f"nominal and with the mismatched truth (seeds {seeds(table, 'normal')}). Each run is driven uncontrolled through the",
        "same actuators; the runs that lift two wheels uncontrolled, and every normal-driving",
        "run, are driven again with each controller. A tip-up: two wheels lift without a",
        "rollover.",
        "",
        *(
            [
                f"The battery's {table['index'].nunique()} runs took {elapsed / 60:.0f} min with {workers} worker"
                f"{'s' if workers > 1 else ''} on the shared two-core machine (the command above).",
                "",
            ]
            if elapsed is not None
            else []
        ),
        "| | rsc | reactive |",
        "|---|---|---|",
    ]
    rows = [
        ("rollover runs (uncontrolled)", "rollover_runs", "d"),
        ("rollovers prevented", "rollovers_prevented", "d"),
        ("rollovers prevented, rate", "rollovers_prevented_rate", ".3f"),
        ("tip-up runs (uncontrolled)", "tip_up_runs", "d"),
        ("tip-ups prevented, rate", "tip_ups_prevented_rate", ".3f"),
        ("two-wheel lifts prevented, rate (all lifting runs)", "lifts_prevented_rate", ".3f"),
        ("normal-driving runs", "normal_driving_runs", "d"),
        ("normal-driving runs with an intervention", "normal_driving_interventions", "d"),
        ("speed loss, median [km/h]", "median_speed_loss_kmh", ".1f"),
        ("speed loss, worst [km/h]", "worst_speed_loss_kmh", ".1f"),
        ("path deviation, median [m]", "median_path_deviation_m", ".2f"),
        ("path deviation, worst [m]", "worst_path_deviation_m", ".2f"),
    ]
    for label, key, spec in rows:
        lines.append(f"| {label} | {fmt(sums['rsc'][key], spec)} | {fmt(sums['reactive'][key], spec)} |")
    thr = table[table["kind"] == "threshold"]
    for man in sorted(thr["maneuver"].unique()):
        leads = {
            c: lead_stats(thr[(thr["controller"] == c) & (thr["maneuver"] == man)])
            for c in ("rsc", "reactive")
        }
        lines.append(
            f"| intervention ahead of the uncontrolled lift, {man}, median (range) [s] | "
            + " | ".join(
                f"{fmt(med)} ({fmt(lo)} to {fmt(hi)}; {n} run{'s' if n > 1 else ''})" if n else "-"
                for med, lo, hi, n in (leads["rsc"], leads["reactive"])
            )
            + " |"
        )
    lines += [
        "",
        "Speed loss: the largest shortfall of the controlled run's speed against the",
        "uncontrolled run's over the same time; path deviation: the largest distance of the",
        "controlled path from the uncontrolled one over the same time (runs with an",
        "intervention): the battery's maneuvers are open-loop steering programs, so the",
        "uncontrolled path is the reference. Where the path-following driver steers",
        "(`rollover simulate --maneuver double-lane-change --path-driver --controller rsc`, the",
        "driver of the ISO 3888-2 procedure) `path_deviation_m` is measured from the intended",
        "path instead (`path_reference` says which).",
        "",
    ]
    by = []
    for c in ("rsc", "reactive"):
        sel = table[(table["controller"] == c) & (table["kind"] == "threshold")]
        sel = sel[sel["uncontrolled_rollover"].notna()]
        for (veh, man), g in sel.groupby(["vehicle", "maneuver"]):
            by.append(f"| {c} | {veh} | {man} | {len(g)} | {int(g['rollover'].isna().sum())} |")
    lines += notes(table)
    lines += [
        "Rollover runs by vehicle and maneuver:",
        "",
        "| controller | vehicle | maneuver | rollover runs | prevented |",
        "|---|---|---|---|---|",
        *by,
        "",
    ]
    lines += [
        "## The bundled sample",
        "",
        "The sample of `tools/docs/make_sample_log.py` (tall SUV, fishhook, 50 mph), uncontrolled,",
        "with `rsc` and with `reactive`:",
        "",
        "![controlled against uncontrolled](figures/control_sample.png)",
        "",
        "| controller | rollover [s] | two-wheel lift [s] | intervention [s] | max brake [N m] | speed loss [km/h] | path deviation [m] |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, s in sample.items():
        lines.append(
            f"| {name} | {fmt(s['rollover_s'])} | {fmt(s['two_wheel_lift_s'])} | {fmt(s['intervention_start_s'])}"
            f" | {fmt(s['max_brake_torque_nm'], '.0f')} | {fmt(s['speed_loss_kmh'], '.1f')} | {fmt(s['path_deviation_m'])} |"
        )
    lines += [
        "",
        "The same with the CLI: `rollover simulate --vehicle tall_suv --maneuver fishhook --speed 80",
        "--controller rsc --json` (`--monitor-vehicle V` runs the monitor and the controller on",
        "another vehicle).",
        "",
    ]
    DOC.write_text("\n".join(lines), encoding="utf-8")
    print(json.dumps(sums, indent=2))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--seeds", type=int, nargs="*", default=None)
    ap.add_argument("--normal-seeds", type=int, nargs="*", default=None)
    ap.add_argument("--out", default="build/control")
    ap.add_argument("--from", dest="source", nargs="*", default=None, help="finished control_runs.csv files")
    ap.add_argument("--threshold-only", action="store_true")
    ap.add_argument("--resume", action="store_true", help="keep the finished runs of OUT/runs")
    ap.add_argument("--made-by", default=None, help="with --from: the commands that wrote the tables")
    args = ap.parse_args(argv)
    t0 = time.time()
    elapsed = None
    battery = Battery()
    if args.seeds:
        battery = Battery(seeds=tuple(args.seeds), normal_seeds=battery.normal_seeds)
    if args.normal_seeds:
        battery = Battery(seeds=battery.seeds, normal_seeds=tuple(args.normal_seeds))
    if args.source:
        table = pd.concat([pd.read_csv(f) for f in args.source], ignore_index=True)
        table = table.drop_duplicates(
            ["vehicle", "maneuver", "bank_deg", "speed_factor", "seed", "mismatched", "kind", "controller"]
        )
    else:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        runs_dir = out / "runs"  # each run's rows as it finishes (rollover.engine.run_many)
        if runs_dir.exists() and not args.resume:
            shutil.rmtree(runs_dir)
        table = run_control_battery(
            battery,
            ("rsc", "reactive"),
            mismatched_only=("threshold",),
            kinds=("threshold",) if args.threshold_only else ("threshold", "normal"),
            workers=args.workers,
            progress=lambda m, d, n: print(m, file=sys.stderr, flush=True),
            resume_dir=runs_dir,
        )
        table.to_csv(out / "control_runs.csv", index=False)
        elapsed = time.time() - t0
    cmd = f"python tools/docs/control_report.py --seeds {' '.join(map(str, battery.seeds))}"
    cmd += f" --normal-seeds {' '.join(map(str, battery.normal_seeds))}"
    if args.threshold_only:
        cmd += " --threshold-only"
    cmd += f" --workers {args.workers}"
    if args.source:
        cmd = "python tools/docs/control_report.py --from " + " ".join(args.source)
        if args.made_by:
            cmd += f"` on the tables of `{args.made_by}"
    write(table, battery, cmd, elapsed, args.workers)
    print(f"control_report: {time.time() - t0:.0f} s in all", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
