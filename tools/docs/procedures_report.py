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
import templates  # tools/docs/templates.py: the page's prose (templates/procedures/)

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
    return fmvss_render(rows)


def fmvss_render(rows: list[str]) -> str:
    """The FMVSS 126 section from its table's rows."""
    return templates.fill("procedures/fmvss126", heading=FMVSS_HEADING, rows="\n".join(rows)) + "\n"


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
    old = out.read_text(encoding="utf-8") if out.exists() else ""
    text = render(
        checks, rows_ncap, fmvss, rows_iso, rows_4138, thesis_4138, ay_g, sim_gradient, shot, kept_sections(old)
    )
    out.write_text(stamp.add_stamp(text, stamp.invocation()), encoding="utf-8")
    print(f"wrote {out}")


# sections of docs/procedures.md written by hand, between <!-- NAME:begin --> and
# <!-- NAME:end -->: the script keeps them where they stand, before the vehicle report
HAND_WRITTEN = ("steering-robot", "tilt-table-lip")


def kept_sections(old: str) -> str:
    """The hand-written sections of the page as it stands, markers included, in order."""
    blocks = []
    for name in HAND_WRITTEN:
        begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
        if begin in old and end in old:
            blocks.append(begin + old.split(begin, 1)[1].split(end, 1)[0] + end + "\n\n")
    return "".join(blocks)


def render(
    checks, rows_ncap, fmvss, rows_iso, rows_4138, thesis_4138, ay_g, sim_gradient, shot, hand_written=""
) -> str:
    """The page (without its stamp): the tables' rows, the FMVSS 126 section (stamped), the
    sedan's ISO 4138 result, the open-loop turn's lateral acceleration [g] and roll gradient
    [deg/g], whether the screenshot was taken, and the page's hand-written sections
    (:func:`kept_sections`)."""
    text = templates.fill(
        "procedures/page",
        driver_checks="\n".join(checks),
        ncap_rows="\n".join(rows_ncap),
        fmvss126=fmvss,
        iso3888_rows="\n".join(rows_iso),
        sedan_limit=f"{thesis_4138.lateral_acceleration_limit:.2f}",
        iso4138_rows="\n".join(rows_4138),
        turn_ay=f"{ay_g:.3f}",
        turn_gradient=f"{sim_gradient:.3f}",
        iso_gradient=f"{thesis_4138.roll_gradient:.3f}",
        gradient_difference=f"{100 * (thesis_4138.roll_gradient / sim_gradient - 1):+.2f}",
        hand_written=hand_written,
    )
    shot_line = (
        templates.fill("procedures/screenshot") if shot else templates.fill("procedures/no_screenshot")
    )
    return text + "\n\n" + shot_line + "\n"


if __name__ == "__main__":
    with stamp.stamped_figures(stamp.invocation()):
        main()
