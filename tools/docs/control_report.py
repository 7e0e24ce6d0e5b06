"""Write docs/control.md: roll stability control against the reactive baseline, ESC and ESC
beside roll stability control on the default battery's runs with model mismatch, FMVSS 126 with
and without ESC, and the bundled sample controlled against uncontrolled.

    python tools/docs/control_report.py --seeds 1 2 3 4 --normal-seeds 1 2 --workers 1
                                              # the page as committed: the threshold runs with
                                              # the mismatched truth on seeds 1-4, every
                                              # normal-driving run (seeds 1 and 2, nominal and
                                              # mismatched truth: the default battery's 88)
    python tools/docs/control_report.py --from DIR/control_runs.csv   # the page from a finished run

The battery's table goes to DIR/control_runs.csv (``--out DIR``, default build/control), the
FMVSS 126 runs (every preset and CommonRoad's vehicles 1-3 as imported, with the controllers
none, esc and esc+rsc) to DIR/fmvss126.json, which ``--from`` reuses when it lies beside the
first table; the figure docs/figures/control_sample.png is drawn by the same command
(``sample_figure``).
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import stamp  # tools/docs/stamp.py: the page's and the figures' command and commit

from rollover.control import EscSettings, run_closed_loop  # noqa: E402
from rollover.evaluation import Battery, control_summary, run_control_battery  # noqa: E402
from rollover.evaluation.control import SPIN_OUT_MIN_SPEED, SPIN_OUT_SLIP  # noqa: E402
from rollover.physics.actuators import BrakeHydraulics, Powertrain  # noqa: E402
from rollover.standards import fmvss126  # noqa: E402
from rollover.standards.procedures import build  # noqa: E402
from rollover.units import DEG, KMH  # noqa: E402
from rollover.vehicle.importer import from_commonroad  # noqa: E402
from rollover.vehicle.record import load_vehicle, preset_names  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "control.md"
FIG = ROOT / "docs" / "figures"
# the bundled sample (tools/docs/make_sample_log.py): tall SUV, fishhook, 50 mph
SAMPLE = {"vehicle": "tall_suv", "maneuver": "fishhook", "speed_mph": 50.0, "duration": 6.0, "seed": 1}
# the controllers of the battery; "none" is the uncontrolled run every row carries
CONTROLLERS = ("rsc", "reactive", "esc", "esc+rsc")
FMVSS_CONTROLLERS = ("none", "esc", "esc+rsc")


def fmvss_vehicles() -> list:
    """Every preset and CommonRoad's vehicles 1-3 as ``rollover vehicle import`` maps them."""
    from importlib import resources

    cars = [load_vehicle(n) for n in preset_names()]
    folder = resources.files("vehiclemodels") / "parameters"
    for n in (1, 2, 3):
        cars.append(
            from_commonroad(folder / f"parameters_vehicle{n}.yaml", name=f"commonroad_vehicle{n}").vehicle
        )
    return cars


