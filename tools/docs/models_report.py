"""Generate docs/models.md: reduced models against the full car, and the switching study.

Run: python tools/docs/models_report.py [--out docs/models.md]

Writes the markdown page and its figures under docs/figures/. Every number on the page is
computed by this script.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib
import numpy as np
import stamp  # tools/docs/stamp.py: the page's and the figures' command and commit
import templates  # tools/docs/templates.py: the page's prose (templates/models/)

from rollover import Road, load_vehicle, reference_steer_angle, simulate
from rollover.analysis.comparison import (
    EVENT_TIME_TOLERANCE_S,
    PEAK_ROLL_ERROR_DEG,
    PEAK_ROLL_ERROR_FRACTION,
    VerdictCriterion,
    compare_models,
    event_side,
)
from rollover.analysis.switching import switching_error_study
from rollover.maneuvers import standard as M
from rollover.physics.tire import lateral_curve
from rollover.plotting.analysis import comparison_figure, switching_figure
from rollover.units import KMH, MPH

matplotlib.use("Agg")  # the figures go to files


def scenarios():
    sedan, suv = load_vehicle("thesis"), load_vehicle("tall_suv")
    a_sedan, a_suv = reference_steer_angle(sedan), reference_steer_angle(suv)
    return [
        (
            "gentle",
            "gentle turn: thesis sedan, constant steer 1 A, 80 km/h",
            sedan,
            M.constant_steer(a_sedan, start=1.0, duration=6.0),
            80 * KMH,
            None,
        ),
        (
            "quick",
            "quick turn that rolls over: thesis sedan, J-turn 8 A at 1000 deg/s, 90 km/h",
            sedan,
            M.j_turn(8 * a_sedan, duration=5.0),
            90 * KMH,
            None,
        ),
        (
            "bank",
            "turn on a 25 deg bank (outer edge low): thesis sedan, constant steer 1 A, 90 km/h",
            sedan,
            M.constant_steer(a_sedan, start=1.0, duration=6.0),
            90 * KMH,
            Road.constant(bank=math.radians(25)),
        ),
        ("fishhook", "fishhook: tall SUV, 6.5 A, 50 mph", suv, M.fishhook(6.5 * a_suv), 50 * MPH, None),
    ]


def _event_cell(row, event: str) -> str:
    t = row[f"{event}_s"]
    if t is None or not np.isfinite(t):
        return "no"
    return f"{t:.2f} s, to the {row[f'{event}_side']}"


def table_md(errors) -> str:
    head = (
        "| model | roll RMS / peak [deg] | roll rate RMS / peak [deg/s] | ay RMS / peak [m/s²] "
        "| yaw rate RMS / peak [deg/s] | two-wheel lift, rolling | rollover, rolling | verdict | reason |"
    )
    lines = [head, "|---|---|---|---|---|---|---|---|---|"]
    for _, row in errors.iterrows():
        cells = [f"`{row['model']}`"]
        for sig, unit in (("roll", "deg"), ("roll_rate", "deg_s"), ("ay", "m_s2"), ("yaw_rate", "deg_s")):
            cells.append(f"{row[f'rms_{sig}_error_{unit}']:.3f} / {row[f'peak_{sig}_error_{unit}']:.3f}")
        verdict = row["verdict"]
        cells += [
            _event_cell(row, "two_wheel_lift"),
            _event_cell(row, "rollover"),
            f"**{verdict}**" if verdict == "differs" else verdict,
            "" if verdict == "reference" else row["reason"],
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def normal_runs():
    """Runs without a contradicting event in any model but the imaginary-tire ones: the
    evidence for the criterion's thresholds."""
    sedan, suv = load_vehicle("thesis"), load_vehicle("tall_suv")
    a_sedan, a_suv = reference_steer_angle(sedan), reference_steer_angle(suv)
    return [
        (
            "thesis sedan, constant steer 1 A, 80 km/h",
            sedan,
            M.constant_steer(a_sedan, start=1.0, duration=6.0),
        ),
        ("thesis sedan, sine with dwell 2 A, 80 km/h", sedan, M.sine_with_dwell(2 * a_sedan, start=0.5)),
        ("tall SUV, step steer 1 A, 80 km/h", suv, M.step_steer(a_suv, start=0.5)),
        ("tall SUV, sine with dwell 2 A, 80 km/h", suv, M.sine_with_dwell(2 * a_suv, start=0.5)),
        ("tall SUV, fishhook 3 A, 80 km/h", suv, M.fishhook(3 * a_suv)),
    ]


