"""Generate docs/procedures.md: the standard procedures on every preset, the driver's checks,
and a screenshot of the vehicle report.

Run: python tools/docs/procedures_report.py [--out docs/procedures.md]
     python tools/docs/procedures_report.py --section fmvss126   # that section only, in place

Writes the page and its figures under docs/figures/procedures/. Every number on the page is
computed by this script; the screenshot needs headless Chromium (apt-get install chromium).
``--section fmvss126`` recomputes the FMVSS 126 section (the bare vehicles and with ESC) and
puts it in place of the page's, the rest of the page as it is.
"""

from __future__ import annotations

import argparse
import math
import shutil
import subprocess
import tempfile
from pathlib import Path

import matplotlib
import numpy as np
import stamp  # tools/docs/stamp.py: the page's and the figures' command and commit

from rollover.control.path_following import DriverSettings, PathFollower, circle_path, straight_path
from rollover.maneuvers.standard import constant_steer, straight
from rollover.plotting.report import write_report
from rollover.plotting.standards import png_bytes, procedure_figure
from rollover.sim.simulate import simulate
from rollover.standards import fmvss126, iso3888_2, iso4138, ncap_fishhook
from rollover.standards.report import run_all, tilt_table_angle
from rollover.units import GRAVITY, KMH
from rollover.vehicle.record import load_vehicle, preset_names

matplotlib.use("Agg")  # the figures go to files


def driver_checks(fig_dir: Path) -> list[str]:
    import matplotlib.pyplot as plt

    car = load_vehicle("thesis")
    lines = []
    # straight line from a 0.5 m offset, against linear pure pursuit
    speed, e0 = 40 * KMH, 0.5
    st = DriverSettings(reaction_delay=0.0, lead_time=0.0)
    drv = PathFollower(car, straight_path(200.0, lateral=e0), speed, st)
    simulate(car, straight(8.0, speed_hold=False), speed, controller=drv)
    d = st.preview_distance + st.preview_time * speed
    s = np.array(drv.log["s"])
    e = np.array(drv.log["lateral_error"])
    cf = -e0 * np.exp(-s / d) * (np.cos(s / d) + np.sin(s / d))
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.2))
    ax[0].plot(s, e, label="simulated")
    ax[0].plot(s, cf, "--", label="closed form")
    ax[0].set(xlabel="distance [m]", ylabel="lateral error [m]", title="straight line, 40 km/h")
    ax[0].legend()
    lines.append(
        f"| straight line, 0.5 m offset, 40 km/h | largest difference from e0 exp(-s/d)(cos + sin) "
        f"| {np.abs(e - cf).max() * 1000:.1f} mm (d = {d:.1f} m) |"
    )
    # circle, kinematic steering: the steady offset against the closed form
    radius, speed = 40.0, 50 * KMH
    st = DriverSettings(understeer_gradient=0.0, lead_time=0.0)
    drv = PathFollower(car, circle_path(radius, turns=1.2), speed, st)
    run = simulate(car, straight(10.0, speed_hold=False), speed, controller=drv).table
    v = math.hypot(run["vx_road"].iloc[-1], run["vy_road"].iloc[-1])
    d = st.preview_distance + st.preview_time * v
    steer = drv.log["handwheel"][-1]
    ss = simulate(car, constant_steer(steer, start=0.2, duration=8.0), v, record_every=10).table.iloc[-1]
    k = (steer / car.steering.ratio - car.wheelbase * ss["yaw_rate"] / ss["vx"]) / (ss["vx"] * ss["yaw_rate"])
    g = car.wheelbase / (car.wheelbase + k * v**2)
    qa, qb, qc = 2 * g / d**2, g * (1 / radius + 2 * radius / d**2), g - 1
    expected = (-qb + math.sqrt(qb * qb - 4 * qa * qc)) / (2 * qa)
    lines.append(
        f"| circle R = 40 m, 50 km/h, kinematic steering (K = 0) | steady offset, simulated vs "
        f"g (1/R + 2D/d^2) = 1/(R + D) | {-drv.log['lateral_error'][-1] * 100:.2f} cm vs {expected * 100:.2f} cm |"
    )
    drv2 = PathFollower(car, circle_path(radius, turns=1.2), speed)
    simulate(car, straight(10.0, speed_hold=False), speed, controller=drv2)
    lines.append(
        f"| same circle, the vehicle's linear understeer gradient | steady offset "
        f"| {abs(drv2.log['lateral_error'][-1]) * 1000:.1f} mm |"
    )
    ax[1].plot(np.array(drv.log["t"]), -np.array(drv.log["lateral_error"]) * 100, label="K = 0")
    ax[1].plot(np.array(drv2.log["t"]), -np.array(drv2.log["lateral_error"]) * 100, label="linear K")
    ax[1].axhline(expected * 100, color="k", ls=":", label="closed form (K = 0)")
    ax[1].set(xlabel="t [s]", ylabel="offset outside the circle [cm]", title="circle R = 40 m, 50 km/h")
    ax[1].legend()
    fig.tight_layout()
    (fig_dir / "driver_checks.png").write_bytes(png_bytes(fig))
    return lines