def fmvss_table(workers: int, save: Path | None = None) -> list[dict]:
    """FMVSS 126 of every vehicle with each of ``FMVSS_CONTROLLERS`` (three reference runs a side).

    A combination that fails with an exception is a row with its ``error`` (the monitor's EKF
    diverges on the unphysical ``thesis_as_printed``: the page says so); with ``save`` the rows
    so far are written there after each combination."""
    from rollover.standards.tasks import engine_runner

    runner = engine_runner(workers)
    rows = []
    for car in fmvss_vehicles():
        for controller in FMVSS_CONTROLLERS:
            t0 = time.time()
            try:
                result = fmvss126.run(car, runner=runner, controller=controller)
            except Exception as exc:  # a report tool: the failure is a finding, written down
                rows.append(
                    {"vehicle": car.name, "controller": controller, "error": f"{type(exc).__name__}: {exc}"}
                )
                print(f"fmvss126 {car.name} {controller}: {rows[-1]['error']}", file=sys.stderr, flush=True)
                continue
            doc = result.as_dict()
            measured = [
                r for r in doc["runs"] if r["yaw_ratio_1s"] is not None and r["yaw_ratio_1_75s"] is not None
            ]
            disp = [
                r
                for r in doc["runs"]
                if r["displacement_applies"] and r["lateral_displacement_m"] is not None
            ]
            rows.append(
                {
                    "vehicle": car.name,
                    "controller": controller,
                    "pass": doc["pass"],
                    "applicable": doc["applicable"],
                    "runs": len(doc["runs"]),
                    "failed": sum(not r["pass"] for r in doc["runs"]),
                    "rolled_over": sum("rolled over" in r["reason"] for r in doc["runs"]),
                    "lifted": sum(r["two_wheel_lift_s"] is not None for r in doc["runs"]),
                    "reference_angle_deg": doc["reference_angle_deg"],
                    "worst_ratio_1s": max((r["yaw_ratio_1s"] for r in measured), default=None),
                    "worst_ratio_1_75s": max((r["yaw_ratio_1_75s"] for r in measured), default=None),
                    "least_displacement_m": min((r["lateral_displacement_m"] for r in disp), default=None),
                    "verdict": doc["verdict"],
                    "seconds": time.time() - t0,
                }
            )
            print(f"fmvss126 {car.name} {controller}: {doc['verdict'][:100]}", file=sys.stderr, flush=True)
            if save is not None:
                save.parent.mkdir(parents=True, exist_ok=True)
                save.write_text(json.dumps(rows, indent=1), encoding="utf-8")
    if save is not None:
        save.write_text(json.dumps(rows, indent=1), encoding="utf-8")
    return rows


