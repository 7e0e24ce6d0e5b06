"""Many independent runs on every core or on a Dask cluster: the engine of batteries, sweeps
and test procedures.

:func:`run_many` takes :class:`Task` objects (a key, a module-level function and its
arguments) and returns their results in the order of the tasks, whatever the worker count,
the backend or the order in which the runs finish: a run's randomness must come from its
own arguments (its seed), never from the process. Backends:

- ``workers=1`` without a scheduler: in this process, one task after the other;
- ``workers=N``: a pool of N fresh interpreters (``spawn``: numba and ``fork`` do not mix);
- ``scheduler="local"``: a Dask ``LocalCluster`` of N single-threaded worker processes;
- ``scheduler="tcp://host:port"``: an existing Dask cluster (``dask[distributed]``, an
  optional dependency, imported only then).

With ``resume_dir`` every result is written there (one pickle a task, named by its key, written
atomically) as soon as it arrives, and a later call with the same directory loads the
finished ones instead of running them again. ``progress(done, total, eta_s)`` is called after
each result, the ETA from the mean time a fresh result has taken so far.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import pickle
import re
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import RolloverError
from .interrupts import blocked_interrupts, ignore_interrupts
from .optional import require

LOCAL = "local"
_KEY = re.compile(r"^[A-Za-z0-9_.=+-]{1,200}$")


class EngineError(RolloverError, ValueError):
    """A run set is malformed (duplicate or unsafe keys, bad worker count, no scheduler)."""


@dataclass(frozen=True)
class Task:
    """One independent run.

    Parameters
    ----------
    key : str
        Unique, stable name of the run (letters, digits, ``_ . = + -``): the file name of
        its result in a resume directory.
    fn : callable
        A module-level function (workers import it by name).
    args : tuple
        Its positional arguments (picklable).
    kwargs : dict
        Its keyword arguments (picklable).
    """

    key: str
    fn: Callable
    args: tuple = ()
    kwargs: dict = field(default_factory=dict)

    def __call__(self) -> Any:
        """Run the task.

        Returns
        -------
        object
            Whatever ``fn`` returns.
        """
        return self.fn(*self.args, **self.kwargs)


def _run_task(task: Task) -> Any:
    return task()


def _run_chunk(tasks: list[Task]) -> list[tuple[str, Any]]:
    return [(t.key, t()) for t in tasks]


def default_workers() -> int:
    """The number of cores this process may use.

    Returns
    -------
    int
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _result_path(resume_dir: Path, key: str) -> Path:
    return resume_dir / f"{key}.pkl"


def _save(resume_dir: Path, key: str, value: Any) -> None:
    path = _result_path(resume_dir, key)
    tmp = path.with_suffix(".tmp")
    try:
        with open(tmp, "wb") as fh:
            pickle.dump(value, fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)  # atomic: a killed run leaves no half-written result
    except BaseException:  # Ctrl-C or a full disk: no temporary file left behind
        tmp.unlink(missing_ok=True)
        raise


def finished_keys(resume_dir: str | Path) -> set[str]:
    """Keys of the runs whose results a resume directory holds.

    Parameters
    ----------
    resume_dir : str or Path
        The directory (missing: none finished).

    Returns
    -------
    set of str
    """
    d = Path(resume_dir)
    return {p.stem for p in d.glob("*.pkl")} if d.is_dir() else set()


class _Progress:
    def __init__(self, total: int, done: int, callback) -> None:
        self.total, self.done, self.callback = total, done, callback
        self.fresh = 0
        self.start = time.perf_counter()

    def advance(self, n: int = 1) -> None:
        self.done += n
        self.fresh += n
        if self.callback is None:
            return
        per_run = (time.perf_counter() - self.start) / self.fresh
        self.callback(self.done, self.total, per_run * (self.total - self.done))


