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
import templates  # tools/docs/templates.py: the page's prose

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


def notes(table: pd.DataFrame) -> str:
    """Facts read off the table, for the page's discussion (the block ends with a blank line)."""
    thr = table[table["kind"] == "threshold"]
    both = thr.pivot_table(
        index=["vehicle", "maneuver", "bank_deg", "speed_factor", "seed"],
        columns="controller",
        values="intervention_start",
        aggfunc="first",
    )
    gap_note = ""
    if {"rsc", "reactive"} <= set(both.columns):
        sel = both.dropna(subset=["rsc", "reactive"])
        if len(sel):
            gap = (sel["reactive"] - sel["rsc"]).to_numpy()
            med = float(np.median(gap))
            share = float(np.mean(gap > 0))
            gap_note = (
                templates.fill(
                    "control/notes_gap",
                    runs=len(sel),
                    gap=f"{abs(med) * 1e3:.0f}",
                    order="after" if med > 0 else "before",
                    low=f"{gap.min() * 1e3:.0f}",
                    high=f"{gap.max() * 1e3:.0f}",
                    share=f"{share:.0%}",
                )
                + "\n"
            )
    bullets = []
    for c in [c for c in CONTROLLERS if c in set(thr["controller"])]:
        r = thr[(thr["controller"] == c) & thr["uncontrolled_rollover"].notna() & thr["rollover"].notna()]
        if len(r) > 6:
            total = int(thr[(thr["controller"] == c) & thr["uncontrolled_rollover"].notna()].shape[0])
            bullets.append(
                templates.fill("control/not_prevented_many", controller=c, failed=len(r), rollovers=total)
            )
        elif len(r):
            cols = ["vehicle", "maneuver", "bank_deg", "speed_factor", "seed"]
            where = ", ".join(
                f"{v} {m} bank {b:g} deg x{f:g} seed {int(sd)}"
                for v, m, b, f, sd in r[cols].itertuples(index=False)
            )
            bullets.append(templates.fill("control/not_prevented", controller=c, runs=where))
        else:
            bullets.append(templates.fill("control/prevented_all", controller=c))
    text = templates.fill("control/notes", gap=gap_note, controllers="".join(b + "\n" for b in bullets))
    return text + "\n\n"


def _ratio(x) -> str:
    return "-" if x is None else f"{round(100 * x)} %"


def esc_section(table: pd.DataFrame, sums: dict, present: list[str], fmvss: list[dict] | None) -> str:
    """The ESC section: what it does, its defaults, FMVSS 126 with and without it, the battery."""
    e = EscSettings()
    fmvss_block = ""
    if fmvss:
        rows = []
        for r in fmvss:
            if "error" in r:
                rows.append(
                    f"| {r['vehicle']} | {r['controller']} | did not run: {r['error']} | - | - | - | - | - | - |"
                )
                continue
            verdict = ("pass" if r["pass"] else "fail") if r["applicable"] else "n/a (no ESC)"
            rows.append(
                f"| {r['vehicle']} | {r['controller']} | {verdict} | {r['failed']} of {r['runs']} | "
                f"{r['rolled_over']} | {r['lifted']} | {_ratio(r['worst_ratio_1s'])} | "
                f"{_ratio(r['worst_ratio_1_75s'])} | {fmt(r['least_displacement_m'])} |"
            )
        fmvss_block = (
            templates.fill("control/fmvss", rows="\n".join(rows), notes="\n".join(fmvss_notes(fmvss)))
            + "\n\n"
        )
    return templates.fill(
        "control/esc",
        nominal_friction=f"{e.nominal_friction:g}",
        grip_memory=f"{e.grip_memory:g}",
        side_slip_leak=f"{e.side_slip_leak:g}",
        yaw_rate_threshold=f"{math.degrees(e.yaw_rate_threshold):g}",
        yaw_rate_share=f"{e.yaw_rate_threshold_share:g}",
        delay_uncertainty=f"{e.delay_uncertainty * 1e3:.0f}",
        side_slip_limit=f"{math.degrees(e.side_slip_limit):g}",
        slip_rate_gate=f"{math.degrees(e.slip_rate_gate):g}",
        ungated_error_factor=f"{e.ungated_error_factor:g}",
        exit_fraction=f"{e.exit_fraction:g}",
        speed_floor=f"{e.speed_floor / KMH:g}",
        response_time=f"{e.response_time:g}",
        derivative_time=f"{e.derivative_time * 1e3:.0f}",
        side_slip_time=f"{e.side_slip_time:g}",
        max_torque=f"{e.max_torque:.0f}",
        engine_limit=f"{e.engine_limit:.0f}",
        fmvss=fmvss_block,
        comparison=battery_comparison(sums, present),
        battery_notes=esc_battery_notes(table, present),
    )


