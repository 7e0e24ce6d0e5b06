"""The task runners the procedures hand their independent runs to.

A task is ``(function, arguments)`` with a module-level function and picklable arguments:
``runner(function, tasks) -> list of results`` in the tasks' order. :func:`run_tasks` runs
them one after the other; :func:`engine_runner` on the project's engine
(:func:`rollover.runtime.engine.run_many`: a process pool over every core, or a Dask cluster), the
same engine the battery and the sweeps use.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import Any

from ..runtime.engine import Task, default_workers, run_many

TaskRunner = Callable[[Callable[..., Any], Sequence[tuple]], list]


def run_tasks(function: Callable[..., Any], tasks: Iterable[tuple]) -> list:
    """Run ``function(*task)`` for every task, one after the other.

    Parameters
    ----------
    function : callable
        A module-level function (picklable).
    tasks : iterable of tuple
        The arguments of each call.

    Returns
    -------
    list
        The results, in the tasks' order.
    """
    return [function(*task) for task in tasks]


def engine_runner(
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[int, int, float], None] | None = None,
) -> TaskRunner:
    """A task runner on :func:`rollover.runtime.engine.run_many`.

    The results are those of :func:`run_tasks`, in the same order, whatever the worker count:
    every run of a procedure is deterministic and independent of the others.

    Parameters
    ----------
    workers : int, optional
        Processes (default every core). A batch of one task, or ``workers=1``, runs in this
        process (no pool to start for a bisection's single runs).
    scheduler : str, optional
        A Dask scheduler's address or ``"local"`` (a LocalCluster of ``workers``).
    progress : callable, optional
        ``progress(done, total, eta_s)`` after each result of a batch.

    Returns
    -------
    callable
        ``runner(function, tasks) -> list``.
    """
    n_workers = default_workers() if workers is None else int(workers)

    def runner(function: Callable[..., Any], tasks: Iterable[tuple]) -> list:
        tasks = [tuple(t) for t in tasks]
        if scheduler is None and min(n_workers, len(tasks)) <= 1:
            results = []
            for i, task in enumerate(tasks):
                results.append(function(*task))
                if progress is not None:
                    progress(i + 1, len(tasks), float("nan"))
            return results
        jobs = [Task(f"{function.__name__}-{i}", function, task) for i, task in enumerate(tasks)]
        pool = n_workers if scheduler is not None else min(n_workers, len(tasks))
        return run_many(jobs, workers=pool, scheduler=scheduler, progress=progress)

    return runner
