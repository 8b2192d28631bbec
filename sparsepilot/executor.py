"""Executors: a stage's tasks run serially, on local processes, or on a Ray cluster.

A stage (training, evaluation, a UAV lattice, the fidelity study's maps) splits its work
into tasks: a module-level function applied to one task value and to the stage's shared
inputs (a scene, its BS maps, the parameters), returning its result to the driver, which
alone writes artifacts. Tasks read no artifact written by another task and keep no state
between calls, so every engine gives the same results in the same order:

- :class:`SerialExecutor`: in the driver's process, one after the other;
- :class:`ProcessExecutor`: ``jobs`` local worker processes (``--jobs N``);
- :class:`RayExecutor`: Ray Core tasks on a cluster (``--ray``, ``--ray-address``), one
  CPU each; the shared inputs go into Ray's object store once and each node fetches them
  once, not once per task, and no shared file system is assumed between nodes.

A task whose worker dies (killed, out of memory, a lost node) is run again, up to
``max_retries`` times; its result does not depend on the attempt. A task that raises an
exception is not retried: the exception is a bug or a bad input, and running it again
would raise it again. Either way the stage fails with one error naming the task, before
its driver writes anything.

Ray is the cluster engine because its tasks are exactly this model (pure functions,
results returned to the driver, an object store for inputs shared by many tasks, retries
of tasks whose worker died) and it runs unchanged from one laptop to many nodes; the
process pool covers one machine without the extra dependency.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any, Protocol

from .errors import ConfigError, TaskFailedError

__all__ = [
    "Executor",
    "SerialExecutor",
    "ProcessExecutor",
    "RayExecutor",
    "TaskFailedError",
    "Fault",
    "executor_from",
    "EXECUTORS",
]

EXECUTORS = ("serial", "processes", "ray")


class Fault(Protocol):
    """A fault to inject into tasks, for tests (``tests/faults.py``): armed as each task
    starts, in the worker that runs it. It must pickle, to reach the workers."""

    def arm(self, name: str) -> Callable[[], None]:
        """Start the fault for task ``name``; return what to call when the task returns."""
        ...


#: A task function, ``fn(task, shared) -> result``.
TaskFn = Callable[[Any, Any], Any]
#: Called in the driver with (task index, result) as each task completes.
ResultHook = Callable[[int, Any], None]


def _call(fn: TaskFn, name: str, task: Any, shared: Any, fault: Fault | None) -> Any:
    finished = fault.arm(name) if fault else (lambda: None)
    result = fn(task, shared)
    finished()
    return result


# The process pool's workers receive the shared inputs once, through the pool's
# initializer, and keep them here for the tasks they run (a worker serves one stage).
_WORKER_SHARED: Any = None


def _init_worker(shared: Any, driver_pid: int) -> None:
    global _WORKER_SHARED
    _WORKER_SHARED = shared
    _one_thread()
    _exit_with_driver(driver_pid)


def _exit_with_driver(driver_pid: int, every_s: float = 1.0) -> None:
    """End this worker when its driver is gone. A driver killed outright (SIGKILL, its
    terminal closed) cannot shut its pool down, and its workers would go on computing for
    nobody, holding the CPUs a rerun needs; the pool's own check notices only between
    tasks, and a training task lasts minutes. Polling the parent id works on every POSIX
    system, unlike Linux's parent-death signal, which follows the thread that spawned."""

    def watch() -> None:
        while os.getppid() == driver_pid:
            time.sleep(every_s)
        os._exit(1)

    threading.Thread(target=watch, name="driver-watch", daemon=True).start()


def _call_in_worker(fn: TaskFn, name: str, task: Any, fault: Fault | None) -> Any:
    return _call(fn, name, task, _WORKER_SHARED, fault)


def _one_thread() -> None:
    """One torch thread and one ray-tracing thread per worker: the workers are the
    parallelism (:func:`sparsepilot.propagation.geometry.ray_threads`). Torch is not
    imported for it (a task that needs none starts faster): set before the import, the
    variable gives torch one thread; after it, ``set_num_threads`` does."""
    os.environ["SPARSEPILOT_RAY_THREADS"] = "1"
    os.environ["OMP_NUM_THREADS"] = "1"
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(1)


Progress = Callable[[int], None]


class Executor(Protocol):
    """Runs ``fn(task, shared)`` for every task; returns the results in task order.

    Attributes
    ----------
    kind
        One of :data:`EXECUTORS`.
    workers
        How many tasks run at once.
    """

    @property
    def kind(self) -> str: ...

    @property
    def workers(self) -> int: ...

    def map(
        self,
        fn: TaskFn,
        tasks: Sequence[Any],
        *,
        names: Sequence[str],
        shared: Any = None,
        progress: Progress = lambda done: None,
        on_result: ResultHook | None = None,
    ) -> list[Any]:
        """Run the tasks.

        Parameters
        ----------
        fn
            A module-level function ``fn(task, shared) -> result`` (picklable by reference).
        tasks
            One value per task; each is sent to its worker.
        names
            One name per task, unique, for progress and errors (e.g. "raleigh sparsepilot
            seed 0").
        shared
            Inputs every task reads, sent once per worker.
        progress
            Called with the number of tasks done after each completes.
        on_result
            Called in the driver with (task index, result) as each task completes, in the
            order they complete; the list returned then holds None, so that results too
            big to hold together (a lattice of radio maps) are written one by one.

        Raises
        ------
        TaskFailedError
            If a task's worker died more than ``max_retries`` times.
        Exception
            What a task raised, as it raised it.
        """
        ...

    def describe(self) -> dict[str, Any]:
        """What a manifest records: the kind, the worker count (and Ray's address)."""
        ...