def esc_battery_notes(table: pd.DataFrame, present: list[str]) -> str:
    """Facts of the battery about ESC, read off the table."""
    thr = table[table["kind"] == "threshold"]
    esc_note = first = spin = quiet = ""
    if "esc" in present:
        e = thr[(thr["controller"] == "esc") & thr["uncontrolled_rollover"].notna()]
        by = ", ".join(
            f"{v} {m} {int(g['rollover'].isna().sum())} of {len(g)}"
            for (v, m), g in e.groupby(["vehicle", "maneuver"])
        )
        esc_note = (
            templates.fill(
                "control/notes_esc", prevented=int(e["rollover"].isna().sum()), rollovers=len(e), by=by
            )
            + "\n"
        )
    if {"rsc", "esc+rsc"} <= set(present):
        piv = thr.pivot_table(
            index=["vehicle", "maneuver", "bank_deg", "speed_factor", "seed"],
            columns="controller",
            values="intervention_start",
            aggfunc="first",
        ).dropna(subset=["rsc", "esc+rsc"])
        if len(piv):
            gap = (piv["esc+rsc"] - piv["rsc"]).to_numpy()
            first = (
                templates.fill(
                    "control/notes_first",
                    share=f"{np.mean(gap < -1e-9):.0%}",
                    runs=len(piv),
                    earlier=f"{abs(min(gap.min(), 0.0)):.2f}",
                )
                + "\n"
            )
    ref = thr[thr["controller"] == (present[0] if present else "rsc")]
    if "uncontrolled_spin_out" in ref:
        rolled = ref[ref["uncontrolled_rollover"].notna()]
        tipped = ref[ref["uncontrolled_rollover"].isna()]
        spun = table.loc[table["controller"] != "none", "spin_out"].fillna(False).astype(bool).any()
        spin = (
            templates.fill(
                "control/notes_spin",
                rolled_spin=int(rolled["uncontrolled_spin_out"].sum()),
                rolled=len(rolled),
                tipped_spin=int(tipped["uncontrolled_spin_out"].sum()),
                tipped=len(tipped),
                controlled=templates.fill("control/some_spin_out")
                if spun
                else templates.fill("control/no_spin_out"),
                slips=", ".join(
                    f"{thr.loc[thr['controller'] == c, 'peak_side_slip_deg'].max():.1f} deg (`{c}`)"
                    for c in present
                    if "peak_side_slip_deg" in thr
                ),
            )
            + "\n"
        )
    normal = table[table["kind"] == "normal"]
    if len(normal) and "uncontrolled_peak_side_slip_deg" in normal:
        slip = f"{normal['uncontrolled_peak_side_slip_deg'].max():.1f}"
        quiet = (
            templates.fill("control/normal_quiet", slip=slip)
            if not normal.loc[normal["controller"] != "none", "intervention_start"].notna().any()
            else templates.fill("control/normal_acted", slip=slip)
        ) + "\n"
    return templates.fill("control/battery_notes", esc=esc_note, first=first, spin=spin, normal=quiet)


def fmvss_notes(fmvss: list[dict]) -> list[str]:
    """The FMVSS 126 table read off: which vehicles pass with which controller (one bullet a line)."""
    by = {(r["vehicle"], r["controller"]): r for r in fmvss}
    vehicles = list(dict.fromkeys(r["vehicle"] for r in fmvss))
    passing = [v for v in vehicles if by.get((v, "esc"), {}).get("pass")]
    failing = [v for v in vehicles if (v, "esc") in by and not by[(v, "esc")].get("pass", True)]
    out = [
        templates.fill(
            "control/fmvss_passing",
            passing=len(passing),
            vehicles=len(vehicles),
            names=", ".join(passing) or "none",
        )
    ]
    for v in failing:
        r, both = by[(v, "esc")], by.get((v, "esc+rsc"))
        tail = ""
        if both is not None and "error" not in both:
            tail = (
                templates.fill("control/fmvss_both_pass")
                if both["pass"]
                else templates.fill(
                    "control/fmvss_both_fail",
                    failed=both["failed"],
                    runs=both["runs"],
                    rolled=both["rolled_over"],
                )
            )
        out.append(
            templates.fill(
                "control/fmvss_fails",
                vehicle=v,
                failed=r["failed"],
                runs=r["runs"],
                lifted=templates.fill("control/fmvss_lifted", lifted=r["lifted"]) if r["lifted"] else "",
                rolled=templates.fill("control/fmvss_rolled", rolled=r["rolled_over"])
                if r["rolled_over"]
                else "",
                with_both=tail,
            )
        )
    for r in fmvss:
        if "error" in r:
            out.append(
                templates.fill(
                    "control/fmvss_error_monitor",
                    vehicle=r["vehicle"],
                    controller=r["controller"],
                    error=r["error"],
                )
                if r["vehicle"] == "thesis_as_printed" and "LinAlgError" in r["error"]
                else templates.fill(
                    "control/fmvss_error", vehicle=r["vehicle"], controller=r["controller"], error=r["error"]
                )
            )
    return out


