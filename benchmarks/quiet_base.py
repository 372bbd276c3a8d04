"""A quiet base: the free-floating truss mission planned with the clearance alone in the search's objective, and
with the base's attitude beside it (``optimize.base_attitude: true``), and what the attitude term bought.

For each plan: the largest base attitude drift (deg) and position drift (mm) along the trajectory, the least
clearance on the dense path check against the margin, the tool's largest miss of the inertial targets, the
trajectory's duration, the nodes (inserted ones among them), and the plan's wall and CPU time (the CPU time
says what the plan costs on a loaded machine; the load averages are recorded), after one untimed plan that loads
the compiled kernels and the imports.  The plans are deterministic (fixed seeds): one run each gives the drift
figures.

    python benchmarks/quiet_base.py [missions/truss_20dof_free.yaml] [--weights 0.3 1 3]

Without ``--weights`` the quiet plan uses the mission's weight, or the default.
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

import yaml

from hyperik.mission import load_mission_dict
from hyperik.planning.plan import plan_mission

ROOT = Path(__file__).resolve().parent.parent


def plan_row(data: dict, source: Path, quiet: bool, weight: float | None = None) -> dict:
    """Plan the mission ``data`` with the clearance alone (``quiet`` False) or the base's attitude beside it
    (at ``weight`` m/deg, None: the mission's own or the default); its figures."""
    d = copy.deepcopy(data)
    opt = d.setdefault("optimize", {})
    opt.pop("base_attitude", None)
    if quiet:
        opt["base_attitude"] = True
        if weight is not None:
            opt["base_attitude_weight_m_per_deg"] = weight
    else:
        opt.pop("base_attitude_weight_m_per_deg", None)
    mission = load_mission_dict(d, str(source))
    wall, cpu = time.perf_counter(), time.process_time()
    plan = plan_mission(mission)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    f = plan.base
    used = mission.optimize.base_attitude_weight_m_per_deg
    return {
        "objective": f"clearance + attitude ({used:g} m/deg)" if quiet else "clearance",
        "success": plan.success,
        "reason": plan.reason,
        "max_attitude_deg": None if f is None else math.degrees(f.max_attitude_rad),
        "max_position_mm": None if f is None else 1e3 * f.max_position_m,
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
    args = ap.parse_args()
    data = yaml.safe_load(args.mission.read_text())
    load_before = os.getloadavg()
    started = datetime.datetime.now(datetime.UTC)
    plan_row(data, args.mission, False)  # warm: the compiled kernels loaded, toppra imported
    rows = [plan_row(data, args.mission, False)]
    rows += [plan_row(data, args.mission, True, w) for w in args.weights or [None]]
    base = rows[0]["max_attitude_deg"]
    for row in rows[1:]:
        if base and row["max_attitude_deg"] is not None:
            row["attitude_drift_change_pct"] = 100.0 * (row["max_attitude_deg"] - base) / base
    print(json.dumps({
        "command": " ".join(["python", *sys.argv]),
        "started_utc": started.strftime("%Y-%m-%d %H:%M"),
        "load_average_1_5_15_before": [round(x, 2) for x in load_before],
        "load_average_1_5_15_after": [round(x, 2) for x in os.getloadavg()],
        "cpus": os.cpu_count(),
        "mission": str(args.mission.relative_to(ROOT) if args.mission.is_relative_to(ROOT) else args.mission),
        "plans": rows,
    }, indent=2))


if __name__ == "__main__":
    main()
