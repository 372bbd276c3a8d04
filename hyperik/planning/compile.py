"""The first compile of a machine on both cores: a helper process compiles the IK's first pass (about half of
the compile) while the plan's own process compiles the motion check's and the clearance search's kernels into
the same cache; the plan waits for the helper before its first node.

``python -m hyperik.planning.compile MISSION`` is the helper: it solves one easy target of the mission's arm.
"""

from __future__ import annotations

import os
import sys

from hyperik import jit


def searches(mission) -> bool:
    """Whether the plan of ``mission`` searches its nodes for clearance."""
    env = mission.environment
    return mission.optimize.enabled and mission.optimize.clearance and env is not None and not env.is_empty


def begin(mission, cold: bool) -> bool:
    """Start the helper where ``cold`` (no kernel of this version cached), the plan searches for clearance
    (else the plan's process has little to compile beside it) and there are two cores; whether it started."""
    if not (cold and searches(mission) and (os.cpu_count() or 1) >= 2):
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
