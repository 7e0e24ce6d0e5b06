"""Generate docs/models.md: reduced models against the full car, and the switching study.

Run: python tools/models_report.py [--out docs/models.md]

Writes the markdown page and its figures under docs/figures/. Every number on the page is
computed by this script.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from rollover import Road, load_vehicle, reference_steer_angle, simulate
from rollover import maneuvers as M
from rollover.analysis.comparison import compare_models, comparison_figure
from rollover.analysis.switching import switching_error_study, switching_figure

DEG = math.pi / 180


def scenarios():
    sedan, suv = load_vehicle("thesis"), load_vehicle("tall_suv")
    a_sedan, a_suv = reference_steer_angle(sedan), reference_steer_angle(suv)
    return [
        (
            "gentle",
            "gentle turn: thesis sedan, constant steer 1 A, 80 km/h",
            sedan,
            M.constant_steer(a_sedan, start=1.0, duration=6.0),
            80 / 3.6,
            None,
        ),
        (
            "quick",
            "quick turn that rolls over: thesis sedan, J-turn 8 A at 1000 deg/s, 90 km/h",
            sedan,
            M.j_turn(8 * a_sedan, duration=5.0),
            90 / 3.6,
            None,
        ),
        (
            "bank",
            "turn on a 25 deg bank (outer edge low): thesis sedan, constant steer 1 A, 90 km/h",
            sedan,
            M.constant_steer(a_sedan, start=1.0, duration=6.0),
            90 / 3.6,
            Road.constant(bank=25 * DEG),
        ),
        ("fishhook", "fishhook: tall SUV, 6.5 A, 50 mph", suv, M.fishhook(6.5 * a_suv), 50 * 0.44704, None),
    ]


def table_md(errors) -> str:
    head = (
        "| model | roll RMS / peak [deg] | roll rate RMS / peak [deg/s] | ay RMS / peak [m/s²] "
        "| yaw rate RMS / peak [deg/s] | two-wheel lift | rollover | verdict agrees |"
    )
    lines = [head, "|---|---|---|---|---|---|---|---|"]
    for _, row in errors.iterrows():
        cells = [f"`{row['model']}`"]
        for sig in ("roll", "roll_rate", "ay", "yaw_rate"):
            rms = next(v for k, v in row.items() if k.startswith(f"rms_{sig} ["))
            peak = next(v for k, v in row.items() if k.startswith(f"peak_{sig} ["))
            cells.append(f"{rms:.3f} / {peak:.3f}")
        cells += [
            "yes" if row["two_wheel_lift"] else "no",
            "yes" if row["rollover"] else "no",
            "yes" if row["verdict_agrees"] else "**no**",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/models.md")
    args = ap.parse_args()
    out = Path(args.out)
    figs = out.parent / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    parts = [HEADER]
    for key, title, vehicle, man, speed, road in scenarios():
        comp = compare_models(vehicle, man, speed, road)
        fig = figs / f"models_{key}.png"
        comparison_figure(comp, fig, title=title)
        parts.append(f"### {title}\n\n{table_md(comp.errors)}\n\n![{key}](figures/{fig.name})\n")
        print(f"{key}: done")
    parts.append(SWITCHING_INTRO)
    sedan = load_vehicle("thesis")
    a = reference_steer_angle(sedan)
    study = switching_error_study(sedan, M.sine_with_dwell(2 * a, start=0.5), 80 / 3.6)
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
    ref = simulate(sedan, M.sine_with_dwell(2 * a, start=0.5), 80 / 3.6, model="yaw-roll", duration=4.0)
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
            80 / 3.6,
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
    out.write_text("\n".join(parts), encoding="utf-8")
    print(f"wrote {out}")


HEADER = """# Reduced models against the full-car model

Generated by `python tools/models_report.py`; do not edit by hand.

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
limit after a rollover). A is the 0.3 g reference handwheel angle of the vehicle.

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
  pessimistic in rollover: a useful observer model, a poor verdict model near the limit.
- The roll-plane model with the vehicle's equivalent stiffness and gravity arm (errata R3)
  follows the full car closely in gentle turns but, like the yaw-roll model, does not capture
  the tip-over after two-wheel lift: its two-wheel lift is |LTR| = 1 from Rajamani (2), with no
  lift-off of a suspension.
"""


if __name__ == "__main__":
    main()