def sample_figure(path: Path) -> dict:
    car = load_vehicle(SAMPLE["vehicle"])
    speed = SAMPLE["speed_mph"] * 0.44704
    man = build(SAMPLE["maneuver"], car, speed)
    runs = {
        name: run_closed_loop(
            car, man, speed, controller=name, duration=SAMPLE["duration"], seed=SAMPLE["seed"]
        )
        for name in ("none", *CONTROLLERS)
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
    fig.suptitle("tall SUV, fishhook at 50 mph: uncontrolled and with " + ", ".join(CONTROLLERS))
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
    for c in [c for c in CONTROLLERS if c in set(thr["controller"])]:
        r = thr[(thr["controller"] == c) & thr["uncontrolled_rollover"].notna() & thr["rollover"].notna()]
        if len(r) > 6:
            total = int(thr[(thr["controller"] == c) & thr["uncontrolled_rollover"].notna()].shape[0])
            out.append(
                f"- `{c}` did not prevent {len(r)} of {total} rollovers (by vehicle and maneuver below)."
            )
        elif len(r):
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


def _ratio(x) -> str:
    return "-" if x is None else f"{round(100 * x)} %"


def esc_section(table: pd.DataFrame, sums: dict, present: list[str], fmvss: list[dict] | None) -> list[str]:
    """The ESC section: what it does, its defaults, FMVSS 126 with and without it, the battery."""
    e = EscSettings()
    out = [
        "## ESC: electronic stability control beside roll stability control",
        "",
        "`esc` (`rollover.control.esc.Esc`, settings `rollover.control.EscSettings`, loadable from",
        "the `[esc]` table of a TOML file with `EscSettings.from_toml`) sees the sensor readings only:",
        "the wheel-speed mean, the lateral acceleration, the yaw rate, the handwheel and the",
        "suspension (and the monitor's roll and bank estimates when a monitor runs, in `esc+rsc`).",
        "Every default below is argued in `EscSettings`'s docstring, from first principles and the",
        "project's sensor and actuator defaults; no production ESC's calibration was at hand to cite",
        "(the search tool was not available to this work), so none is claimed. The thresholds were",
        "checked on hard but safe driving of our own, never on the battery: `python",
        "tools/analysis/esc_normal_check.py` (lane changes, slaloms and braked curves at levels and",
        "speeds the battery does not have, nominal and mismatched truths on seeds 51-54: no",
        "intervention in 90 runs).",
        "",
        "- **Reference yaw rate**: the steady state of the linear bicycle model of the vehicle the",
        "  ESC is given (the nominal one; `rollover.control.BicycleModel`, the axles' cornering",
        "  stiffnesses at the static loads), r_ss = v delta / (L + K v^2), delta the handwheel over",
        "  the steering ratio and K = (m / L) (b / C_f - a / C_r) the understeer gradient; bounded",
        f"  by the grip, |r_ss| <= mu g / v with mu = max({e.nominal_friction:g}, peak |a_y| / g): a dry",
        "  road's friction until the car shows more (the peak of the low-passed lateral",
        f"  acceleration, decaying over {e.grip_memory:g} s). The reference follows r_ss through a",
        "  first-order lag of the bicycle model's own low-frequency delay at the speed",
        "  (0.12-0.16 s at 70-80 km/h on the presets).",
        "- **Speed**: the wheel-speed mean, or where that is lower in a turn (a locked wheel: the",
        "  truth has no ABS, and an inner rear braked in a curve locks), the kinematic a_y / r,",
        "  never above the last estimate.",
        "- **Side slip**: dv_y/dt = a_y - g sin(phi) - r v (phi the monitor's roll and bank, or",
        "  the suspension's roll without a monitor), pulled toward the bicycle model's v beta_b",
        f"  (beta_b = b r / v - m a a_y / (L C_r)) with a {e.side_slip_leak:g} s time constant, which",
        "  bounds the drift from the sensors' biases to about 1.3 deg.",
        f"- **Engaging**: the yaw-rate error beyond {math.degrees(e.yaw_rate_threshold):g} deg/s +",
        f"  {e.yaw_rate_threshold_share:g} |r_ref| + {e.delay_uncertainty * 1e3:.0f} ms x |dr_ref/dt|, or the side slip",
        f"  {math.degrees(e.side_slip_limit):g} deg beyond the bicycle model's; an error in the sense of",
        "  the rotation (the car yaws faster than asked) only while the slip grows in the spin's",
        f"  sense faster than {math.degrees(e.slip_rate_gate):g} deg/s or beyond {e.ungated_error_factor:g} bands (a car",
        "  braked in a curve tightens its line on a stable slip). Released below",
        f"  {e.exit_fraction:g} of the band; nothing below {e.speed_floor / KMH:g} km/h.",
        f"- **Yaw moment**: M = -(I_z / {e.response_time:g} s) (e_x + {e.derivative_time * 1e3:.0f} ms de/dt - s / {e.side_slip_time:g} s),",
        "  e_x the error beyond the exit band, s the slip beyond its limit.",
        "- **One wheel**: oversteer (|r| > |r_ref| same sign, a yaw rate against the reference,",
        "  or the slip over its limit) brakes the outer front wheel; understeer (|r| < |r_ref|)",
        "  the inner rear (the side of the turn's centre). T = |M| r_wheel / (track / 2), at most",
        f"  {e.max_torque:.0f} N m and at most what the tire can take, mu F_z r_wheel (F_z the static",
        "  load plus the lateral transfer the measured a_y gives). In oversteer the engine torque is",
        f"  capped at {e.engine_limit:.0f} N m.",
        "",
        "`esc+rsc` (`rollover.control.RollBeforeYaw`) steps both every sample and makes one",
        "request (`rollover.control.arbitrate`): while `rsc` acts or the monitor's alert stands",
        "(a predicted lift), every wheel `rsc` brakes gets `rsc`'s torque and `esc` keeps a wheel",
        "only on the outer side (the side `rsc` brakes, else the one opposite the predicted lift,",
        "else the one the estimated roll leans to): its brake there lowers the yaw rate and the",
        "lateral acceleration with it; its inner-side brake (an understeer correction) is dropped.",
        "Otherwise `esc`'s request is the request. The engine cap is the lower of the two. So no",
        "wheel gets two torques: each is one controller's request for it, or zero",
        "(tests/test_esc.py checks it on random requests).",
        "",
        "On the command line (`--controller` of `simulate`, `evaluate` and `test fmvss126`):",
        "",
        "```bash",
        "rollover simulate --vehicle thesis --maneuver sine-with-dwell --amplitude 100 --speed 80 --controller esc --json",
        "rollover test fmvss126 --vehicle tall_suv --controller esc+rsc --out fmvss_esc/",
        "```",
        "",
    ]
    if fmvss:
        out += [
            "### FMVSS 126 with and without ESC",
            "",
            "`rollover test fmvss126 --vehicle V --controller esc` runs the regulation's ladder (A",
            "from three slowly-increasing-steer runs a side; 1.5 A in 0.5 A steps to max(6.5 A, 270",
            "deg), left and right first) in closed loop with the controller, the throttle released;",
            "the yaw rates of the ratios (1.0 and 1.75 s after the completion of steer, against the",
            "first peak after the reversal) are the truth's, the test's instrumentation, and the",
            "lateral displacement is the CG's at 1.07 s after the beginning of steer. With `none` the",
            "runs are the bare vehicle's, open loop, as before: FMVSS 126 tests an ESC, so the verdict",
            "there is *not applicable* and the figures describe the bare car. The CommonRoad vehicles",
            "are `rollover vehicle import parameters_vehicleN.yaml --from commonroad` of the installed",
            "`commonroad-vehicle-models`. *Two-wheel lift* counts the runs whose truth reaches |LTR| = 1",
            "at any moment (both tires of a side unloaded, no height criterion): the regulation does",
            "not judge it, the sine with dwell's top amplitudes reach it on most vehicles.",
            "",
            "| vehicle | controller | verdict | runs outside the limits | rolled over | two-wheel lift | worst ratio at COS+1 s | at COS+1.75 s | least displacement [m] |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for r in fmvss:
            if "error" in r:
                out.append(
                    f"| {r['vehicle']} | {r['controller']} | did not run: {r['error']} | - | - | - | - | - | - |"
                )
                continue
            verdict = ("pass" if r["pass"] else "fail") if r["applicable"] else "n/a (no ESC)"
            out.append(
                f"| {r['vehicle']} | {r['controller']} | {verdict} | {r['failed']} of {r['runs']} | "
                f"{r['rolled_over']} | {r['lifted']} | {_ratio(r['worst_ratio_1s'])} | "
                f"{_ratio(r['worst_ratio_1_75s'])} | {fmt(r['least_displacement_m'])} |"
            )
        out += ["", *fmvss_notes(fmvss), ""]
    out += battery_comparison(sums, present)
    out += esc_battery_notes(table, present)
    return out


def esc_battery_notes(table: pd.DataFrame, present: list[str]) -> list[str]:
    """Facts of the battery about ESC, read off the table."""
    thr = table[table["kind"] == "threshold"]
    out = ["Reading the comparison:", ""]
    if "esc" in present:
        e = thr[(thr["controller"] == "esc") & thr["uncontrolled_rollover"].notna()]
        by = ", ".join(
            f"{v} {m} {int(g['rollover'].isna().sum())} of {len(g)}"
            for (v, m), g in e.groupby(["vehicle", "maneuver"])
        )
        out.append(
            f"- `esc` alone prevents {int(e['rollover'].isna().sum())} of {len(e)} rollovers ({by}): it brakes the"
        )
        out += [
            "  outer front of an oversteer, which lowers the yaw rate and the lateral acceleration with",
            "  it, but it acts on the yaw rate and the slip, not on the roll, and holds back where the",
            "  car follows the steer; its speed loss is the smallest for that.",
        ]
    if {"rsc", "esc+rsc"} <= set(present):
        piv = thr.pivot_table(
            index=["vehicle", "maneuver", "bank_deg", "speed_factor", "seed"],
            columns="controller",
            values="intervention_start",
            aggfunc="first",
        ).dropna(subset=["rsc", "esc+rsc"])
        if len(piv):
            gap = (piv["esc+rsc"] - piv["rsc"]).to_numpy()
            out += [
                f"- In `esc+rsc` the ESC acts before the roll controller in {np.mean(gap < -1e-9):.0%} of the",
                f"  {len(piv)} lifting runs (up to {abs(min(gap.min(), 0.0)):.2f} s earlier); once the monitor's alert",
                "  stands, roll comes first and the brakes are `rsc`'s, so the figures are `rsc`'s to within",
                "  the ESC's early share.",
            ]
    ref = thr[thr["controller"] == (present[0] if present else "rsc")]
    if "uncontrolled_spin_out" in ref:
        rolled = ref[ref["uncontrolled_rollover"].notna()]
        tipped = ref[ref["uncontrolled_rollover"].isna()]
        out += [
            f"- Uncontrolled, {int(rolled['uncontrolled_spin_out'].sum())} of the {len(rolled)} rollover runs and "
            f"{int(tipped['uncontrolled_spin_out'].sum())} of the {len(tipped)} tip-ups",
            "  spin out as well: a car on two wheels slides. "
            + (
                "No controlled run spins out"
                if not table.loc[table["controller"] != "none", "spin_out"].fillna(False).astype(bool).any()
                else "Some controlled runs spin out (the table)"
            )
            + "; the largest controlled side slip is "
            + ", ".join(
                f"{thr.loc[thr['controller'] == c, 'peak_side_slip_deg'].max():.1f} deg (`{c}`)"
                for c in present
                if "peak_side_slip_deg" in thr
            )
            + ".",
        ]
    normal = table[table["kind"] == "normal"]
    if len(normal) and "uncontrolled_peak_side_slip_deg" in normal:
        out.append(
            f"- Normal driving stays below {normal['uncontrolled_peak_side_slip_deg'].max():.1f} deg of side slip, and no"
            " controller acts in it."
            if not normal.loc[normal["controller"] != "none", "intervention_start"].notna().any()
            else f"- Normal driving stays below {normal['uncontrolled_peak_side_slip_deg'].max():.1f} deg of side slip."
        )
    out.append("")
    return out


def fmvss_notes(fmvss: list[dict]) -> list[str]:
    """The FMVSS 126 table read off: which vehicles pass with which controller."""
    by = {(r["vehicle"], r["controller"]): r for r in fmvss}
    vehicles = list(dict.fromkeys(r["vehicle"] for r in fmvss))
    passing = [v for v in vehicles if by.get((v, "esc"), {}).get("pass")]
    failing = [v for v in vehicles if (v, "esc") in by and not by[(v, "esc")].get("pass", True)]
    out = [f"- With `esc`: {len(passing)} of {len(vehicles)} pass ({', '.join(passing) or 'none'})."]
    for v in failing:
        r, both = by[(v, "esc")], by.get((v, "esc+rsc"))
        why = f"{r['failed']} of {r['runs']} runs outside the limits"
        if r["lifted"]:
            why += f", {r['lifted']} runs lift two wheels"
        if r["rolled_over"]:
            why += f", {r['rolled_over']} roll over"
        tail = ""
        if both is not None and "error" not in both:
            tail = (
                "; with `esc+rsc` it passes"
                if both["pass"]
                else f"; with `esc+rsc` still {both['failed']} of {both['runs']} outside ({both['rolled_over']} roll over)"
            )
        out.append(f"- `{v}` fails with `esc`: {why}{tail}.")
    for r in fmvss:
        if "error" in r:
            out.append(
                f"- `{r['vehicle']}` with `{r['controller']}` did not run: {r['error']} (the monitor's EKF, which"
                " `esc+rsc` runs and `esc` does not, diverges on this preset's unphysical tire and"
                " spring; `rsc` does the same on it: a monitor defect, not the controller's)."
                if r["vehicle"] == "thesis_as_printed" and "LinAlgError" in r["error"]
                else f"- `{r['vehicle']}` with `{r['controller']}` did not run: {r['error']}."
            )
    out += [
        "- A run that lifts two wheels in the dwell is a roll event before it is a yaw event: on",
        "  two wheels the car's yaw is no longer the bicycle model's, and one braked wheel cannot",
        "  bring it back; the roll controller acts on the predicted lift before it comes.",
    ]
    return out


def battery_comparison(sums: dict, present: list[str]) -> list[str]:
    """none / rsc / esc / esc+rsc on the battery and the pre-registered decision."""
    cols = ["none", *[c for c in ("rsc", "esc", "esc+rsc") if c in present]]
    rows = [
        ("rollover runs (uncontrolled)", "rollover_runs", "d"),
        ("rollovers prevented", "rollovers_prevented", "d"),
        ("tip-ups prevented, rate", "tip_ups_prevented_rate", ".3f"),
        ("spin-outs", "spin_outs", "d"),
        ("normal-driving runs with an intervention", "normal_driving_interventions", "d"),
        ("threshold runs with an intervention", "threshold_interventions", "d"),
        ("speed loss, median [km/h]", "median_speed_loss_kmh", ".1f"),
        ("path deviation, median [m]", "median_path_deviation_m", ".2f"),
    ]
    out = [
        "### The battery: none, rsc, esc and esc+rsc",
        "",
        "The battery above, the same runs. A spin-out (pre-registered, docs/batteries/preregistration.md):",
        f"the truth's |side slip| beyond {math.degrees(SPIN_OUT_SLIP):g} deg while faster than {SPIN_OUT_MIN_SPEED / KMH:g} km/h; `none` counts",
        "the uncontrolled runs the controllers act on (the lifting threshold runs and normal driving).",
        "",
        "| | " + " | ".join(cols) + " |",
        "|---|" + "---|" * len(cols),
    ]
    for label, key, spec in rows:
        out.append(f"| {label} | " + " | ".join(fmt(sums[c].get(key), spec) for c in cols) + " |")
    out.append("")
    if {"rsc", "esc+rsc"} <= set(present):
        both, rsc = sums["esc+rsc"], sums["rsc"]
        loss_b, loss_r = both["median_speed_loss_kmh"], rsc["median_speed_loss_kmh"]
        checks = [
            (
                f"rollovers prevented {both['rollovers_prevented']} >= `rsc`'s {rsc['rollovers_prevented']}",
                both["rollovers_prevented"] >= rsc["rollovers_prevented"],
            ),
            (f"spin-outs {both['spin_outs']} = 0", both["spin_outs"] == 0),
            (
                f"normal-driving interventions {both['normal_driving_interventions']} = 0",
                both["normal_driving_interventions"] == 0,
            ),
            (
                f"median speed loss {fmt(loss_b, '.1f')} km/h <= 1.10 x `rsc`'s {fmt(loss_r, '.1f')} km/h",
                loss_b is not None and loss_r is not None and loss_b <= 1.10 * loss_r,
            ),
        ]
        met = all(ok for _, ok in checks)
        out += [
            "The pre-registered targets for `esc+rsc` (docs/batteries/preregistration.md):",
            "",
            *(f"- {text}: {'met' if ok else '**missed**'}" for text, ok in checks),
            "",
            f"All four met: {'yes' if met else 'no'}.",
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
    table: pd.DataFrame,
    battery: Battery,
    command: str,
    elapsed: float | None = None,
    workers: int = 1,
    fmvss: list[dict] | None = None,
) -> None:
    FIG.mkdir(parents=True, exist_ok=True)
    sample = sample_figure(FIG / "control_sample.png")
    present = [c for c in CONTROLLERS if c in set(table["controller"])]
    sums = {c: control_summary(table, c) for c in ("none", *present)}
    page = render(table, command, sample, sums, present, elapsed, workers, fmvss)
    DOC.write_text(stamp.add_stamp(page, stamp.invocation()), encoding="utf-8")
    print(json.dumps(sums, indent=2))


def render(
    table: pd.DataFrame,
    command: str,
    sample: dict,
    sums: dict,
    present: list[str],
    elapsed: float | None = None,
    workers: int = 1,
    fmvss: list[dict] | None = None,
) -> str:
    """The page (without its stamp): the battery's table, the command that wrote it, the
    sample's summaries (:func:`sample_figure`), the controllers' summaries and the controllers
    present, the battery's minutes and workers, and the FMVSS 126 rows (:func:`fmvss_table`)."""
    brakes, pt = BrakeHydraulics(), Powertrain()
    lines = [
        "# Rollover prevention: roll and electronic stability control in closed loop",
        "",
        f"Generated by `{command}` (tools/docs/control_report.py); the numbers and the figure below",
        "come from that command.",
        "",
        "## What runs",
        "",
        "The closed loop (`rollover.control.run_closed_loop`) runs, sample by sample at the",
        "sensor rate (100 Hz), the truth (the 21-state full car), the sensor models of",
        "`rollover.physics.sensors` (the same noise, bias, quantisation and dropouts a log of the run",
        "with the same seed carries: `rollover.control.SensorStream`), the monitor",
        "(`rollover.monitor.RolloverMonitor`, on the *nominal* vehicle) and a controller. The",
        "controller is handed the sensor sample and the monitor's status only, never the",
        "truth; its request (four brake torques, an engine torque cap) takes effect one sample",
        "later, through the actuators of `rollover.physics.actuators`, which the loop steps every 2 ms:",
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
        "  torques and the total drive torque from the command vector (`rollover.physics.command`:",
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
        "- `esc`: electronic stability control on the yaw rate and the side slip, one wheel",
        "  braked (below, *ESC*). It reads no monitor: the closed loop runs none for it.",
        "- `esc+rsc`: both, arbitrated wheel by wheel, roll before yaw (below).",
        "",
        "## The battery",
        "",
        "The default battery's threshold runs with the model mismatch (truth drawn from",
        f"`rollover.physics.mismatch`; seeds {seeds(table, 'threshold')}) and its normal-driving runs, with the",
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
        "| | " + " | ".join(present) + " |",
        "|---|" + "---|" * len(present),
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
    rows += [
        ("spin-outs (controlled runs)", "spin_outs", "d"),
        ("spin-outs of the same runs uncontrolled", "uncontrolled_spin_outs", "d"),
        ("threshold runs with an intervention", "threshold_interventions", "d"),
    ]
    for label, key, spec in rows:
        lines.append(f"| {label} | " + " | ".join(fmt(sums[c][key], spec) for c in present) + " |")
    thr = table[table["kind"] == "threshold"]
    for man in sorted(thr["maneuver"].unique()):
        leads = {c: lead_stats(thr[(thr["controller"] == c) & (thr["maneuver"] == man)]) for c in present}
        lines.append(
            f"| intervention ahead of the uncontrolled lift, {man}, median (range) [s] | "
            + " | ".join(
                f"{fmt(med)} ({fmt(lo)} to {fmt(hi)}; {n} run{'s' if n > 1 else ''})" if n else "-"
                for med, lo, hi, n in (leads[c] for c in present)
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
    for c in present:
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
        "and with each controller:",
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
    lines += esc_section(table, sums, present, fmvss)
    return "\n".join(lines)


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
    ap.add_argument(
        "--took-min", type=float, default=None, help="with --from: the minutes the battery of --made-by took"
    )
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
        runs_dir = out / "runs"  # each run's rows as it finishes (rollover.runtime.engine.run_many)
        if runs_dir.exists() and not args.resume:
            shutil.rmtree(runs_dir)
        table = run_control_battery(
            battery,
            CONTROLLERS,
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
    fmvss_file = (Path(args.source[0]).parent if args.source else Path(args.out)) / "fmvss126.json"
    if args.source and fmvss_file.exists():
        fmvss = json.loads(fmvss_file.read_text(encoding="utf-8"))
    else:
        fmvss = fmvss_table(args.workers, save=fmvss_file)
    if args.source and args.took_min is not None:
        elapsed = 60.0 * args.took_min
    write(table, battery, cmd, elapsed, args.workers, fmvss)
    print(f"control_report: {time.time() - t0:.0f} s in all", file=sys.stderr)
    return 0


if __name__ == "__main__":
    with stamp.stamped_figures(stamp.invocation()):
        raise SystemExit(main())
