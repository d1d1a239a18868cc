"""Child processes in tests that never outlive a test: each runs in its own session (process group), and the whole
group is killed on a failure, a timeout or the test's end; and waits on files, bounded by a deadline, never sleeps."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

#: Generous: a slow, loaded 2-core machine runs about 4x slower than a normal one.
DEADLINE_S = 600.0


def kill_group(process: subprocess.Popen[Any]) -> None:
    """Kill ``process`` and every process it started (its session's group), then reap it."""
    if process.poll() is None or _group_alive(process.pid):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(process.pid, signal.SIGKILL)
    with contextlib.suppress(subprocess.TimeoutExpired):
        process.wait(timeout=30)


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except (ProcessLookupError, PermissionError):
        return False
    return True


@contextlib.contextmanager
def started(command: Sequence[str], **kwargs: Any) -> Iterator[subprocess.Popen[Any]]:
    """``subprocess.Popen(command, **kwargs)`` in a new session; the process and its children are killed on leaving."""
    process = subprocess.Popen(list(command), start_new_session=True, **kwargs)
    try:
        yield process
    finally:
        kill_group(process)


def run(
    command: Sequence[str],
    *,
    timeout: float = DEADLINE_S,
    input: str | None = None,
    check: bool = False,
    **kwargs: Any,
) -> subprocess.CompletedProcess[str]:
    """Like ``subprocess.run(command, capture_output=True, text=True, timeout=timeout, check=check)``, in a new
    session: on a timeout (or any error) the process and every child of it are killed before the error propagates;
    ``check`` fails with the command's output."""
    kwargs.setdefault("stdout", subprocess.PIPE)
    kwargs.setdefault("stderr", subprocess.PIPE)
    with started(command, stdin=subprocess.PIPE if input is not None else None, text=True, **kwargs) as process:
        try:
            stdout, stderr = process.communicate(input, timeout=timeout)
        except subprocess.TimeoutExpired:
            kill_group(process)
            stdout, stderr = process.communicate()
            raise AssertionError(
                f"{' '.join(map(str, command))} ran past {timeout:.0f} s and was killed; its output:\n{stdout}{stderr}"
            ) from None
        kill_group(process)  # children it left behind
    if check and process.returncode != 0:
        raise AssertionError(f"{' '.join(map(str, command))} exited {process.returncode}:\n{stdout}{stderr}")
    return subprocess.CompletedProcess(list(command), process.returncode, stdout, stderr)


def wait_for(
    ready: Callable[[], bool],
    what: str,
    *,
    deadline_s: float = DEADLINE_S,
    process: subprocess.Popen[Any] | None = None,
) -> None:
    """Wait until ``ready()`` holds (checked every 0.1 s), failing with ``what`` after ``deadline_s`` or as soon as
    ``process`` has exited without it."""
    end = time.monotonic() + deadline_s
    while not ready():
        if process is not None and process.poll() is not None and not ready():
            raise AssertionError(f"the process exited (code {process.returncode}) before {what}")
        if time.monotonic() > end:
            raise AssertionError(f"{what}: not after {deadline_s:.0f} s")
        time.sleep(0.1)


def wait_for_file(path: Path, **kwargs: Any) -> Path:
    """Wait until the file ``path`` exists (see :func:`wait_for`); returns it."""
    wait_for(path.is_file, f"{path} to be written", **kwargs)
    return path
