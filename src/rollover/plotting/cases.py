"""Thesis Cases I-V (``rollover cases``, rollover.analysis.cases): the thesis's six panels, truth
against the thesis's system and ours."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt

from ..analysis.cases import SENSORS_OFF, STEER_CHANGE, Case


def case_figure(thesis: dict, ours: dict, case: Case, path) -> None:
    """The thesis's six-panel figure: truth solid, the thesis's system and ours dashed.

    Parameters
    ----------
    thesis, ours : dict
        From :func:`rollover.analysis.cases.run_case`.
    case : Case
        The case.
    path : str or Path
        PNG path.
    """
    deg = 180 / math.pi
    tt = thesis["truth"]
    fig, ax = plt.subplots(2, 3, figsize=(13, 6.5), constrained_layout=True)
    panels = (
        (0, 0, "handwheel", "steering wheel [deg]", deg),
        (1, 0, "ay", "lateral accelerometer [m/s^2]", 1.0),
        (0, 1, "roll", "roll [deg]", deg),
        (1, 1, "roll_rate", "roll rate [deg/s]", deg),
        (0, 2, "yaw", "yaw [deg]", deg),
        (1, 2, "yaw_rate", "yaw rate [deg/s]", deg),
    )
    for i, j, col, label, scale in panels:
        a = ax[i, j]
        truth_col = "ay_body" if col == "ay" else col
        a.plot(tt["t"], tt[truth_col] * scale, "b", lw=1.8, label=f"truth ({thesis['truth_model']})")
        if col != "handwheel":
            for row, style, name in ((thesis, "g--", "thesis system"), (ours, "r:", "ours")):
                out = row["output"]
                a.plot(out["t"], out[col] * scale, style, lw=1.4, label=name)
        a.axvline(SENSORS_OFF, color="0.5", lw=0.8)
        a.axvline(STEER_CHANGE, color="0.5", lw=0.8, ls=":")
        a.set_ylabel(label)
        if col == "roll":
            a.set_ylim(-100, 100)
        if i == 1:
            a.set_xlabel("t [s]")
    ax[0, 1].legend(fontsize=7)
    fig.suptitle(f"Case {case.name}: {case.description} (sensors off at 5 s, steer changed at 8 s)")
    fig.savefig(path, dpi=100)
    plt.close(fig)
