"""Work done in a forked child process beside the parent's (the report's animation, the sampling planner's
calls): the child has the parent's memory as it was and hands what ``work()`` returns back through a pipe,
pickled.  Only on Linux and while no other Python thread runs (another could hold a lock the child needs);
elsewhere, or where the child fails, ``work()`` runs in this process when the result is asked for.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import sys
import threading
import warnings
from collections.abc import Callable
from typing import Any

OK, FAILED = b"\x00", b"\x01"


def can_fork(with_threads: bool = False) -> bool:
    """Whether :func:`start` forks here: Linux, and no other Python thread (unless ``with_threads``)."""
    alone = with_threads or threading.active_count() == 1
    return sys.platform.startswith("linux") and hasattr(os, "fork") and alone


class Job:
    """``work()`` running in a child process (``pid``), or to be run here (``pid`` None)."""

    def __init__(self, work: Callable[[], Any], pid: int | None, pipe: int | None) -> None:
        self.work, self.pid, self.pipe = work, pid, pipe

    def result(self) -> Any:
        """What ``work()`` returned, in the child or here (where there is no child or it failed)."""
        if self.pid is None:
            return self.work()
        chunks = []
        try:
            while chunk := os.read(self.pipe, 1 << 20):
                chunks.append(chunk)
            os.waitpid(self.pid, 0)
            self.pid = None
        finally:
            self.stop()
        data = b"".join(chunks)
        if data[:1] == OK:
            return pickle.loads(data[1:])
        return self.work()  # the child failed (its exception, or it was killed): the same work, here

    def stop(self) -> None:
        """End the child if it still runs, and reap it."""
        if self.pipe is not None:
            os.close(self.pipe)
            self.pipe = None
        if self.pid is not None:
            end_child(self.pid)
            self.pid = None


def end_child(pid: int) -> None:
    """End the child process ``pid`` if it still runs, and reap it."""
    with contextlib.suppress(ProcessLookupError):
        os.kill(pid, signal.SIGKILL)
    with contextlib.suppress(ChildProcessError):
        os.waitpid(pid, 0)


def start(work: Callable[[], Any], with_threads: bool = False) -> Job:
    """Start ``work()`` in a forked child process where :func:`can_fork`, else leave it to
    :meth:`Job.result`.  ``with_threads``: fork even while other Python threads run, for work that imports
    nothing, writes nothing and takes no lock of theirs (the sampling planner's)."""
    if not can_fork(with_threads):
        return Job(work, None, None)
    read_end, write_end = os.pipe()
    with warnings.catch_warnings():
        # Python 3.12 warns of forking a process with other threads: here they are the math library's idle
        # workers (no Python thread but this one runs), which the child does not wait on.
        warnings.simplefilter("ignore", DeprecationWarning)
        pid = os.fork()
    if pid == 0:  # the child
        os.close(read_end)
        status = 1
        try:
            payload = OK + pickle.dumps(work(), protocol=pickle.HIGHEST_PROTOCOL)
            status = 0
        except BaseException:  # noqa: BLE001 - the parent does the work again and reports what it raises
            payload = FAILED
        try:
            view = memoryview(payload)
            while view:
                view = view[os.write(write_end, view):]
        finally:
            os._exit(status)
    os.close(write_end)
    return Job(work, pid, read_end)