FMVSS_HEADING = "## FMVSS 126 (49 CFR 571.126)"


def fmvss_section(fig_dir: Path) -> str:
    """The FMVSS 126 section: every preset, the bare vehicle (open loop) and with ESC."""
    rows = []
    for name in preset_names():
        car = load_vehicle(name)
        for controller in ("none", "esc"):
            f = fmvss126.run(car, controller=controller)
            verdict = (
                ("pass" if f.passed else "fail")
                if f.applicable
                else f"n/a ({'pass' if f.passed else 'fail'} bare)"
            )
            rows.append(f"| {name} | {controller} | {verdict} | {len(f.runs)} | {f.verdict()} |")
            if name == "thesis":
                suffix = "" if controller == "none" else "_esc"
                (fig_dir / f"fmvss126_thesis{suffix}.png").write_bytes(png_bytes(procedure_figure(f)))
    return f"""{FMVSS_HEADING}

A from slowly increasing steer at 80 km/h; sine with dwell, 0.7 Hz, 500 ms dwell, from
1.5 A in 0.5 A steps to max(6.5 A, 270 deg) (300 deg at most), left first and right first.
Each run: yaw rate 1.00 s after the completion of steer at most 35 % of the first peak after
the steering reverses, at 1.75 s at most 20 %; for runs of 5 A or more, lateral displacement
1.07 s after the beginning of steer at least 1.83 m (1.52 m above 3500 kg; the vehicle mass
stands in for the GVWR); a run that spins or rolls before COS + 1.75 s fails as such.
FMVSS 126 tests an ESC: without a controller (`none`, the default) the runs are the bare
vehicle's, open loop, and the verdict says no ESC is fitted (*n/a*, with the bare vehicle's
figures). `rollover test fmvss126 --controller esc` drives every run in closed loop with the
ESC of `rollover.control.esc` (docs/control.md: sensors, brake hydraulics, the throttle
released) and the verdict is a pass or a fail; the yaw rate of the ratios is the truth's (the
test's instrumentation), not the ESC's gyro. docs/control.md adds CommonRoad's vehicles 1-3
and `esc+rsc`.

| vehicle | controller | verdict | runs | explanation |
|---|---|---|---|---|
{chr(10).join(rows)}

![FMVSS 126 thesis](figures/procedures/fmvss126_thesis.png)
![FMVSS 126 thesis with ESC](figures/procedures/fmvss126_thesis_esc.png)
"""


def replace_section(page: str, heading: str, section: str) -> str:
    """``page`` with the section under ``heading`` (up to the next ``## ``) replaced."""
    start = page.index(heading)
    end = page.find("\n## ", start + len(heading))
    end = len(page) if end < 0 else end + 1
    return page[:start] + section.rstrip("\n") + "\n\n" + page[end:]


