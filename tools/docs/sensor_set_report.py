"""The production sensor set beside the full set on the default battery (docs/evaluation.md).

Run: python tools/docs/sensor_set_report.py [--workers 2] [--from DIR]

Runs the default battery (``rollover.evaluation.Battery()``) twice, once with every sensor
(``sensor_set = "full"``) and once with the production ESC cluster only (``"production"``:
lateral acceleration, yaw and roll rate, speed, steering angle; no suspension or tilt
sensor), saves each run's ``runs.csv`` and ``evaluation.json`` under ``DIR/full`` and
``DIR/production`` (default ``out/sensor-sets``), and writes the section between the
``sensor-sets`` markers of docs/evaluation.md. ``--from DIR`` rewrites the section from
saved runs without running the battery again. The same battery as a CLI command:
``rollover evaluate --battery B.toml`` with ``sensor_set = "production"`` in ``B.toml``.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import replace
from pathlib import Path

import pandas as pd
import stamp  # tools/docs/stamp.py: the page's and the figures' command and commit
import templates  # tools/docs/templates.py: the section's prose (templates/evaluation/sensor_sets*.md)

from rollover.evaluation import Battery, run_battery
from rollover.io.tables import OutputDir

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "evaluation.md"
BEGIN, END = "<!-- sensor-sets:begin -->", "<!-- sensor-sets:end -->"
SETS = ("full", "production")
RUN_ORDER = ("production", "full")  # the new figures first
ROWS = [  # (label, key, kind) kind: rate | s | count | score | rel
    ("tip-up detection (first alert before the lift)", "tip_up_detection_rate", "rate"),
    ("rollover warned before the lift", "rollover_warned_before_lift_rate", "rate"),
    ("rollover warned before the rollover", "rollover_warned_before_rollover_rate", "rate"),
    ("lead time before lift, median", "lead_time_median_s", "s"),
    ("lead time before lift, 5th percentile", "lead_time_p5_s", "s"),
    ("nuisance alerts (of the no-lift runs)", "nuisance_rate", "rate"),
    ("normal-driving runs with an alert", "normal_driving_alerts", "count"),
    ("Brier score, rollover within the horizon", "brier_score", "score"),
    ("warning ROC area (rollover)", "warning_auc", "score"),
    (
        "roll-prediction error at 1 s / peak roll, rollover runs",
        "roll_prediction_error_1000ms_rollover_runs_median",
        "rel",
    ),
]


def _fmt(value, kind: str) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if kind in ("rate", "rel"):
        return f"{100 * value:.1f} %"
    if kind == "s":
        return f"{value:.2f} s"
    if kind == "count":
        return f"{int(value)}"
    return f"{value:.3f}"


def run(out: Path, workers: int | None, sets=RUN_ORDER) -> None:
    for name in sets:
        battery = replace(Battery(), sensor_set=name)
        print(f"battery with the {name} sensor set ({battery.size} runs) ...", flush=True)
        result = run_battery(battery, workers=workers)
        runs, summary = result.runs, result.summary
        with OutputDir(out / name) as d:
            runs.to_csv(d.stage("runs.csv"), index=False)
            d.stage("evaluation.json").write_text(json.dumps(summary, indent=2, default=str) + "\n")


def section(out: Path) -> list[str]:
    data = {}
    for name in SETS:
        if (out / name / "evaluation.json").exists():
            data[name] = (
                json.loads((out / name / "evaluation.json").read_text()),
                pd.read_csv(out / name / "runs.csv"),
            )
    if not data:
        raise SystemExit(f"no saved battery in {out}")
    return render(data)


def render(data: dict) -> list[str]:
    """The section's lines from ``data[set] = (evaluation.json's summary, runs.csv's table)``."""
    sets = [n for n in SETS if n in data]
    cols = [(scope, name) for scope in ("nominal", "all") for name in sets]
    head = " | ".join(
        f"{name} set, {'nominal truth' if scope == 'nominal' else 'all runs'}" for scope, name in cols
    )
    table = [f"| figure | {head} |", "|---|" + "---|" * len(cols)]
    for label, key, kind in ROWS:
        cells = []
        for scope, name in cols:
            s = data[name][0]
            v = s.get("by_mismatch", {}).get("nominal", {}).get(key) if scope == "nominal" else s.get(key)
            cells.append(_fmt(v, kind))
        table.append(f"| {label} | {' | '.join(cells)} |")
    cells = []
    for scope, name in cols:
        r = data[name][1]
        sel = r if scope == "all" else r[~r["mismatched"].astype(bool)]
        cells.append(f"{sel['roll_estimate_rms_deg'].median():.2f} deg")
    table.append(f"| roll estimate RMS error, median of the runs | {' | '.join(cells)} |")
    lines = [BEGIN, templates.fill("evaluation/sensor_sets", table="\n".join(table))]
    if "full" not in data:
        lines += ["", templates.fill("evaluation/sensor_sets_full_missing")]
    lines += ["", END]
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--workers", type=int, default=None, help="processes for the battery (default every core)"
    )
    ap.add_argument("--from", dest="source", default=None, help="rewrite the section from saved runs in DIR")
    ap.add_argument("--sets", default=",".join(RUN_ORDER), help="the sets to run (comma-separated)")
    ap.add_argument("--no-doc", action="store_true", help="run and save, leave docs/evaluation.md alone")
    args = ap.parse_args()
    out = Path(args.source) if args.source else ROOT / "out" / "sensor-sets"
    if not args.source:
        run(out, args.workers, [s.strip() for s in args.sets.split(",") if s.strip()])
    if args.no_doc:
        return
    text = DOC.read_text()
    new = stamp.add_stamp("\n".join(section(out)), stamp.invocation())  # the section carries its own
    if BEGIN in text:
        head, rest = text.split(BEGIN, 1)
        text = head + new + rest.split(END, 1)[1]
    else:
        text = text.rstrip("\n") + "\n\n" + new + "\n"
    DOC.write_text(text)
    print(f"wrote the sensor-set section of {DOC}")


if __name__ == "__main__":
    with stamp.stamped_figures(stamp.invocation()):
        main()
