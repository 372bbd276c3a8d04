"""The first compile of a machine on both cores: a helper process compiles the node's kernels (the IK's first
pass and the clearance search: :meth:`hyperik.planning.nodes.NodeSolver.load_kernels` there) while the plan's own
process compiles the motion check's (:meth:`hyperik.planning.motion_check.MotionChecker.load_kernels`), both
into the same cache, few kernels compiled by both; the plan waits for the helper before its first node.

``python -m hyperik.planning.compile MISSION`` is the helper: it reads the mission and loads its node kernels,
which compiles (and caches) them.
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
    from hyperik.mission import load_mission
    from hyperik.planning.nodes import NodeSolver

    NodeSolver(load_mission(argv[0])).load_kernels()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
