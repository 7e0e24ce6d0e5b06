"""Compare two `rollover evaluate` outputs: online CG off against on (docs/estimation.md).

Run: python tools/cg_online_compare.py OFF_DIR ON_DIR

Prints a markdown table of the mismatched runs' figures from each directory's evaluation.json.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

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
)


def main() -> None:
    off, on = (json.loads((Path(d) / "evaluation.json").read_text()) for d in sys.argv[1:3])
    print("| figure | online CG off | online CG on | better |\n|---|---|---|---|")
    for key, label, better in KEYS:
        a, b = off.get(key), on.get(key)
        if a is None or b is None:
            continue
        verdict = "=" if a == b else ("on" if (b < a) == (better == "lower") else "off")
        print(f"| {label} | {a:.3g} | {b:.3g} | {verdict} |")
    print(f"\nruns: {off.get('runs')} / {on.get('runs')}")


if __name__ == "__main__":
    main()
