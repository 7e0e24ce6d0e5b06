"""Our MF 6.1 evaluator against MFeval 4.3.1 outputs stored in the Open-Grid repository.

Run: python tools/validation/mfeval_check.py PATH [--tire opengrid_mf61_synthetic] [--tir FILE] [--cases FILE] [--rows]

PATH is a checkout of github Konstantinos-Chatzistavrou/Open-Grid (Apache-2.0; its .tir files
carry their own notices). Nothing of it is copied into this repository: the script reads, at
run time, ``data/validation/mf62/golden/<tire>_mfeval.csv`` (MFeval's 30 output columns, 17
digits), the operating points ``data/validation/mf62/mf62_cases.csv`` (for MFeval's
``useMode`` of each row) and the ``.tir`` file (``data/validation/mf62/tyres/`` or
``web/public/registry/tyres/``; ``--tir`` names it where the golden file's name differs, as
for MFeval's examples: ``example_MagicFormula61_Parameters`` is
``web/public/registry/tyres/mfeval-example-mf61.tir``), evaluates ``rollover.physics.mf61`` on the same inputs and prints the
largest relative differences of Fx, Fy and Mz per group of rows, three ways:

1. **as given**: the golden's slip angle and inclination fed to our evaluator unchanged;
2. **MFeval's slip measure**: MFeval's ``useMode`` with tens digit 1 (111, 211: most rows)
   evaluates the formulas with alpha* = alpha and gamma* = gamma, where Pacejka's (4.E3),
   (4.E4) and our evaluator use alpha* = tan(alpha), gamma* = sin(gamma) (tens digit 2, as in
   121 and 221). Those rows are fed to ours with atan(alpha) and asin(gamma) (PDX3, the one
   raw-gamma term of ours, compensated);
3. **and MFeval's aligning-torque forms**, expressed as per-row changes of the coefficient
   block (exact, not fitted): cos'alpha = V_cx / (V_c + 1e-6) with V_c from the raw alpha in
   the trail (ours: cos(alpha) from alpha*); cos(alpha*) in the residual torque's Dr; the raw
   inclination, and QDZ3 gamma signed rather than QDZ3 |gamma*|, in the trail's Bt and Dt;
   F_z0 = FNOMIN (not FNOMIN LFZO) and the raw inclination in the Fx arm s.

A last column repeats 3 with the trail normalised by F'z0 = FNOMIN LFZO (Pacejka's (4.E43),
and this evaluator before it followed MF-Tyre there): the part of the Mz gap that was ours.

Rows left out, and why, are counted per reason: MFeval's turn slip (``useMode`` units digit
2), its low-speed reductions (|Vx| <= VXLOW), reverse running (ours is forward only), and
inputs outside the file's ranges where MFeval's limit checks (hundreds digit 1) clip them.
A relative difference is |ours - MFeval| / max(|MFeval|, floor), floor 1e-3 Fz for forces
and 1e-3 Fz R0 for Mz (where a value passes through zero). ``--rows`` prints every compared row. docs/tires.md explains the
result.
"""

from __future__ import annotations

import argparse
import csv
import math
import re
import tempfile
from pathlib import Path

import numpy as np

from rollover.physics import mf61
from rollover.vehicle import tir

EPS_V = 1e-6  # MFeval's epsilon_v in V_c' = V_c + eps_v (4.E6a)


def _tir_copy(path: Path, folder: Path) -> Path:
    """A copy of the file our reader accepts: a section header that repeats (Open-Grid's files
    have two [MODEL] sections) is renamed, so its entries stay out of the first one."""
    seen: set[str] = set()
    lines = []
    for line in path.read_text(errors="replace").splitlines():
        match = re.match(r"\s*\[(\w+)\]", line)
        if match:
            name = match.group(1).upper()
            if name in seen:
                line = f"[{name}_REPEATED_{len(seen)}]"
            seen.add(name)
        lines.append(line)
    copy = folder / path.name
    copy.write_text("\n".join(lines) + "\n")
    return copy


def _find_tir(root: Path, name: str) -> Path:
    for folder in ("data/validation/mf62/tyres", "web/public/registry/tyres"):
        path = root / folder / f"{name}.tir"
        if path.exists():
            return path
    raise SystemExit(f"no {name}.tir under data/validation/mf62/tyres or web/public/registry/tyres")


