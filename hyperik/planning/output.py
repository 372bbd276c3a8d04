"""Writing a plan to its folder, whole or not at all (:func:`hyperik.atomic.atomic_directory`), a failed one
to ``<out>.failed``; the files are the same on every run of a version but ``run_times.json``.
"""

from __future__ import annotations

import csv
import functools
import io
import json
import math
import os
from pathlib import Path

import numpy as np

from hyperik import __version__, forked
from hyperik.atomic import atomic_directory
from hyperik.heap import frozen_heap
from hyperik.jit import work_clock
from hyperik.kinematics.layout import Layout
from hyperik.kinematics.result import MODAL
from hyperik.planning.result import Plan
from hyperik.planning.trajectory_export import TRAJECTORY_JSON, trajectory_json


def _num(x: float) -> float | None:
    """JSON has no infinities or NaN: those become null."""
    x = float(x)
    return x if math.isfinite(x) else None


def summary(plan: Plan) -> dict:
    m = plan.mission
    ok_nodes = [n for n in plan.nodes if n.result.success]
    traj = plan.trajectory
    env = m.environment
    failure = {} if plan.success else {"failure_details": plan.details or plan.reason}
    return {
        "mission": m.name,
        "dof": m.chain.dof,
        "link_length_m": m.chain.link_length_m,
        "link_radius_m": m.link_radius_m,
        "nodes": len(plan.nodes),
        "mission_nodes": len(m.nodes),
        "inserted_nodes": sum(n.inserted for n in plan.nodes),
        "success": plan.success,
        "reason": plan.reason,
        "duration_s": _num(traj.duration_s) if traj is not None else None,
        "timing_mode": m.timing.mode,
        "min_clearance_m": _num(plan.min_clearance_dense_m),
        "min_clearance_nodes_m": _num(min((n.clearance_m for n in ok_nodes), default=math.inf)),
        "min_clearance_default_m": _num(min((n.default_clearance_m for n in ok_nodes), default=math.inf)),
        "clearance_margin_m": env.clearance_margin_m if env is not None else None,
        "meshes": list(plan.meshes),
        "worst_clearance": plan.worst,
        "min_clearance_t_s": getattr(plan.worst, "t_s", None),
        "max_position_error_m": max((n.result.position_error_m for n in ok_nodes), default=None),
        "max_direction_error_rad": max((n.result.direction_error_rad for n in ok_nodes), default=None),
        "max_velocity_ratio": _num(traj.max_velocity_ratio) if traj is not None else None,
        "max_acceleration_ratio": _num(traj.max_acceleration_ratio) if traj is not None else None,
        "max_path_deviation_m": _num(plan.max_path_deviation_m),
        "max_joint_velocity_rad_s": m.max_joint_velocity_rad_s,
        "max_joint_acceleration_rad_s2": m.max_joint_acceleration_rad_s2,
        "seed": m.seed,
        "optimizer_seed": plan.optimizer_seed,
        "optimizer_seeds_tried": list(plan.optimizer_seeds_tried),
        "phases": _phases(plan),
        "approach": _transfer(plan.approach),
        "retreat": _transfer(plan.retreat),
        "connections": [{"between_nodes": [c.left, c.left + 1]} | _transfer(c.transfer) for c in plan.connections],
        "version": __version__,
    } | _methods_summary(plan) | failure | plan.base.summary_block(m)


def _methods_summary(plan: Plan) -> dict:
    """``node_methods``, how each node was solved (null where it failed), where any is not plain ``modal``."""
    methods = [n.result.parameters.method if n.result.parameters is not None else None for n in plan.nodes]
    return {"node_methods": methods} if any(m not in (MODAL, None) for m in methods) else {}


def _phases(plan: Plan) -> list[dict]:
    """Each part of the trajectory: its name, first and last row, start and end time (s)."""
    traj = plan.trajectory
    if traj is None or plan.row_phase is None or plan.row_phase.size != traj.t_s.size:
        return []
    out = []
    for i, name in enumerate(plan.phases):
        rows = np.flatnonzero(plan.row_phase == i)
        if rows.size:
            out.append({"phase": name, "first_row": int(rows[0]), "last_row": int(rows[-1]),
                        "start_s": float(traj.t_s[rows[0]]), "end_s": float(traj.t_s[rows[-1]])})
    return out


