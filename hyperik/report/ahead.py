"""The report's process started ahead of the plan: a forked child that imports what the report draws with
(0.35 s) on the other core while the mission is planned, then builds the report of the folder it is given
(where it fails, the caller builds it).  It leaves with ``os._exit``: nothing of the parent's runs twice."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

from hyperik import forked

OK, FAILED = b"\x00", b"\x01"


class ReportAhead:
    """The forked child ``pid``: it reads an animation flag and a folder from ``to_child``, answers on
    ``from_child``."""

    def __init__(self, pid: int, to_child: int, from_child: int) -> None:
        self.pid, self.to_child, self.from_child = pid, to_child, from_child

    def build(self, plan_dir: Path, animation: bool) -> bool:
        """Whether the child built the report of ``plan_dir``."""
        if self.pid is None:
            return False
        try:
            os.write(self.to_child, f"{int(animation)}{plan_dir}\n".encode())
            os.close(self.to_child)
            self.to_child = None
            answer = os.read(self.from_child, 1)
            os.waitpid(self.pid, 0)
            self.pid = None
        except OSError:
            answer = FAILED
        finally:
            self.stop()
        return answer == OK

    def stop(self) -> None:
        """End the child if it still runs, and reap it."""
        for name in ("to_child", "from_child"):
            fd = getattr(self, name)
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)
                setattr(self, name, None)
        if self.pid is not None:
            forked.end_child(self.pid)
            self.pid = None


def start() -> ReportAhead | None:
    """The report's child, forked now (None where this process cannot fork)."""
    if not forked.can_fork():
        return None
    down_read, down_write = os.pipe()
    up_read, up_write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child
        os.close(down_write)
        os.close(up_read)
        status = 1
        try:
            _serve(down_read, up_write)
            status = 0
        finally:
            os._exit(status)
    os.close(down_read)
    os.close(up_write)
    return ReportAhead(pid, down_write, up_read)


def _serve(requests: int, answers: int) -> None:
    """In the child: import the report's modules, build the report of the folder asked for (none where the
    pipe closes first), answer OK or FAILED."""
    answer = FAILED
    try:
        from hyperik.report.build import build_report

        _load_kernels()
        chunks = []
        while chunk := os.read(requests, 4096):
            chunks.append(chunk)
        line = b"".join(chunks).decode()
        if line.endswith("\n"):  # (build_report freezes the heap)
            build_report(Path(line[1:-1]), animation=line[0] == "1")
            answer = OK
    except BaseException:  # noqa: BLE001 - the parent builds the report again and reports what it raises
        answer = FAILED
    with contextlib.suppress(OSError):
        os.write(answers, answer)


def _load_kernels() -> None:
    """Load numba and the forward kinematics from the cache, where it holds them (else the plan's process
    compiles them)."""
    from hyperik import jit

    if jit.kernels_cached():
        import numpy as np

        from hyperik.kinematics.chain import Chain, forward_kinematics

        forward_kinematics(Chain(4, 0.1, 1.0), np.zeros((1, 4)))