def _rows(path: Path) -> list[dict[str, float]]:
    with path.open() as fh:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def _group(case: dict[str, float], row: dict[str, float]) -> str:
    mode = int(case["usemode"])
    if mode % 100 // 10 == 2:
        return f"useMode {mode}: alpha* = tan(alpha)"
    if mode // 100 == 2:
        return f"useMode {mode}: no limit checks"
    if case["p_rel"] not in (0.0, 1.0):
        return "inflation pressure 0.7-1.3 NOMPRES"
    if case["vx_rel"] != 1.0:
        return "speed 5-33 m/s"
    kappa, alpha, gamma = row["kappa"], row["alpha"], row["gamma"]
    if gamma != 0.0 and kappa == 0.0:
        return "camber, pure side slip"
    if kappa != 0.0 and alpha != 0.0:
        return "combined slip (with/without camber)"
    if kappa != 0.0:
        return "pure longitudinal slip"
    return "pure side slip"


def _left_out(case: dict[str, float], row: dict[str, float], tire: tir.TirFile) -> str | None:
    if not all(math.isfinite(row[k]) for k in ("Fx", "Fy", "Mz")):
        return "MFeval returned NaN"
    mode = int(case["usemode"])
    if mode % 10 == 2 or row["phit"] != 0.0:
        return "turn slip (useMode units digit 2)"
    vx = row["Vx"]
    if vx < 0.0:
        return "reverse running"
    if mode // 100 == 1:
        vxlow = tire.value("VXLOW", 1.0)
        if abs(vx) <= vxlow or abs(vx) * (1.0 + abs(math.tan(row["alpha"]))) < vxlow:
            return "MFeval's low-speed reductions (|Vx| <= VXLOW)"
        checks = (
            ("FZ", row["Fz"], tire.value("FZMIN", 0.0), tire.value("FZMAX", math.inf)),
            ("KPU", row["kappa"], tire.value("KPUMIN", -math.inf), tire.value("KPUMAX", math.inf)),
            ("ALP", row["alpha"], tire.value("ALPMIN", -math.inf), tire.value("ALPMAX", math.inf)),
            ("CAM", row["gamma"], tire.value("CAMMIN", -math.inf), tire.value("CAMMAX", math.inf)),
            ("PRES", row["P"], tire.value("PRESMIN", 0.0), tire.value("PRESMAX", math.inf)),
        )
        for name, value, low, high in checks:
            if not low <= value <= high:
                return f"outside the file's {name}MIN/{name}MAX (MFeval clips)"
    return None


