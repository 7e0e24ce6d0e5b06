"""Reduced models against the full-car model on one maneuver (thesis Figs. 4.2, 4.3, 5.6)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..maneuvers import Maneuver
from ..road import Road
from ..simulate import SimulationResult, simulate
from ..vehicle import Vehicle

SIGNALS = {"roll": "rad", "roll_rate": "rad/s", "ay": "m/s^2", "yaw_rate": "rad/s"}
DEFAULT_MODELS = ("full", "yaw-roll", "separated", "separated-pitch", "roll-plane")


@dataclass
class Comparison:
    """Runs of several models on one maneuver and their errors against the first.

    Attributes
    ----------
    results : dict
        Model name to :class:`SimulationResult`.
    errors : pandas.DataFrame
        One row a model: RMS and peak error of each signal against the reference model (SI
        units and degrees for the angles), and whether the rollover verdict agrees.
    reference : str
        Name of the reference model.
    """

    results: dict[str, SimulationResult]
    errors: pd.DataFrame
    reference: str


def _on_common_grid(res: SimulationResult, t: np.ndarray, column: str) -> np.ndarray:
    df = res.table
    values = np.interp(t, df["t"].to_numpy(), df[column].to_numpy())
    # past the end of a run stopped at the roll limit, hold the last value
    return values


def compare_models(
    vehicle: Vehicle,
    maneuver: Maneuver,
    speed: float,
    road: Road | None = None,
    models=DEFAULT_MODELS,
    duration: float | None = None,
    dt: float = 1e-3,
) -> Comparison:
    """Run ``models`` on the same maneuver and compare each with the first.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    maneuver : Maneuver
        Driver inputs.
    speed : float
        Entry speed [m/s].
    road : Road, optional
        Road; flat by default.
    models : sequence of str
        Model names; the first is the reference (default the full car).
    duration : float, optional
        Simulated time [s].
    dt : float
        Step (and switching interval) [s].

    Returns
    -------
    Comparison
    """
    models = list(models)
    results = {m: simulate(vehicle, maneuver, speed, road, model=m, duration=duration, dt=dt) for m in models}
    ref = results[models[0]]
    # errors over the time both runs cover (a run ends early at the roll limit)
    rows = []
    for name, res in results.items():
        t_end = min(ref.table["t"].iloc[-1], res.table["t"].iloc[-1])
        t = ref.table["t"].to_numpy()
        t = t[t <= t_end]
        row: dict = {"model": name}
        for sig in SIGNALS:
            diff = _on_common_grid(res, t, sig) - _on_common_grid(ref, t, sig)
            scale = math.degrees(1.0) if sig in ("roll", "roll_rate", "yaw_rate") else 1.0
            unit = "deg" if sig == "roll" else "deg/s" if sig in ("roll_rate", "yaw_rate") else "m/s^2"
            row[f"rms_{sig} [{unit}]"] = float(np.sqrt(np.mean(diff**2)) * scale)
            row[f"peak_{sig} [{unit}]"] = float(np.max(np.abs(diff)) * scale)
        row["rollover"] = res.events["rollover"] is not None
        row["two_wheel_lift"] = res.events["two_wheel_lift"] is not None
        row["verdict_agrees"] = row["rollover"] == (ref.events["rollover"] is not None)
        rows.append(row)
    return Comparison(results, pd.DataFrame(rows), models[0])


def comparison_figure(comp: Comparison, path=None, title: str | None = None):
    """Overlay the models' responses (thesis Figs. 4.2, 4.3 and 5.6 layout).

    Upper row: longitudinal, lateral and vertical velocity; lower row: yaw rate, roll rate,
    roll angle.

    Parameters
    ----------
    comp : Comparison
        The runs.
    path : str or Path, optional
        Write the figure there.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [
        ("vx", 1.0, "longitudinal velocity [m/s]"),
        ("vy", 1.0, "lateral velocity [m/s]"),
        ("vz", 1.0, "vertical velocity [m/s]"),
        ("yaw_rate", math.degrees(1), "yaw rate [deg/s]"),
        ("roll_rate", math.degrees(1), "roll rate [deg/s]"),
        ("roll", math.degrees(1), "roll angle [deg]"),
    ]
    fig, axes = plt.subplots(2, 3, figsize=(13, 7), constrained_layout=True)
    styles = ["-", "--", "-.", ":", (0, (5, 1, 1, 1))]
    for ax, (col, scale, label) in zip(axes.flat, panels, strict=True):
        for k, (name, res) in enumerate(comp.results.items()):
            df = res.table
            if col in df:
                ax.plot(
                    df["t"],
                    df[col] * scale,
                    ls=styles[k % len(styles)],
                    lw=1.5 if k == 0 else 1.2,
                    label=name,
                )
        ax.set_ylabel(label)
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    first = next(iter(comp.results.values()))
    fig.suptitle(
        title or f"{first.vehicle.name}: {first.maneuver.description} at {first.speed * 3.6:.0f} km/h"
    )
    if path is not None:
        from pathlib import Path

        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=100)
        plt.close(fig)
    return fig