def _transfer(transfer) -> dict | None:
    """The summary of an approach or retreat (None where the mission has none)."""
    if transfer is None:
        return None
    out = {
        "found": transfer.found,
        "planner": transfer.planner,
        "seed": transfer.seed,
        "duration_s": _num(transfer.duration_s),
        "path_length_rad": _num(transfer.path_length_rad),
        "raw_path_length_rad": _num(transfer.raw_length_rad),
        "waypoints": int(transfer.waypoints_rad.shape[0]),
        "reason": transfer.reason,
    }
    if transfer.blocked_q_rad is not None:
        out["blocked_joints_deg"] = [float(x) for x in np.degrees(transfer.blocked_q_rad)]
    return out


def run_times(plan: Plan, report_s: float | None = None, report_cpu_s: dict | None = None) -> dict:
    """How long the run of ``plan`` took here (s), the kernels' compile apart (``compile_s``); ``report_s``
    and ``report_cpu_s`` (:func:`cpu_since`) None where no report was built."""
    return {
        "planning_s": plan.planning_s,
        "compile_s": plan.compile_s,
        "solve_time_s": plan.solve_time_s,
        "stage_times_s": plan.stage_times_s,
        "node_solve_times_s": [n.solve_time_s for n in plan.nodes],
        "transfer_planning_s": {t.phase: t.planning_time_s for t in (plan.approach, plan.retreat) if t is not None},
        "report_s": report_s,
        "report_cpu_s": report_cpu_s,
    }


def cpu_since(start: os.times_result) -> dict:
    """Processor time (s, user and system) since ``start`` (``os.times()``) of this process and of the
    children waited for meanwhile: unlike a wall time it hardly grows when other jobs share the cores."""
    now = os.times()
    return {"this_process_s": (now.user - start.user) + (now.system - start.system),
            "children_s": (now.children_user - start.children_user) + (now.children_system - start.children_system)}


def trajectory_csv(plan: Plan) -> str:
    traj = plan.trajectory
    n = plan.mission.chain.dof
    base_head, base_columns = plan.base.trajectory_columns(traj.t_s.size)  # a floating base's pose, ...
    head = ["t", *[f"q{i}" for i in range(1, n + 1)], *[f"dq{i}" for i in range(1, n + 1)],
            *[f"ddq{i}" for i in range(1, n + 1)], "ee_x", "ee_y", "ee_z", "ee_kx", "ee_ky", "ee_kz",
            "clearance_m", *base_head, "phase"]  # the phase last: text among numbers
    table = np.column_stack([traj.t_s, traj.q_rad, traj.dq_rad_s, traj.ddq_rad_s2, plan.p_base_tip,
                             plan.k_base_tip, plan.clearance_m, base_columns])
    row_phase = plan.row_phase if plan.row_phase is not None else np.zeros(traj.t_s.size, dtype=int)
    names = np.array(plan.phases)[row_phase]
    buf = io.StringIO()
    np.savetxt(buf, table, delimiter=",", fmt="%.17g")
    lines = buf.getvalue().splitlines()
    return ",".join(head) + "\n" + "".join(f"{line},{name}\n" for line, name in zip(lines, names))


