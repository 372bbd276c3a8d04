"""``hyperik plan`` cold from the shell: wall time of whole runs and where it goes.

Each run is a fresh process (``hyperik plan MISSION --out TMP --quiet``), so imports are paid every time.  The
breakdown comes from the plan's own run_times.json (``stage_times_s``: setup, loading the kernels, nodes split
into the plain IK solves and the clearance search, timing, path check, refinement; ``report_s``, the report
built in the plan's process, its imports of matplotlib included, and ``report_cpu_s``, the processor time of
that process and of its forked child meanwhile, which hardly grows when other jobs share the cores), from a
``--no-report`` run and from a separate cold import of the command line.

    python benchmarks/plan_time.py --runs 5 [missions/truss_20dof.yaml missions/circle_12dof.yaml ...]
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def cold_import_s() -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import hyperik.cli.main"], check=True)
    return time.perf_counter() - t0


def run(mission: Path, runs: int) -> dict:
    walls, bare, stages = [], [], []
    for _ in range(runs):
        for extra, into in (([], walls), (["--no-report"], bare)):
            with tempfile.TemporaryDirectory() as tmp:
                out = Path(tmp) / "plan"
                cmd = [sys.executable, "-m", "hyperik", "plan", str(mission), "--out", str(out), "--quiet", *extra]
                t0 = time.perf_counter()
                subprocess.run(cmd, check=True, cwd=ROOT)
                into.append(time.perf_counter() - t0)
                if not extra:
                    times = json.loads((out / "run_times.json").read_text())
                    cpu = times["report_cpu_s"]
                    stages.append({**times["stage_times_s"], "report_s": times["report_s"],
                                   "report_cpu_self_s": cpu["this_process_s"], "report_cpu_child_s": cpu["children_s"]})
    keys = stages[0].keys()
    reports = [s["report_s"] for s in stages]
    return {
        "mission": str(mission),
        "runs": runs,
        "wall_s": {"min": min(walls), "median": statistics.median(walls), "max": max(walls)},
        "wall_no_report_s": statistics.median(bare),
        "stages_median_s": {k: statistics.median(s[k] for s in stages) for k in keys},
        "report_s": {"min": min(reports), "median": statistics.median(reports), "mean": statistics.mean(reports),
                     "max": max(reports)},
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("missions", nargs="*", type=Path,
                    default=[ROOT / "missions/truss_20dof.yaml", ROOT / "missions/circle_12dof.yaml",
                             ROOT / "missions/thread_40dof.yaml"])
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    imports = statistics.median(cold_import_s() for _ in range(3))
    print(f"# hyperik plan, cold, {datetime.date.today()}, {platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}")
    print(f"cold import of the command line: {imports:.2f} s (median of 3)")
    print(f"load average at the start: {os.getloadavg()[0]:.2f}")
    print("| mission | runs | wall median (min-max) | without report | report median / mean (min-max) | "
          "report CPU: plan / child | setup | kernels | nodes: IK | nodes: search | timing | path check | refine |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for m in args.missions:
        r = run(m, args.runs)
        s, w, rep = r["stages_median_s"], r["wall_s"], r["report_s"]
        print(f"| {Path(r['mission']).name} | {r['runs']} | {w['median']:.2f} s ({w['min']:.2f}-{w['max']:.2f}) | "
              f"{r['wall_no_report_s']:.2f} s | {rep['median']:.2f} / {rep['mean']:.2f} s ({rep['min']:.2f}-"
              f"{rep['max']:.2f}) | {s['report_cpu_self_s']:.2f} / {s['report_cpu_child_s']:.2f} s | {s['setup_s']:.2f} | {s['kernels_s']:.2f} | {s['nodes_ik_s']:.3f} | "
              f"{s['nodes_search_s']:.2f} | {s['timing_s']:.2f} | {s['check_s']:.2f} | {s['refine_s']:.2f} |")
    print(f"load average at the end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
