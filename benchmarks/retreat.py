"""The retreat out of the structure (``hyperik.planning.retreat``) on the missions' node 0: how it ends, wall
time (best and worst of ``--runs``), waypoints, joint-path length, the least clearance on dense samples, and,
with a stowed pose (``--stowed``, an .npy of joints per mission, the same order), the whole path to it and that
path's length after OMPL's PathSimplifier (10 s budget, seed 1; needs ``ompl``).

    python benchmarks/retreat.py [--runs 3] [--stowed coil_20.npy coil_40.npy] \
        [missions/truss_20dof.yaml missions/thread_40dof.yaml]

Node 0 is solved by the mission's own clearance search (``solve_node``), as ``hyperik plan`` does.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.node import solve_node
from hyperik.mission.load import load_mission
from hyperik.planning.motion_check import MotionChecker, path_length_rad
from hyperik.planning.retreat import retreat_path
from hyperik.planning.sampling import simplify

ROOT = Path(__file__).resolve().parent.parent
MISSIONS = [ROOT / "missions" / "truss_20dof.yaml", ROOT / "missions" / "thread_40dof.yaml"]
def simplified_length_rad(checker: MotionChecker, q_rad: np.ndarray) -> tuple:
    """(length rad, seconds, valid) of the path ``q_rad`` (K, n) after OMPL's path simplification as the
    planner shortens a transfer (:func:`hyperik.planning.sampling.simplify`, seed 1)."""
    t0 = time.perf_counter()
    short = simplify(checker, q_rad, 1)
    return path_length_rad(short), time.perf_counter() - t0, checker.first_blocked(short) is None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("missions", nargs="*", type=Path, default=MISSIONS)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--stowed", nargs="*", type=Path, default=[])
    args = parser.parse_args()
    for k, path in enumerate(args.missions):
        mission = load_mission(path)
        chain, margin = mission.chain, mission.environment.clearance_margin_m
        scene = CollisionScene(mission.environment, mission.link_radius_m, mission.source_path.parent)
        q_goal = solve_node(
            chain, mission.nodes[0].target, scene, mission.ik, mission.search_settings()
        ).result.q_rad
        stowed = [None] + ([np.load(args.stowed[k])] if k < len(args.stowed) else [])
        for q_outside in stowed:
            times = []
            for _ in range(args.runs):
                t0 = time.perf_counter()
                retreat = retreat_path(chain, scene, q_goal, margin, q_outside=q_outside)
                times.append(time.perf_counter() - t0)
            print(
                f"{path.name} {'to the stowed pose' if q_outside is not None else 'out'}: ends {retreat.ends}, "
                f"wall {min(times):.2f}-{max(times):.2f} s, {len(retreat.q_rad)} waypoints, "
                f"length {retreat.length_rad:.2f} rad, least dense clearance {retreat.clearance_m * 1e3:.2f} mm, "
                f"largest |q| {np.degrees(np.abs(retreat.q_rad).max()):.2f} deg"
            )
            if q_outside is not None and retreat.ends == "line":
                length, seconds, ok = simplified_length_rad(MotionChecker(chain, scene, margin), retreat.q_rad)
                print(f"    OMPL PathSimplifier: {length:.2f} rad in {seconds:.1f} s, valid {ok}")


if __name__ == "__main__":
    main()
