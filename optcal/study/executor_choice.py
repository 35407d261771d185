"""The executor of ``optcal run``'s ``--workers`` / ``--dask`` options: serial, a local process
pool (:mod:`.executors`) or a Dask cluster (:mod:`.dask_executor`, distributed imported on use)."""
from __future__ import annotations

from .dask_executor import DaskExecutor
from .executors import ProcessExecutor, SerialExecutor, check_workers, default_workers


def make_executor(workers: int | None = None, dask: str | None = None, n_tasks: int | None = None):
    """The executor for ``--workers`` / ``--dask``.

    ``dask`` wins when given. Otherwise ``workers`` (default :func:`default_workers`), capped by
    the number of tasks; one worker means :class:`SerialExecutor` (no extra process).
    """
    if dask:
        return DaskExecutor(dask, None if workers is None else check_workers(workers))
    n = default_workers() if workers is None else check_workers(workers)
    if n_tasks is not None:
        n = min(n, max(1, n_tasks))
    return SerialExecutor() if n == 1 else ProcessExecutor(n)
