"""The battery runner: one plan (:func:`plan_battery`) and one way to run a battery's tasks on
the engine (:func:`run_tasks`: :func:`rollover.runtime.engine.run_many`, resumable, one progress
signature ``progress(message, done, total)``), used by the monitor battery
(:func:`run_battery`) and the control battery (:func:`rollover.evaluation.run_control_battery`).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from ..runtime.engine import EngineError, Task, run_many
from ..sim import commonroad as CR
from .battery import Battery, BatteryError
from .metrics import summarise
from .monitor_run import run_one
from .plan import RunSpec, plan

Progress = Callable[[str, int, int], None]  # progress(message, done, total)
Planned = tuple[list[RunSpec], list[str]]  # plan()'s runs and the combinations left out


@dataclass(frozen=True)
class BatteryResult:
    """What a battery gives.

    Parameters
    ----------
    runs : pandas.DataFrame
        One row a run (:func:`rollover.evaluation.run_one`), by run index.
    summary : dict
        The figures (:func:`rollover.evaluation.summarise`) and ``left_out_never_roll_over``:
        what ``rollover evaluate --json`` prints.
    samples : pandas.DataFrame
        The runs' calibration samples (OUT/calibration.csv).
    """

    runs: pd.DataFrame
    summary: dict
    samples: pd.DataFrame


def _check_workers(workers: int | None) -> None:
    if workers is not None and int(workers) < 1:
        raise BatteryError(f"workers must be at least 1, got {workers}")


def plan_battery(
    battery: Battery,
    progress: Progress | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
) -> Planned:
    """The battery's plan (:func:`rollover.evaluation.plan`), its critical speeds searched on
    the engine, reported through the battery's progress signature.

    Parameters
    ----------
    battery : Battery
        The battery.
    progress : callable, optional
        ``progress(message, done, total)``, told before the critical-speed searches.
    workers : int, optional
        Processes (default: the machine's cores).
    scheduler : str, optional
        A Dask scheduler (``"local"`` or an address).

    Returns
    -------
    (list of RunSpec, list of str)
        The runs and the combinations left out because they never roll over.

    Raises
    ------
    BatteryError
        For a worker count below 1 or a malformed run set.
    """
    _check_workers(workers)
    try:
        return plan(
            battery,
            progress=None if progress is None else lambda m: progress(m, 0, battery.size),
            workers=workers,
            scheduler=scheduler,
        )
    except EngineError as exc:
        raise BatteryError(str(exc)) from None


def run_tasks(
    tasks: Sequence[Task],
    progress: Progress | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume_dir: str | Path | None = None,
) -> list[Any]:
    """A battery's tasks on the engine (:func:`rollover.runtime.engine.run_many`), in task order.

    Parameters
    ----------
    tasks : sequence of Task
        The runs (keys from :func:`run_key`: a resume directory of another battery is never
        mistaken for this one's).
    progress : callable, optional
        ``progress(message, done, total)`` after each run (``"3 of 8 runs, 12 s left"``).
    workers : int, optional
        Processes (default: the machine's cores); 1 runs in this process.
    scheduler : str, optional
        A Dask scheduler (``"local"`` or an address); None for the process pool.
    resume_dir : str or Path, optional
        Each result is written here as it finishes; the tasks already there are not run again.

    Returns
    -------
    list
        Each task's result.

    Raises
    ------
    BatteryError
        For a worker count below 1 or a malformed run set (the engine's error).
    """
    _check_workers(workers)

    def report(done: int, total: int, eta: float) -> None:
        if progress is not None:
            left = "" if not math.isfinite(eta) else f", {eta:.0f} s left"
            progress(f"{done} of {total} runs{left}", done, total)

    try:
        return run_many(tasks, workers=workers, scheduler=scheduler, resume_dir=resume_dir, progress=report)
    except EngineError as exc:
        raise BatteryError(str(exc)) from None


def run_key(spec: RunSpec, battery: Battery) -> str:
    """A run's engine key: its index and a digest of the run and its battery, so a resume
    directory of another battery is never mistaken for this one's.

    Parameters
    ----------
    spec : RunSpec
        The run.
    battery : Battery
        Its battery.

    Returns
    -------
    str
    """
    digest = hashlib.sha1(repr((spec, battery)).encode()).hexdigest()[:10]
    return f"run-{spec.index:05d}-{digest}"


def run_battery(
    battery: Battery,
    progress: Progress | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume_dir: str | Path | None = None,
    *,
    planned: Planned | None = None,
) -> BatteryResult:
    """Plan and run a battery, on every core or a Dask cluster (:func:`rollover.runtime.engine.run_many`).

    The result does not depend on the number of workers, the backend or the order the runs
    finish in: each run's randomness comes from its own seed, and the rows are sorted by the
    run's index.

    Parameters
    ----------
    battery : Battery
        The battery.
    progress : callable, optional
        ``progress(message, done, total)`` after each step.
    workers : int, optional
        Processes (default: the machine's cores); 1 runs in this process.
    scheduler : str, optional
        ``"local"`` for a Dask LocalCluster of ``workers`` processes, or a Dask scheduler's
        address; None for the process pool.
    resume_dir : str or Path, optional
        Each run's result is written here as it finishes; runs already there are not rerun.
    planned : (list of RunSpec, list of str), optional
        The battery's :func:`plan_battery`, when the caller has it (one plan for the monitor
        and the control battery); planned here otherwise.

    Returns
    -------
    BatteryResult
        One row a run, the summary (:func:`summarise` plus the combinations left out) and the
        calibration samples.
    """
    runs, skipped = plan_battery(battery, progress, workers, scheduler) if planned is None else planned
    if battery.truth == "commonroad":
        CR.vehiclemodels()  # the missing package in one line, before any worker starts
    if not runs:
        raise BatteryError("the battery has no runs: nothing to evaluate")
    if battery.truth == "ours" and not any(r.kind == "threshold" for r in runs):
        raise BatteryError("no combination of the battery rolls over below max_speed: nothing to evaluate")
    tasks = [Task(run_key(spec, battery), run_one, (spec, battery)) for spec in runs]
    results = run_tasks(tasks, progress, workers=workers, scheduler=scheduler, resume_dir=resume_dir)
    results.sort(key=lambda r: r[0]["index"])
    table = pd.DataFrame([r[0] for r in results])
    samples = pd.concat([r[1] for r in results], ignore_index=True)
    summary = summarise(table, samples)
    summary["left_out_never_roll_over"] = skipped
    return BatteryResult(runs=table, summary=summary, samples=samples)