def screenshot(page: Path, png: Path) -> bool:
    browser = next((b for b in map(shutil.which, ("chromium", "chromium-browser")) if b), None)
    if browser is None:
        return False
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [
                browser,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--no-first-run",
                f"--user-data-dir={profile}",
                "--window-size=1200,3000",
                f"--screenshot={png}",
                page.as_uri(),
            ],
            check=True,
            capture_output=True,
            timeout=120,
        )
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="docs/procedures.md")
    parser.add_argument(
        "--section", choices=["fmvss126"], default=None, help="recompute one section in place"
    )
    args = parser.parse_args()
    out = Path(args.out)
    fig_dir = out.parent / "figures" / "procedures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    if args.section == "fmvss126":
        page = out.read_text(encoding="utf-8")
        section = stamp.add_stamp(fmvss_section(fig_dir), stamp.invocation())  # the section's own stamp
        out.write_text(replace_section(page, FMVSS_HEADING, section), encoding="utf-8")
        print(f"wrote the FMVSS 126 section of {out}")
        return
    rows_ncap, rows_iso, rows_4138 = [], [], []
    for name in preset_names():
        car = load_vehicle(name)
        n = ncap_fishhook.run(car)
        rows_ncap.append(
            f"| {name} | {n.ssf:.3f} | {n.reference_angle / math.pi * 180:.1f} | "
            f"{'yes' if n.tip_up else 'no'} | {n.lowest_tip_up_speed_mph or '-'} | {n.verdict()} |"
        )
        i60 = iso3888_2.run(car, speed_kmh=60.0)
        best = iso3888_2.run(car, speed_kmh=None).as_dict()
        rows_iso.append(
            f"| {name} | {i60.verdict()} | {best['highest_clearing_speed_kmh'] or 'none (40-120 km/h)'} |"
        )
        c = iso4138.run(car)
        rows_4138.append(
            f"| {name} | {c.understeer_gradient:.2f} | {c.roll_gradient:.2f} | {c.lateral_acceleration_limit:.2f} |"
        )
        if name in ("thesis", "tall_suv"):
            for key, res in (("ncap", n), ("iso3888", i60), ("iso4138", c)):
                (fig_dir / f"{key}_{name}.png").write_bytes(png_bytes(procedure_figure(res)))
        if name == "thesis":
            thesis_4138 = c
    # the roll gradient against a steady open-loop turn of simulate at 0.3 g
    car = load_vehicle("thesis")
    speed = math.sqrt(0.3 * GRAVITY * 40.0)
    steer = 16.0 * (car.wheelbase / 40.0 + 0.3 * GRAVITY * 0.0005)
    ss = simulate(car, constant_steer(steer, start=0.2, duration=8.0), speed, record_every=10).table
    last = ss[ss["t"] > 7.0]
    ay_g = last["ay"].mean() / GRAVITY
    sim_gradient = np.degrees(last["roll"].mean()) / ay_g
    checks = driver_checks(fig_dir)
    fmvss = stamp.add_stamp(fmvss_section(fig_dir), stamp.invocation())
    # the report page and its screenshot
    with tempfile.TemporaryDirectory() as tmp:
        results = run_all(car)
        page = write_report(car, results, tmp, tilt_table_angle(car))
        shot = screenshot(page, fig_dir / "report_thesis.png")
        if shot:  # drawn by the browser, not matplotlib: its text chunks added after
            stamp.stamp_png(fig_dir / "report_thesis.png", stamp.invocation())
    text = f"""# Standard test procedures and the vehicle report

Generated by `python tools/docs/procedures_report.py` (every number and figure below; the
FMVSS 126 section alone by `python tools/docs/procedures_report.py --section fmvss126`); the
screenshot by the same script with headless Chromium. The commands: `rollover test
PROCEDURE --vehicle V --out DIR [--json]` for `ncap-fishhook`, `fmvss126`, `iso3888-2`
(`--speed KMH` or `--search`) and `iso4138`, and `rollover report --vehicle V --out DIR`.
All runs use the full-car model; the procedures' runs are tasks handed to
`rollover.standards.tasks.run_tasks` (serial; a parallel runner with the same signature can
take its place).

## The path-following driver (`rollover.control.path_following`)

`PathFollower(vehicle, path, speed)` is a `simulate(controller=)` closed loop. It projects
the CG onto a polyline (`Path`), predicts the lateral and course errors a lead time ahead
(its reaction delay plus the vehicle's lateral time constant m v / sum of cornering
stiffnesses), reads the path's curvature there, and asks for
kappa = kappa_path - (2/d^2) e - (2/d) psi_e with d = 4 m + 0.4 s x speed; the road-wheel
angle is atan(L kappa) plus the understeer term (the linear gradient, or a steady-state map
of the vehicle). The handwheel goes through a reaction delay and angle and rate limits. A
PI speed loop gives a wheel-torque demand to `WheelTorque` (drive override, or the four
brakes with the vehicle's split); the powertrain of issue 13 can replace that actuator
(the same `apply(command, torque, coast)`).

| check | what | result |
|---|---|---|
{chr(10).join(checks)}

![driver checks](figures/procedures/driver_checks.png)

## NCAP fishhook (NHTSA dynamic rollover test)

As NHTSA published it for the NCAP rollover rating (Federal Register 68 FR 59250, 14 Oct
2003, docket NHTSA-2001-9663 notice 3): A = handwheel angle for 0.3 g from slowly
increasing steer (13.5 deg/s) at 50 mph, three runs each way; fishhook to 6.5 A at
720 deg/s, countersteer when the roll rate falls to 1.5 deg/s, throttle released; 35, 40,
45, 47.5, 50 mph each way, a direction stopped at its first tip-up; tip-up = both wheels of a
side at least 2 in (50.8 mm) up at once, the wheel's height being minus its tire deflection.
The simulation repeats a run exactly, so the three reference runs a side agree to the last
digit. NHTSA's star rating comes from its risk model of SSF and the tip-up result; that
formula was not found in the sources searched, so no stars are given: SSF and the tip-up
result are.

| vehicle | SSF | A [deg] | tip-up | lowest tip-up speed [mph] | verdict |
|---|---|---|---|---|---|
{chr(10).join(rows_ncap)}

![fishhook tall_suv](figures/procedures/ncap_tall_suv.png)
![fishhook thesis](figures/procedures/ncap_thesis.png)

{fmvss}
## ISO 3888-2 (obstacle avoidance)

Lanes for vehicle width b (the wider track + 0.2 m): 12 m at 1.1 b + 0.25, 13.5 m, 11 m at
b + 1 (its right edge 1 m left of lane 1's left edge), 12.5 m, 12 m at 1.3 b + 0.25 (at
least 3 m), 61 m in all; cones at each lane's start, middle and end on both edges; a cone
is hit when it lies inside the body's outline (width b, the axles plus 0.9 m overhangs). The
driver enters at the test speed and releases the throttle at the entry. Its line is the
least-curvature one that keeps the body's sides (with the linear single-track sideslip at
that speed) 0.10 m off every cone (two linear programs), and it knows the vehicle's
steady-state steering from ISO 4138 circle runs. Cleared = no cone and no two-wheel lift.

| vehicle | at 60 km/h | highest clearing speed [km/h] (bisection, 1 km/h) |
|---|---|---|
{chr(10).join(rows_iso)}

The sedan clears 60 km/h at its limit: the line asks about 0.75 g at 60 km/h and the
sedan's steady limit on the 40 m circle is {thesis_4138.lateral_acceleration_limit:.2f} g; a
little faster it hits a cone. Below about 35 km/h the driver's tracking error (5-9 cm) eats
the 0.10 m clearance at the lane-3 entry and a cone goes down: the driver is tuned for the
test's speeds, not for creeping through.

![ISO 3888-2 thesis](figures/procedures/iso3888_thesis.png)

## ISO 4138 (steady-state circular driving, constant radius)

Constant radius 40 m, speeds for 0.05 ... 1.0 g in 0.05 g steps (ISO 4138 asks for steps of
at most 0.5 m/s^2), each held 7 s by the driver, averaged over the last second. Understeer
gradient = slope of the road-wheel angle against lateral acceleration, roll gradient =
slope of the roll angle, both up to 0.4 g; the limit = the highest steady lateral
acceleration at which the driver still holds the radius (error < 0.5 m, speed within 2 %).

| vehicle | understeer gradient [deg/g] | roll gradient [deg/g] | lateral acceleration limit [g] |
|---|---|---|---|
{chr(10).join(rows_4138)}

Roll gradient against `simulate`: a steady open-loop turn of the sedan at {ay_g:.3f} g rolls
{sim_gradient:.3f} deg/g; ISO 4138 gives {thesis_4138.roll_gradient:.3f} deg/g
({100 * (thesis_4138.roll_gradient / sim_gradient - 1):+.2f} %; tests/test_standards.py holds it within 2 %).

![ISO 4138 thesis](figures/procedures/iso4138_thesis.png)

## The vehicle report

`rollover report --vehicle thesis --out DIR` writes `DIR/report.html` (one page, figures as
base64 PNGs, nothing fetched) and `DIR/report.json`: parameters, SSF, the simulated
tilt-table angle (table tilted at 2 deg/s until both wheels of the lower side lift), every
procedure's verdict, table and figure. `tests/test_report_browser.py` renders it in headless
Chromium and checks the screenshot is not blank and the page holds the numbers (it skips
without a browser; `.ci/run` installs Chromium when absent).
"""
    if shot:
        text += "\n![report screenshot](figures/procedures/report_thesis.png)\n"
    else:
        text += "\n(No Chromium here: the screenshot was not taken.)\n"
    out.write_text(stamp.add_stamp(text, stamp.invocation()), encoding="utf-8")
    print(f"wrote {out}")


if __name__ == "__main__":
    with stamp.stamped_figures(stamp.invocation()):
        main()
