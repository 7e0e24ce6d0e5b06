"""The frontier of the lift probability's calibration across the two truth families.

Run: python tools/analysis/lift_recalibration.py OURS_DIR COMMONROAD_DIR

Each DIR is written by ``rollover evaluate --out DIR`` (its ``calibration.csv``): OURS_DIR the
default battery (our full car as the truth), COMMONROAD_DIR the CommonRoad check battery
(docs/batteries/commonroad_check.toml). Prints, per family, the reliability bins of the lift
probability as the monitor reports it (the samples that ``rollover.evaluation`` scores: those
whose horizon is still open), then the same after the best monotone recalibration map fitted
on the two families pooled (pool-adjacent-violators on the probability), and after a map
fitted on each family alone. Where the families need corrections of opposite sign in the
same probability range, no map of the probability alone puts every bin of both within 0.1:
that is the frontier docs/evaluation.md quotes.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import isotonic_regression

EDGES = np.linspace(0.0, 1.0, 11)
MIN_SAMPLES = 20  # a bin counts from 20 samples (the rule)


def load(folder: str) -> pd.DataFrame:
    """The scored lift samples of a battery: the probability and whether the lift came."""
    cal = pd.read_csv(Path(folder) / "calibration.csv")
    cal = cal[cal["lift_open"].astype(bool)]
    return pd.DataFrame({"p": cal["p_lift"].to_numpy(float), "y": cal["lift_within_horizon"].astype(float)})


def isotonic(p: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pool-adjacent-violators (scipy's): the non-decreasing step map p -> frequency.

    Returns the upper knot (the largest p) of each pooled block and the block's frequency.
    """
    order = np.argsort(p, kind="stable")
    ps, ys = p[order], y[order]
    fit = isotonic_regression(ys)
    starts = fit.blocks[:-1]
    knots = ps[fit.blocks[1:] - 1]
    return knots, fit.x[starts]


def apply(knots: np.ndarray, values: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The step map at p (the block whose upper knot is the first at or above p)."""
    i = np.minimum(np.searchsorted(knots, p, side="left"), len(knots) - 1)
    return values[i]


def worst_bin(p: np.ndarray, y: np.ndarray) -> tuple[float, list[str]]:
    """The largest |mean predicted - observed| over bins of >= MIN_SAMPLES, and the bins."""
    worst = 0.0
    rows = []
    idx = np.clip(np.digitize(p, EDGES[1:-1]), 0, len(EDGES) - 2)
    for b in range(len(EDGES) - 1):
        sel = idx == b
        n = int(sel.sum())
        if n < MIN_SAMPLES:
            continue
        gap = float(p[sel].mean() - y[sel].mean())
        worst = max(worst, abs(gap))
        rows.append(f"{EDGES[b]:.1f}-{EDGES[b + 1]:.1f}: {p[sel].mean():.2f} vs {y[sel].mean():.2f} ({n})")
    return worst, rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ours")
    ap.add_argument("commonroad")
    args = ap.parse_args()
    fam = {"ours": load(args.ours), "commonroad": load(args.commonroad)}
    pooled = pd.concat(fam.values(), ignore_index=True)
    maps = {"pooled": isotonic(pooled["p"].to_numpy(), pooled["y"].to_numpy())}
    for name, d in fam.items():
        maps[name] = isotonic(d["p"].to_numpy(), d["y"].to_numpy())
    for name, d in fam.items():
        p, y = d["p"].to_numpy(), d["y"].to_numpy()
        worst, rows = worst_bin(p, y)
        brier = float(np.mean((p - y) ** 2))
        print(f"{name}: {len(d)} samples, Brier {brier:.3f}, worst bin {worst:.2f} as reported")
        for r in rows:
            print(f"    {r}")
        for m in ("pooled", *fam):
            q = apply(*maps[m], p)
            w, _ = worst_bin(q, y)
            print(f"  map fitted on {m}: Brier {np.mean((q - y) ** 2):.3f}, worst bin {w:.2f}")


if __name__ == "__main__":
    main()
