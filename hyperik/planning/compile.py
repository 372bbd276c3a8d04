"""The first compile of a machine on both cores: a helper process compiles the first pass (the IK's largest
kernel) while the plan's own process compiles the clearance search's kernels (:func:`hyperik.planning.nodes.
NodeSolver.load_kernels`), both into the same cache; the plan waits for the helper before its first node.

``python -m hyperik.planning.compile MISSION`` is the helper: it reads the mission and solves one easy target
of its arm, which compiles (and caches) the first pass.
"""

from __future__ import annotations

import os
import sys

from hyperik import jit


def begin(mission, cold: bool) -> bool:
    """Start the helper for ``mission`` where ``cold`` (no kernel of this version was cached when the command
    began), the plan searches for clearance (else the first pass is all it compiles, and a helper would only
    compile it twice) and a core is idle (the load average of the last minute at most the cores less one: the
    two processes compile some kernels both, which costs a busy machine more than it gains).  Returns whether
    it started."""
    env = mission.environment
    searches = mission.optimize.enabled and mission.optimize.clearance and env is not None and not env.is_empty
    if not (cold and searches and idle_core()):
        return False
    jit.start_helper([sys.executable, "-m", "hyperik.planning.compile", str(mission.source_path)])
    return True


def idle_core() -> bool:
    """Whether this machine has a core to spare: two or more, and a load average (1 min) of at most the
    cores less one."""
    cores = os.cpu_count() or 1
    return cores >= 2 and os.getloadavg()[0] <= cores - 1


def main(argv: list[str]) -> int:
    from hyperik.kinematics.solver import solve
    from hyperik.mission import load_mission
    from hyperik.planning.nodes import easy_target

    mission = load_mission(argv[0])
    solve(mission.chain, easy_target(mission.chain), mission.ik)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