def criterion_section(event_runs) -> str:
    """The verdict criterion and the numbers it is chosen from.

    ``event_runs`` are the four maneuvers' comparisons (for the event-time differences).
    """
    models = ("yaw-roll", "separated", "separated-pitch", "roll-plane")
    head = "| run | full car's peak roll [deg] | " + " | ".join(f"`{m}`" for m in models) + " |"
    lines = [head, "|---|---|" + "---|" * len(models)]
    worst = dict.fromkeys(models, 0.0)
    for title, vehicle, man in normal_runs():
        comp = compare_models(vehicle, man, 80 * KMH)
        ref_peak = math.degrees(float(comp.results["full"].table["roll"].abs().max()))
        cells = [title, f"{ref_peak:.2f}"]
        for m in models:
            row = comp.errors.set_index("model").loc[m]
            err = float(row["peak_roll_error_deg"])
            lift = (
                ""
                if row["two_wheel_lift_s"] is None or not np.isfinite(row["two_wheel_lift_s"])
                else " (lifts)"
            )
            if not lift:
                worst[m] = max(worst[m], err)
            cells.append(f"{err:.3f} ({100 * err / ref_peak:.0f} %){lift}")
        lines.append("| " + " | ".join(cells) + " |")
    shifts = []
    for comp in event_runs:
        ref = comp.results["full"]
        res = comp.results["separated-pitch"]
        for ev in ("two_wheel_lift", "rollover"):
            if ref.events[ev] is not None and res.events[ev] is not None:
                shifts.append(abs(res.events[ev] - ref.events[ev]))
    crit = VerdictCriterion()
    # how much time shift of the final fall the relative limit allows: the full car's roll rate
    # at its rollover in the fishhook
    fall = next(c for c in event_runs if c.results["full"].events["rollover"] is not None)
    ref = fall.results["full"]
    t_roll = ref.events["rollover"]
    rate = abs(math.degrees(float(np.interp(t_roll, ref.table["t"], ref.table["roll_rate"]))))
    roll_limit = crit.roll_error_limit_deg(math.degrees(float(ref.table["roll"].abs().max())))
    return criterion_render(crit.text, lines, worst, shifts, roll_limit, rate)


def criterion_render(criterion: str, lines: list[str], worst: dict, shifts: list, roll_limit, rate) -> str:
    """The criterion's section from its text, the table's lines, the worst peak roll error of
    each model [deg], the event-time shifts [s], the roll limit at the rollover [deg] and the
    full car's roll rate there [deg/s]."""
    section = templates.fill(
        "models/criterion",
        criterion=criterion,
        tol=f"{EVENT_TIME_TOLERANCE_S:g}",
        y=f"{PEAK_ROLL_ERROR_DEG:g}",
        z=f"{100 * PEAK_ROLL_ERROR_FRACTION:g}",
        table="\n".join(lines),
        worst_yr=f"{worst['yaw-roll']:.2f}",
        worst_sep=f"{worst['separated']:.2f}",
        worst_rp=f"{worst['roll-plane']:.2f}",
        max_shift_ms=f"{1000 * max(shifts):.1f}",
        roll_limit=f"{roll_limit:.1f}",
        fall_rate=f"{rate:.0f}",
        fall_shift_ms=f"{1000 * roll_limit / rate:.0f}",
    )
    return "\n" + section + "\n"


def _dwell_window(res, t_armed: float) -> tuple[float, float]:
    cs = res.events["countersteer"]
    t_end = cs if cs is not None else float(res.table["t"].iloc[-1])
    return t_armed, t_end


