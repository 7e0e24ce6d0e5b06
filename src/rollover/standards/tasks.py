"""The task runner the procedures hand their independent runs to.

A task is ``(function, arguments)`` with a module-level function and picklable arguments, so
a parallel runner can take this one's place: ``runner(function, tasks) -> list of results``
in the tasks' order.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import Any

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
