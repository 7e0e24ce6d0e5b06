"""A simulated run: the thesis's six-panel response figure with a panel of tire loads."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..sim.results import WHEELS, SimulationResult
from ..units import GRAVITY, KMH

_EVENT_STYLE = {
    "first_wheel_lift": ("tab:orange", "first wheel lift"),
    "two_wheel_lift": ("tab:red", "two-wheel lift"),
    "rollover": ("black", "rollover"),
}


def response_figure(result: SimulationResult, path: str | Path | None = None, title: str | None = None):
    """Draw steer, lateral acceleration, roll, roll rate, yaw, yaw rate and tire loads.

    The six upper panels follow thesis Figs. 5.1-5.6 (steering wheel angle and lateral
    acceleration on the left, roll angle and roll rate in the middle, yaw angle and yaw
    rate on the right); the bottom panel shows the four tire normal loads. Event times are
    drawn as vertical lines.

    Parameters
    ----------
    result : SimulationResult
        The run to draw.
    path : str or Path, optional
        Write the figure there (PNG, PDF or SVG by suffix).
    title : str, optional
        Figure title; the maneuver description by default.

    Returns
    -------
    matplotlib.figure.Figure
    """
    df = result.table
    t = df["t"].to_numpy()
    fig = plt.figure(figsize=(13, 9), constrained_layout=True)
    grid = fig.add_gridspec(3, 3, height_ratios=[1, 1, 1.1])
    panels = [
        (0, 0, np.degrees(df["handwheel"]), "steering wheel angle [deg]"),
        (1, 0, df["ay"] / GRAVITY, "lateral acceleration [g]"),
        (0, 1, np.degrees(df["roll"]), "roll angle [deg]"),
        (1, 1, np.degrees(df["roll_rate"]), "roll rate [deg/s]"),
        (0, 2, np.degrees(df["yaw"]), "yaw angle [deg]"),
        (1, 2, np.degrees(df["yaw_rate"]), "yaw rate [deg/s]"),
    ]
    axes = []
    for row, col, y, label in panels:
        ax = fig.add_subplot(grid[row, col])
        ax.plot(t, y, color="tab:blue", lw=1.4)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        axes.append(ax)
    crit = np.degrees(result.rollover_roll)
    axes[2].axhline(crit, color="k", ls=":", lw=0.8)
    axes[2].axhline(-crit, color="k", ls=":", lw=0.8)
    ax_load = fig.add_subplot(grid[2, :])
    for w, color in zip(WHEELS, ("tab:blue", "tab:orange", "tab:red", "tab:green"), strict=True):
        ax_load.plot(t, df[f"fz_{w}"] / 1000.0, color=color, lw=1.3, label=w.upper())
    ax_load.set_ylabel("tire normal load [kN]")
    ax_load.set_xlabel("time [s]")
    ax_load.grid(alpha=0.3)
    ax_load.legend(ncol=4, loc="upper right")
    axes.append(ax_load)
    for key, (color, label) in _EVENT_STYLE.items():
        te = result.events.get(key)
        if te is None:
            continue
        for ax in axes:
            ax.axvline(te, color=color, ls="--", lw=0.9)
        ax_load.annotate(
            label, (te, ax_load.get_ylim()[1]), color=color, fontsize=8, rotation=90, va="top", ha="right"
        )
    for ax in axes[:-1]:
        ax.set_xlabel("time [s]")
    speed = result.speed / KMH
    fig.suptitle(title or f"{result.vehicle.name}: {result.maneuver.description} at {speed:.0f} km/h")
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig
