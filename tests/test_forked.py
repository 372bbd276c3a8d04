"""Work in a forked child process: the report's animation is drawn there while the plots are drawn here; the
sampling planner's calls fork beside other threads too."""

import os
import threading

import pytest

from hyperik import forked
from hyperik.report import build_report

needs_fork = pytest.mark.skipif(not forked.can_fork(), reason="this process cannot fork (not Linux, or threads)")
# The child's mechanics are tested with ``with_threads``: another test of the same worker (a Dask cluster's) may
# leave a Python thread behind, after which a plain start() rightly runs the work here.
ANY_THREADS = {"with_threads": True}


@needs_fork
def test_a_child_hands_back_what_its_work_returns():
    parent = os.getpid()
    job = forked.start(lambda: (os.getpid(), b"x" * 3_000_000), **ANY_THREADS)  # more than a pipe holds at once
    assert job.pid is not None
    pid, data = job.result()
    assert pid != parent and data == b"x" * 3_000_000
    with pytest.raises(ChildProcessError):
        os.waitpid(job.pid or pid, 0)  # reaped


@needs_fork
def test_work_that_fails_in_the_child_is_done_again_here_and_raises_here():
    calls = []

    def work():
        calls.append(os.getpid())
        raise ValueError("bad plan")

    job = forked.start(work, **ANY_THREADS)
    with pytest.raises(ValueError, match="bad plan"):
        job.result()
    assert calls == [os.getpid()]  # (the child's call is in the child's memory)


@needs_fork
def test_a_job_whose_result_is_not_wanted_is_stopped_and_reaped():
    import time

    job = forked.start(lambda: time.sleep(30), **ANY_THREADS)
    pid = job.pid
    job.stop()
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, 0)


def test_without_fork_the_work_runs_here(monkeypatch):
    monkeypatch.setattr(forked, "can_fork", lambda with_threads=False: False)
    job = forked.start(lambda: os.getpid())
    assert job.pid is None and job.result() == os.getpid()


@needs_fork
@pytest.mark.parametrize("in_child", [(), ("snapshots.png", "clearance.png")])
def test_the_report_is_the_same_with_pictures_drawn_in_a_child(tmp_path, monkeypatch, in_child):
    from test_report import make_plan

    monkeypatch.setattr("hyperik.report.build.CHILD_PICTURES", in_child)  # the animation and these there
    parallel = make_plan(tmp_path / "parallel")
    build_report(parallel)
    monkeypatch.setattr(forked, "can_fork", lambda with_threads=False: False)
    here = make_plan(tmp_path / "here")
    build_report(here)
    for name in sorted(p.name for p in here.iterdir()):
        assert (parallel / name).read_bytes() == (here / name).read_bytes(), name


@pytest.mark.skipif(not forked.can_fork(with_threads=True), reason="this system cannot fork (not Linux)")
def test_with_threads_a_child_runs_beside_another_thread():
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        assert not forked.can_fork() and forked.can_fork(with_threads=True)
        job = forked.start(lambda: os.getpid(), with_threads=True)
        assert job.pid is not None and job.result() not in (None, os.getpid())  # the child's own pid
        assert forked.start(lambda: os.getpid()).result() == os.getpid()  # without: here
    finally:
        stop.set()
        other.join()


@needs_fork
def test_the_report_built_by_the_child_started_ahead_is_the_report_built_here(tmp_path, monkeypatch):
    """``hyperik plan`` forks the report's child before the plan (its imports on the other core meanwhile): the
    files it writes are byte for byte those built in the plan's process."""
    from test_report import make_plan

    from hyperik.report import ahead

    monkeypatch.setattr(forked, "can_fork", lambda with_threads=False: True)  # (a test worker's idle threads)
    child = ahead.start()
    assert child is not None and child.pid is not None
    there = make_plan(tmp_path / "there")
    assert child.build(there, animation=True)
    assert child.pid is None  # reaped
    here = make_plan(tmp_path / "here")
    build_report(here)
    names = sorted(p.name for p in here.iterdir())
    assert "report.html" in names and sorted(p.name for p in there.iterdir()) == names
    for name in names:
        assert (there / name).read_bytes() == (here / name).read_bytes(), name


@needs_fork
def test_a_report_child_that_is_gone_leaves_the_report_to_the_plan_process(tmp_path, monkeypatch):
    from test_report import make_plan

    from hyperik.report import ahead

    monkeypatch.setattr(forked, "can_fork", lambda with_threads=False: True)
    child = ahead.start()
    assert child is not None
    os.kill(child.pid, 9)
    folder = make_plan(tmp_path / "p")
    assert not child.build(folder, animation=False)  # the caller then builds it itself (write_plan does)
    assert not (folder / "report.html").exists()
    stopped = ahead.start()
    stopped.stop()
    assert not stopped.build(folder, animation=False) and stopped.pid is None


@needs_fork
def test_a_plan_whose_report_child_is_gone_builds_its_report_itself(tmp_path, monkeypatch):
    from pathlib import Path

    from hyperik.cli.main import main
    from hyperik.report import ahead

    monkeypatch.setattr(forked, "can_fork", lambda with_threads=False: True)
    started = ahead.start

    def gone():
        child = started()
        os.kill(child.pid, 9)
        return child

    monkeypatch.setattr(ahead, "start", gone)
    mission = Path(__file__).resolve().parent.parent / "missions" / "circle_12dof.yaml"
    assert main(["plan", str(mission), "--out", str(tmp_path / "c"), "--quiet", "--no-animation"]) == 0
    assert (tmp_path / "c" / "report.html").exists() and (tmp_path / "c" / "joints.png").exists()