def fishhook_study(speed_kmh: float = 80.0) -> dict:
    """Why the separated model rolls the other way in the tall SUV's 6.5 A fishhook.

    Runs the full car, the separated model at several switching intervals and schemes, the
    separated-pitch model, and the separated model with the countersteer forced at the
    full car's countersteer time; returns their events and the dwell's roll rate and
    lateral acceleration, and the front axle's lateral force at several load splits.

    Parameters
    ----------
    speed_kmh : float
        Entry speed [km/h].

    Returns
    -------
    dict
        ``rows`` (one dict a run), ``tire`` (one dict a load split), ``t_armed`` [s].
    """
    suv = load_vehicle("tall_suv")
    a = reference_steer_angle(suv)
    man = M.fishhook(6.5 * a)
    v = speed_kmh * KMH
    t_armed = man.trigger_armed
    variants = [
        ("full car", "full", {}),
        ("separated, tau 1 ms (the default)", "separated", {}),
        ("separated, tau 0.25 ms", "separated", {"tau": 2.5e-4, "dt": 2.5e-4}),
        ("separated, tau 0.1 ms", "separated", {"tau": 1e-4, "dt": 1e-4}),
        ("separated, monolithic RK4 (no switching)", "separated", {"scheme": "monolithic"}),
        ("separated, Euler switching (4.7)", "separated", {"method": "euler"}),
        ("separated-pitch, tau 1 ms", "separated-pitch", {}),
        ("separated-pitch, tau 0.25 ms", "separated-pitch", {"tau": 2.5e-4, "dt": 2.5e-4}),
    ]
    rows = []
    runs = {}
    for label, model, kw in variants:
        runs[label] = simulate(suv, man, v, model=model, **kw)
    t_cs_full = runs["full car"].events["countersteer"]
    # the same fishhook with the countersteer at the full car's time, whatever the roll rate
    forced = M.fishhook(6.5 * a, max_dwell=t_cs_full - t_armed, trigger_rate=1e-9)
    runs[f"separated, countersteer forced at {t_cs_full:.3f} s"] = simulate(suv, forced, v, model="separated")
    for label, res in runs.items():
        df = res.table
        t0, t1 = _dwell_window(res, t_armed)
        dwell = df[(df["t"] >= t0) & (df["t"] <= t1)]
        # lateral acceleration over the full car's dwell, the same window for every run
        common = df[(df["t"] >= t_armed) & (df["t"] <= t_cs_full)]
        rows.append(
            {
                "run": label,
                "countersteer_s": res.events["countersteer"],
                "min_roll_rate_deg_s": math.degrees(float(dwell["roll_rate"].min())),
                "peak_ay_m_s2": float(common["ay"].abs().max()),
                "two_wheel_lift_s": res.events["two_wheel_lift"],
                "two_wheel_lift_side": event_side(res, "two_wheel_lift"),
                "rollover_s": res.events["rollover"],
                "rollover_side": event_side(res, "rollover"),
            }
        )
    # the front axle's lateral force: the imaginary tire always splits the load 50/50
    f_axle = suv.static_loads[0] + suv.static_loads[1]
    slips = np.radians(np.linspace(0.0, 15.0, 301))
    at4 = int(np.argmin(np.abs(slips - math.radians(4.0))))
    tire = []
    for outer in (0.5, 0.75, 0.95, 1.0):
        force = sum(
            lateral_curve(suv, share * f_axle, slips) for share in (outer, 1.0 - outer) if share > 0.0
        )
        tire.append({"outer_share": outer, "force_4deg_n": float(force[at4]), "peak_n": float(force.max())})
    # the full car's outer share of the front axle load at its countersteer
    full = runs["full car"].table
    at_cs = full.iloc[int(np.searchsorted(full["t"].to_numpy(), t_cs_full))]
    outer_share = float(at_cs["fz_fr"] / (at_cs["fz_fl"] + at_cs["fz_fr"]))
    # when the separated model's inner (left) side carries no load at all
    sep = runs["separated, tau 1 ms (the default)"].table
    unloaded = float(sep["t"].to_numpy()[np.flatnonzero(sep["fz_left"].to_numpy() <= 0.0)[0]])
    return {
        "rows": rows,
        "tire": tire,
        "t_armed": t_armed,
        "t_countersteer_full": t_cs_full,
        "outer_share_full": outer_share,
        "separated_side_unloaded_s": unloaded,
        "axle_load_n": f_axle,
        "speed_kmh": speed_kmh,
    }


