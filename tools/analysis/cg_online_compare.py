"""Compare two `rollover evaluate` outputs: online CG off against on (docs/estimation.md).

Run: python tools/analysis/cg_online_compare.py OFF_DIR ON_DIR

Prints a markdown table of the mismatched runs' figures from each directory's evaluation.json
and whether ON meets session 6's criterion against OFF;
the split by vehicle and seed (runs.csv: the file's and the run's starting CG error, the runs
that never lift with a warning, the rollovers warned before the lift); and, where a directory's
runs had a lead-in drive (the battery's ``lead_in``), how close the lead-in's CG-height estimate
came to each run's truth.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

KEYS = (
    ("nuisance_rate", "nuisance rate", "lower"),
    ("rollover_warned_before_lift_rate", "rollover warned before lift", "higher"),
    ("rollover_warned_before_rollover_rate", "rollover warned before rollover", "higher"),
    ("tip_up_detection_rate", "tip-up detection", "higher"),
    ("lead_time_median_s", "lead median [s]", "higher"),
    ("lead_time_p5_s", "lead p5 [s]", "higher"),
    ("over_warning_rate", "over-warning rate", "lower"),
    ("normal_driving_alerts", "normal-driving alerts", "lower"),
    ("brier_score", "Brier (rollover)", "lower"),
    ("brier_score_lift", "Brier (lift)", "lower"),
    ("roll_prediction_error_1000ms_median", "roll error at 1 s / peak roll, median", "lower"),
    ("roll_prediction_error_1000ms_rollover_runs_median", "the same, rollover runs", "lower"),
)


# session 6's criterion: no worse on each of these, better on at least one
CRITERION = (
    "nuisance_rate",
    "rollover_warned_before_lift_rate",
    "lead_time_median_s",
    "brier_score",
    "normal_driving_alerts",
)


def main() -> None:
    off, on = (json.loads((Path(d) / "evaluation.json").read_text()) for d in sys.argv[1:3])
    print("| figure | online CG off | online CG on | better |\n|---|---|---|---|")
    for key, label, better in KEYS:
        a, b = off.get(key), on.get(key)
        if a is None or b is None:
            continue
        verdict = "=" if a == b else ("on" if (b < a) == (better == "lower") else "off")
        print(f"| {label} | {a:.4g} | {b:.4g} | {verdict} |")
    better, worse = [], []
    for key, label, direction in KEYS:
        if key not in CRITERION or off.get(key) is None or on.get(key) is None:
            continue
        a, b = off[key], on[key]
        if a != b:
            (better if (b < a) == (direction == "lower") else worse).append(label)
    verdict = "meets" if better and not worse else "does not meet"
    print(
        f"\ncriterion (no worse on {', '.join(CRITERION)}; better on one): on is better on "
        f"{', '.join(better) or 'none'}, worse on {', '.join(worse) or 'none'}: it {verdict} it"
    )
    print(f"\nruns: {off.get('runs')} / {on.get('runs')}")
    by_seed(Path(sys.argv[1]), Path(sys.argv[2]))
    for d in sys.argv[1:3]:
        lead_in_table(Path(d))


def _threshold_runs(directory: Path) -> pd.DataFrame:
    runs = pd.read_csv(directory / "runs.csv")
    return runs[(runs["kind"] == "threshold") & runs["mismatched"].astype(bool)]


def by_seed(off_dir: Path, on_dir: Path) -> None:
    """Per vehicle and seed: the CG errors and the two warning counts, off against on."""
    from rollover.evaluation.plan import _vehicle

    off, on = _threshold_runs(off_dir), _threshold_runs(on_dir)
    if "truth_cg_height_m" not in off or "truth_cg_height_m" not in on:
        return  # no lead-in: runs.csv has no CG columns
    print(
        "\n| vehicle | seed | file's CG error [%] | the run's starting CG error, on [%] "
        "| warnings in no-lift runs, off | on | rollovers warned before the lift, off | on |"
        "\n|---|---|---|---|---|---|---|---|"
    )
    for (vehicle, seed), a in off.groupby(["vehicle", "seed"]):
        b = on[(on["vehicle"] == vehicle) & (on["seed"] == seed)]
        truth = float(a["truth_cg_height_m"].iloc[0])
        file_error = 100 * (_vehicle(vehicle).body.cg_height - truth) / truth
        start = 100 * (float(b["start_cg_height_m"].median()) - truth) / truth
        cells = []
        for col, mask in (("first_warning", "no_lift"), ("rollover_warned_before_lift", "rolled")):
            for runs in (a, b):
                sel = ~runs["lifted"].astype(bool) if mask == "no_lift" else runs["rolled_over"].astype(bool)
                hit = (
                    runs.loc[sel, col].notna() if col == "first_warning" else runs.loc[sel, col].astype(bool)
                )
                cells.append(f"{int(hit.sum())}/{int(sel.sum())}" if sel.any() else "-")
        print(f"| {vehicle} | {seed} | {file_error:+.1f} | {start:+.1f} | " + " | ".join(cells) + " |")


def lead_in_table(directory: Path) -> None:
    """The lead-in's CG-height estimates against the truth, by vehicle (when the runs had one)."""
    runs = pd.read_csv(directory / "runs.csv")
    if "lead_in_cg_height_m" not in runs or runs["lead_in_cg_height_m"].isna().all():
        return
    # one lead-in per (vehicle, seed, mismatch): the runs that share it repeat it
    lead = runs.drop_duplicates(["vehicle", "seed", "mismatched"])
    print(f"\nlead-in CG-height estimates ({directory}): {len(lead)} lead-ins")
    print("| vehicle | seed | truth [m] | estimate [m] | sigma [m] | error [%] | within 3 sigma | updates |")
    print("|---|---|---|---|---|---|---|---|")
    for _, r in lead.iterrows():
        err = r["lead_in_cg_height_m"] - r["truth_cg_height_m"]
        print(
            f"| {r['vehicle']} | {r['seed']} | {r['truth_cg_height_m']:.3f} | {r['lead_in_cg_height_m']:.3f} "
            f"| {r['lead_in_cg_height_sigma_m']:.3f} | {100 * err / r['truth_cg_height_m']:+.1f} "
            f"| {'yes' if abs(err) <= 3 * r['lead_in_cg_height_sigma_m'] else 'no'} | {int(r['lead_in_updates'])} |"
        )
    rel = np.abs(lead["lead_in_cg_height_m"] - lead["truth_cg_height_m"]) / lead["truth_cg_height_m"]
    print(f"\nmedian |error| {100 * rel.median():.1f} %, largest {100 * rel.max():.1f} %")


if __name__ == "__main__":
    main()
