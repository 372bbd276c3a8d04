"""The approach from a stowed arm to the mission's first node: hyperik's transfer planner side by side with
OMPL's RRTConnect on the same problems.

Each problem is an arm, a truss, a stowed start configuration and the first node's configuration (hyperik's
clearance-searched solution of the node).  On each, for each of 5 seeds:

- ``hyperik``: :func:`hyperik.planning.transfer.plan_transfer` (the straight joint motion where it is clear,
  else its own steps), with the seed and a 30 s limit for its sampling stage;
- ``RRTConnect``: OMPL's RRTConnect in joint space from the start to the node configuration, with the same
  validity test (joint limits, and the clearance to the truss and between non-adjacent links at least the
  margin, checked every 0.25 deg of joint motion, one Python call per state), 30 s, then OMPL's path
  simplification (``SimpleSetup.simplifySolution``), called here directly through OMPL's Python bindings, in
  a forked child with a fresh OMPL generator seeded with seed + 1 (as hyperik seeds its own).

Both paths are verified afterwards by the same dense check.  The table gives success, planning time (to the
simplified path; wall clock, and CPU time of this process and its children, which is fair where the machine is
shared) and joint-path length (the sum of the Euclidean norms of the joint steps, rad) as median and mean over
the runs that succeeded.

Problems: the two example missions that start stowed (``missions/truss_20dof.yaml``,
``missions/thread_40dof.yaml``) and ``--generated`` (default 20) more: the truss mission's arm and truss, the
truss turned about the base's vertical axis by up to +/-35 deg and shifted up or down by up to 5 cm, a node
drawn inside its first bay (its tool direction within 40 deg of the line from the base), and a stowed coil
(as in the truss mission, its first bend 60-85 deg, 260-320 deg of coil, its plane turned by up to +/-40 deg).

Run from the repository root:

    python benchmarks/approach.py                    # both missions, 20 generated problems, 5 seeds
    python benchmarks/approach.py --generated 4 --seeds 2 --json approach.json
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import resource
import subprocess
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from hyperik import forked
from hyperik.clearance import CollisionScene, solve_node
from hyperik.clearance.environment import EnvironmentSpec, Pose
from hyperik.kinematics import Target
from hyperik.kinematics.joint_angles import joint_angles_from_points
from hyperik.mission import Mission, load_mission
from hyperik.planning.motion_check import CHECK_STEP_RAD, MotionChecker, path_length_rad
from hyperik.planning.sampling import SamplingSettings
from hyperik.planning.transfer import plan_transfer

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = ("truss_20dof.yaml", "thread_40dof.yaml")
TIME_LIMIT_S = 30.0
GENERATOR_SEED = 20261216


@dataclass(frozen=True)
class Problem:
    """One approach: ``q_start_rad`` (n,) the stowed arm, ``q_goal_rad`` (n,) the first node's joints."""

    name: str
    checker: MotionChecker
    q_start_rad: np.ndarray
    q_goal_rad: np.ndarray


@dataclass(frozen=True)
class Run:
    solver: str
    problem: str
    seed: int
    found: bool
    time_s: float
    length_rad: float
    planner: str
    cpu_s: float  # CPU time of this process and its children (hyperik forks for OMPL)


def cpu_s() -> float:
    """CPU seconds used so far by this process and its finished children."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def coil_joints(mission: Mission, first_bend_deg: float, coil_deg: float, turn_deg: float) -> np.ndarray:
    """The joints (n,) rad of the arm coiled behind its base: its links leave the base ``first_bend_deg`` up
    from the x axis and turn evenly by ``coil_deg`` in all, in the x-z plane turned ``turn_deg`` about z."""
    chain = mission.chain
    m = chain.n_ujoints
    heading = np.radians(first_bend_deg) + np.radians(coil_deg) / (m - 1) * np.arange(m)
    steps = chain.link_length_m * np.column_stack([np.cos(heading), np.zeros(m), np.sin(heading)])
    c, s = np.cos(np.radians(turn_deg)), np.sin(np.radians(turn_deg))
    steps = steps @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    points = np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])
    q, _ = joint_angles_from_points(chain, points)
    return q


def node_configuration(mission: Mission, scene: CollisionScene, target: Target, seed: int) -> np.ndarray | None:
    """hyperik's clearance-searched joints (n,) rad at ``target``, or None where it finds no clear arm."""
    settings = mission.search_settings(seed=seed)
    sol = solve_node(mission.chain, target, scene, mission.ik, settings)
    if not sol.success or sol.clearance_m < settings.margin_m:
        return None
    return sol.result.q_rad


def mission_problem(path: Path) -> Problem:
    mission = load_mission(path)
    scene = CollisionScene(mission.environment, mission.link_radius_m, path.parent)
    checker = MotionChecker(mission.chain, scene, mission.environment.clearance_margin_m)
    q_goal = node_configuration(mission, scene, mission.nodes[0].target, mission.optimize.seed)
    if q_goal is None or mission.start_q_rad is None:
        raise SystemExit(f"{path}: needs a start configuration and a clear first node")
    return Problem(path.stem, checker, mission.start_q_rad, q_goal)


