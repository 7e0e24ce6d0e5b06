"""The main job's figure (``monitor.png``): estimate against measurement, the predicted
roll fan at the first warning, and the time to rollover with the alerts."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure


def _nothing(axis, text: str) -> None:
    axis.text(0.5, 0.5, text, ha="center", va="center", transform=axis.transAxes, color="0.4")


def _finite(values) -> bool:
    return bool(np.isfinite(np.asarray(values, dtype=float)).any())


def monitor_figure(series: dict, summary: dict, path: str | Path | None = None) -> Figure:
    """Estimate vs measurement, the predicted roll fan at the first warning, TTR over time.

    A panel without data (no warning, nothing predicted within the horizon, no finite
    estimate) says so in words ("nothing to draw: ..."); no arithmetic runs on empty or
    infinite series.

    Parameters
    ----------
    series : dict
        From :func:`rollover.jobs.log_run.run_log`.
    summary : dict
        From :func:`rollover.jobs.log_run.run_log`.
    path : str or Path, optional
        Write the figure there as a PNG (and close it).

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = np.asarray(series["t"], dtype=float)
    truth = np.asarray(series["truth_roll"], dtype=float)
    has_truth = _finite(truth)
    fig, ax = plt.subplots(3, 1, figsize=(9, 9), constrained_layout=True)
    a = ax[0]
    if has_truth:
        a.plot(t, np.degrees(truth), "k", lw=2, label="roll, truth")
    if _finite(series["tilt"]):
        a.plot(
            t, np.degrees(series["tilt"]), color="0.6", lw=0.8, label="tilt sensor (inertial: roll + bank)"
        )
    if _finite(series["roll"]):
        a.plot(t, np.degrees(series["roll"]), "C0--", label="roll, monitor estimate")
    if a.lines:
        a.legend(loc="best", fontsize=8)
    else:
        _nothing(a, "nothing to draw: no finite roll estimate or measurement")
    a.set_ylabel("roll [deg]")
    a.set_title("estimate vs measurement")
    a = ax[1]
    fan = series.get("fan")
    if fan is not None:
        t0 = fan["t0"]
        for tm, roll in fan["members"]:
            a.plot(t0 + tm, np.degrees(roll), color="C1", lw=0.8, alpha=0.7)
        tn, rn = fan["nominal"]
        a.plot(
            t0 + tn,
            np.degrees(rn),
            "C3",
            lw=2,
            label=f"predicted at first warning, t = {t0:.2f} s (nominal; members thin)",
        )
        if has_truth:
            sel = (t >= t0 - 0.5) & (t <= t0 + tn[-1] + 0.2)
            a.plot(t[sel], np.degrees(truth[sel]), "k", lw=2, label="truth")
        a.legend(loc="best", fontsize=8)
    else:
        _nothing(a, "nothing to draw: no warning, so no prediction fan")
    a.set_ylabel("roll [deg]")
    a.set_title("predicted roll fan at the first warning")
    a = ax[2]
    ttr = np.asarray(series["ttr"], dtype=float)
    b = a.twinx()
    if _finite(ttr):
        a.plot(
            t,
            np.where(np.isfinite(ttr), ttr, np.nan),
            "C0",
            label="time to rollover (finite within the horizon)",
        )
        a.legend(loc="upper left", fontsize=8)
    else:
        _nothing(a, "nothing to draw: no rollover predicted within the horizon")
    a.set_ylabel("TTR [s]")
    a.set_xlabel("t [s]")
    if len(t):
        b.plot(t, series["probability"], "C2", lw=1, label="probability")
        b.legend(loc="upper right", fontsize=8)
    b.set_ylim(-0.05, 1.05)
    b.set_ylabel("probability of rollover")
    for key, color in (("first_caution_s", "gold"), ("first_warning_s", "red"), ("two_wheel_lift_s", "k")):
        if summary.get(key) is not None:
            for axis in (ax[0], ax[2]):
                axis.axvline(summary[key], color=color, ls=":", lw=1.2)
    a.set_title("time to rollover (dotted: first caution, first warning, actual two-wheel lift)")
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig
