"""Peak memory of ``rollover run`` over an hour of multi-rate MDF4 (issue 15).

Run: python benchmarks/long_mdf.py [--minutes 60]

Writes a synthetic drive to a temporary MDF4 file, a fragment at a time: the IMU (lateral
acceleration, yaw and roll rate; forward-right-down, in g and deg/s), the four suspension
deflections [mm] and the tilt [deg] at 100 Hz, the wheel speed [km/h] at 50 Hz and the
steering-wheel angle [deg] at 10 Hz, with its signal map. Then runs ``rollover run LOG
--signals MAP --no-plot`` in a child process (the streaming MDF reader, the aligner, the
monitor, the black box) and prints the child's peak resident memory and the time, first
for half a minute of the same drive (the interpreter, numba, pandas: the floor) then for
the whole length.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from rollover.units import DEG, GRAVITY, KMH

GROUPS = {  # rate [Hz] -> channels (MDF name, unit, our column, factor from SI)
    100: [
        ("LatAcc", "g", "meas_ay", -1 / GRAVITY),
        ("YawRate", "deg/s", "meas_yaw_rate", -1 / DEG),
        ("RollRate", "deg/s", "meas_roll_rate", 1 / DEG),
        ("SuspFL", "mm", "meas_susp_fl", 1e3),
        ("SuspFR", "mm", "meas_susp_fr", 1e3),
        ("SuspRR", "mm", "meas_susp_rr", 1e3),
        ("SuspRL", "mm", "meas_susp_rl", 1e3),
        ("Tilt", "deg", "meas_tilt", 1 / DEG),
    ],
    50: [("WheelSpeed", "km/h", "meas_vx", 1 / KMH)],
    10: [("SteerAngle", "deg", "meas_handwheel", 1 / DEG)],
}


def drive(t: np.ndarray, rng) -> dict[str, np.ndarray]:
    """A gentle weave at 20-25 m/s with sensor noise (SI, ISO 8855)."""
    steer = 0.3 * np.sin(2 * np.pi * 0.1 * t)
    ay = 2.0 * np.sin(2 * np.pi * 0.1 * t - 0.3)
    n = t.size
    return {
        "meas_vx": 22.0 + 2.0 * np.sin(2 * np.pi * t / 600) + 0.02 * rng.standard_normal(n),
        "meas_ay": ay + 0.05 * rng.standard_normal(n),
        "meas_yaw_rate": ay / 22.0 + 0.002 * rng.standard_normal(n),
        "meas_roll_rate": 0.01 * np.cos(2 * np.pi * 0.1 * t) + 0.002 * rng.standard_normal(n),
        # the body rolls outward: a left turn (ay > 0) compresses the right side (the log's
        # plausibility check refuses an inward roll, issue 26)
        "meas_susp_fl": -0.005 * ay / 2 + 1e-4 * rng.standard_normal(n),
        "meas_susp_fr": 0.005 * ay / 2 + 1e-4 * rng.standard_normal(n),
        "meas_susp_rr": 0.005 * ay / 2 + 1e-4 * rng.standard_normal(n),
        "meas_susp_rl": -0.005 * ay / 2 + 1e-4 * rng.standard_normal(n),
        "meas_tilt": 0.01 * ay / 2 + 1e-3 * rng.standard_normal(n),
        "meas_handwheel": steer,
    }


def write_mdf(path: Path, seconds: float, piece_s: float = 60.0) -> int:
    from asammdf import MDF, Signal

    rng = np.random.default_rng(0)
    mdf = MDF(version="4.10")
    samples = 0
    for k, start in enumerate(np.arange(0.0, seconds, piece_s)):
        for g, (rate, channels) in enumerate(GROUPS.items()):
            t = start + np.arange(int(round(min(piece_s, seconds - start) * rate))) / rate
            values = drive(t, rng)
            sigs = [Signal(values[col] * f, t, name=name, unit=unit) for name, unit, col, f in channels]
            if k == 0:
                mdf.append(sigs, comment=f"{rate} Hz")
            else:
                mdf.extend(g, [(t, None), *((s.samples, None) for s in sigs)])
            samples += t.size * len(channels)
    mdf.save(path, overwrite=True)
    mdf.close()
    return samples


def signal_map(path: Path) -> None:
    lines = ['[frame]\nimu = "frd"\n', "[clock]\nrate_hz = 100\n"]
    for rate, channels in GROUPS.items():
        for name, unit, col, _ in channels:
            lines.append(f'[signals.{col}]\nchannel = "{name}"\nunit = "{unit}"\nrate_hz = {rate}\n')
    lines[-1] = lines[-1].rstrip("\n") + '\nalign = "hold"\n'  # the steering angle: held between its samples
    path.write_text("\n".join(lines))


def run_child(log: Path, smap: Path, out: Path) -> tuple[float, float, int]:
    """``rollover run`` in a child process: (wall time [s], its peak RSS [MB], rows written)."""
    src = Path(__file__).resolve().parents[1] / "src"
    cmd = [
        sys.executable,
        "-m",
        "rollover",
        "run",
        str(log),
        "--signals",
        str(smap),
        "--vehicle",
        "thesis",
        "--out",
        str(out),
        "--no-plot",
        "--json",
    ]
    t0 = time.perf_counter()
    child = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env={"PYTHONPATH": str(src), "PATH": ""}
    )
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - t0
    if status:
        sys.exit(f"rollover run failed: {child.stderr.read().decode().strip()}")
    with open(out / "monitor.csv") as fh:
        rows = sum(1 for _ in fh) - 1
    return wall, usage.ru_maxrss / 1024, rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        smap = tmp / "map.toml"
        signal_map(smap)
        for label, minutes in (("baseline", 0.5), ("long", args.minutes)):
            log = tmp / f"{label}.mf4"
            samples = write_mdf(log, minutes * 60.0)
            wall, peak_mb, rows = run_child(log, smap, tmp / label)
            print(
                f"{label}: {minutes:g} min of MDF4 ({log.stat().st_size / 1e6:.1f} MB, {samples} samples) "
                f"-> {rows} rows on the 100 Hz clock in {wall:.0f} s; peak resident memory {peak_mb:.0f} MB",
                flush=True,
            )


if __name__ == "__main__":
    main()
