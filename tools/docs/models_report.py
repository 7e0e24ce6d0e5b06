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
    return CRITERION_TEXT.format(
        criterion=crit.text,
        tol=EVENT_TIME_TOLERANCE_S,
        y=PEAK_ROLL_ERROR_DEG,
        z=100 * PEAK_ROLL_ERROR_FRACTION,
        table="\n".join(lines),
        worst_yr=worst["yaw-roll"],
        worst_sep=worst["separated"],
        worst_rp=worst["roll-plane"],
        max_shift_ms=1000 * max(shifts),
        roll_limit=roll_limit,
        fall_rate=rate,
        fall_shift_ms=1000 * roll_limit / rate,
    )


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
    return FISHHOOK_TEXT.format(
        speed=study["speed_kmh"],
        table="\n".join(lines),
        tire="\n".join(tire),
        t_armed=study["t_armed"],
        latest=study["t_armed"] + 1.0,
        full_cs=full["countersteer_s"],
        full_ay=full["peak_ay_m_s2"],
        full_lift=full["two_wheel_lift_s"],
        full_roll=full["rollover_s"],
        sep_ay=sep["peak_ay_m_s2"],
        sep_unloaded=study["separated_side_unloaded_s"],
        sep_min=sep["min_roll_rate_deg_s"],
        sep_roll=sep["rollover_s"],
        forced_roll=forced["rollover_s"],
        forced_side=forced["rollover_side"],
        forced_early=full["rollover_s"] - forced["rollover_s"],
        axle=study["axle_load_n"],
        outer=100 * study["outer_share_full"],
        loss4=100 * (1 - t95["force_4deg_n"] / t50["force_4deg_n"]),
        losspk=100 * (1 - t95["peak_n"] / t50["peak_n"]),
    )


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
    parts = [HEADER]
    comps = []
    for key, title, vehicle, man, speed, road in scenarios():
        comp = compare_models(vehicle, man, speed, road)
        comps.append(comp)
        fig = figs / f"models_{key}.png"
        comparison_figure(comp, fig, title=title)
        parts.append(f"### {title}\n\n{table_md(comp.errors)}\n\n![{key}](figures/{fig.name})\n")
        print(f"{key}: done")
    parts.append(criterion_section(comps))
    parts.append(fishhook_section(fishhook_study()))
    print("criterion and fishhook study: done")
    parts.append(SWITCHING_INTRO)
    sedan = load_vehicle("thesis")
    a = reference_steer_angle(sedan)
    study = switching_error_study(sedan, M.sine_with_dwell(2 * a, start=0.5), 80 * KMH)
    switching_figure(study, figs / "switching_error.png")
    rows = [
        "| tau [ms] | global: roll error over 4 s [deg] | local: roll-rate error after one tau [deg/s] | stable |",
        "|---|---|---|---|",
    ]
    for tau, g, loc, ok in zip(study.taus, study.global_error, study.local_error, study.stable, strict=True):
        rows.append(
            f"| {tau * 1000:g} | {math.degrees(g):.3g} | {math.degrees(loc):.3g} | {'yes' if ok else 'no'} |"
        )
    parts.append("\n".join(rows))
    parts.append(
        f"\n\nObserved orders (least-squares slopes): **global {study.global_order:.2f}**, "
        f"**local {study.local_order:.2f}**. The thesis claims an error of O(tau^2) for the RK4-based "
        "scheme (close of 4.2.4): that is the local error of one interval, which we observe; over a "
        "fixed time the intervals add up to a global error O(tau), first order, as for any Lie-type "
        "(sequential) splitting. At the default tau = 1 ms the global roll error is "
        f"{math.degrees(study.global_error[list(study.taus).index(0.001)]):.2g} deg.\n\n"
        "![switching error](figures/switching_error.png)\n"
    )
    # the separated model as tau -> 0
    ref = simulate(sedan, M.sine_with_dwell(2 * a, start=0.5), 80 * KMH, model="yaw-roll", duration=4.0)
    lines = [
        "\n### The separated model as tau shrinks\n",
        "Roll-angle error of the separated yaw-roll model (imaginary tires, switching with RK4) against "
        "the integrated yaw-roll model, sine with dwell 2 A at 80 km/h:\n",
        "| tau [ms] | RMS roll error [deg] | peak roll error [deg] |",
        "|---|---|---|",
    ]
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
        lines.append(
            f"| {tau * 1000:g} | {math.degrees(np.sqrt(np.mean(d**2))):.4f} | "
            f"{math.degrees(np.max(np.abs(d))):.4f} |"
        )
    lines.append(SEPARATED_NOTE)
    parts.append("\n".join(lines))
    out.write_text(stamp.add_stamp("\n".join(parts), stamp.invocation()), encoding="utf-8")
    print(f"wrote {out}")


