"""The control battery: a battery's runs with and without a stability controller
(``rollover evaluate --controller``).

Each run of the battery's plan (:func:`rollover.evaluation.plan`: the same vehicles,
maneuvers, banks, speeds, seeds, model mismatch and normal-driving scenarios) is driven once
uncontrolled, through the same actuators and powertrain, and, where the uncontrolled run lifts
two wheels or is a normal-driving run, once with each controller asked for, the monitor and
the controller running on the nominal vehicle while the truth is the drawn one. It runs on the
battery runner (:mod:`rollover.evaluation.runner`): the same plan, resume and progress.

Besides the rollover and the lift, each run records its truth's peak side slip and whether it
**spun out** (:func:`spin_out`: |side slip| beyond 15 deg above 20 km/h; the definition
pre-registered in docs/batteries/preregistration.md for ESC beside roll stability control).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..control import run_closed_loop
from ..monitor import MonitorSettings
from ..runtime.engine import Task
from ..units import DEG, KMH
from .battery import Battery, BatteryError
from .plan import RunSpec
from .runner import Planned, Progress, plan_battery, run_key, run_tasks
from .truth import run_truth

SPIN_OUT_SLIP = 15.0 * DEG  # rad: beyond the tires' peak slip, the car slides sideways
SPIN_OUT_MIN_SPEED = 20.0 * KMH  # m/s: below it a large side slip is a tight turn's kinematics


def side_slip(table: pd.DataFrame) -> np.ndarray:
    """The truth's side slip at the CG over a run, atan2(v_y, v_x) in the heading frame [rad].

    Parameters
    ----------
    table : pandas.DataFrame
        A full-car trajectory (``vx``, ``vy``).

    Returns
    -------
    numpy.ndarray
    """
    return np.arctan2(table["vy"].to_numpy(), table["vx"].to_numpy())


def peak_side_slip(table: pd.DataFrame, min_speed: float = SPIN_OUT_MIN_SPEED) -> float:
    """Largest |side slip| while the forward speed is above ``min_speed`` [rad] (0 when never).

    Parameters
    ----------
    table : pandas.DataFrame
        A full-car trajectory.
    min_speed : float
        Speed floor [m/s].

    Returns
    -------
    float
    """
    fast = table["vx"].to_numpy() > min_speed
    slip = np.abs(side_slip(table))[fast]
    return float(slip.max()) if slip.size else 0.0


def spin_out(
    table: pd.DataFrame, limit: float = SPIN_OUT_SLIP, min_speed: float = SPIN_OUT_MIN_SPEED
) -> bool:
    """Whether a run spins out: its |side slip| exceeds ``limit`` while faster than ``min_speed``.

    Parameters
    ----------
    table : pandas.DataFrame
        A full-car trajectory.
    limit : float
        Side slip [rad]: 15 deg (docs/batteries/preregistration.md).
    min_speed : float
        Speed [m/s]: 20 km/h.

    Returns
    -------
    bool
    """
    return peak_side_slip(table, min_speed) > limit


def control_run(spec: RunSpec, battery: Battery, controllers: tuple[str, ...]) -> list[dict]:
    """One run of the battery, uncontrolled and with each controller.

    Parameters
    ----------
    spec : RunSpec
        The run.
    battery : Battery
        Duration, monitor settings, mismatch ranges.
    controllers : tuple of str
        Controller names (``rsc``, ``reactive``, ``esc``, ``esc+rsc``).

    Returns
    -------
    list of dict
        One row a controller (threshold runs without a two-wheel lift uncontrolled are not
        run controlled: one row with the controller ``none``).
    """
    truth = run_truth(spec, battery)
    nominal, man, road = truth.nominal, truth.maneuver, truth.road
    settings = MonitorSettings.from_dict({**battery.monitor, "record": 0})
    mounting = None if truth.draw.is_nominal else truth.draw.mounting()
    common = dict(duration=truth.duration, seed=spec.seed, mounting=mounting, monitor_vehicle=nominal)
    ref = run_closed_loop(truth.vehicle, man, spec.speed, road, controller="none", **common).result
    base = {
        "index": spec.index,
        "kind": spec.kind,
        "vehicle": nominal.name,
        "maneuver": spec.maneuver,
        "bank_deg": spec.bank / DEG,
        "speed_kmh": spec.speed / KMH,
        "speed_factor": spec.speed_factor,
        "seed": spec.seed,
        "mismatched": spec.mismatched,
        "uncontrolled_two_wheel_lift": ref.events["two_wheel_lift"],
        "uncontrolled_rollover": ref.events["rollover"],
        "uncontrolled_peak_abs_ltr": float(ref.table["ltr"].abs().max()),
        "uncontrolled_peak_side_slip_deg": peak_side_slip(ref.table) / DEG,
        "uncontrolled_spin_out": spin_out(ref.table),
    }
    if spec.kind == "threshold" and ref.events["two_wheel_lift"] is None:
        return [{**base, "controller": "none"}]
    rows = []
    for name in controllers:
        run = run_closed_loop(
            truth.vehicle, man, spec.speed, road, controller=name, monitor_settings=settings, **common
        )
        ev = run.result.events
        rows.append(
            {
                **base,
                "controller": name,
                "two_wheel_lift": ev["two_wheel_lift"],
                "rollover": ev["rollover"],
                "peak_abs_ltr": float(run.result.table["ltr"].abs().max()),
                "peak_side_slip_deg": peak_side_slip(run.result.table) / DEG,
                "spin_out": spin_out(run.result.table),
                "intervention_start": run.intervention_start,
                "max_brake_torque_nm": run.max_brake_torque,
                "speed_loss_kmh": run.speed_loss(ref) / KMH,
                "path_deviation_m": run.path_deviation(ref),
            }
        )
    return rows


def run_control_battery(
    battery: Battery,
    controllers: tuple[str, ...] = ("rsc",),
    *,
    mismatched_only: bool | tuple[str, ...] = False,
    kinds: tuple[str, ...] = ("threshold", "normal"),
    workers: int | None = None,
    progress: Progress | None = None,
    scheduler: str | None = None,
    resume_dir: str | Path | None = None,
    planned: Planned | None = None,
) -> pd.DataFrame:
    """Every run of a battery uncontrolled and controlled, on the battery runner
    (:func:`rollover.evaluation.runner.run_tasks`: a process pool or a Dask cluster, resumable).

    Parameters
    ----------
    battery : Battery
        The battery.
    controllers : tuple of str
        Controllers to run.
    mismatched_only : bool or tuple of str
        Keep the runs with the mismatched truth only: ``True`` for every kind, or the kinds
        (e.g. ``("threshold",)``) whose nominal-truth runs are left out.
    kinds : tuple of str
        The kinds of run to keep (``threshold``, ``normal``).
    workers : int, optional
        Processes (default every core); 1 runs here.
    progress : callable, optional
        ``progress(message, done, total)``.
    scheduler : str, optional
        A Dask scheduler's address or ``"local"`` (``rollover.runtime.engine.run_many``).
    resume_dir : str or Path, optional
        Each run's rows are written here as it finishes; the runs already there are not
        run again.
    planned : (list of RunSpec, list of str), optional
        The battery's :func:`rollover.evaluation.plan_battery`, when the caller has it (the
        monitor battery's); planned here otherwise.

    Returns
    -------
    pandas.DataFrame
        :func:`control_run` rows, by run index.
    """
    runs, _ = plan_battery(battery, progress, workers, scheduler) if planned is None else planned
    if mismatched_only is True:
        mismatched_only = ("threshold", "normal")
    elif mismatched_only is False:
        mismatched_only = ()
    runs = [r for r in runs if r.mismatched or r.kind not in mismatched_only]
    runs = [r for r in runs if r.kind in kinds]
    if not runs:
        raise BatteryError("the battery has no runs")
    # the fastest runs first: the ones that roll over finish first (a battery cut short
    # keeps the rollover runs); the rows are sorted by index at the end
    runs.sort(
        key=lambda r: (r.kind != "threshold", -(r.speed_factor if r.speed_factor == r.speed_factor else 0))
    )
    tag = "+".join(controllers)
    tasks = [
        Task(f"control-{tag}-{run_key(spec, battery)}", control_run, (spec, battery, tuple(controllers)))
        for spec in runs
    ]
    results = run_tasks(tasks, progress, workers=workers, scheduler=scheduler, resume_dir=resume_dir)
    rows = [row for rows in results for row in rows]
    return pd.DataFrame(rows).sort_values(["index", "controller"]).reset_index(drop=True)


def _stats(values: pd.Series) -> tuple[float | None, float | None]:
    v = values.dropna().to_numpy(dtype=float)
    return (float(np.median(v)), float(np.max(v))) if v.size else (None, None)


def control_summary(table: pd.DataFrame, controller: str) -> dict:
    """A controller's figures on a control battery.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`run_control_battery` rows.
    controller : str
        The controller.

    Returns
    -------
    dict
        ``rollover_runs`` and ``tip_up_runs`` (uncontrolled, counts),
        ``rollovers_prevented_rate``, ``tip_ups_prevented_rate`` (a tip-up: two wheels lift
        without a rollover, uncontrolled), ``normal_driving_runs``,
        ``normal_driving_interventions`` (runs with any intervention), ``threshold_interventions``
        (threshold runs driven controlled in which it acted), ``spin_outs`` (controlled runs,
        threshold and normal driving, that spin out: :func:`spin_out`) and
        ``uncontrolled_spin_outs`` (the same runs uncontrolled), and the speed loss and path
        deviation of the controlled threshold runs (median and worst). The controller
        ``none`` reads the uncontrolled runs the other controllers act on (the rows of the
        first controller in the table): nothing prevented, no intervention, no speed loss.
    """
    if controller == "none":
        return _uncontrolled_summary(table)
    rows = table[table["controller"] == controller]
    thr = rows[rows["kind"] == "threshold"]
    rolled = thr[thr["uncontrolled_rollover"].notna()]
    tipped = thr[thr["uncontrolled_rollover"].isna() & thr["uncontrolled_two_wheel_lift"].notna()]
    normal = rows[rows["kind"] == "normal"]
    acted = thr[thr["intervention_start"].notna()]
    loss_med, loss_max = _stats(acted["speed_loss_kmh"])
    dev_med, dev_max = _stats(acted["path_deviation_m"])

    def rate(sel: pd.DataFrame, col: str) -> float | None:
        return float(sel[col].isna().mean()) if len(sel) else None

    return {
        "controller": controller,
        "rollover_runs": int(len(rolled)),
        "rollovers_prevented": int(rolled["rollover"].isna().sum()),
        "rollovers_prevented_rate": rate(rolled, "rollover"),
        "tip_up_runs": int(len(tipped)),
        "tip_ups_prevented_rate": rate(tipped, "two_wheel_lift"),
        "lifts_prevented_rate": rate(thr, "two_wheel_lift"),
        "normal_driving_runs": int(len(normal)),
        "normal_driving_interventions": int(normal["intervention_start"].notna().sum()),
        "median_speed_loss_kmh": loss_med,
        "worst_speed_loss_kmh": loss_max,
        "median_path_deviation_m": dev_med,
        "worst_path_deviation_m": dev_max,
        "median_intervention_lead_s": _lead(thr),
        "threshold_interventions": int(acted.shape[0]),
        "spin_outs": _count(rows, "spin_out"),
        "uncontrolled_spin_outs": _count(rows, "uncontrolled_spin_out"),
    }


def _count(rows: pd.DataFrame, col: str) -> int | None:
    """True values of a boolean column (None when the table has no such column: an old one)."""
    if col not in rows:
        return None
    return int(rows[col].fillna(False).astype(bool).sum())


def _uncontrolled_summary(table: pd.DataFrame) -> dict:
    """:func:`control_summary` of the uncontrolled runs (``none``)."""
    driven = table[table["controller"] != "none"]
    first = driven["controller"].iloc[0] if len(driven) else None
    rows = driven[driven["controller"] == first] if first is not None else driven
    thr = rows[rows["kind"] == "threshold"]
    rolled = thr[thr["uncontrolled_rollover"].notna()]
    tipped = thr[thr["uncontrolled_rollover"].isna() & thr["uncontrolled_two_wheel_lift"].notna()]
    normal = rows[rows["kind"] == "normal"]
    spins = _count(rows, "uncontrolled_spin_out")
    return {
        "controller": "none",
        "rollover_runs": int(len(rolled)),
        "rollovers_prevented": 0,
        "rollovers_prevented_rate": 0.0 if len(rolled) else None,
        "tip_up_runs": int(len(tipped)),
        "tip_ups_prevented_rate": 0.0 if len(tipped) else None,
        "lifts_prevented_rate": 0.0 if len(thr) else None,
        "normal_driving_runs": int(len(normal)),
        "normal_driving_interventions": 0,
        "median_speed_loss_kmh": None,
        "worst_speed_loss_kmh": None,
        "median_path_deviation_m": None,
        "worst_path_deviation_m": None,
        "median_intervention_lead_s": None,
        "threshold_interventions": 0,
        "spin_outs": spins,
        "uncontrolled_spin_outs": spins,
    }


def _lead(thr: pd.DataFrame) -> float | None:
    """Median time from the intervention to the uncontrolled two-wheel lift."""
    sel = thr[thr["intervention_start"].notna() & thr["uncontrolled_two_wheel_lift"].notna()]
    lead = sel["uncontrolled_two_wheel_lift"] - sel["intervention_start"]
    return float(np.median(lead)) if len(lead) else None
