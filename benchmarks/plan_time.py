"""``hyperik plan`` cold from the shell, stage by stage, beside the tree before, in one run.

Each run is a fresh process (``python -m hyperik plan MISSION --out TMP --quiet``), so imports are paid every
time; the stages come from the plan's own run_times.json (``stage_times_s``: setup, loading the kernels, nodes
split into the plain IK solves and the clearance search, timing, path check, refinement, approach, retreat;
``report_s``, the report built in the plan's process; ``planning_s``).  Each mission is planned with its
report and with ``--no-report`` (the clutter mission, benchmarks/clutter_24dof.yaml, with ``--no-report``
only), ``--runs`` times per tree, the trees taking turns run by run.  ``--before COMMIT`` checks that commit out
in a temporary git worktree and runs the same commands with its code (``PYTHONPATH``); each tree's kernels are
loaded once, untimed, before its first timed run (a tree's numba cache lives in its own ``hyperik/__pycache__``).

Also measured, per tree: a cold ``hyperik --help`` (``python -m hyperik --help``, median of 5); with
``--first-plan N``, N first plans of the README main job (``plan missions/truss_20dof.yaml``, with its report) on
an empty numba cache (``HYPERIK_CACHE_DIR`` a fresh folder), wall and compile time; with ``--warm N``, a warm
sweep worker: one process planning the truss mission as a sweep case (``hyperik.sweep.run.run_case``,
``--no-report``) N + 1 times, the first (loading everything) left out.

    python benchmarks/plan_time.py --runs 5 --before bc15702 --first-plan 3 --warm 5
    python benchmarks/plan_time.py --runs 5 missions/truss_20dof.yaml      # some missions, this tree only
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
CLUTTER = ROOT / "benchmarks" / "clutter_24dof.yaml"
README_JOB = ROOT / "missions" / "truss_20dof.yaml"
STAGES = ("setup_s", "kernels_s", "nodes_ik_s", "nodes_search_s", "timing_s", "check_s", "refine_s", "approach_s",
          "retreat_s")

WARM_WORKER = """
import json, sys, tempfile, time
from pathlib import Path
import yaml
from hyperik.sweep.run import CaseTask, run_case
mission = Path(sys.argv[1])
data = yaml.safe_load(mission.read_text())
walls = []
with tempfile.TemporaryDirectory() as out:
    for i in range(int(sys.argv[2]) + 1):
        task = CaseTask(f"case{i}", (), [], data, str(mission), out, with_report=False, animation=False)
        t0 = time.perf_counter()
        record = run_case(task)
        walls.append(time.perf_counter() - t0)
        assert record["status"] == "succeeded", record
