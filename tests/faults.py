"""Faults to inject into the executors' tasks (their ``fault``,
:class:`sparsepilot.executor.Fault`): a worker process that dies mid-task.

A fault is pickled to the workers, which import this module by name: the tests' folder
must be on their path (a process pool's spawned workers inherit the driver's; Ray's get
it through ``PYTHONPATH``, see ``tests/test_executor.py``).
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

__all__ = ["KillOnce", "kill_self"]


def kill_self() -> None:
    """Kill this process outright (SIGKILL): what a worker lost to the OOM killer sees."""
    os.kill(os.getpid(), signal.SIGKILL)


@dataclass(frozen=True)
class KillOnce:
    """The first attempt of the task named ``task`` kills its own worker process
    (SIGKILL) ``after_s`` seconds into the task, or when it returns if that comes first.
    ``marker`` (a file, created by that attempt) makes it happen once across processes
    and retries; it must be on a file system the workers share."""

    task: str
    marker: Path
    after_s: float = 0.2

    def arm(self, name: str) -> Callable[[], None]:
        """Start the fault for task ``name``; return what to call when the task returns."""
        if name != self.task:
            return lambda: None
        try:
            Path(self.marker).touch(exist_ok=False)
        except FileExistsError:
            return lambda: None
        timer = threading.Timer(self.after_s, kill_self)
        timer.daemon = True
        timer.start()
        return kill_self
