"""The first compile of a machine on both cores: a helper process compiles the first pass (the IK's largest
kernel) while the plan's own process compiles the clearance search's kernels (:func:`hyperik.planning.nodes.
NodeSolver.load_kernels`), both into the same cache; the plan waits for the helper before its first node.

``python -m hyperik.planning.compile MISSION`` is the helper: it reads the mission and solves one easy target
of its arm, which compiles (and caches) the first pass.
"""

from __future__ import annotations

import sys

from hyperik import jit


def begin(mission, cold: bool) -> bool:
    """Start the helper for ``mission`` where ``cold`` (no kernel of this version was cached when the command
    began) and the plan searches for clearance (else the first pass is all it compiles, and a helper would
    only compile it twice).  Returns whether it started."""
    env = mission.environment
    searches = mission.optimize.enabled and mission.optimize.clearance and env is not None and not env.is_empty
    if not (cold and searches):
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