HEADER = """# Reduced models against the full-car model

Generated by `python tools/docs/models_report.py`; do not edit by hand.

The models (`rollover simulate --model NAME`, `rollover compare-models`):

| name | what | states |
|---|---|---|
| `full` | the full-car model of thesis ch. 2 (docs/model.md) | 21 |
| `yaw-roll` | integrated yaw-roll model, thesis 3.4: the full car with Euler pitch neglected, rotational dynamics (3.1) | 21, pitch held at 0 |
| `separated` | separated yaw-roll model, thesis 4.1: a yaw model (bicycle with imaginary tires at the axle centres, eq. 4.1) and a roll model (imaginary left and right sides, eq. 4.2), integrated by the switching scheme | 9 + 6 |
| `separated-pitch` | separated yaw-roll-pitch model, thesis 6.2's future work (below) | 13 + 8 |
| `roll-plane` | the yaw model with Rajamani et al.'s roll-plane model (15) for roll, parameters the vehicle's equivalent | 9 + 2 |

**The yaw-roll-pitch design.** The thesis proposes keeping pitch in a separated model. We
keep it in the second (body) group: the switching split is the full car's own equations into a
planar group (position, velocity and yaw in the road plane, road heading, wheel spin) and a body
group (heave, roll, pitch and the four suspensions), each integrated with the other frozen.
Pitch belongs with roll and heave because all three are driven by the same four suspension
forces and share the corner geometry; the planar group sees them only through the tire loads
and the contact-patch positions. Because the split is of the full model's own right-hand side,
the scheme converges to the full car as tau shrinks (order 1, below), where the imaginary-tire
models carry a model error that does not shrink.

Errors are against the full car over the time both runs cover (a run ends at the 69 deg roll
limit after a rollover). A is the 0.3 g reference handwheel angle of the vehicle. The events
columns give the time and the side the body rolls toward (right for positive roll); the verdict
follows the criterion of "When a model agrees" below.

## Four maneuvers
"""

SWITCHING_INTRO = """
## The switching scheme's error (thesis 4.2)

The integrated yaw-roll model split into its planar and body groups, switching with RK4 inner
steps of at most 0.25 ms (so the inner integration is nearly exact, as (4.17) assumes), against
monolithic RK4 of the same model at 0.125 ms; sine with dwell 2 A at 80 km/h, thesis sedan.

"""

SEPARATED_NOTE = """
The error levels off: what remains is the model reduction (imaginary tires at mean load have
no load sensitivity across an axle, so the separated model corners a little harder and lifts
and rolls over earlier than the models with four tires, as the tables above show), not the
switching.

## What we found

- Neglecting Euler pitch (`yaw-roll`) costs little in steady and slowly varying turns but
  changes the verdict in the coasting J-turn and the fishhook: after two-wheel lift the full
  car pitches as it pivots on its outer wheels and goes over, the pitch-locked model lifts but
  falls back. That is the thesis's Case V conclusion (neglecting pitch may be erroneous), here
  made measurable.
- The separated yaw-roll-pitch model follows the full car to the switching error (order 1 in
  tau), so it keeps the verdicts.
- The imaginary-tire separated model, the thesis's observer model, is optimistic in grip and
  pessimistic in rollover: a useful observer model, a poor verdict model near the limit. Where
  the driver's input depends on the response (the fishhook's roll-rate countersteer) that can
  turn the verdict around: it rolls over toward the other side (above).
- The roll-plane model with the vehicle's equivalent stiffness and gravity arm (errata R3)
  follows the full car closely in gentle turns but, like the yaw-roll model, does not capture
  the tip-over after two-wheel lift: its two-wheel lift is |LTR| = 1 from Rajamani (2), with no
  lift-off of a suspension.
"""


