"""The test procedures' figures (rollover.standards, ``rollover test``), and a figure as
PNG bytes for the files and the vehicle report."""

from __future__ import annotations

import io

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ..standards.fmvss126 import HEAVY_MASS, MIN_DISPLACEMENT, Fmvss126Result
from ..standards.iso3888_2 import Iso3888Result, cones
from ..standards.iso4138 import LINEAR_RANGE_G, Iso4138Result
from ..standards.ncap_fishhook import TIP_UP_LIFT, NcapFishhookResult
from ..units import DEG, GRAVITY


def png_bytes(fig: Figure) -> bytes:
    """A matplotlib figure as PNG bytes (and the figure closed).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.

    Returns
    -------
    bytes
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def procedure_figure(result) -> Figure:
    """The figure of any procedure's result: the one of the four that drew it.

    Parameters
    ----------
    result : NcapFishhookResult or Fmvss126Result or Iso3888Result or Iso4138Result
        A procedure's result (``rollover.standards.run_procedure``).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    TypeError
        Not one of the four results.
    """
    for kind, draw in _FIGURES.items():
        if isinstance(result, kind):
            return draw(result)
    raise TypeError(f"no figure for {type(result).__name__}")


def fishhook_figure(result: NcapFishhookResult) -> Figure:
    """Roll angle and two-wheel lift of the runs.

    Parameters
    ----------
    result : NcapFishhookResult
        The NCAP fishhook (rollover.standards.ncap_fishhook.run).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for r in result.runs:
        tab = r["_table"]
        style = "-" if r["direction"] == "left" else "--"
        label = f"{r['speed_mph']:g} mph {r['direction']}"
        axes[0].plot(tab["t"], np.degrees(tab["roll"]), style, lw=1, label=label)
        axes[1].plot(tab["t"], tab["two_wheel_lift_height"] * 1000, style, lw=1, label=label)
    axes[1].axhline(TIP_UP_LIFT * 1000, color="k", lw=0.8, ls=":", label="2 in")
    axes[0].set(xlabel="t [s]", ylabel="roll [deg]", title=f"{result.vehicle}: fishhook 6.5 A")
    axes[1].set(
        xlabel="t [s]",
        ylabel="lift of both wheels of a side [mm]",
        title="tip-up" if result.tip_up else "no tip-up",
    )
    axes[1].set_ylim(0, max(4 * TIP_UP_LIFT * 1000, 1))
    axes[0].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    return fig


def fmvss126_figure(result: Fmvss126Result) -> Figure:
    """Yaw-rate ratios and lateral displacement against the amplitude, with the limits.

    Parameters
    ----------
    result : Fmvss126Result
        The FMVSS 126 test (rollover.standards.fmvss126.run).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4))
    for direction, marker in (("left", "o"), ("right", "s")):
        rs = [r for r in result.runs if r["direction"] == direction]
        amp = [r["amplitude_deg"] for r in rs]
        axes[0].plot(amp, [100 * _num(r["yaw_ratio_1s"]) for r in rs], marker + "-", label=direction)
        axes[1].plot(amp, [100 * _num(r["yaw_ratio_1_75s"]) for r in rs], marker + "-", label=direction)
        axes[2].plot(amp, [_num(r["lateral_displacement_m"]) for r in rs], marker + "-", label=direction)
    axes[0].axhline(35, color="r", lw=0.8)
    axes[1].axhline(20, color="r", lw=0.8)
    axes[2].axhline(MIN_DISPLACEMENT["heavy" if result.mass > HEAVY_MASS else "light"], color="r", lw=0.8)
    axes[2].axvline(5 * result.reference_angle / DEG, color="0.5", lw=0.8, ls=":")
    axes[0].set(xlabel="amplitude [deg]", ylabel="yaw rate at COS+1 s [% of peak]")
    axes[1].set(xlabel="amplitude [deg]", ylabel="yaw rate at COS+1.75 s [% of peak]")
    axes[2].set(xlabel="amplitude [deg]", ylabel="lateral displacement at 1.07 s [m]")
    state = ("pass" if result.passed else "fail") if result.applicable else "not applicable (no ESC fitted)"
    axes[0].set_title(f"{result.vehicle}: FMVSS 126 {state}")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def _num(value, default: float = float("nan")) -> float:
    return default if value is None else float(value)


def iso3888_figure(result: Iso3888Result) -> Figure:
    """The course, the cones, the driver's line and the CG path; roll and ay along it.

    Parameters
    ----------
    result : Iso3888Result
        The ISO 3888-2 run (rollover.standards.iso3888_2.run).

    Returns
    -------
    matplotlib.figure.Figure
    """
    tab = result.run["_table"]
    fig, axes = plt.subplots(2, 1, figsize=(10, 5.2), sharex=True)
    line_x, line_y = result.run["_line"]
    c = cones(result.width)
    axes[0].plot(c[:, 0], c[:, 1], "^", color="orange", label="cones")
    for cx, cy in result.run["cone_positions_m"]:
        axes[0].plot(cx, cy, "x", color="r", ms=10)
    axes[0].plot(line_x, line_y, "k:", lw=0.8, label="driver's line")
    axes[0].plot(tab["x"], tab["y"], lw=1.2, label=f"CG at {result.run['speed_kmh']:.0f} km/h")
    axes[0].set(
        ylabel="y [m]", xlim=(-10, 75), title=f"{result.vehicle}: ISO 3888-2, {result.verdict()[:70]}"
    )
    axes[0].legend(fontsize=7)
    axes[1].plot(tab["x"], tab["ay"] / GRAVITY, label="ay [g]")
    axes[1].plot(tab["x"], np.degrees(tab["roll"]) / 10, label="roll [10 deg]")
    axes[1].plot(tab["x"], tab["ltr"], label="LTR")
    axes[1].set(xlabel="x along the course [m]")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    return fig


def iso4138_figure(result: Iso4138Result) -> Figure:
    """Road-wheel angle and roll against the lateral acceleration.

    Parameters
    ----------
    result : Iso4138Result
        The ISO 4138 ladder (rollover.standards.iso4138.run).

    Returns
    -------
    matplotlib.figure.Figure
    """
    held = [p for p in result.points if p["held"]]
    ay = [p["ay_g"] for p in held]
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
    axes[0].plot(ay, [p["road_wheel_deg"] for p in held], "o-")
    axes[0].set(xlabel="lateral acceleration [g]", ylabel="road-wheel angle [deg]")
    axes[0].set_title(f"{result.vehicle}: K = {result.understeer_gradient:.2f} deg/g", fontsize=9)
    axes[1].plot(ay, [p["roll_deg"] for p in held], "o-")
    axes[1].set(xlabel="lateral acceleration [g]", ylabel="roll [deg]")
    axes[1].set_title(f"roll gradient {result.roll_gradient:.2f} deg/g", fontsize=9)
    for ax in axes:
        ax.axvline(LINEAR_RANGE_G, color="0.6", ls=":", lw=0.8)
    fig.tight_layout()
    return fig


_FIGURES = {
    NcapFishhookResult: fishhook_figure,
    Fmvss126Result: fmvss126_figure,
    Iso3888Result: iso3888_figure,
    Iso4138Result: iso4138_figure,
}