def _t(value) -> str:
    return "never" if value is None else f"{value:.3f}"


def fishhook_section(study: dict) -> str:
    """The markdown of :func:`fishhook_study`."""
    lines = [
        "| run | countersteer [s] | lowest roll rate from the end of the first steer to the countersteer "
        "(or the end of the run) [deg/s] | peak ay in the full car's dwell [m/s²] "
        "| two-wheel lift [s], rolling | rollover [s], rolling |",
        "|---|---|---|---|---|---|",
    ]
    for r in study["rows"]:
        lift = (
            "no"
            if r["two_wheel_lift_s"] is None
            else f"{r['two_wheel_lift_s']:.3f}, to the {r['two_wheel_lift_side']}"
        )
        roll = "no" if r["rollover_s"] is None else f"{r['rollover_s']:.3f}, to the {r['rollover_side']}"
        lines.append(
            f"| {r['run']} | {_t(r['countersteer_s'])} | {r['min_roll_rate_deg_s']:.1f} | "
            f"{r['peak_ay_m_s2']:.2f} | {lift} | {roll} |"
        )
    tire = [
        "| outer / inner share of the axle load | lateral force at 4 deg slip [N] | peak lateral force [N] |",
        "|---|---|---|",
    ]
    for r in study["tire"]:
        label = f"{100 * r['outer_share']:.0f} / {100 * (1 - r['outer_share']):.0f}"
        if r["outer_share"] == 0.5:
            label += " (the imaginary tire, always)"
        tire.append(f"| {label} | {r['force_4deg_n']:.0f} | {r['peak_n']:.0f} |")
    rows = {r["run"]: r for r in study["rows"]}
    full = rows["full car"]
    sep = rows["separated, tau 1 ms (the default)"]
    forced = study["rows"][-1]
    t50 = study["tire"][0]
    t95 = study["tire"][2]
    section = templates.fill(
        "models/fishhook",
        speed=f"{study['speed_kmh']:g}",
        table="\n".join(lines),
        tire="\n".join(tire),
        t_armed=f"{study['t_armed']:.3f}",
        latest=f"{study['t_armed'] + 1.0:.3f}",
        full_cs=f"{full['countersteer_s']:.3f}",
        full_ay=f"{full['peak_ay_m_s2']:.2f}",
        full_lift=f"{full['two_wheel_lift_s']:.3f}",
        full_roll=f"{full['rollover_s']:.2f}",
        sep_ay=f"{sep['peak_ay_m_s2']:.2f}",
        sep_unloaded=f"{study['separated_side_unloaded_s']:.3f}",
        sep_min=f"{sep['min_roll_rate_deg_s']:.1f}",
        sep_roll_2dp=f"{sep['rollover_s']:.2f}",
        sep_roll=f"{sep['rollover_s']:.3f}",
        forced_roll=f"{forced['rollover_s']:.3f}",
        forced_side=forced["rollover_side"],
        forced_early=f"{full['rollover_s'] - forced['rollover_s']:.2f}",
        axle=f"{study['axle_load_n']:.0f}",
        outer=f"{100 * study['outer_share_full']:.0f}",
        loss4=f"{100 * (1 - t95['force_4deg_n'] / t50['force_4deg_n']):.0f}",
        losspk=f"{100 * (1 - t95['peak_n'] / t50['peak_n']):.0f}",
    )
    return "\n" + section + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/models.md")
    ap.add_argument(
        "--fishhook-only",
        action="store_true",
        help="Print only the study of the separated model in the 80 km/h fishhook (seconds).",
    )
    args = ap.parse_args()
    if args.fishhook_only:
        print(fishhook_section(fishhook_study()))
        return
    out = Path(args.out)
    figs = out.parent / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    parts = [header()]
    comps = []
    for key, title, vehicle, man, speed, road in scenarios():
        comp = compare_models(vehicle, man, speed, road)
        comps.append(comp)
        fig = figs / f"models_{key}.png"
        comparison_figure(comp, fig, title=title)
        parts.append(scenario_part(key, title, comp.errors, fig.name))
        print(f"{key}: done")
    parts.append(criterion_section(comps))
    parts.append(fishhook_section(fishhook_study()))
    print("criterion and fishhook study: done")
    parts.append(switching_intro())
    sedan = load_vehicle("thesis")
    a = reference_steer_angle(sedan)
    study = switching_error_study(sedan, M.sine_with_dwell(2 * a, start=0.5), 80 * KMH)
    switching_figure(study, figs / "switching_error.png")
    parts.append(switching_part(study))
    # the separated model as tau -> 0
    ref = simulate(sedan, M.sine_with_dwell(2 * a, start=0.5), 80 * KMH, model="yaw-roll", duration=4.0)
    errors = []
    for tau in (0.016, 0.008, 0.004, 0.002, 0.001, 0.0005):
        res = simulate(
            sedan,
            M.sine_with_dwell(2 * a, start=0.5),
            80 * KMH,
            model="separated",
            tau=tau,
            dt=min(tau, 1e-3),
            duration=4.0,
        )
        tr = ref.table["t"].to_numpy()
        d = np.interp(tr, res.table["t"], res.table["roll"]) - ref.table["roll"].to_numpy()
        errors.append((tau, float(np.sqrt(np.mean(d**2))), float(np.max(np.abs(d)))))
    parts.append(separated_part(errors))
    out.write_text(stamp.add_stamp("\n".join(parts), stamp.invocation()), encoding="utf-8")
    print(f"wrote {out}")


