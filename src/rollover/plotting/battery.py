"""A scenario battery's figures (``rollover evaluate``, rollover.evaluation): lead times and
the share of runs lifted and alerted, the calibration of the probabilities, and the tiers'
trade-off over their thresholds."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd

from ..evaluation.scoring import auc, roc_curve


def battery_figure(table: pd.DataFrame, path) -> None:
    """Lead-time histogram and the share of runs lifted / alerted against speed factor.

    Parameters
    ----------
    table : pandas.DataFrame
        One row a run.
    path : str or Path
        PNG path.
    """
    thr = table[table["kind"] == "threshold"] if "kind" in table else table
    fig, ax = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    for label, flag, colour in (("nominal truth", False, "C0"), ("mismatched truth", True, "C3")):
        sel = thr[thr["mismatched"] == flag] if "mismatched" in thr else thr
        lead = sel["lead_time"].dropna()
        if len(lead):
            bins = 20 if lead.max() - lead.min() > 1e-9 else 1  # one bar when every lead is the same
            ax[0].hist(lead, bins=bins, alpha=0.6, color=colour, label=label)
    ax[0].axvline(0.0, color="k", lw=0.8)
    ax[0].set_xlabel("first alert before two-wheel lift [s]")
    ax[0].set_ylabel("runs that lift")
    ax[0].legend(fontsize=8)
    # a grid of fixed speeds (the commonroad truth) has no speed factors: plot against speed
    x_col = "speed_factor" if thr["speed_factor"].notna().any() else "speed_kmh"
    for i, ((veh, man), grp) in enumerate(thr.groupby(["vehicle", "maneuver"])):
        g = grp.groupby(x_col)
        ax[1].plot(
            g["two_wheel_lift"].apply(lambda s: s.notna().mean()),
            "o-",
            color=f"C{i}",
            label=f"{veh} {man}: lifted",
        )
        ax[1].plot(
            g["first_alert"].apply(lambda s: s.notna().mean()),
            "x--",
            color=f"C{i}",
            label=f"{veh} {man}: alerted",
        )
    ax[1].set_xlabel("entry speed / critical speed" if x_col == "speed_factor" else "entry speed [km/h]")
    ax[1].set_ylabel("share of runs")
    ax[1].legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def calibration_figure(summary: dict, table: pd.DataFrame, path) -> None:
    """Reliability diagrams (lift, rollover) and the ROC curve of each tier.

    Parameters
    ----------
    summary : dict
        :func:`rollover.evaluation.run_battery`'s summary (its reliability tables).
    table : pandas.DataFrame
        One row a run (the tiers' scores).
    path : str or Path
        PNG path.
    """
    thr = table[table["kind"] == "threshold"]
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.3), constrained_layout=True)
    for a, key, label in (
        (ax[0], "reliability_lift", "two-wheel lift"),
        (ax[1], "reliability_rollover", "rollover"),
    ):
        a.plot([0, 1], [0, 1], "k:", lw=0.8, label="calibrated")
        for group, style in (("nominal", "o-"), ("mismatched", "s--")):
            rows = summary.get("by_mismatch", {}).get(group, summary).get(key, [])
            pts = [(r["mean_predicted"], r["observed"], r["runs"]) for r in rows if r["observed"] is not None]
            if pts:
                x, y, n = zip(*pts, strict=True)
                a.plot(x, y, style, label=f"{group} truth")
                for xi, yi, ni in pts:
                    a.annotate(str(ni), (xi, yi), fontsize=6, xytext=(3, -8), textcoords="offset points")
        a.set_xlabel(f"predicted probability of {label} within the horizon")
        a.set_ylabel("observed frequency")
        a.set_title(f"reliability: {label} (numbers: runs in the bin)", fontsize=9)
        a.legend(fontsize=8)
    ax[2].plot([0, 1], [0, 1], "k:", lw=0.8, label="chance")
    for label, score, truth_col in (
        ("caution (lift)", "caution_score", "two_wheel_lift"),
        ("warning (rollover)", "warning_score", "rollover"),
    ):
        y = thr[truth_col].notna()
        if y.all() or not y.any():
            continue
        roc = roc_curve(thr[score], y)
        ax[2].plot(
            roc["false_positive_rate"], roc["true_positive_rate"], "-", label=f"{label}: AUC {auc(roc):.3f}"
        )
    ax[2].set_xlabel("false-positive rate (runs without the event)")
    ax[2].set_ylabel("true-positive rate (event runs alerted before lift)")
    ax[2].set_title("ROC per tier over its threshold", fontsize=9)
    ax[2].legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def tradeoff_figure(summary: dict, path) -> None:
    """Lead time against nuisance alerts over the caution threshold, and rollover detection
    against warnings in runs without rollover over the warning threshold.

    Parameters
    ----------
    summary : dict
        :func:`rollover.evaluation.run_battery`'s summary (its ``tradeoff`` rows, overall and by mismatch).
    path : str or Path
        PNG path.
    """
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    groups = summary.get("by_mismatch") or {"all": summary}
    for (group, s), style, colour in zip(
        groups.items(), ("o-", "s--", "^-."), ("C0", "C3", "C2"), strict=False
    ):
        rows = [
            r
            for r in s.get("tradeoff", [])
            if r["lead_time_median_s"] is not None and r["nuisance_rate"] is not None
        ]
        if rows:
            x = [100 * r["nuisance_rate"] for r in rows]
            ax[0].plot(
                x, [r["lead_time_median_s"] for r in rows], style, color=colour, label=f"{group}: median"
            )
            p5 = [r["lead_time_p5_s"] for r in rows]
            ax[0].plot(x, p5, style, color=colour, alpha=0.35, label=f"{group}: 5th percentile")
            for r, xi in zip(rows, x, strict=True):
                ax[0].annotate(f"{r['threshold']:g}", (xi, r["lead_time_median_s"]), fontsize=6)
        rows = [r for r in s.get("tradeoff", []) if r["rollover_warned_before_lift_rate"] is not None]
        if rows:
            ax[1].plot(
                [100 * (r["warning_nuisance_rate"] or 0.0) for r in rows],
                [100 * r["rollover_warned_before_lift_rate"] for r in rows],
                style,
                color=colour,
                label=group,
            )
    ax[0].axhline(0.75, color="k", ls=":", lw=0.8, label="goal 0.75 s")
    ax[0].axvline(2.0, color="k", ls="--", lw=0.8, label="goal 2 % nuisance")
    # nuisance by margin (the design notes): no-lift runs whose truth stays below a peak |LTR| of 0.9
    ax[0].set_xlabel("nuisance alerts [% of the no-lift runs below peak |LTR| 0.9]")
    ax[0].set_ylabel("first alert before lift [s]")
    ax[0].set_title("caution tier over its threshold (labels)", fontsize=9)
    ax[0].legend(fontsize=7)
    ax[1].set_xlabel("warning in a run without rollover [%]")
    ax[1].set_ylabel("rollover warned before lift [%]")
    ax[1].set_title("warning tier over its threshold", fontsize=9)
    ax[1].legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)
