"""Generate docs/observability.md: linear and empirical gramians, sensor ranking, Lyapunov.

Run: python tools/docs/observability_report.py [--out docs/observability.md]

Every number and figure on the page comes from this script (about a minute).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib
import numpy as np
import stamp  # tools/docs/stamp.py: the page's and the figures' command and commit
import templates  # tools/docs/templates.py: the page's prose (templates/observability/)
from scipy.stats import spearmanr

from rollover import build, load_vehicle
from rollover.analysis.lyapunov import RollCoefficients, certified_range, search
from rollover.analysis.observability import normalised
from rollover.analysis.sensor_ranking import (
    SENSOR_COST,
    achieved_roll_error,
    rank_sensor_sets,
    ranking_maneuvers,
)
from rollover.analysis.vehicle_observability import trajectory_gramian, yaw_model_modes
from rollover.models import full_car as FC
from rollover.models.roll_plane import RollPlaneParams
from rollover.plotting.analysis import lyapunov_figure
from rollover.units import KMH

matplotlib.use("Agg")  # the figures go to files
ROOT = Path(__file__).resolve().parents[2]


def compute(fig_dir: Path) -> dict:
    """Every figure of the page (and the Lyapunov figure drawn into ``fig_dir``)."""
    sedan = load_vehicle("thesis")
    tables = {}
    for outs in (["ay"], ["vx"], ["ay", "vx"]):
        tables[tuple(outs)] = yaw_model_modes(sedan, outs, speed=90 * KMH)
    # Table 3.1
    man = build("sine-with-dwell", sedan, 80 * KMH)
    tg = trajectory_gramian(sedan, man, 80 * KMH, None, points=12)
    w = normalised(tg.total)
    # sensor ranking
    mans = ranking_maneuvers(sedan)
    ranking = rank_sensor_sets(sedan, mans)
    for r in ranking:
        r["achieved"] = achieved_roll_error(sedan, mans, r["channels"])
    rho_roll = spearmanr([r["roll_bound_deg"] for r in ranking], [r["achieved"] for r in ranking]).statistic
    achieved = {r["name"]: r["achieved"] for r in ranking}
    ekf_sets = [r for r in ranking if set(r["channels"]) not in ({"roll_rate", "tilt"}, {"ay", "roll_rate"})]
    rho_ekf = spearmanr([r["roll_bound_deg"] for r in ekf_sets], [r["achieved"] for r in ekf_sets]).statistic
    rho_window = {}
    for window in (1.0, 2.0):  # does a longer window rank the sets better?
        longer = rank_sensor_sets(sedan, mans, points=8, window=window)
        bounds = [r["roll_bound_deg"] for r in longer]
        rho_window[window] = spearmanr(bounds, [achieved[r["name"]] for r in longer]).statistic
    # Lyapunov
    rp = RollPlaneParams.table_i()
    coef = RollCoefficients.from_roll_plane(rp)
    fig9 = search(coef, 0.8)
    widest = certified_range(coef)
    lyapunov_figure(
        coef, fig9, fig_dir / "lyapunov_table_i.png", title="Rajamani Table I as printed: both sides of (24)"
    )
    suv = RollCoefficients.from_roll_plane(RollPlaneParams.from_vehicle(load_vehicle("rajamani_suv")))
    suv_cert = certified_range(suv)
    return {
        "tables": tables,
        "tg": tg,
        "w": w,
        "ranking": ranking,
        "rho_roll": rho_roll,
        "rho_ekf": rho_ekf,
        "ekf_sets": len(ekf_sets),
        "rho_window": rho_window,
        "coef": coef,
        "fig9": fig9,
        "widest": widest,
        "suv": suv,
        "suv_cert": suv_cert,
    }


def render(f: dict) -> str:
    """The page (without its stamp) from :func:`compute`'s figures."""
    tables, tg, w, ranking = f["tables"], f["tg"], f["w"], f["ranking"]
    rho_roll, rho_ekf, rho_window = f["rho_roll"], f["rho_ekf"], f["rho_window"]
    coef, fig9, widest, suv, suv_cert = f["coef"], f["fig9"], f["widest"], f["suv"], f["suv_cert"]
    yaw_tables = [
        templates.fill(
            "observability/yaw_outputs",
            outputs=", ".join(outs),
            observable=m.observable(),
            table=m.table(),
        )
        for outs, m in tables.items()
    ]
    ay, both = tables[("ay",)], tables[("ay", "vx")]
    cols = [FC.YAW, FC.YAW_RATE, FC.PITCH, FC.PITCH_RATE, FC.ROLL, FC.ROLL_RATE]
    gramian = [
        "| state | " + " | ".join(tg.names[c] for c in cols) + " |",
        "|---|" + "---|" * len(cols),
    ]
    for i, name in enumerate(tg.names):
        gramian.append(f"| {name} | " + " | ".join(f"{w[i, c]:.3f}" for c in cols) + " |")
    roll_col = np.abs(w[:, FC.ROLL])
    body = {
        n: roll_col[FC.STATE_NAMES.index(n)]
        for n in ("z", "vz", "yaw", "yaw_rate", "pitch", "pitch_rate", "roll_rate")
    }
    order = sorted(body, key=body.get)
    ranking_rows = [
        f"| {i} | {r['name']} | {r['cost']:.1f} | {r['roll_bound_deg']:.4f} | {r['ltr_bound']:.4f} | {r['achieved']:.3f} |"
        for i, r in enumerate(ranking, 1)
    ]
    by_achieved = sorted(ranking, key=lambda r: r["achieved"])
    suspension = [r for r in ranking if any(c.startswith("susp") for c in r["channels"])]
    inertial = [r for r in ranking if not any(c.startswith("susp") for c in r["channels"])]
    page = templates.fill(
        "observability/page",
        yaw_tables="\n\n".join(yaw_tables),
        ay_first=f"{ay.values[0]:.3g}",
        ay_third=f"{ay.values[2]:.3g}",
        ay_fifth=f"{ay.values[4]:.3g}",
        both_third=f"{both.values[2]:.3g}",
        gramian_table="\n".join(gramian),
        roll_column=", ".join(f"{n} {body[n]:.3f}" for n in order),
        pitch=f"{body['pitch']:.3f}",
        pitch_rate=f"{body['pitch_rate']:.3f}",
        sensor_costs=", ".join(f"{k} {v:g}" for k, v in SENSOR_COST.items()),
        ranking_rows="\n".join(ranking_rows),
        rho_roll=f"{rho_roll:.2f}",
        rho_ekf=f"{rho_ekf:.2f}",
        ekf_sets=f["ekf_sets"],
        best_bound=ranking[0]["name"],
        best_name=by_achieved[0]["name"],
        best_achieved=f"{by_achieved[0]['achieved']:.3f}",
        best_cost=f"{by_achieved[0]['cost']:.1f}",
        second_name=by_achieved[1]["name"],
        second_achieved=f"{by_achieved[1]['achieved']:.3f}",
        second_cost=f"{by_achieved[1]['cost']:.1f}",
        median_suspension=f"{np.median([r['achieved'] for r in suspension]):.3f}",
        median_inertial=f"{np.median([r['achieved'] for r in inertial]):.3f}",
        rho_1s=f"{rho_window[1.0]:.2f}",
        rho_2s=f"{rho_window[2.0]:.2f}",
        coef_a=f"{coef.a:.4g}",
        coef_b=f"{coef.b:.4g}",
        p1=f"{fig9.p1:.4g}",
        p3=f"{fig9.p3:.4g}",
        widest_strip=f"{math.degrees(widest.strip):.1f}",
        search_limit=f"{math.degrees(1.5):.0f}",
        widest_region=f"{math.degrees(widest.region):.1f}",
        suv_a=f"{suv.a:.4g}",
        suv_b=f"{suv.b:.4g}",
        suv_strip=f"{math.degrees(suv_cert.strip):.1f}",
        suv_region=f"{math.degrees(suv_cert.region):.1f}",
    )
    return page + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "observability.md"))
    args = ap.parse_args()
    page = render(compute(ROOT / "docs" / "figures"))
    Path(args.out).write_text(stamp.add_stamp(page, stamp.invocation()) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    with stamp.stamped_figures(stamp.invocation()):
        main()