def _mfeval_forms(block: np.ndarray, alpha_in: float, gamma_in: float, row, tan_slip: bool) -> np.ndarray:
    """A copy of ``block`` whose aligning torque uses MFeval's forms at this operating point."""
    b = block.copy()
    alpha, gamma, vx = row["alpha"], row["gamma"], row["Vx"]
    ours_cos = math.cos(alpha_in)  # ours: cos'alpha = 1 / sqrt(1 + tan^2 alpha_in)
    vc = vx / math.cos(alpha)  # MFeval: V_c from V_sy = tan(alpha) |V_cx|, the raw alpha
    b[mf61.LTR] *= (vx / (vc + EPS_V)) / ours_cos
    alpha_star = math.tan(alpha) if tan_slip else alpha
    residual = math.cos(alpha_star) / ours_cos  # MFeval's Dr carries cos(alpha*)
    b[mf61.LRES] *= residual
    b[mf61.LKZC] *= residual
    gs = math.sin(gamma_in)  # our gamma*
    if gamma != 0.0:
        ratio = gamma / gs  # MFeval's Bt, Dt and s take the raw inclination
        b[mf61.QBZ4] *= ratio
        b[mf61.QBZ5] *= ratio
        b[mf61.QDZ3] *= ratio * math.copysign(1.0, gamma)  # QDZ3 gamma, not QDZ3 |gamma*|
        b[mf61.QDZ4] *= ratio * ratio
        b[mf61.SSZ3] *= ratio
        b[mf61.SSZ4] *= ratio
    b[mf61.SSZ2] *= b[mf61.LFZO]  # s = R0 (SSZ1 + SSZ2 Fy / FNOMIN + ...)
    return b


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("open_grid", type=Path, help="a checkout of Konstantinos-Chatzistavrou/Open-Grid")
    ap.add_argument("--tire", default="opengrid_mf61_synthetic", help="the golden file's tire name")
    ap.add_argument("--tir", type=Path, help="the .tir file, when its name is not the golden file's")
    ap.add_argument("--cases", type=Path, help="the operating points (default: mf62_cases.csv)")
    ap.add_argument("--rows", action="store_true", help="print every compared row")
    args = ap.parse_args()
    root = args.open_grid
    golden = _rows(root / "data/validation/mf62/golden" / f"{args.tire}_mfeval.csv")
    cases = _rows(args.cases or root / "data/validation/mf62/mf62_cases.csv")
    if len(cases) != len(golden):
        raise SystemExit(f"{len(golden)} golden rows but {len(cases)} operating points")
    with tempfile.TemporaryDirectory() as folder:
        tire = tir.read_tir(_tir_copy(args.tir or _find_tir(root, args.tire), Path(folder)))
    r0 = tire.value("UNLOADED_RADIUS")
    blocks: dict[float, np.ndarray] = {}
    table: dict[str, np.ndarray] = {}
    counts: dict[str, int] = {}
    left_out: dict[str, int] = {}
    book_gap: dict[str, float] = {}  # largest |Mz difference| [N m] with the trail by F'z0
    for case, row in zip(cases, golden, strict=True):
        reason = _left_out(case, row, tire)
        if reason:
            left_out[reason] = left_out.get(reason, 0) + 1
            continue
        tan_slip = int(case["usemode"]) % 100 // 10 == 2
        block = blocks.setdefault(row["P"], mf61.pack_coefficients(tire, pressure=row["P"]))
        fz, kappa, alpha, gamma = row["Fz"], row["kappa"], row["alpha"], row["gamma"]
        alpha_in, gamma_in = (alpha, gamma) if tan_slip else (math.atan(alpha), math.asin(gamma))
        slip_block = block.copy()
        if gamma_in != 0.0:
            slip_block[mf61.PDX3] *= (gamma / gamma_in) ** 2  # ours: PDX3 times the raw inclination
        matched = _mfeval_forms(slip_block, alpha_in, gamma_in, row, tan_slip)
        book_trail = matched.copy()
        book_trail[mf61.LTR] /= book_trail[mf61.LFZO]  # Dt0 with R0 / F'z0 (Pacejka's 4.E43)
        variants = (
            mf61.evaluate(block, fz, kappa, alpha, gamma)[0],
            mf61.evaluate(slip_block, fz, kappa, alpha_in, gamma_in)[0],
            mf61.evaluate(matched, fz, kappa, alpha_in, gamma_in)[0],
            mf61.evaluate(book_trail, fz, kappa, alpha_in, gamma_in)[0],
        )
        ref = np.array([row["Fx"], row["Fy"], row["Mz"]])
        floor = np.array([1e-3 * fz, 1e-3 * fz, 1e-3 * fz * r0])
        rel = np.array(
            [np.abs(v - ref) / np.maximum(np.abs(ref), floor) for v in variants]
        )  # (4 variants, 3)
        group = _group(case, row)
        table[group] = np.maximum(table.get(group, 0.0), rel)
        book_gap[group] = max(book_gap.get(group, 0.0), abs(variants[3][2] - ref[2]))
        counts[group] = counts.get(group, 0) + 1
        if args.rows:
            print(
                f"{group:38s} Fz {fz:7.1f} kappa {kappa:+.3f} alpha {alpha:+.3f} gamma {gamma:+.4f}"
                f"  Mz {ref[2]:+10.4f}  rel Fx/Fy/Mz: as given {rel[0, 0]:.1e} {rel[0, 1]:.1e} {rel[0, 2]:.1e}"
                f"  slip measure {rel[1, 0]:.1e} {rel[1, 1]:.1e} {rel[1, 2]:.1e}  + Mz forms {rel[2, 2]:.1e}  trail by F'z0 {rel[3, 2]:.1e}"
            )
    print(
        f"{args.tire}: MFeval 4.3.1 (Open-Grid golden file) against rollover.physics.mf61, largest relative difference"
    )
    head = ("as given", "MFeval slip measure", "+ its Mz forms")
    print(
        f"{'rows':38s} {'n':>3s} | "
        + " | ".join(f"{h:^23s}" for h in head)
        + " | Mz, trail by F'z0: rel, N m"
    )
    print(f"{'':38s} {'':3s} | " + " | ".join(f"{'Fx      Fy      Mz':^23s}" for _ in head) + " |")
    total = np.zeros((4, 3))

    def cells(rel: np.ndarray, gap: float) -> str:
        return (
            " | ".join(" ".join(f"{x:7.1e}" for x in rel[v]) for v in range(3))
            + f" | {rel[3, 2]:7.1e} {gap:6.2f}"
        )

    for group in sorted(table):
        total = np.maximum(total, table[group])
        print(f"{group:38s} {counts[group]:3d} | {cells(table[group], book_gap[group])}")
    print(f"{'all compared rows':38s} {sum(counts.values()):3d} | {cells(total, max(book_gap.values()))}")
    for reason, n in sorted(left_out.items()):
        print(f"left out: {n:3d} rows, {reason}")


if __name__ == "__main__":
    main()