def nodes_csv(plan: Plan) -> str:
    n = plan.mission.chain.dof
    groups = Layout(plan.mission.chain.n_ujoints).n_groups + 1
    target_head, targets = plan.base.target_columns(plan.nodes)  # in the frames the base gives them
    head = ["node", "t", "inserted", *target_head,
            *[f"q{i}" for i in range(1, n + 1)], "position_error_m", "direction_error_rad", "clearance_m",
            "default_clearance_m", *[f"psi_{i}" for i in range(1, groups + 1)],
            *[f"rho_{i}" for i in range(1, groups + 1)], "reason", "note"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(head)
    times = None  # (a plan that failed while inserting nodes has more nodes than its last trajectory)
    if plan.trajectory is not None and plan.trajectory.node_rows.size == len(plan.nodes):
        times = plan.trajectory.t_s[plan.trajectory.node_rows]
    for i, node in enumerate(plan.nodes):
        r = node.result
        t = times[i] if times is not None else node.t_s
        q = [repr(float(x)) for x in r.q_rad] if r.success else [""] * n
        sp = r.parameters
        psi = [_cell(x) for x in sp.psi_rad] if sp is not None else [""] * groups
        rho = [_cell(x) for x in sp.rho] if sp is not None else [""] * groups
        w.writerow([
            i, repr(float(t)), "true" if node.inserted else "false", *[repr(float(x)) for x in targets[i]],
            *q, _cell(r.position_error_m), _cell(r.direction_error_rad), _cell(node.clearance_m, keep_inf=True),
            _cell(node.default_clearance_m, keep_inf=True), *psi, *rho, r.reason or "", node.note,
        ])
    return buf.getvalue()


def _cell(x: float, keep_inf: bool = False) -> str:
    x = float(x)
    if math.isnan(x):
        return ""
    if math.isinf(x):
        return ("inf" if x > 0 else "-inf") if keep_inf else ""
    return repr(x)


def scene_stl(mission) -> bytes | None:
    """scene.stl (binary STL), None in free space; cached per process unless it has mesh files."""
    env = mission.environment
    if env is None or env.is_empty:
        return None
    return (_stl_of if env.meshes else _cached_stl)(env, mission.source_path.parent)


def _stl_of(env, base_dir: Path) -> bytes | None:
    from hyperik.clearance.scene import scene_mesh

    mesh = scene_mesh(env, base_dir)
    return None if mesh is None else mesh.export(file_type="stl")


_cached_stl = functools.lru_cache(maxsize=8)(_stl_of)


def start_scene_stl(mission) -> forked.Job | None:
    """:func:`scene_stl` begun in a forked child, on the second core while the plan is made."""
    env = mission.environment
    return None if env is None or env.is_empty else forked.start(lambda: scene_stl(mission))


def write_plan(plan: Plan, out_dir: Path, mission_text: str, with_report: bool = True,
               animation: bool = True, scene: forked.Job | None = None, report_ahead=None) -> Path:
    """Write ``plan`` into ``out_dir`` (or ``<out_dir>.failed``), with the report of a success, and return the
    folder.  ``scene``: from :func:`start_scene_stl`; ``report_ahead``: the report's child
    (:func:`hyperik.report.ahead.start`); else, or where that fails, they are built here."""
    out_dir = Path(out_dir)
    dest = out_dir if plan.success else out_dir.with_name(out_dir.name + ".failed")
    with atomic_directory(dest) as tmp:
        (tmp / "mission.yaml").write_text(mission_text, encoding="utf-8")
        (tmp / "summary.json").write_text(json.dumps(summary(plan), indent=2) + "\n", encoding="utf-8")
        (tmp / "nodes.csv").write_text(nodes_csv(plan), encoding="utf-8")
        if plan.trajectory is not None and plan.p_base_tip.shape[0] == plan.trajectory.t_s.size:
            (tmp / "trajectory.csv").write_text(trajectory_csv(plan), encoding="utf-8")
            traj = plan.trajectory
            (tmp / TRAJECTORY_JSON).write_text(trajectory_json(traj.t_s, traj.q_rad, traj.dq_rad_s, traj.ddq_rad_s2),
                                               encoding="utf-8")
        stl = scene.result() if scene is not None else scene_stl(plan.mission)
        if stl is not None:
            (tmp / "scene.stl").write_bytes(stl)
        if not plan.success:
            whole = f"\n\n{plan.details}" if plan.details and plan.details != plan.reason else ""
            (tmp / "failure.txt").write_text(f"{plan.reason}{whole}\n", encoding="utf-8")
        report_s = report_cpu_s = None
        if with_report and plan.success:
            # Built here, the report's time holds its imports (matplotlib, Pillow): a plan without one skips them.
            t0, cpu0 = work_clock(), os.times()
            if report_ahead is None or not report_ahead.build(tmp, animation):
                with frozen_heap():  # the plan's objects left out of the collector's passes over matplotlib's
                    from hyperik.report import build_report

                    build_report(tmp, animation=animation)
            report_s, report_cpu_s = work_clock() - t0, cpu_since(cpu0)
        (tmp / "run_times.json").write_text(json.dumps(run_times(plan, report_s, report_cpu_s), indent=2) + "\n",
                                          encoding="utf-8")
    return dest
