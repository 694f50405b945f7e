"""Tasks for the worker-pool tests (a light module: spawned workers import it)."""

from __future__ import annotations

import os
import signal
from pathlib import Path


def flaky(task: tuple[int, str]) -> int:
    """``10 * n``; task 1 kills its worker on the first attempt only, task 2 always."""
    n, folder = task
    marker = Path(folder) / f"attempt-{n}"
    first = not marker.exists()
    marker.touch()
    if n == 2 or (n == 1 and first):
        os.kill(os.getpid(), signal.SIGKILL)
    return 10 * n
