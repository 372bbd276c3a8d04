"""Speed and outcome of the clearance search on the truss mission (``missions/truss_20dof.yaml``).

Run: ``python3 benchmarks/search_speed.py`` (``--quick`` skips the seed sweep).  It prints

- trials per second of one backbone (the modal steps and the clearance of a batch of arms), for batch sizes
  1, the differential-evolution population and 400, with the share of the clearance;
- every node of the mission: the default arm's clearance, the searched one's, the joint step from the previous
  node, evaluations, backbones searched and time;
- the way between the nodes: the least clearance along the straight joint-space moves between consecutive
  solutions, directly and with 3 (and 7) intermediate tool poses solved in between (position linear,
  direction interpolated and normalized);
- the same mission with seeds 1..4;
- a cold run from the shell (interpreter start, imports, mission, the 4 nodes and 3 intermediate poses per
  segment) timed as a subprocess.
"""

from __future__ import annotations

import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from hyperik.clearance import BackboneTrials, CollisionScene, solve_node
from hyperik.kinematics import IKParameters, Target, forward_kinematics
from hyperik.kinematics.problem import build_problem
from hyperik.kinematics.roots import build_backbones
from hyperik.mission import load_mission

MISSION = Path(__file__).resolve().parents[1] / "missions" / "truss_20dof.yaml"
COLD = f"""
import time, numpy as np
t0 = time.perf_counter()
from hyperik.mission import load_mission
from hyperik.clearance import CollisionScene, solve_node
from hyperik.kinematics import Target
m = load_mission({str(MISSION)!r})
scene = CollisionScene(m.environment, m.link_radius_m)
settings = m.search_settings()
t1 = time.perf_counter()
q = warm = None
worst = np.inf
count = 0
for i, node in enumerate(m.nodes):
    poses = []
    if i:
        a = m.nodes[i - 1]
        for f in (0.25, 0.5, 0.75):
            poses.append(Target(a.p_tip + f * (node.p_tip - a.p_tip),
                                (1 - f) * a.k_tip + f * node.k_tip))
    for target in poses + [node.target]:
        s = solve_node(m.chain, target, scene, m.ik, settings, q_previous=q, warm=warm)
        q, warm, worst, count = s.result.q_rad, s.params, min(worst, s.clearance_m), count + 1
print(f"{{count}} poses, least clearance {{worst * 1e3:.1f}} mm, imports and setup {{t1 - t0:.2f}} s, "
      f"search {{time.perf_counter() - t1:.2f}} s")
"""


def rate(fn, repeats: int) -> float:
    """Calls per second of ``fn()`` (after one warm-up call)."""
    fn()
    start = time.perf_counter()
    for _ in range(repeats):
        fn()
    return repeats / (time.perf_counter() - start)


def joint_path_clearance(mission, scene: CollisionScene, qa: np.ndarray, qb: np.ndarray, samples: int = 60):
    """Least clearance (m) along the straight joint-space move from ``qa`` to ``qb``."""
    q = qa[None] + np.linspace(0.0, 1.0, samples)[:, None] * (qb - qa)[None]
    return float(scene.clearance_batch(forward_kinematics(mission.chain, q).p_base_points).min())


def poses_between(mission, inserted: int) -> list[tuple[str, Target]]:
    """The mission's nodes with ``inserted`` tool poses between consecutive ones."""
    out = []
    nodes = mission.nodes
    for i, node in enumerate(nodes):
        if i:
            a = nodes[i - 1]
            for f in np.linspace(0.0, 1.0, inserted + 2)[1:-1]:
                k = (1 - f) * a.k_tip + f * node.k_tip
                out.append((f"  {i}+{f:.2f}", Target(a.p_tip + f * (node.p_tip - a.p_tip), k)))
        out.append((f"T{i + 1}", node.target))
    return out


