"""The analyses' figures (rollover.analysis): the models compared on one maneuver, the
switching scheme's error against its interval, and Rajamani's Lyapunov check."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..analysis.comparison import Comparison
from ..analysis.lyapunov import Certificate, RollCoefficients, sides
from ..analysis.switching import SwitchingStudy
from ..units import KMH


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
        title or f"{first.vehicle.name}: {first.maneuver.description} at {first.speed / KMH:.0f} km/h"
    )
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=100)
        plt.close(fig)
    return fig


def switching_figure(study: SwitchingStudy, path=None):
    """Log-log plot of the switching errors against tau with slope-1 and slope-2 guides.

    Parameters
    ----------
    study : SwitchingStudy
        The measured errors.
    path : str or Path, optional
        Write the figure there.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = plt.subplots(figsize=(6.5, 4.8), constrained_layout=True)
    tau_ms = study.taus * 1000
    ax.loglog(
        tau_ms, np.degrees(study.global_error), "o-", label=f"global (run), order {study.global_order:.2f}"
    )
    ax.loglog(
        tau_ms,
        np.degrees(study.local_error),
        "s-",
        label=f"local (one interval), order {study.local_order:.2f}",
    )
    for order, err in ((1, study.global_error), (2, study.local_error)):
        ref = np.degrees(err[-1]) * (study.taus / study.taus[-1]) ** order
        ax.loglog(tau_ms, ref, "k:", lw=0.8)
        ax.annotate(f"slope {order}", (tau_ms[0], ref[0]), fontsize=8)
    ax.set_xlabel("switching interval tau [ms]")
    ax.set_ylabel("largest error")
    ax.set_title("switching vs monolithic RK4, integrated yaw-roll model")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig


def lyapunov_figure(coef: RollCoefficients, cert: Certificate | None, path, title: str = "") -> None:
    """Rajamani Fig. 9: both sides of (24) over roll, corrected and as printed.

    Parameters
    ----------
    coef : RollCoefficients
        Coefficients a, b.
    cert : Certificate or None
        The certificate to plot (none: a note).
    path : str or Path
        PNG path.
    title : str
        Figure title.
    """
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    if cert is None:
        ax.text(
            0.5, 0.5, "no certificate: the roll dynamics are not stable", ha="center", transform=ax.transAxes
        )
    else:
        phi = np.linspace(1e-3, 0.8 if cert.strip >= 0.8 else cert.strip, 300)
        s = sides(coef, cert.p1, cert.p2, cert.p3, phi)
        ax.plot(phi, np.abs(s["C"]), "C3", label="|left side| of (24)")
        ax.plot(phi, s["rhs"], "C0", label="right side, corrected: 2 sqrt(A B)")
        ax.plot(phi, s["rhs_printed"], "C0--", label="right side as printed: sqrt(A) sqrt(B)")
        ax.set_title(
            title
            or f"p1 = {cert.p1:.3g}, p2 = 1, p3 = {cert.p3:.3g}; strip {math.degrees(cert.strip):.0f} deg"
        )
        ax.legend(fontsize=8)
    ax.set_xlabel("roll angle [rad]")
    fig.savefig(path, dpi=110)
    plt.close(fig)
