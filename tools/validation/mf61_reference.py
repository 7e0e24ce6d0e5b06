"""Reference values of the MF 6.1 test tire from an independent open implementation.

Run: python tools/validation/mf61_reference.py --tyredyn PATH [--out tests/data/tires/sample_mf61_reference.csv]

PATH is a checkout of TyreDyn (github NiekvanRossem/TyreDyn, MIT licence, an MF 6.1/6.2
implementation in Python following Pacejka 2012 and MFeval). It needs numpy and pydantic;
run this script with an interpreter that has them (it imports only TyreDyn, not rollover).
The script evaluates tests/data/tires/sample_mf61.tir (the project's own coefficients)
on a grid of loads, slip ratios, slip angles, inclinations and pressures, and writes
combined-slip Fx, Fy, Mz. Harness choices (docs/tires.md):

- absent coefficients read as 0 and absent scaling factors as 1 (as rollover.physics.mf61 does);
- the speed is 1e5 m/s so that TyreDyn's low-speed regularisation V_c + eps_v (a
  0.6 % change of cos'alpha at 16.7 m/s) vanishes: rollover's evaluator has none;
- TyreDyn's Et (4.E44) multiplies atan(Bt Ct alpha_t) by pi/2 where Pacejka (2012)
  and the MF-Tyre manual have 2/pi: the script corrects that one factor in a temporary
  copy of the checkout.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TIRE = ROOT / "tests" / "data" / "tires" / "sample_mf61.tir"
PI_HALF = "* np.pi / 2 * self.atan(BT * CT * alpha_t))"
TWO_OVER_PI = "* 2.0 / np.pi * self.atan(BT * CT * alpha_t))"

LOADS = (2000.0, 4000.0, 6000.0)
SLIP_RATIOS = (0.0, 0.05, -0.1)
SLIP_ANGLES = (0.0, 0.03, -0.1)
INCLINATIONS = (0.0, 0.03)
PRESSURES = (220000.0, 180000.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tyredyn", required=True, type=Path, help="a TyreDyn checkout")
    ap.add_argument("--out", type=Path, default=TIRE.with_name("sample_mf61_reference.csv"))
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        copy = Path(folder) / "tyredyn"
        shutil.copytree(args.tyredyn / "src", copy / "src")
        trail = copy / "src" / "modules" / "trail" / "trail_mf6x.py"
        text = trail.read_text()
        if PI_HALF not in text:
            sys.exit("the TyreDyn checkout differs from the one this script knows (Et factor not found)")
        trail.write_text(text.replace(PI_HALF, TWO_OVER_PI))
        for module in ("radius_and_deflection/radius_mf62.py",):
            path = copy / "src" / "modules" / module
            path.write_text(path.read_text().replace("import matplotlib.pyplot as plt\n", ""))
        path = copy / "src" / "tyre_models" / "magic_formula_61.py"
        path.write_text(path.read_text().replace("from jedi import settings\n", ""))
        (copy / "data").mkdir()
        shutil.copy(TIRE, copy / "data" / TIRE.name)
        sys.path.insert(0, str(copy))
        import numpy as np
        import src.tyre_models.base_tyre as base
        from src.initialize_tyre import Tyre

        original = base.TyreBase.__getattr__

        def getattr_with_defaults(self, item):
            try:
                return original(self, item)
            except AttributeError:
                if item.isupper():
                    return 1.0 if (item.startswith("L") or item == "Q_RE0") else 0.0
                try:
                    return object.__getattribute__(self, "_" + item)
                except AttributeError:
                    raise AttributeError(item) from None

        base.TyreBase.__getattr__ = getattr_with_defaults
        tyre = Tyre(TIRE.name, validate=False, print_status=False, check_limits=False)
        rows = []
        for fz, kappa, alpha, gamma, pressure in itertools.product(
            LOADS, SLIP_RATIOS, SLIP_ANGLES, INCLINATIONS, PRESSURES
        ):
            a, k, f = np.array([alpha]), np.array([kappa]), np.array([fz])
            kw = {"IA": np.array([gamma]), "P": np.array([pressure]), "VX": np.array([1.0e5])}
            fx = float(np.ravel(tyre.find_fx_combined(a, k, f, **kw))[0])
            fy = float(np.ravel(tyre.find_fy_combined(a, k, f, **kw))[0])
            mz = float(np.ravel(tyre.find_mz_combined(a, k, f, **kw))[0])
            rows.append((fz, kappa, alpha, gamma, pressure, fx, fy, mz))
    with args.out.open("w", newline="") as fh:
        fh.write(
            "# MF 6.1 reference values of sample_mf61.tir from TyreDyn; tools/validation/mf61_reference.py\n"
        )
        w = csv.writer(fh)
        w.writerow(
            (
                "fz_n",
                "slip_ratio",
                "slip_angle_rad",
                "inclination_rad",
                "pressure_pa",
                "fx_n",
                "fy_n",
                "mz_nm",
            )
        )
        for r in rows:
            w.writerow([f"{x:.10g}" for x in r])
    print(f"wrote {len(rows)} rows to {args.out}")


if __name__ == "__main__":
    main()