CRITERION_TEXT = """
## When a model agrees

The verdict in the tables above, and in `rollover compare-models`, follows one criterion
(`rollover.analysis.comparison.VerdictCriterion`, constants `EVENT_TIME_TOLERANCE_S`,
`PEAK_ROLL_ERROR_DEG`, `PEAK_ROLL_ERROR_FRACTION`):

> {criterion}.

The events are the two-wheel lift (both wheels of one side off the ground) and the rollover
(|roll| past the static tip angle atan(T / 2h)); the side of an event is the side the body rolls
down toward at that instant (right for positive roll). A missing or extra event, or one toward
the other side, is a contradiction: the verdict is "differs" whatever the errors, and the
reason names the contradiction first, then late or early events, then the roll error.

**The thresholds** come from what the reduced models achieve where they have no contradicting
event. Peak roll error against the full car [deg] (and as a share of the full car's peak
roll); "lifts" marks a run where the model lifts two wheels and the full car does not (left out
of the worst cases below):

{table}

- **{y:g} deg.** On these runs the yaw-roll model's worst peak roll error is {worst_yr:.2f} deg
  and the separated model's {worst_sep:.2f} deg, at least twice below the limit; the two-state
  roll-plane model's worst is {worst_rp:.2f} deg, about a fifth of the full car's peak, at the
  limit. A tighter limit would fail models that follow the full car to a few percent of its
  peak; a looser one would pass models a fifth or more off.
- **{z:g} % of the full car's peak roll**, when that is larger. Near a tip-over the roll sweeps
  at {fall_rate:.0f} deg/s (the full car at its rollover in the fishhook), so the same motion a
  few milliseconds late is degrees of error, and 1 deg would judge the timing of the fall, not
  the model. At a rollover the limit is {roll_limit:.1f} deg, the same fall {fall_shift_ms:.0f} ms
  late: in a rollover the roll error is the stricter test of timing, the event tolerance the
  stricter one of the lift.
- **{tol:g} s** for the event times. The separated-pitch model's lift and rollover times are
  within {max_shift_ms:.1f} ms of the full car's in the four maneuvers above; the evaluation asks
  for a warning at least 0.3 s before the two-wheel lift (docs/evaluation.md), and a model whose
  events are more than a third of that off cannot stand in for the full car there.
"""
FISHHOOK_TEXT = """
## Why the separated model rolls the other way in the 80 km/h fishhook

`rollover compare-models --vehicle tall_suv --maneuver fishhook --speed 80`: the full car rolls
over onto its left side at {full_roll:.2f} s, the separated model onto its right at
{sep_roll:.2f} s. The numbers below come from `python tools/docs/models_report.py --fishhook-only`
(seconds).

The fishhook steers left 6.5 A, holds until the roll rate falls to 1.5 deg/s (the trigger is
armed at the end of the steer, {t_armed:.3f} s, and fires at the latest 1 s later,
{latest:.3f} s), then countersteers right. Tall SUV at {speed:g} km/h:

{table}

**It is the separated model's physics near lift (its imaginary tires), not a defect of the
switching scheme, of a sign or of the countersteer trigger.**

- Not the switching: a ten times smaller tau, Euler switching, and no switching at all (the
  same right-hand side integrated monolithically) give the same events to a few milliseconds.
- Not the trigger or the runner: the separated-pitch model runs through the same switching
  runner and the same roll-rate trigger, countersteers at the full car's time, and has the full
  car's events.
- Not a sign: through the first steer the separated model's roll, roll rate and lateral
  acceleration follow the full car's (the fishhook figure above), both roll right (positive)
  in the left steer.
- The separated model corners harder: over the full car's dwell its lateral acceleration
  peaks at {sep_ay:.2f} m/s² against the full car's {full_ay:.2f} m/s². Its inner (left) side
  carries no load from {sep_unloaded:.3f} s, still in the hold of the first steer, and it keeps
  rolling: its roll
  rate never falls below {sep_min:.1f} deg/s, so the 1.5 deg/s trigger never fires, and it rolls
  over at {sep_roll:.3f} s, before the trigger's 1 s backstop ({latest:.3f} s). The full car's
  roll peaks, its roll rate reaches the trigger at {full_cs:.3f} s, it countersteers, lifts its
  right wheels at {full_lift:.3f} s and rolls over to the left.
- With the countersteer forced at the full car's time, {full_cs:.3f} s (last row), the separated
  model rolls over to the {forced_side}, the full car's side, at {forced_roll:.3f} s ({forced_early:.2f} s
  early): the side is decided by the countersteer that never comes, nothing else.
- Why it corners harder: each imaginary tire is the axle's two tires at half the axle load
  each, always. The tires' grip and cornering stiffness fall with load (the light-truck tire:
  friction 1.0 at 5.5 kN, 0.9 at 11 kN), so an axle whose load has moved to the outer wheel
  makes less force; at its countersteer the full car carries {outer:.0f} % of its front axle's
  load on the outer wheel. Front axle of the tall SUV, lateral force at the static axle load
  ({axle:.0f} N) by load split:

{tire}

  At 95 / 5 the axle makes {loss4:.0f} % less force at 4 deg slip and {losspk:.0f} % less at the
  peak than the imaginary tire. That extra force is the separated model's extra lateral
  acceleration; it lifts the body before the full car's roll can peak.

So this is the limit of the thesis's reduction (imaginary tires without lateral load transfer),
which no tau removes; the verdict says "differs" and why. An imaginary tire that split its axle
load by the roll model's side loads (two tire evaluations an axle instead of one) would keep the
load sensitivity; that would be a new model option, not a fix of this one.
"""

if __name__ == "__main__":
    with stamp.stamped_figures(stamp.invocation()):
        main()