def battery_comparison(sums: dict, present: list[str]) -> str:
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
    table = ["| | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]
    for label, key, spec in rows:
        table.append(f"| {label} | " + " | ".join(fmt(sums[c].get(key), spec) for c in cols) + " |")
    targets = ""
    if {"rsc", "esc+rsc"} <= set(present):
        both, rsc = sums["esc+rsc"], sums["rsc"]
        loss_b, loss_r = both["median_speed_loss_kmh"], rsc["median_speed_loss_kmh"]
        checks = {
            "prevented": both["rollovers_prevented"] >= rsc["rollovers_prevented"],
            "spin_outs": both["spin_outs"] == 0,
            "normal": both["normal_driving_interventions"] == 0,
            "loss": loss_b is not None and loss_r is not None and loss_b <= 1.10 * loss_r,
        }
        verdict = {k: "met" if ok else "**missed**" for k, ok in checks.items()}
        targets = (
            templates.fill(
                "control/targets",
                prevented=both["rollovers_prevented"],
                rsc_prevented=rsc["rollovers_prevented"],
                prevented_met=verdict["prevented"],
                spin_outs=str(both["spin_outs"]),  # None from a table without the spin-out columns
                spin_outs_met=verdict["spin_outs"],
                normal=both["normal_driving_interventions"],
                normal_met=verdict["normal"],
                loss=fmt(loss_b, ".1f"),
                rsc_loss=fmt(loss_r, ".1f"),
                loss_met=verdict["loss"],
                met="yes" if all(checks.values()) else "no",
            )
            + "\n\n"
        )
    return templates.fill(
        "control/comparison",
        spin_slip=f"{math.degrees(SPIN_OUT_SLIP):g}",
        spin_speed=f"{SPIN_OUT_MIN_SPEED / KMH:g}",
        table="\n".join(table),
        targets=targets,
    )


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
    """The page (without its stamp), from ``templates/control/``: the battery's table, the
    command that wrote it, the sample's summaries (:func:`sample_figure`), the controllers'
    summaries and the controllers present, the battery's minutes and workers, and the FMVSS 126
    rows (:func:`fmvss_table`)."""
    brakes, pt = BrakeHydraulics(), Powertrain()
    summary_table = ["| | " + " | ".join(present) + " |", "|---|" + "---|" * len(present)]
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
        summary_table.append(f"| {label} | " + " | ".join(fmt(sums[c][key], spec) for c in present) + " |")
    thr = table[table["kind"] == "threshold"]
    for man in sorted(thr["maneuver"].unique()):
        leads = {c: lead_stats(thr[(thr["controller"] == c) & (thr["maneuver"] == man)]) for c in present}
        summary_table.append(
            f"| intervention ahead of the uncontrolled lift, {man}, median (range) [s] | "
            + " | ".join(
                f"{fmt(med)} ({fmt(lo)} to {fmt(hi)}; {n} run{'s' if n > 1 else ''})" if n else "-"
                for med, lo, hi, n in (leads[c] for c in present)
            )
            + " |"
        )
    by = []
    for c in present:
        sel = table[(table["controller"] == c) & (table["kind"] == "threshold")]
        sel = sel[sel["uncontrolled_rollover"].notna()]
        for (veh, man), g in sel.groupby(["vehicle", "maneuver"]):
            by.append(f"| {c} | {veh} | {man} | {len(g)} | {int(g['rollover'].isna().sum())} |")
    sample_rows = [
        f"| {name} | {fmt(s['rollover_s'])} | {fmt(s['two_wheel_lift_s'])} | {fmt(s['intervention_start_s'])}"
        f" | {fmt(s['max_brake_torque_nm'], '.0f')} | {fmt(s['speed_loss_kmh'], '.1f')} | {fmt(s['path_deviation_m'])} |"
        for name, s in sample.items()
    ]
    took = ""
    if elapsed is not None:
        took = (
            templates.fill(
                "control/elapsed",
                runs=table["index"].nunique(),
                minutes=f"{elapsed / 60:.0f}",
                workers=workers,
                plural="s" if workers > 1 else "",
            )
            + "\n\n"
        )
    return templates.fill(
        "control/page",
        command=command,
        brake_lag=f"{brakes.lag * 1e3:.0f}",
        brake_rate=f"{brakes.rate / 1e3:.0f}",
        brake_max=f"{brakes.max_torque:.0f}",
        peak_torque=f"{pt.peak_torque:.0f}",
        engine_lag=f"{pt.lag * 1e3:.0f}",
        gear_count=len(pt.gears),
        gears=", ".join(f"{g:g}" for g in pt.gears),
        upshift=f"{pt.upshift_speed:.0f}",
        downshift=f"{pt.downshift_speed:.0f}",
        final_drive=f"{pt.final_drive:g}",
        efficiency=f"{pt.efficiency:g}",
        threshold_seeds=seeds(table, "threshold"),
        normal_seeds=seeds(table, "normal"),
        elapsed=took,
        summary_table="\n".join(summary_table),
        notes=notes(table),
        # one line per row, each with its newline: a battery without rollovers leaves it empty
        by_rows="".join(row + "\n" for row in by),
        sample_rows="\n".join(sample_rows),
        esc=esc_section(table, sums, present, fmvss),
    )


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
