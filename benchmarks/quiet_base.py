"""A quiet base: the free-floating truss mission planned with the clearance alone in the search's objective, and
with the base's attitude beside it (``optimize.base_attitude: true``), and what the attitude term bought, traded
against joint motion (``optimize.joint_motion_weight_m_per_deg``).

For each plan: the largest base attitude drift (deg) and position drift (mm) along the trajectory, the turn of
the base during the mission's own phase (from where it was at node 0; the approach's is not the search's to
lower), the joint motion between the nodes (the sum over the steps of the largest single joint move, deg) and
the largest single joint move, the least clearance on the dense path check against the margin, the tool's
largest miss of the inertial targets, the trajectory's duration (and the mission phase's), the nodes (inserted
ones among them), and the plan's wall and CPU time (the CPU time, the sampling planner's child processes
included, says what the plan costs on a loaded machine; the load averages are recorded), after one untimed plan that loads the compiled kernels and the imports.  The
plans are deterministic (fixed seeds): one run each gives the drift figures.

    python benchmarks/quiet_base.py [missions/truss_20dof_free.yaml] [--joint-weights 0 0.002 0.01]
        [--weights 0.3 1 3] [--base-mass-kg 400 [--base-inertia-kgm2 96 113.3 113.3]] [--no-transfers]

``--joint-weights`` plans the quiet base once for each ``joint_motion_weight_m_per_deg`` (at the mission's
attitude weight, or the first of ``--weights``); ``--weights`` once for each ``base_attitude_weight_m_per_deg``.
Without either the quiet plan uses the mission's weights, or the defaults.  ``--base-mass-kg`` gives the base
that mass, its inertia scaled with it (or ``--base-inertia-kgm2``); ``--no-transfers`` leaves the approach and the retreat out (the mission
as it was before they were planned on a floating base).
"""

from __future__ import annotations

import argparse
import copy
import datetime
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from hyperik.mission import load_mission_dict
from hyperik.planning.plan import plan_mission
from hyperik.planning.quiet_base import joint_motion_rad

ROOT = Path(__file__).resolve().parent.parent


