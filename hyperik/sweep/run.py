"""Running the cases of a sweep, each a whole plan written into ``DIR/cases/<case id>`` and then recorded, on
a local process pool or a Dask cluster (the sweep folder on a file system its workers share).  The local pool
survives a worker that dies: the cases it held run again, those that were running one at a time (one dying
alone is recorded as an error).  Ctrl-C or SIGTERM stops the workers; the cases not recorded run next time.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import socket
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from hyperik.errors import InvalidInputError
from hyperik.sweep import record as rec
from hyperik.sweep.spec import Case, Sweep, validate_cases, values_text
from hyperik.threads import one_blas_thread

DASK_HINT = "pip install 'hyperik[dask]'"


@dataclass(frozen=True)
class CaseTask:
    """What a worker needs to run one case, as plain data that pickles to any process or host; relative mesh
    paths are taken from the folder of ``mission_path``; ``out_dir`` is the sweep folder."""

    case_id: str
    keys: tuple[str, ...]
    values: list
    mission_data: dict = field(repr=False)
    mission_path: str
    out_dir: str
    with_report: bool = True
    animation: bool = True


@dataclass(frozen=True)
class Counts:
    """Progress: cases ``done`` (with a record, this run or before), of them ``failed``, of the ``total``."""

    done: int
    failed: int
    total: int

    @property
    def left(self) -> int:
        return self.total - self.done


@dataclass(frozen=True)
class SweepRun:
    """The outcome of :func:`run_sweep`: ``records`` by case id, ``ran`` the ids this call ran, ``skipped``
    those recorded before and kept."""

    out_dir: Path
    cases: tuple[Case, ...]
    records: dict
    ran: tuple[str, ...]
    skipped: tuple[str, ...]

    def ids_with(self, status: str) -> list[str]:
        return [c.case_id for c in self.cases if self.records.get(c.case_id, {}).get("status") == status]

    @property
    def not_run(self) -> list[str]:
        return [c.case_id for c in self.cases if c.case_id not in self.records]


def case_mission_text(task: CaseTask) -> str:
    """The mission of a case as YAML, headed by where it came from."""
    head = f"# Sweep case {task.case_id} of {task.mission_path}: {values_text(task.keys, task.values)}\n"
    return head + yaml.safe_dump(task.mission_data, sort_keys=False, allow_unicode=True, width=110)


def _record(task: CaseTask, status: str, reason: str, folder: str | None, metrics: dict, started: str,
            wall_s: float | None) -> dict:
    return {"case": task.case_id, "keys": list(task.keys), "values": task.values,
            "host": socket.gethostname(), "pid": os.getpid(), "status": status,
            "success": status == rec.STATUS_SUCCEEDED, "reason": reason, "folder": folder, "metrics": metrics,
            "started": started, "finished": rec.now_text(), "wall_s": wall_s}


def error_record(task: CaseTask, message: str, started: str | None = None,
                 wall_s: float | None = None) -> dict:
    """The record of a case that raised instead of giving a plan."""
    return _record(task, rec.STATUS_ERROR, f"error: {message}", None, dict.fromkeys(rec.METRICS),
                   started or rec.now_text(), wall_s)


def run_case(task: CaseTask) -> dict:
    """Plan one case, write its folder and then its record; return the record.  Any exception of the case
    becomes an error record, so a failing case does not stop the sweep."""
    from hyperik.mission.load import load_mission_dict
    from hyperik.planning.output import run_times, summary, write_plan
    from hyperik.planning.plan import plan_mission

    out = Path(task.out_dir)
    started, t0 = rec.now_text(), time.perf_counter()
    marker = rec.started_path(out, task.case_id)
    marker.parent.mkdir(parents=True, exist_ok=True)
    marker.write_text(json.dumps({"pid": os.getpid(), "started": started}), encoding="utf-8")
    try:
        mission = load_mission_dict(task.mission_data, task.mission_path, Path(task.mission_path).parent)
        plan = plan_mission(mission)
        folder = write_plan(plan, out / rec.CASES / task.case_id, case_mission_text(task),
                            with_report=task.with_report, animation=task.animation)
        other = task.case_id if folder.name.endswith(".failed") else f"{task.case_id}.failed"
        shutil.rmtree(out / rec.CASES / other, ignore_errors=True)  # an earlier outcome of this case
        s = {**summary(plan), **run_times(plan)}
        status = rec.STATUS_SUCCEEDED if plan.success else rec.STATUS_FAILED
        record = _record(task, status, plan.reason, folder.relative_to(out).as_posix(),
                         {k: s.get(k) for k in rec.METRICS}, started, time.perf_counter() - t0)
    except Exception as exc:  # noqa: BLE001 - a case's failure, whatever it is, must not stop the sweep
        record = error_record(task, f"{type(exc).__name__}: {exc}", started, time.perf_counter() - t0)
    rec.write_record(out, record)
    marker.unlink(missing_ok=True)
    return record


def default_workers() -> int:
    """The cores this process may use (its CPU affinity where the platform tells it)."""
    count = getattr(os, "process_cpu_count", None)  # Python 3.13
    if count is not None:
        return count() or 1
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0)) or 1
    return os.cpu_count() or 1


def run_sweep(sweep: Sweep, out_dir: Path | str, *, workers: int | None = None, scheduler: str | None = None,
              retry_failed: bool = False, with_report: bool = True, animation: bool = True,
              progress: Callable[[Counts], None] | None = None, work: Callable[[CaseTask], dict] = run_case
              ) -> SweepRun:
    """Run every case of ``sweep`` into ``out_dir`` that has no record yet (and, with ``retry_failed``, those
    whose plan failed or raised), on ``workers`` local processes (default: one per core) or on the Dask
    ``scheduler``; ``with_report`` and ``animation`` go to each case's ``write_plan``, ``progress`` gets the
    :class:`Counts` whenever a case ends, ``work`` runs one case.  An invalid case, or an ``out_dir`` holding
    another sweep, raises InvalidInputError and nothing runs.  ``sweep.csv`` is written, also when interrupted.
    """
    out_dir = Path(out_dir).resolve()
    cases = sweep.cases()
    validate_cases(sweep, cases)
    if workers is not None and workers < 1:
        raise InvalidInputError(f"--workers: must be 1 or more, got {workers}")
    # the Dask client connects before anything is written
    with _connect(scheduler) if scheduler else contextlib.nullcontext() as client, rec.locked(out_dir):
        rec.claim(out_dir, sweep, cases)
        rec.clean_leftovers(out_dir)
        records, tasks = {}, []
        for c in cases:
            old = rec.read_record(out_dir, c.case_id, list(c.values))
            if old is not None and (old["status"] == rec.STATUS_SUCCEEDED or not retry_failed):
                records[c.case_id] = old
                continue
            rec.record_path(out_dir, c.case_id).unlink(missing_ok=True)  # a case to run loses its old record
            tasks.append(CaseTask(c.case_id, sweep.keys, list(c.values), c.data, str(sweep.mission_path),
                                  str(out_dir), with_report, animation))
        skipped = tuple(records)
        state = {"failed": sum(r["status"] != rec.STATUS_SUCCEEDED for r in records.values())}

        def on_record(record: dict) -> None:
            records[record["case"]] = record
            state["failed"] += record["status"] != rec.STATUS_SUCCEEDED
            if progress is not None:
                progress(Counts(len(records), state["failed"], len(cases)))

        if progress is not None:
            progress(Counts(len(records), state["failed"], len(cases)))
        try:
            with _sigterm_as_interrupt():
                if tasks and client is not None:
                    _run_dask(tasks, client, work, on_record, out_dir)
                elif tasks:
                    _run_local(tasks, workers or default_workers(), work, on_record, out_dir)
        finally:
            rec.write_table(out_dir)
        for t in tasks:  # recorded by a worker whose result never came back (its pool broke meanwhile)
            found = None if t.case_id in records else rec.read_record(out_dir, t.case_id, t.values)
            if found is not None:
                on_record(found)
    ran = tuple(t.case_id for t in tasks if t.case_id in records)
    return SweepRun(out_dir, tuple(cases), records, ran, skipped)


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """While running, SIGTERM stops the sweep the way Ctrl-C does (workers stopped, records kept)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _ignore_sigint() -> None:
    """Worker initializer: Ctrl-C is the parent's to handle (it stops the workers)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def _one_blas_thread() -> Iterator[None]:
    """Processes started inside inherit one BLAS/OpenMP thread each (unless the user set otherwise)."""
    unset = one_blas_thread()
    try:
        yield
    finally:
        for v in unset:
            os.environ.pop(v, None)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    terminate = getattr(pool, "terminate_workers", None)  # Python 3.14
    if terminate is not None:
        terminate()
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        with contextlib.suppress(Exception):
            process.terminate()


def _pool_round(tasks: list[CaseTask], workers: int, work, on_record) -> bool:
    """Run ``tasks`` on a fresh pool; return whether a worker died (the pool broke)."""
    import multiprocessing

    broken = False
    with _one_blas_thread():
        context = multiprocessing.get_context("spawn")
        pool = ProcessPoolExecutor(max_workers=max(1, min(workers, len(tasks))), mp_context=context,
                                   initializer=_ignore_sigint)
        futures = {pool.submit(work, t): t for t in tasks}
    try:
        for future in as_completed(futures):
            task = futures[future]
            try:
                record = future.result()
            except BrokenProcessPool:
                broken = True
                continue
            except Exception as exc:  # noqa: BLE001 - the work function itself failed (e.g. writing)
                record = error_record(task, f"{type(exc).__name__}: {exc}")
                rec.write_record(Path(task.out_dir), record)
            on_record(record)
    except BaseException:
        _stop_workers(pool)
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return broken


def _run_local(tasks: list[CaseTask], workers: int, work, on_record, out_dir: Path) -> None:
    """Run ``tasks`` on pools of ``workers`` processes: when a worker dies, the cases it may have held run
    again one at a time.  Whatever the workers leave unfinished (temporary folders) is removed at the end."""
    pending, alone = list(tasks), []

    def unrecorded(ts: list[CaseTask]) -> list[CaseTask]:
        return [t for t in ts if not rec.record_path(out_dir, t.case_id).exists()]

    try:
        while pending or alone:
            if alone:
                task = alone.pop(0)
                if _pool_round([task], 1, work, on_record) and unrecorded([task]):
                    record = error_record(task, "the worker process died while running this case "
                                                "(killed, or out of memory?)")
                    rec.write_record(out_dir, record)
                    on_record(record)
                continue
            broken = _pool_round(pending, workers, work, on_record)
            left = unrecorded(pending)
            if not broken:
                break
            alone = [t for t in left if rec.started_path(out_dir, t.case_id).exists()] or left
            for t in alone:
                rec.started_path(out_dir, t.case_id).unlink(missing_ok=True)
            pending = [t for t in left if t not in alone]
    finally:  # every worker is stopped by now
        rec.clean_leftovers(out_dir)


def _connect(scheduler: str):
    """A Dask client of ``scheduler`` (InvalidInputError where Dask is missing or cannot reach it)."""
    try:
        from distributed import Client
    except ImportError:
        hint = f"--scheduler needs Dask distributed, which is not installed: {DASK_HINT}"
        raise InvalidInputError(hint) from None
    try:
        return Client(scheduler, timeout="20s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InvalidInputError(f"--scheduler {scheduler}: cannot connect: {exc}") from None


def _run_dask(tasks: list[CaseTask], client, work, on_record, out_dir: Path) -> None:
    from distributed import as_completed as dask_completed

    run_tag = f"{os.getpid()}-{time.time_ns()}"
    futures = client.map(work, tasks, pure=False, key=[f"hyperik-case-{t.case_id}-{run_tag}" for t in tasks])
    by_future = dict(zip(futures, tasks))
    missing = []
    try:
        for future in dask_completed(futures, loop=client.loop):
            task = by_future[future]
            try:
                record = future.result()
            except Exception as exc:  # noqa: BLE001 - KilledWorker, a lost worker: the case's error
                record = error_record(task, f"{type(exc).__name__}: {exc}")
                rec.write_record(out_dir, record)
            if not rec.record_path(out_dir, task.case_id).exists():
                missing.append(task.case_id)
                continue
            on_record(record)
    except BaseException:
        client.cancel(futures)
        raise
    if missing:
        raise InvalidInputError(
            f"the Dask workers wrote {len(missing)} cases where this machine cannot see them: the sweep "
            f"folder {out_dir} must be on a file system the workers share"
        )