def _deliver(index: int, result: Any, on_result: ResultHook | None) -> Any:
    """The result to keep: ``result``, or None once ``on_result`` has taken it."""
    if on_result is None:
        return result
    on_result(index, result)
    return None


def _check(tasks: Sequence[Any], names: Sequence[str]) -> None:
    if len(names) != len(tasks) or len(set(names)) != len(names):
        raise ValueError("names must give each task one unique name")


@dataclass(frozen=True)
class SerialExecutor:
    """Every task in the driver's process, in order (no retries: a death is the driver's)."""

    kind: str = "serial"
    workers: int = 1

    def map(
        self,
        fn: TaskFn,
        tasks: Sequence[Any],
        *,
        names: Sequence[str],
        shared: Any = None,
        progress: Progress = lambda done: None,
        on_result: ResultHook | None = None,
    ) -> list[Any]:
        _check(tasks, names)
        results: list[Any] = []
        for i, task in enumerate(tasks):
            results.append(_deliver(i, fn(task, shared), on_result))
            progress(len(results))
        return results

    def describe(self) -> dict[str, Any]:
        return {"kind": self.kind, "workers": self.workers}


@dataclass(frozen=True)
class ProcessExecutor:
    """``jobs`` local worker processes (started with ``spawn``: a fresh interpreter, so
    neither torch's nor Embree's threads are forked). When a worker dies the pool breaks;
    the tasks it had not finished are resubmitted to a new pool."""

    jobs: int
    max_retries: int = 2
    fault: Fault | None = None
    kind: str = "processes"

    def __post_init__(self) -> None:
        if self.jobs < 1:
            raise ConfigError(f"--jobs {self.jobs} is invalid: give at least one worker.")

    @property
    def workers(self) -> int:
        return self.jobs

    def map(
        self,
        fn: TaskFn,
        tasks: Sequence[Any],
        *,
        names: Sequence[str],
        shared: Any = None,
        progress: Progress = lambda done: None,
        on_result: ResultHook | None = None,
    ) -> list[Any]:
        _check(tasks, names)
        results: dict[int, Any] = {}
        deaths = [0] * len(tasks)
        context = multiprocessing.get_context("spawn")
        isolate = False  # one worker at a time, so that a death names its own task
        while len(results) < len(tasks):
            todo = [i for i in range(len(tasks)) if i not in results]
            workers = 1 if isolate else min(self.jobs, len(todo))
            pool = ProcessPoolExecutor(
                workers,
                mp_context=context,
                initializer=_init_worker,
                initargs=(shared, os.getpid()),
            )
            broken: list[int] = []
            try:
                futures: dict[Future[Any], int] = {}
                for i in todo:
                    futures[pool.submit(_call_in_worker, fn, names[i], tasks[i], self.fault)] = i
                broken = self._collect(futures, results, progress, on_result)
            except BrokenProcessPool:  # broken while the tasks were being submitted
                broken = [i for i in todo if i not in results]
            finally:
                if broken:
                    # A broken pool's surviving workers are ended first: its shutdown would
                    # otherwise wait on them for ever (CPython's pool joins every worker).
                    for process in list((pool._processes or {}).values()):
                        process.terminate()
                pool.shutdown(wait=True, cancel_futures=True)
            # With one worker the task that died is the first unfinished one; with more,
            # any unfinished task may have been on the dead worker.
            for i in broken[:1] if workers == 1 else broken:
                deaths[i] += 1
            over = [i for i in broken if deaths[i] > self.max_retries]
            if over and workers == 1:
                raise TaskFailedError(
                    f"task {names[over[0]]!r} failed: its worker process died "
                    f"{deaths[over[0]]} times (killed, or out of memory); nothing was "
                    f"written. Run the stage again, with fewer --jobs if memory is short."
                )
            isolate = isolate or bool(over)
        return [results[i] for i in range(len(tasks))]

    @staticmethod
    def _collect(
        futures: dict[Future[Any], int],
        results: dict[int, Any],
        progress: Progress,
        on_result: ResultHook | None,
    ) -> list[int]:
        """Gather results until done or the pool breaks; the tasks left unfinished by a
        broken pool (their worker, or a neighbour's, died)."""
        pending: set[Future[Any]] = set(futures)
        broken: list[int] = []
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                i = futures[future]
                try:
                    results[i] = _deliver(i, future.result(), on_result)
                except BrokenProcessPool:
                    broken.append(i)
                    continue
                except BaseException:
                    for other in pending:
                        other.cancel()
                    raise
                progress(len(results))
        return sorted(broken)

    def describe(self) -> dict[str, Any]:
        return {"kind": self.kind, "workers": self.jobs}


