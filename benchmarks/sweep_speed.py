"""``hyperik sweep`` on 1 and on 2 local workers: the speed-up of the process pool (goal: >= 1.6x on 2 cores).

An 8-case sweep of the circle mission (``ik.rho_default`` over 8 values), each run a fresh ``hyperik sweep``
process into an empty folder, so worker start-up (spawned interpreters importing hyperik) is paid every time.
Wall time of the whole command, CPU time of it and its workers, and their ratio, the cores the sweep really
got: near 2 for 2 workers on an idle 2-core machine, near 1 when other work holds a core (the load average
beside it tells the same).  With ``--no-report`` the cases skip their plots (planning alone).

    python benchmarks/sweep_speed.py [--runs 3] [--no-report]
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import resource
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MISSION = ROOT / "missions" / "circle_12dof.yaml"
SET = "ik.rho_default=1.55:1.9:8"


def command(out: Path, workers: int, report: bool) -> list[str]:
    return [sys.executable, "-m", "hyperik", "sweep", str(MISSION), "--set", SET, "--out", str(out),
            "--workers", str(workers), "--quiet", *([] if report else ["--no-report"])]


def one_run(workers: int, report: bool) -> tuple[float, float]:
    """(wall s, CPU s of the command and its workers) of one cold sweep."""
    with tempfile.TemporaryDirectory() as tmp:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(command(Path(tmp) / "sweep", workers, report), check=True, cwd=ROOT)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        if len(list((Path(tmp) / "sweep" / "records").glob("*.json"))) != 8:
            raise SystemExit("the sweep did not record its 8 cases")
    return wall, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3, help="runs per worker count (alternating); medians")
    ap.add_argument("--no-report", action="store_true", help="cases without their plots and report.html")
    args = ap.parse_args()
    report = not args.no_report
    when = datetime.datetime.now().isoformat(timespec="minutes")
    print(f"# hyperik sweep speed, {when}, {platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}, cases {'with' if report else 'without'} their report")
    print("command: " + shlex.join(command(Path("<tmp>"), 0, report)).replace("--workers 0", "--workers N"))
    times: dict[int, list[tuple[float, float]]] = {1: [], 2: []}
    loads = []
    for _ in range(args.runs):
        for workers in (1, 2):
            loads.append(os.getloadavg()[0])
            times[workers].append(one_run(workers, report))
    print("| workers | runs | wall median (min-max) | CPU median | cores used (CPU/wall) | per case (wall) |")
    print("|---|---|---|---|---|---|")
    median = {}
    for workers, runs in times.items():
        walls = [w for w, _ in runs]
        median[workers] = statistics.median(walls)
        cpu = statistics.median(c for _, c in runs)
        print(f"| {workers} | {len(runs)} | {median[workers]:.2f} s ({min(walls):.2f}-{max(walls):.2f}) | "
              f"{cpu:.2f} s | {cpu / median[workers]:.2f} | {median[workers] / 8:.2f} s |")
    speedup = median[1] / median[2]
    print(f"speed-up of 2 workers over 1: {speedup:.2f}x (goal >= 1.6x); load average (1 min) before the "
          f"runs: {min(loads):.2f}-{max(loads):.2f}")


if __name__ == "__main__":
    main()