def header() -> str:
    """The page's opening: the models and how they are compared."""
    return templates.fill("models/header") + "\n"


def switching_intro() -> str:
    """The switching study's heading and set-up."""
    return "\n" + templates.fill("models/switching_intro") + "\n\n"


def scenario_part(key: str, title: str, errors, figure: str) -> str:
    """One maneuver's heading, table and figure."""
    return (
        templates.fill("models/scenario", title=title, table=table_md(errors), key=key, figure=figure) + "\n"
    )


def switching_part(study) -> str:
    """The switching study's table and orders (:func:`switching_intro` goes before it)."""
    rows = [
        "| tau [ms] | global: roll error over 4 s [deg] | local: roll-rate error after one tau [deg/s] | stable |",
        "|---|---|---|---|",
    ]
    for tau, g, loc, ok in zip(study.taus, study.global_error, study.local_error, study.stable, strict=True):
        rows.append(
            f"| {tau * 1000:g} | {math.degrees(g):.3g} | {math.degrees(loc):.3g} | {'yes' if ok else 'no'} |"
        )
    orders = templates.fill(
        "models/switching_orders",
        global_order=f"{study.global_order:.2f}",
        local_order=f"{study.local_order:.2f}",
        default_error=f"{math.degrees(study.global_error[list(study.taus).index(0.001)]):.2g}",
    )
    return "\n".join(rows) + "\n\n\n" + orders + "\n"


def separated_part(errors) -> str:
    """The separated model against the yaw-roll model: (tau [s], RMS, peak roll error [rad]) rows."""
    rows = [
        f"| {tau * 1000:g} | {math.degrees(rms):.4f} | {math.degrees(peak):.4f} |"
        for tau, rms, peak in errors
    ]
    return "\n" + templates.fill("models/separated", rows="\n".join(rows)) + "\n"


if __name__ == "__main__":
    with stamp.stamped_figures(stamp.invocation()):
        main()