def _cpu_s() -> float:
    """Processor time (s) of this process and of its children ended meanwhile (the sampling planner's)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def plan_row(data: dict, source: Path, quiet: bool, weight: float | None = None,
             joint_weight: float | None = None) -> dict:
    """Plan the mission ``data`` with the clearance alone (``quiet`` False) or the base's attitude beside it
    (at ``weight`` m/deg and ``joint_weight`` m/deg of joint motion, None: the mission's own or the default);
    its figures."""
    d = copy.deepcopy(data)
    opt = d.setdefault("optimize", {})
    opt.pop("base_attitude", None)
    if quiet:
        opt["base_attitude"] = True
        if weight is not None:
            opt["base_attitude_weight_m_per_deg"] = weight
        if joint_weight is not None:
            opt["joint_motion_weight_m_per_deg"] = joint_weight
    else:
        opt.pop("base_attitude_weight_m_per_deg", None)
        opt.pop("joint_motion_weight_m_per_deg", None)
    mission = load_mission_dict(d, str(source))
    wall, cpu = time.perf_counter(), _cpu_s()
    plan = plan_mission(mission)
    wall, cpu = time.perf_counter() - wall, _cpu_s() - cpu
    f = plan.base if plan.success else None
    used, joint = mission.optimize.base_attitude_weight_m_per_deg, mission.optimize.joint_motion_weight_m_per_deg
    joints = [n.result.q_rad for n in plan.nodes if n.result.success]
    steps = np.abs(np.diff(np.array(joints), axis=0)) if len(joints) > 1 else np.zeros((1, 1))  # the largest
    mission_rows = (np.flatnonzero(plan.row_phase == plan.phases.index("mission"))
                    if plan.success and plan.row_phase is not None else None)
    return {
        "objective": f"clearance + attitude ({used:g} m/deg, joint motion {joint:g} m/deg)" if quiet else "clearance",
        "success": plan.success,
        "reason": plan.reason,
        "max_attitude_deg": None if f is None else math.degrees(f.max_attitude_rad),
        "mission_turn_deg": None if f is None else math.degrees(dict(f.phase_turns_rad)["mission"]),
        "max_position_mm": None if f is None else 1e3 * f.max_position_m,
        "joint_motion_deg": math.degrees(joint_motion_rad(joints)) if len(joints) > 1 else 0.0,
        "largest_joint_move_deg": math.degrees(float(np.max(steps))),
        "mission_duration_s": None if mission_rows is None else float(
            plan.trajectory.t_s[mission_rows[-1]] - plan.trajectory.t_s[mission_rows[0]]),
        "min_clearance_mm": 1e3 * plan.min_clearance_dense_m,
        "margin_mm": 1e3 * mission.environment.clearance_margin_m,
        "max_target_error_m": None if f is None else f.max_target_error_m,
        "max_target_error_rad": None if f is None else f.max_target_error_rad,
        "duration_s": None if plan.trajectory is None else plan.trajectory.duration_s,
        "nodes": len(plan.nodes),
        "inserted": sum(n.inserted for n in plan.nodes),
        "plan_wall_s": wall,
        "plan_cpu_s": cpu,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mission", nargs="?", type=Path, default=ROOT / "missions/truss_20dof_free.yaml")
    ap.add_argument("--weights", type=float, nargs="*", default=[],
                    help="base_attitude_weight_m_per_deg values to plan with (default: the mission's, or the default)")
    ap.add_argument("--joint-weights", type=float, nargs="*", default=[],
                    help="joint_motion_weight_m_per_deg values to plan with (at the first --weights, or the mission's)")
    ap.add_argument("--base-mass-kg", type=float, default=None,
                    help="the base's mass (kg), its inertia scaled with it unless given")
    ap.add_argument("--base-inertia-kgm2", type=float, nargs=3, default=None,
                    help="the base's principal moments of inertia (kg m^2)")
    ap.add_argument("--no-transfers", action="store_true", help="leave trajectory.start and trajectory.end out")
    args = ap.parse_args()
    data = yaml.safe_load(args.mission.read_text())
    if args.base_mass_kg is not None:
        scale = args.base_mass_kg / float(data["base"]["mass_kg"])
        data["base"]["mass_kg"] = args.base_mass_kg
        data["base"]["inertia_kgm2"] = (np.array(data["base"]["inertia_kgm2"], dtype=float) * scale).tolist()
    if args.base_inertia_kgm2 is not None:
        data["base"]["inertia_kgm2"] = list(args.base_inertia_kgm2)
    if args.no_transfers:
        data["trajectory"].pop("start", None)
        data["trajectory"].pop("end", None)
    load_before = os.getloadavg()
    started = datetime.datetime.now(datetime.UTC)
    plan_row(data, args.mission, False)  # warm: the compiled kernels loaded, toppra imported
    rows = [plan_row(data, args.mission, False)]
    if args.joint_weights:
        first = args.weights[0] if args.weights else None
        rows += [plan_row(data, args.mission, True, first, j) for j in args.joint_weights]
    else:
        rows += [plan_row(data, args.mission, True, w) for w in args.weights or [None]]
    for key in ("max_attitude_deg", "mission_turn_deg"):
        base = rows[0][key]
        for row in rows[1:]:
            if base and row[key] is not None:
                row[key.replace("_deg", "_change_pct")] = 100.0 * (row[key] - base) / base
    print(json.dumps({
        "command": " ".join(["python", *sys.argv]),
        "started_utc": started.strftime("%Y-%m-%d %H:%M"),
        "load_average_1_5_15_before": [round(x, 2) for x in load_before],
        "load_average_1_5_15_after": [round(x, 2) for x in os.getloadavg()],
        "cpus": os.cpu_count(),
        "mission": str(args.mission.relative_to(ROOT) if args.mission.is_relative_to(ROOT) else args.mission),
        "base_mass_kg": data["base"]["mass_kg"],
        "base_inertia_kgm2": data["base"]["inertia_kgm2"],
        "transfers": "start" in data["trajectory"] or "end" in data["trajectory"],
        "plans": rows,
    }, indent=2))


if __name__ == "__main__":
    main()