@dataclass(frozen=True)
class RayExecutor:
    """Ray Core tasks, one CPU each, on the cluster at ``address`` (``None``: the one
    ``RAY_ADDRESS`` names, else a local one of ``jobs`` CPUs started here).

    Every node needs this package installed (the same version): tasks are functions of
    it, sent by reference.
    """

    address: str | None = None
    jobs: int | None = None
    max_retries: int = 2
    fault: Fault | None = None
    kind: str = "ray"

    @property
    def workers(self) -> int:
        ray = self._ray()
        return int(ray.cluster_resources().get("CPU", 1))

    @staticmethod
    def _import() -> Any:  # the ray module, imported on first use
        try:
            import ray
        except ImportError:
            raise ConfigError(
                "the Ray executor needs Ray: pip install 'sparsepilot[ray]' "
                "(or choose --jobs N for local processes)."
            ) from None
        return ray

    def _ray(self) -> Any:  # the ray module, connected to the cluster
        ray = self._import()
        if not ray.is_initialized():
            address = self.address or os.environ.get("RAY_ADDRESS")
            kwargs: dict[str, Any] = {
                "include_dashboard": False,
                "log_to_driver": False,
                "configure_logging": False,
            }
            if address:
                kwargs["address"] = address
            else:
                kwargs["num_cpus"] = self.jobs or os.cpu_count()
            try:
                ray.init(**kwargs)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise ConfigError(
                    f"cannot reach the Ray cluster at {address!r} ({exc}); "
                    f"start it with 'ray start --head' or fix --ray-address."
                ) from None
        return ray

    def map(
        self,
        fn: TaskFn,
        tasks: Sequence[Any],
        *,
        names: Sequence[str],
        shared: Any = None,
        progress: Progress = lambda done: None,
        on_result: ResultHook | None = None,
    ) -> list[Any]:
        _check(tasks, names)
        ray = self._ray()
        remote = ray.remote(num_cpus=1, max_retries=self.max_retries)(_call_with_one_thread)
        shared_ref = ray.put(shared)
        # In a list, the reference reaches the task unresolved: a worker then fetches and
        # unpickles the shared inputs once for all the tasks it runs, not once per task.
        refs = [
            remote.options(name=names[i]).remote(fn, names[i], task, [shared_ref], self.fault)
            for i, task in enumerate(tasks)
        ]
        index = {ref: i for i, ref in enumerate(refs)}
        results: dict[int, Any] = {}
        pending = list(refs)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    i = index[ref]
                    results[i] = _deliver(i, self._get(ray, ref, names[i]), on_result)
                    progress(len(results))
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
        return [results[i] for i in range(len(tasks))]

    def _get(self, ray: Any, ref: Any, name: str) -> Any:
        try:
            return ray.get(ref)
        except ray.exceptions.RayTaskError as exc:
            cause = exc.cause
            raise (cause if isinstance(cause, BaseException) else exc) from None
        except (
            ray.exceptions.WorkerCrashedError,
            ray.exceptions.NodeDiedError,
            ray.exceptions.OutOfMemoryError,
            ray.exceptions.TaskUnschedulableError,
        ) as exc:
            raise TaskFailedError(
                f"task {name!r} failed: its Ray worker died {self.max_retries + 1} times "
                f"({type(exc).__name__}); nothing was written. Run the stage again, or "
                f"check the cluster's nodes with 'ray status'."
            ) from None

    def describe(self) -> dict[str, Any]:
        ray = self._ray()
        return {
            "kind": self.kind,
            "workers": self.workers,
            "nodes": len([n for n in ray.nodes() if n.get("Alive")]),
            "address": self.address or os.environ.get("RAY_ADDRESS") or "local",
        }


# A Ray worker's copy of the stage's shared inputs, by object reference: the newest only
# (a worker serves one stage at a time), so that memory stays bounded.
_RAY_SHARED: dict[str, Any] = {}


def _call_with_one_thread(
    fn: TaskFn, name: str, task: Any, shared_box: list[Any], fault: Fault | None
) -> Any:
    import ray

    _one_thread()
    ref = shared_box[0]
    if ref.hex() not in _RAY_SHARED:
        _RAY_SHARED.clear()
        _RAY_SHARED[ref.hex()] = ray.get(ref)
    return _call(fn, name, task, _RAY_SHARED[ref.hex()], fault)


def executor_from(
    kind: str = "serial", jobs: int = 1, address: str | None = None, max_retries: int = 2
) -> Executor:
    """The executor of ``kind`` ("serial", "processes", "ray")."""
    if kind == "serial":
        return SerialExecutor()
    if kind == "processes":
        return ProcessExecutor(jobs, max_retries)
    if kind == "ray":
        RayExecutor._import()
        return RayExecutor(address, jobs if jobs > 1 else None, max_retries)
    raise ConfigError(f"executor kind {kind!r} is not one of {', '.join(EXECUTORS)}.")
