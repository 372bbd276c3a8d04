"""The first compile of a machine on both cores: a helper process compiles the IK's first pass (its largest
kernel, about half of the compile) while the plan's own process compiles the motion check's kernels
(:meth:`hyperik.planning.motion_check.MotionChecker.load_kernels`) and then the clearance search's
(:func:`hyperik.clearance.node.load_search_kernels`), both into the same cache; the plan waits for the helper
before its first node.  (The helper compiling the search too ended 8 s after the plan's process, on a quiet
machine: the two halves are even this way.)

``python -m hyperik.planning.compile MISSION`` is the helper: it reads the mission and solves one easy target
of its arm, which compiles (and caches) the first pass.
"""

from __future__ import annotations

import os
import sys

from hyperik import jit


def begin(mission, cold: bool) -> bool:
    """Start the helper for ``mission`` where ``cold`` (no kernel of this version was cached when the command
    began), the plan searches for clearance (else the first pass is all a node compiles, and the plan's process
    has little to compile beside it) and the machine has two cores or more.  Returns whether it started.  (On
    a busy machine the two processes share the cores: the compile costs the same CPU time either way.)"""
    env = mission.environment
    searches = mission.optimize.enabled and mission.optimize.clearance and env is not None and not env.is_empty
    if not (cold and searches and (os.cpu_count() or 1) >= 2):
        return False
    jit.start_helper([sys.executable, "-m", "hyperik.planning.compile", str(mission.source_path)])
    return True


def main(argv: list[str]) -> int:
    from hyperik.kinematics.solver import solve
    from hyperik.mission import load_mission
    from hyperik.planning.nodes import easy_target

    mission = load_mission(argv[0])
    solve(mission.chain, easy_target(mission.chain), mission.ik)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