def generated_problems(count: int, seed: int) -> list[Problem]:
    """``count`` problems around the truss mission's arm (see the module's docstring)."""
    base = load_mission(ROOT / "missions" / MISSIONS[0])
    rng = np.random.default_rng(seed)
    truss0 = base.environment.truss
    out: list[Problem] = []
    while len(out) < count:
        yaw = np.radians(rng.uniform(-35, 35))
        c, s = np.cos(yaw), np.sin(yaw)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        origin = R @ np.array(truss0.pose.origin_m) + np.array([0.0, 0.0, rng.uniform(-0.05, 0.05)])
        truss = replace(truss0, pose=Pose(origin_m=tuple(origin), rpy_rad=(0.0, 0.0, float(yaw))))
        env = EnvironmentSpec(truss=truss, clearance_margin_m=base.environment.clearance_margin_m)
        scene = CollisionScene(env, base.link_radius_m)
        checker = MotionChecker(base.chain, scene, env.clearance_margin_m)
        bay = truss.bay_size_m
        p = origin + R @ rng.uniform(0.15 * bay, 0.85 * bay, size=3)
        axis = p / np.linalg.norm(p)
        tilt = rng.normal(size=3)
        tilt -= tilt.dot(axis) * axis
        k = np.cos(np.radians(rng.uniform(0, 40))) * axis + np.sin(np.radians(40)) * tilt / np.linalg.norm(tilt)
        q_goal = node_configuration(base, scene, Target(p, k / np.linalg.norm(k)), len(out))
        q_start = coil_joints(base, rng.uniform(60, 85), rng.uniform(260, 320), rng.uniform(-40, 40))
        if q_goal is None or not checker.clear(np.array([q_start, q_goal])).all():
            continue
        out.append(Problem(f"generated {len(out) + 1}", checker, q_start, q_goal))
    return out


def run_hyperik(problem: Problem, seed: int) -> Run:
    t0, c0 = time.perf_counter(), cpu_s()
    t = plan_transfer(problem.checker, "approach", problem.q_start_rad, problem.q_goal_rad,
                      SamplingSettings(time_limit_s=TIME_LIMIT_S, seed=seed))
    elapsed, cpu = time.perf_counter() - t0, cpu_s() - c0
    ok = t.found and problem.checker.first_blocked(t.waypoints_rad) is None
    return Run("hyperik", problem.name, seed, ok, elapsed, t.path_length_rad if ok else float("nan"), t.planner, cpu)


def run_rrtconnect(problem: Problem, seed: int) -> Run:
    """OMPL's RRTConnect and simplification, through OMPL's own Python API, in a forked child whose OMPL
    generator is fresh (OMPL takes a seed only before its first use in a process), seeded with seed + 1 (OMPL
    takes 0 as 1), as hyperik seeds its own."""
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    t0, c0 = time.perf_counter(), cpu_s()
    found, w = forked.start(lambda: _rrtconnect(problem, seed), with_threads=True).result()
    elapsed, cpu = time.perf_counter() - t0, cpu_s() - c0
    if not found:
        return Run("RRTConnect", problem.name, seed, False, elapsed, float("nan"), "RRTConnect", cpu)
    ok = problem.checker.first_blocked(w) is None
    return Run("RRTConnect", problem.name, seed, ok, elapsed, path_length_rad(w) if ok else float("nan"), "RRTConnect",
               cpu)


def _rrtconnect(problem: Problem, seed: int) -> tuple[bool, np.ndarray | None]:
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    chain = problem.checker.chain
    n = chain.dof
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    bounds.setLow(-chain.joint_limit_rad)
    bounds.setHigh(chain.joint_limit_rad)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    buffer = np.empty((1, n))

    def valid(state) -> bool:
        for j in range(n):
            buffer[0, j] = state[j]
        return bool(problem.checker.clear(buffer)[0])

    ss.setStateValidityChecker(valid)
    info = ss.getSpaceInformation()
    info.setStateValidityCheckingResolution(CHECK_STEP_RAD / space.getMaximumExtent())
    start, goal = space.allocState(), space.allocState()
    for j in range(n):
        start[j], goal[j] = float(problem.q_start_rad[j]), float(problem.q_goal_rad[j])
    ss.setStartAndGoalStates(start, goal)
    ss.setPlanner(og.RRTConnect(info))
    ou.RNG.setSeed(seed + 1)
    ss.solve(TIME_LIMIT_S)
    if not ss.haveExactSolutionPath():
        return False, None
    ss.simplifySolution()
    path = ss.getSolutionPath()
    return True, np.array([[path.getState(i)[j] for j in range(n)] for i in range(path.getStateCount())])


