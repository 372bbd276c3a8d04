"""The README's example commands, run and timed, and their figures recorded for the README
(``benchmarks/readme_figures.py`` writes them into it).

- the main job, ``hyperik plan missions/truss_20dof.yaml``, as a fresh process: once with an empty kernel cache
  (``HYPERIK_CACHE_DIR`` a new folder: the first run on a machine, which compiles the kernels), then ``--runs``
  times with the cache filled; each run's wall time, its CPU time (its forked children's included: about the
  wall time on an idle core), its ``run_times.json`` and the summary line it printed; the compile's CPU time
  is the first run's less the median of the others;
- the truss plan in this process, as given and without its approach and retreat (after one untimed plan that
  loads the kernels and the imports): its wall and CPU time (with its forked children's: the sampling
  planner's calls; the CPU time is what the plan costs on a loaded machine);
- the README's first sweep, ``hyperik sweep missions/truss_20dof.yaml --set
  manipulator.link_radius_m=0.015:0.035:5`` (its plans, without their reports): its ``sweep.csv``.

The load averages before and after are recorded: on the shared 2-core machine the wall times are loaded.

    python benchmarks/readme_examples.py [--runs 3]

writes ``benchmarks/results/readme_examples.json`` and ``benchmarks/results/radius_sweep.csv``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
MAIN_JOB = ["plan", "missions/truss_20dof.yaml"]
RADIUS_SWEEP = ["sweep", "missions/truss_20dof.yaml", "--set", "manipulator.link_radius_m=0.015:0.035:5"]


def _children_cpu_s() -> float:
    """The CPU time (user and system, s) of this process's children that have ended, theirs included."""
    t = os.times()
    return t.children_user + t.children_system


def hyperik(args: list[str], env: dict | None = None) -> tuple[float, float, str]:
    """Run ``hyperik ARGS`` from the checkout as a fresh process: its wall time and its CPU time (s, its forked
    children's included) and its stderr."""
    t0, cpu0 = time.perf_counter(), _children_cpu_s()
    done = subprocess.run([sys.executable, "-m", "hyperik", *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, check=True)
    return time.perf_counter() - t0, _children_cpu_s() - cpu0, done.stderr


def main_job_run(env: dict | None = None) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "plan"
        wall, cpu, err = hyperik([*MAIN_JOB, "--out", str(out)], env)
        times = json.loads((out / "run_times.json").read_text())
    summary = [line for line in err.splitlines() if line.startswith("truss-inspection-20dof: ")]
    return {"wall_s": wall, "cpu_s": cpu, "summary_line": summary[0], "planning_s": times["planning_s"],
            "compile_s": times["compile_s"], "report_s": times["report_s"]}


def in_process_plans() -> dict:
    """The truss mission planned in this process, as given and without its approach and retreat (a floating
    mission has none yet), after one untimed plan of each: wall and CPU time of this process (s)."""
    import yaml

    from hyperik.mission import load_mission_dict
    from hyperik.planning.plan import plan_mission

    source = ROOT / "missions/truss_20dof.yaml"
    data = yaml.safe_load(source.read_text())
    bare = {**data, "trajectory": {k: v for k, v in data["trajectory"].items() if k not in ("start", "end")}}
    out = {}
    for name, d in (("truss_plan", data), ("truss_plan_without_transfers", bare)):
        mission = load_mission_dict(d, str(source))
        plan_mission(mission)  # the kernels loaded, the imports done
        wall, cpu = time.perf_counter(), time.process_time() + _children_cpu_s()
        plan = plan_mission(mission)
        out[name] = {"wall_s": time.perf_counter() - wall, "cpu_s": time.process_time() + _children_cpu_s() - cpu,
                     "success": plan.success, "duration_s": plan.trajectory.duration_s}
    return out


def radius_sweep() -> Path:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "sweep"
        hyperik([*RADIUS_SWEEP, "--out", str(out), "--no-report", "--quiet"])  # (its times are not used)
        RESULTS.mkdir(exist_ok=True)
        shutil.copy(out / "sweep.csv", RESULTS / "radius_sweep.csv")
    return RESULTS / "radius_sweep.csv"


def _spread(values: list[float]) -> dict:
    return {"median": statistics.median(values), "mean": statistics.mean(values), "min": min(values),
            "max": max(values)}


def commit() -> str:
    done = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                          check=False)
    return done.stdout.strip() or "unknown"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3, help="main-job runs with the kernels cached (default 3)")
    args = ap.parse_args()
    load_before = os.getloadavg()
    started = datetime.datetime.now(datetime.UTC)
    with tempfile.TemporaryDirectory() as cache:
        first = main_job_run({**os.environ, "HYPERIK_CACHE_DIR": cache})
    later = [main_job_run() for _ in range(args.runs)]
    median = sorted(later, key=lambda r: r["wall_s"])[len(later) // 2]
    record = {
        "command": " ".join(["python", "benchmarks/readme_examples.py", *sys.argv[1:]]),
        "started_utc": started.strftime("%Y-%m-%d %H:%M"),
        "commit": commit(),
        "cpus": os.cpu_count(),
        "load_average_1_5_15_before": [round(x, 2) for x in load_before],
        "main_job": " ".join(["hyperik", *MAIN_JOB]),
        "first_run": first,
        "later_runs": later,
        "later_wall_s": _spread([r["wall_s"] for r in later]),
        "later_cpu_s": _spread([r["cpu_s"] for r in later]),
        "compile_cpu_s": first["cpu_s"] - statistics.median(r["cpu_s"] for r in later),
        "median_run": median,
        "in_process": in_process_plans(),
        "radius_sweep": " ".join(["hyperik", *RADIUS_SWEEP]),
    }
    radius_sweep()
    record["load_average_1_5_15_after"] = [round(x, 2) for x in os.getloadavg()]
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "readme_examples.json").write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    print(json.dumps(record, indent=2))


if __name__ == "__main__":
    main()