def run_many(
    tasks: Sequence[Task],
    workers: int | None = None,
    scheduler: str | None = None,
    resume_dir: str | Path | None = None,
    progress: Callable[[int, int, float], None] | None = None,
    chunk: int | None = None,
) -> list[Any]:
    """Run independent tasks on a process pool or a Dask cluster; results in task order.

    Parameters
    ----------
    tasks : sequence of Task
        The runs; keys must be unique.
    workers : int, optional
        Processes (default every core, :func:`default_workers`); with ``scheduler="local"``
        the LocalCluster's worker count; ignored for a remote scheduler.
    scheduler : str, optional
        None for the process pool, ``"local"`` for a Dask LocalCluster, or the address of
        a Dask scheduler (``tcp://host:8786``).
    resume_dir : str or Path, optional
        Write each result here as it finishes, and skip the tasks already there.
    progress : callable, optional
        ``progress(done, total, eta_s)`` after each result (and once at the start with the
        finished runs of a resume directory, the ETA then NaN).
    chunk : int, optional
        Tasks a pool worker takes at a time (default: about eight chunks a worker, at most
        16 tasks); results are written a chunk at a time.

    Returns
    -------
    list
        ``tasks[i]()`` at position i.

    Raises
    ------
    EngineError
        For duplicate or unsafe keys or a worker count below 1.
    MissingExtraError
        A scheduler without Dask distributed installed (the ``dask`` extra), before any run.
    """
    if scheduler is not None:
        require_dask()
    tasks = list(tasks)
    keys = [t.key for t in tasks]
    if len(set(keys)) != len(keys):
        dup = next(k for k in keys if keys.count(k) > 1)
        raise EngineError(f"task keys must be unique; {dup!r} appears more than once")
    bad = [k for k in keys if not isinstance(k, str) or not _KEY.match(k)]
    if bad:
        raise EngineError(f"task key {bad[0]!r} is not a safe file name (letters, digits, _ . = + -)")
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise EngineError(f"workers must be at least 1, got {workers}")
    results: dict[str, Any] = {}
    rdir = None
    if resume_dir is not None:
        rdir = Path(resume_dir)
        rdir.mkdir(parents=True, exist_ok=True)
        for key in finished_keys(rdir) & set(keys):
            try:
                with open(_result_path(rdir, key), "rb") as fh:
                    results[key] = pickle.load(fh)
            except (OSError, EOFError, pickle.UnpicklingError):
                pass  # unreadable: run it again
    todo = [t for t in tasks if t.key not in results]
    bar = _Progress(len(tasks), len(results), progress)
    if progress is not None:
        progress(bar.done, bar.total, math.nan)

    def collect(pairs: Iterable[tuple[str, Any]]) -> None:
        n = 0
        for key, value in pairs:
            results[key] = value
            if rdir is not None:
                _save(rdir, key, value)
            n += 1
        bar.advance(n)

    if not todo:
        pass
    elif scheduler is not None:
        _run_dask(todo, scheduler, workers, collect)
    elif workers == 1:
        for t in todo:
            collect([(t.key, t())])
    else:
        size = chunk or max(1, min(16, len(todo) // (8 * workers)))
        chunks = [todo[i : i + size] for i in range(0, len(todo), size)]
        _run_pool(chunks, min(workers, len(chunks)), collect)
    return [results[k] for k in keys]


def _run_pool(chunks: list[list[Task]], workers: int, collect) -> None:
    """The chunks on a pool of fresh interpreters; on Ctrl-C (or any error) the workers are
    stopped at once, not waited for, and the exception goes on to the caller."""
    ctx = multiprocessing.get_context("spawn")  # fresh interpreters: numba and fork do not mix
    # the workers ignore SIGINT: a terminal's Ctrl-C reaches them too, and it is the parent's
    # to handle (one line, exit 130), not theirs to print a traceback each
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=ignore_interrupts)
    try:
        # a worker starts (imports, unpickles) before its initializer runs: SIGINT is blocked
        # while the pool spawns them, so they start with it blocked (a Ctrl-C then would print
        # a traceback from spawn_main); the parent's own Ctrl-C waits here, not lost
        with blocked_interrupts():
            futures = [pool.submit(_run_chunk, c) for c in chunks]
        for fut in as_completed(futures):
            collect(fut.result())
    except BaseException:
        _stop_pool(pool)
        raise
    pool.shutdown(wait=True)


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the workers now (shutdown alone waits for them)."""
    # the executor's own table of its worker processes (pid -> Process), read before shutdown
    # clears it; a Python without it leaves the workers to exit when their queue closes
    table = getattr(pool, "_processes", None)
    processes = list(table.values()) if isinstance(table, dict) else []
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        if proc.is_alive():
            proc.terminate()
    for proc in processes:
        proc.join(timeout=5.0)


def require_dask():
    """``distributed``, or the one-line refusal without the ``dask`` extra.

    Returns
    -------
    module

    Raises
    ------
    MissingExtraError
        Dask distributed is not installed.
    """
    return require("distributed", extra="dask", purpose="--scheduler (a Dask cluster)")


def _run_dask(todo: list[Task], scheduler: str, workers: int, collect) -> None:
    distributed = require_dask()
    Client, LocalCluster, dask_completed = (
        distributed.Client,
        distributed.LocalCluster,
        distributed.as_completed,
    )
    cluster = None
    if scheduler == LOCAL:
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout="10s")
        except OSError as exc:
            raise EngineError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
    try:
        futures = {client.submit(_run_task, t, key=f"rollover-{t.key}", pure=False): t.key for t in todo}
        for fut in dask_completed(futures):
            collect([(futures[fut], fut.result())])
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