def summarize(runs: list[Run]) -> dict:
    ok = [r for r in runs if r.found]
    times = np.array([r.time_s for r in ok])
    cpus = np.array([r.cpu_s for r in ok])
    lengths = np.array([r.length_rad for r in ok])
    planners = sorted({r.planner for r in ok})
    return {
        "runs": len(runs),
        "found": len(ok),
        "time_median_s": float(np.median(times)) if ok else None,
        "time_mean_s": float(np.mean(times)) if ok else None,
        "cpu_median_s": float(np.median(cpus)) if ok else None,
        "cpu_mean_s": float(np.mean(cpus)) if ok else None,
        "length_median_rad": float(np.median(lengths)) if ok else None,
        "length_mean_rad": float(np.mean(lengths)) if ok else None,
        "planners": planners,
    }


def _f(x, fmt: str) -> str:
    return "-" if x is None else format(x, fmt)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generated", type=int, default=20, help="generated problems (default 20)")
    parser.add_argument("--seeds", type=int, default=5, help="seeds per problem and solver (default 5)")
    parser.add_argument("--no-missions", action="store_true", help="leave the two example missions out")
    parser.add_argument("--json", type=Path, default=None, help="write every run and the summary here")
    args = parser.parse_args()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=ROOT,
                            check=False)  # before the run: the code it measures
    t_setup = time.perf_counter()
    problems = [] if args.no_missions else [mission_problem(ROOT / "missions" / m) for m in MISSIONS]
    problems += generated_problems(args.generated, GENERATOR_SEED)
    t_setup = time.perf_counter() - t_setup
    load = os.getloadavg()[0]
    runs: list[Run] = []
    for problem in problems:
        straight = problem.checker.first_blocked(np.array([problem.q_start_rad, problem.q_goal_rad]))
        print(f"{problem.name}: straight motion {'clear' if straight is None else 'blocked: ' + straight.why}",
              flush=True)
        for seed in range(args.seeds):
            # the two solvers take turns going first
            order = (run_hyperik, run_rrtconnect) if seed % 2 == 0 else (run_rrtconnect, run_hyperik)
            for solver in order:
                r = solver(problem, seed)
                runs.append(r)
                print(f"  seed {seed} {r.solver:10s} {'found' if r.found else 'FAILED':6s} {r.time_s:7.2f} s "
                      f"({r.cpu_s:6.2f} s CPU) {r.length_rad:7.3f} rad ({r.planner})", flush=True)
    print(f"\nDate {datetime.datetime.now(datetime.UTC).isoformat(timespec='seconds')}; "
          f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores; hyperik at "
          f"{commit.stdout.strip()}; 1-min load average at start {load:.2f}; setup (node solves) {t_setup:.1f} s; "
          f"{args.seeds} seeds, {TIME_LIMIT_S:g} s limit\n")
    groups = {p.name: [p.name] for p in problems if not p.name.startswith("generated")}
    groups[f"generated ({args.generated})"] = [p.name for p in problems if p.name.startswith("generated")]
    print("| problems | solver | found | time median s | time mean s | CPU median s | CPU mean s | length median rad |"
          " length mean rad | how hyperik found it |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---|")
    table = {}
    for group, names in groups.items():
        if not names:
            continue
        for solver in ("hyperik", "RRTConnect"):
            s = summarize([r for r in runs if r.solver == solver and r.problem in names])
            table[f"{group} / {solver}"] = s
            how = ", ".join(s["planners"]) if solver == "hyperik" else ""
            print(f"| {group} | {solver} | {s['found']}/{s['runs']} | {_f(s['time_median_s'], '.2f')} | "
                  f"{_f(s['time_mean_s'], '.2f')} | {_f(s['cpu_median_s'], '.2f')} | {_f(s['cpu_mean_s'], '.2f')} | "
                  f"{_f(s['length_median_rad'], '.2f')} | "
                  f"{_f(s['length_mean_rad'], '.2f')} | {how} |")
    both = [(a, b) for a in runs for b in runs if a.solver == "hyperik" and b.solver == "RRTConnect"
            and a.problem == b.problem and a.seed == b.seed]
    rrt_only = sum(1 for a, b in both if b.found and not a.found)
    shorter = sum(1 for a, b in both if a.found and b.found and a.length_rad <= b.length_rad + 1e-9)
    faster = sum(1 for a, b in both if a.found and b.found and a.time_s < b.time_s)
    less_cpu = sum(1 for a, b in both if a.found and b.found and a.cpu_s < b.cpu_s)
    pairs = sum(1 for a, b in both if a.found and b.found)
    print(f"\nPairs (problem, seed) where RRTConnect succeeded and hyperik did not: {rrt_only}; where both succeeded "
          f"({pairs}): hyperik's path no longer in {shorter}, hyperik faster in {faster}, less CPU in {less_cpu}.")
    if args.json:
        args.json.write_text(json.dumps({"runs": [r.__dict__ for r in runs], "summary": table}, indent=2) + "\n")


if __name__ == "__main__":
    main()
