"""The control battery: a battery's runs with and without a stability controller
(``rollover evaluate --controller``).

Each run of the battery's plan (:func:`rollover.evaluation.plan`: the same vehicles,
maneuvers, banks, speeds, seeds, model mismatch and normal-driving scenarios) is driven once
uncontrolled, through the same actuators and powertrain, and, where the uncontrolled run lifts
two wheels or is a normal-driving run, once with each controller asked for, the monitor and
the controller running on the nominal vehicle while the truth is the drawn one. It runs on the
battery runner (:mod:`rollover.evaluation.runner`): the same plan, resume and progress.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..control import run_closed_loop
from ..engine import Task
from ..monitor import MonitorSettings
from ..units import DEG, KMH
from .battery import Battery, BatteryError
from .plan import RunSpec
from .runner import Planned, Progress, plan_battery, run_key, run_tasks
from .truth import run_truth


def control_run(spec: RunSpec, battery: Battery, controllers: tuple[str, ...]) -> list[dict]:
    """One run of the battery, uncontrolled and with each controller.

    Parameters
    ----------
    spec : RunSpec
        The run.
    battery : Battery
        Duration, monitor settings, mismatch ranges.
    controllers : tuple of str
        Controller names (``rsc``, ``reactive``).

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
        A Dask scheduler's address or ``"local"`` (``rollover.engine.run_many``).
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
        ``normal_driving_interventions`` (runs with any intervention), and the speed loss and
        path deviation of the controlled threshold runs (median and worst).
    """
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
    }


def _lead(thr: pd.DataFrame) -> float | None:
    """Median time from the intervention to the uncontrolled two-wheel lift."""
    sel = thr[thr["intervention_start"].notna() & thr["uncontrolled_two_wheel_lift"].notna()]
    lead = sel["uncontrolled_two_wheel_lift"] - sel["intervention_start"]
    return float(np.median(lead)) if len(lead) else None
