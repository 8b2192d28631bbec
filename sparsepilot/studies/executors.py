"""The executor a stage's tasks run on, and how long a list of tasks takes on some
workers."""

from __future__ import annotations

from collections.abc import Sequence

from ..config import Params
from ..executor import Executor, executor_from

__all__ = ["executor_for", "makespan"]


def executor_for(
    params: Params, jobs: int | None = None, ray: bool = False, ray_address: str | None = None
) -> Executor:
    """The executor the choices name, else the one of ``params.executor``.

    Parameters
    ----------
    params
        Its ``executor`` section gives what no choice does (kind, workers, the Ray
        address, the retries of a task whose worker died).
    jobs
        Local worker processes (1: the tasks run in this process).
    ray, ray_address
        Run on a Ray cluster: the one ``$RAY_ADDRESS`` (else ``executor.address``, else a
        local one) names, or the one at ``ray_address``.
    """
    e = params.executor
    if ray or ray_address:
        kind = "ray"
    elif jobs is not None:
        kind = "serial" if jobs == 1 else "processes"
    else:
        kind = e.kind
    return executor_from(kind, jobs or e.jobs, ray_address or e.address or None, e.max_retries)


def makespan(tasks: Sequence[float], workers: int) -> float:
    """The wall time [s] of ``tasks`` [s each] on ``workers``, scheduled longest first on
    the least loaded worker."""
    loads = [0.0] * workers
    for t in sorted(tasks, reverse=True):
        loads[loads.index(min(loads))] += t
    return max(loads)