print(json.dumps(walls[1:]))
"""


def example_missions() -> list[Path]:
    """missions/*.yaml that are missions (not sweep files), then the clutter mission."""
    found = [p for p in sorted((ROOT / "missions").glob("*.yaml")) if "\nsweep:" not in "\n" + p.read_text()]
    return [*found, CLUTTER]


class Tree:
    """A tree whose code runs the commands: this checkout, or a commit checked out in a temporary worktree."""

    def __init__(self, name: str, path: Path) -> None:
        self.name, self.path = name, path

    def env(self, **extra: str) -> dict:
        """The environment of its commands (which run in the tree's folder: the tree's ``hyperik`` first)."""
        return dict(os.environ, PYTHONPATH=str(self.path), **extra)

    def run(self, args: list[str], **extra: str) -> float:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, *args], check=False, cwd=self.path, env=self.env(**extra),
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return time.perf_counter() - t0

    def plan(self, mission: Path, report: bool, **extra: str) -> dict:
        """One plan in a fresh process: its wall time and its run_times.json."""
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "plan"
            args = ["-m", "hyperik", "plan", str(mission), "--out", str(out), "--quiet"]
            wall = self.run(args + ([] if report else ["--no-report"]), **extra)
            times_file = out / "run_times.json"
            if not times_file.exists():
                raise SystemExit(f"{self.name}: the plan of {mission} failed (no {times_file})")
            times = json.loads(times_file.read_text())
        return {"wall_s": wall, **times}


def stats(values: list[float]) -> dict:
    return {"median": statistics.median(values), "mean": statistics.mean(values), "min": min(values),
            "max": max(values), "n": len(values)}


def fmt(s: dict | None, digits: int = 2) -> str:
    if s is None:
        return "-"
    return f"{s['median']:.{digits}f} / {s['mean']:.{digits}f}"


def measure(trees: list[Tree], missions: list[Path], runs: int) -> dict:
    results: dict = {t.name: {} for t in trees}
    for mission in missions:
        for tree in trees:  # loads (or compiles) the kernels this mission uses, untimed
            tree.plan(mission, report=False)
        variants = [False] if mission == CLUTTER else [True, False]
        rows = {(t.name, r): [] for t in trees for r in variants}
        for _ in range(runs):
            for tree in trees:
                for report in variants:
                    rows[(tree.name, report)].append(tree.plan(mission, report))
        for (name, report), got in rows.items():
            stage = {k: stats([g["stage_times_s"].get(k, 0.0) for g in got]) for k in STAGES
                     if any(k in g["stage_times_s"] for g in got)}
            entry = {"wall_s": stats([g["wall_s"] for g in got]), "planning_s": stats([g["planning_s"] for g in got]),
                     "stages": stage}
            if report:
                entry["report_s"] = stats([g["report_s"] for g in got])
            results[name].setdefault(mission.name, {})["report" if report else "no_report"] = entry
    return results


def first_plans(trees: list[Tree], count: int) -> dict:
    out: dict = {t.name: [] for t in trees}
    for _ in range(count):
        for tree in trees:
            with tempfile.TemporaryDirectory() as cache:
                got = tree.plan(README_JOB, report=True, HYPERIK_CACHE_DIR=cache)
            out[tree.name].append({"wall_s": got["wall_s"], "compile_s": got["compile_s"]})
    return {name: {"wall_s": stats([g["wall_s"] for g in got]), "compile_s": stats([g["compile_s"] for g in got])}
            for name, got in out.items()}


def warm_worker(trees: list[Tree], count: int) -> dict:
    out = {}
    for tree in trees:
        done = subprocess.run([sys.executable, "-c", WARM_WORKER, str(README_JOB), str(count)], cwd=tree.path,
                              env=tree.env(), capture_output=True, text=True, check=True)
        out[tree.name] = stats(json.loads(done.stdout.strip().splitlines()[-1]))
    return out


def print_tables(trees: list[Tree], results: dict, helps: dict, firsts: dict | None, warm: dict | None) -> None:
    print("cold `python -m hyperik --help`, median of 5: " + ", ".join(f"{t.name} {helps[t.name]:.2f} s" for t in trees))
    head = ["mission", "tree", "runs", "wall with report", "wall --no-report", "planning", "report",
            *[k[:-2] for k in STAGES]]
    print("\nMedians / means (s), stages from the --no-report runs:\n")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for mission in next(iter(results.values())):
        for tree in trees:
            r = results[tree.name][mission]
            bare, full = r["no_report"], r.get("report")
            cells = [mission, tree.name, str(bare["wall_s"]["n"]), fmt(full["wall_s"]) if full else "-",
                     fmt(bare["wall_s"]), fmt(bare["planning_s"]), fmt(full["report_s"]) if full else "-"]
            cells += [fmt(bare["stages"].get(k), 3 if k in ("timing_s", "nodes_ik_s") else 2) for k in STAGES]
            print("| " + " | ".join(cells) + " |")
    if firsts:
        print("\nFirst plan of the README main job on an empty numba cache (wall, compile; median / mean, "
              "min-max):")
        for name, f in firsts.items():
            w, c = f["wall_s"], f["compile_s"]
            print(f"- {name}: wall {fmt(w, 1)} s ({w['min']:.1f}-{w['max']:.1f}), compile {fmt(c, 1)} s, "
                  f"{w['n']} runs")
    if warm:
        print("\nA warm sweep worker planning the truss mission as a case (--no-report), per case:")
        for name, w in warm.items():
            print(f"- {name}: {fmt(w, 2)} s ({w['min']:.2f}-{w['max']:.2f}), {w['n']} cases")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("missions", nargs="*", type=Path, help="default: missions/*.yaml and the clutter mission")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--before", help="a commit: its tree is run beside this one, run by run")
    ap.add_argument("--first-plan", type=int, default=0, help="first plans on an empty numba cache, per tree")
    ap.add_argument("--warm", type=int, default=0, help="cases planned by a warm sweep worker, per tree")
    ap.add_argument("--json", type=Path, help="write the figures here too")
    args = ap.parse_args()
    missions = [m.resolve() for m in args.missions] or example_missions()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], check=False, cwd=ROOT, capture_output=True, text=True)
    trees = [Tree(f"this ({commit.stdout.strip()})", ROOT)]
    with tempfile.TemporaryDirectory() as tmp:
        if args.before:
            where = Path(tmp) / "before"
            subprocess.run(["git", "worktree", "add", "--detach", str(where), args.before], cwd=ROOT, check=True,
                           capture_output=True)
            trees.append(Tree(f"before ({args.before})", where))
        try:
            load0, started = os.getloadavg(), datetime.datetime.now(datetime.UTC)
            print(f"# {started:%Y-%m-%d %H:%M} UTC, {platform.machine()}, {os.cpu_count()} cores, python "
                  f"{platform.python_version()}; load average {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f} at "
                  "the start")
            helps = {t.name: statistics.median(t.run(["-m", "hyperik", "--help"]) for _ in range(5)) for t in trees}
            results = measure(trees, missions, args.runs)
            firsts = first_plans(trees, args.first_plan) if args.first_plan else None
            warm = warm_worker(trees, args.warm) if args.warm else None
            print_tables(trees, results, helps, firsts, warm)
            load1 = os.getloadavg()
            print(f"\nload average at the end: {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
            if args.json:
                args.json.write_text(json.dumps({"started": started.isoformat(), "load_start": load0,
                                                 "load_end": load1, "help_s": helps, "plans": results,
                                                 "first_plans": firsts, "warm_worker": warm}, indent=1))
        finally:
            if args.before:
                subprocess.run(["git", "worktree", "remove", "--force", str(where)], cwd=ROOT, check=False,
                               capture_output=True)


if __name__ == "__main__":
    main()
