"""tall_suv fishhook at 50 mph: the thesis tire against its MF 6.1 fit (docs/tires.md).

Run: python tools/analysis/mf61_fishhook.py [--json]

Fits an MF 6.1 property file to tall_suv's thesis tire (rollover.vehicle.tire_fit: same peak
friction, cornering and longitudinal slip stiffness), runs the NHTSA fishhook (6.5 x the
reference steer angle) at 50 mph on both tires and prints the two-wheel-lift and
rollover times, and the peak lateral force and cornering stiffness of both tires at the
static front load.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

from rollover import load_vehicle, reference_steer_angle, simulate
from rollover.maneuvers import standard as M
from rollover.physics import mf61
from rollover.physics.tire import lateral_curve
from rollover.units import MPH
from rollover.vehicle import tir
from rollover.vehicle.tire_fit import fit_mf61_to_thesis


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--speed-mph", type=float, default=50.0)
    args = ap.parse_args()
    thesis = load_vehicle("tall_suv")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "tall_suv_fit.tir"
        path.write_text(fit_mf61_to_thesis(thesis), encoding="utf-8")
        mf = thesis.with_changes(tire={"model": "mf61", "file": str(path)})
        block = mf61.pack_coefficients(tir.read_tir(path))
        man = M.fishhook(6.5 * reference_steer_angle(thesis))
        out = {}
        for label, v in (("thesis", thesis), ("mf61", mf)):
            r = simulate(v, man, speed=args.speed_mph * MPH)
            out[f"{label}_two_wheel_lift_s"] = r.events["two_wheel_lift"]
            out[f"{label}_rollover_s"] = r.events["rollover"]
            out[f"{label}_peak_ay_g"] = float(np.abs(r.table["ay"]).max() / 9.80665)
        fz = thesis.static_loads[0]
        alphas = np.radians(np.linspace(0.0, 15.0, 301))
        fy_thesis = lateral_curve(thesis, fz, alphas)
        fy_mf = mf61.evaluate(block, fz, 0.0, -alphas)[:, 1]
        out["static_front_load_n"] = fz
        out["thesis_peak_fy_n"] = float(fy_thesis.max())
        out["mf61_peak_fy_n"] = float(fy_mf.max())
        out["thesis_cornering_stiffness_n_per_deg"] = float(fy_thesis[1] / np.degrees(alphas[1]))
        out["mf61_cornering_stiffness_n_per_deg"] = float(fy_mf[1] / np.degrees(alphas[1]))
        out["thesis_peak_slip_angle_deg"] = float(np.degrees(alphas[np.argmax(fy_thesis)]))
        out["mf61_peak_slip_angle_deg"] = float(np.degrees(alphas[np.argmax(fy_mf)]))
        t1, t2 = out["thesis_two_wheel_lift_s"], out["mf61_two_wheel_lift_s"]
        out["lift_difference_s"] = None if t1 is None or t2 is None else t2 - t1
    if args.json:
        print(json.dumps(out))
        return
    for k, v in out.items():
        print(f"{k:42s} {v if v is None or isinstance(v, str) else f'{v:.4g}'}")


if __name__ == "__main__":
    main()