def run(mission, scene, settings, inserted: int, verbose: bool) -> tuple[float, float, float, float]:
    """Solve the nodes (and ``inserted`` poses between them) in order; returns the least clearance at the
    mission's nodes, at all poses, along the joint moves, and the total time."""
    q = warm = None
    at_nodes, at_all, along = np.inf, np.inf, np.inf
    total = 0.0
    for name, target in poses_between(mission, inserted):
        s = solve_node(mission.chain, target, scene, mission.ik, settings, q_previous=q, warm=warm)
        total += s.time_s
        step = np.linalg.norm(s.result.q_rad - q) if q is not None else float("nan")
        move = joint_path_clearance(mission, scene, q, s.result.q_rad) if q is not None else s.clearance_m
        along = min(along, move)
        at_all = min(at_all, s.clearance_m)
        if not name.startswith(" "):
            at_nodes = min(at_nodes, s.clearance_m)
        if verbose:
            print(f"{name:>9}: default {s.default_clearance_m * 1e3:7.1f} mm  searched {s.clearance_m * 1e3:6.1f} mm"
                  f"  move from previous {move * 1e3:6.1f} mm  step {step:5.3f} rad  {s.evaluations:4d} trials"
                  f"  {s.backbones} backbone(s)  {s.time_s * 1e3:6.1f} ms")
        q, warm = s.result.q_rad, s.params
    return at_nodes, at_all, along, total


def main() -> None:
    quick = "--quick" in sys.argv
    mission = load_mission(MISSION)
    scene = CollisionScene(mission.environment, mission.link_radius_m)
    margin = mission.environment.clearance_margin_m
    settings = mission.search_settings()
    print(f"mission {MISSION.name}: {mission.chain.dof} DOF, L = {mission.chain.link_length_m} m, link radius "
          f"{mission.link_radius_m} m, {len(scene.names)} struts, margin {margin * 1e3:.0f} mm")
    print(f"settings: {settings}")

    target = mission.nodes[1].target
    backbone = build_backbones(build_problem(mission.chain, mission.ik), target)[0][0]
    trials = BackboneTrials(mission.chain, target, backbone, IKParameters(), scene, settings)
    rng = np.random.default_rng(0)
    pool = np.column_stack([rng.uniform(-np.pi, np.pi, (4000, 4)), rng.uniform(1.42, 1.99, (4000, 3))])
    feasible = pool[np.isfinite(trials.evaluate(pool)[1])]
    pop = settings.popsize * trials.n_variables
    print(f"\ntrials per second on one backbone ({len(feasible) / len(pool):.0%} of uniform trials feasible; "
          "feasible trials: fit, arm-angle joints, joint angles and clearance):")
    for batch in (1, pop, 400):
        x = feasible[:batch]
        per_s = rate(lambda x=x: trials.evaluate(x), max(3, 4000 // batch)) * batch
        arms = trials.arms(x)[0]
        clear_s = rate(lambda a=arms: scene.clearance_batch(a), max(3, 4000 // batch)) * batch
        print(f"  batch {batch:4d}: {per_s:8.0f} trials/s  (the clearance alone {clear_s:8.0f} arms/s)")

    print("\nthe four nodes in order (default arm: psi 0, rho 1.7 L, solved by hyperik.kinematics.solver.solve):")
    run(mission, scene, settings, 0, True)
    for inserted in (3, 7):
        print(f"\nwith {inserted} tool poses inserted between consecutive nodes:")
        nodes, poses, along, total = run(mission, scene, settings, inserted, inserted == 3)
        n = len(poses_between(mission, inserted))
        print(f"  least clearance: nodes {nodes * 1e3:.1f} mm, all {n} poses {poses * 1e3:.1f} mm, joint moves "
              f"between them {along * 1e3:.1f} mm; {total:.2f} s in all, {total / n * 1e3:.0f} ms per pose")
    if not quick:
        print("\nother seeds (nodes only / 3 inserted poses):")
        for seed in range(1, 5):
            s = replace(settings, seed=seed)
            a = run(mission, scene, s, 0, False)
            b = run(mission, scene, s, 3, False)
            print(f"  seed {seed}: nodes {a[0] * 1e3:5.1f} mm, direct moves {a[2] * 1e3:5.1f} mm, {a[3]:.2f} s; "
                  f"with 3 inserted: poses {b[1] * 1e3:5.1f} mm, moves {b[2] * 1e3:5.1f} mm, {b[3]:.2f} s")

    print("\ncold run from the shell (4 nodes + 3 poses per segment = 13 poses):")
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", COLD], capture_output=True, text=True, check=True)
    print(f"  {out.stdout.strip()}; wall time {time.perf_counter() - start:.2f} s")
    print("\ncommand: python3 benchmarks/search_speed.py")


if __name__ == "__main__":
    main()
