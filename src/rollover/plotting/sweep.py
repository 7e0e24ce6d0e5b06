"""The rollover envelope over speed and amplitude (``rollover sweep``, rollover.jobs.sweep)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd


def envelope_figure(table: pd.DataFrame, path, title: str = "") -> None:
    """Heat map of peak |LTR| over entry speed x handwheel amplitude, with the two-wheel-lift
    and the rollover boundaries (the first speed, at each amplitude, where it happens).

    Parameters
    ----------
    table : pandas.DataFrame
        From :func:`rollover.jobs.sweep.sweep_table`; other axes are reduced to the worst case
        (the maximum of peak |LTR|, lift and rollover when any run at that speed and amplitude
        has it).
    path : str or Path
        PNG to write.
    title : str
        The figure's title.
    """
    g = table.groupby(["amplitude_deg", "speed_kmh"]).agg(
        ltr=("peak_abs_ltr", "max"), lift=("two_wheel_lift", "max"), roll=("rollover", "max")
    )
    ltr = g["ltr"].unstack()
    speeds = ltr.columns.to_numpy(dtype=float)
    amps = ltr.index.to_numpy(dtype=float)
    fig, ax = plt.subplots(figsize=(7.5, 5))
    if len(speeds) > 1 and len(amps) > 1:
        mesh = ax.pcolormesh(
            speeds, amps, ltr.to_numpy(), shading="nearest", cmap="viridis", vmin=0.0, vmax=1.0
        )
        fig.colorbar(mesh, ax=ax, label="peak |LTR|")
        for col, color, label in (("lift", "w", "two-wheel lift"), ("roll", "r", "rollover")):
            flag = g[col].unstack().reindex(index=ltr.index, columns=ltr.columns).fillna(False).to_numpy(bool)
            first = [speeds[np.argmax(row)] if row.any() else np.nan for row in flag]
            ax.plot(first, amps, color=color, marker="o", ms=3, lw=2, label=f"{label} from this speed on")
        ax.set_ylabel("handwheel amplitude [deg]")
        ax.legend(loc="lower left", fontsize=8)
    else:
        ax.plot(speeds if len(speeds) > 1 else amps, ltr.to_numpy().ravel(), "o-")
        ax.set_ylabel("peak |LTR|")
    ax.set_xlabel("entry speed [km/h]")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
