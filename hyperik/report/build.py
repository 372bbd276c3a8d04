"""The report of a plan folder from its files alone, each file written atomically; :func:`rebuild_report`
rebuilds a folder whole or not at all."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from hyperik import forked
from hyperik.atomic import atomic_directory, atomic_write_bytes
from hyperik.clearance.capsules import own_links_ceiling_m
from hyperik.heap import frozen_heap
from hyperik.report import floating
from hyperik.report.animation import encode_animation, frame_rows, render_frames, save_animation
from hyperik.report.html import render_report
from hyperik.report.plan_files import PlanFiles, read_plan
from hyperik.report.plots import NodeMarks, plot_clearance, plot_end_effector, plot_joints, plot_velocity
from hyperik.report.png import encode_png, rendered
from hyperik.report.snapshots import node_views, plot_snapshots
from hyperik.report.stage import plan_stage
from hyperik.report.viewer import viewer_html

REPORT_HTML = "report.html"

SNAPSHOTS = "snapshots.png"
PICTURES = ("joints.png", "end_effector.png", "clearance.png", "velocity.png", SNAPSHOTS)
# The pictures drawn in a forked child of their own.  The report is three pieces of work of about the same
# size (the truss mission / the circle): the time plots 0.53 / 0.40 s, the animation 0.52 / 0.44 s and the
# snapshots 0.27 / 0.19 s; with the snapshots after the animation in one child, it finished last.
CHILD_PICTURES: tuple[str, ...] = (SNAPSHOTS,)


def time_plots(plan: PlanFiles, files: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The pixels (H, W, 3) uint8 of the time plots ``files`` of ``plan`` by file name."""
    traj, nodes = plan.trajectory, plan.nodes
    marks = NodeMarks(nodes.t_s, nodes.label, nodes.inserted, traj.transfer_spans())
    name = plan.mission_name
    figures = {
        "joints.png": lambda: plot_joints(traj.t_s, traj.q_rad, marks, plan.joint_limit_rad,
                                          title=f"Joint angles: {name}"),
        "end_effector.png": lambda: plot_end_effector(traj.t_s, traj.p_base_tip, traj.k_base_tip, marks,
                                                      nodes.p_target, nodes.k_target,
                                                      title=f"End point and end direction: {name}"),
        "clearance.png": lambda: plot_clearance(traj.t_s, traj.clearance_m, plan.number("clearance_margin_m"),
                                                marks, nodes.clearance_m, nodes.default_clearance_m,
                                                _own_links_ceiling_m(plan),
                                                title=f"Clearance to the environment: {name}", least=_least(plan)),
        "velocity.png": lambda: plot_velocity(traj.t_s, traj.dq_rad_s, traj.ddq_rad_s2,
                                              plan.number("max_joint_velocity_rad_s"),
                                              plan.number("max_joint_acceleration_rad_s2"), marks,
                                              title=f"Joint velocity and acceleration: {name}"),
    }
    figures.update(floating.base_figures(plan, marks))
    return {file: rendered(figures[file]()) for file in files}  # one figure alive at a time


def _least(plan: PlanFiles) -> tuple[float, float] | None:
    """(t s, clearance m) of the least clearance of the dense check, None where summary.json lacks it."""
    t_s, clearance_m = plan.number("min_clearance_t_s"), plan.number("min_clearance_m")
    return None if t_s is None or clearance_m is None else (t_s, clearance_m)


def _own_links_ceiling_m(plan: PlanFiles) -> float | None:
    """:func:`hyperik.clearance.capsules.own_links_ceiling_m`, None without a link radius."""
    radius = plan.number("link_radius_m")
    return None if radius is None else own_links_ceiling_m(plan.chain.link_length_m, radius)


def snapshots(plan: PlanFiles) -> np.ndarray:
    """The pixels (H, W, 3) uint8 of ``snapshots.png``, on the still view of the nodes alone (so that the arm
    is drawn as large as they allow)."""
    title = f"The arm at the nodes: {plan.mission_name}"
    return plot_snapshots(node_views(plan), plan_stage(plan, []), title).rgb


def build_report(plan_dir: Path | str, animation: bool = True) -> list[Path]:
    """Rebuild the pictures, the animation (unless ``animation`` is False or there is no trajectory) and
    ``report.html`` in ``plan_dir``; return the paths written.  The animation and ``CHILD_PICTURES`` are
    drawn in two forked children (where it cannot fork, here, after the rest) while this process draws the
    rest."""
    with frozen_heap():
        plan = read_plan(plan_dir)
        animate = animation and plan.trajectory.samples > 0
        rows = frame_rows(plan.trajectory.t_s) if animate else []
        # The animation's still view, drawn before the fork: the child starts with matplotlib's 3-D drawing
        # warm (its first still view costs 0.35 s of CPU, a second one 0.1 s).
        stage = plan_stage(plan, rows) if animate else None
        names = (*PICTURES, *floating.base_figures(plan, None))

        def encoded(files: tuple[str, ...]) -> dict[str, bytes]:
            pictures = time_plots(plan, tuple(file for file in files if file != SNAPSHOTS))
            if SNAPSHOTS in files:
                pictures[SNAPSHOTS] = snapshots(plan)
            return {file: encode_png(rgb) for file, rgb in pictures.items()}

        def animated() -> tuple[str, bytes] | None:
            return encode_animation(plan, list(render_frames(plan, rows, stage))) if animate else None

        jobs = [forked.start(animated), forked.start(lambda: encoded(CHILD_PICTURES))]
        try:
            drawn = encoded(tuple(file for file in names if file not in CHILD_PICTURES))
            clip, there = (job.result() for job in jobs)
        finally:
            for job in jobs:
                job.stop()
        drawn.update(there)
        images = {file: drawn[file] for file in names}
        written = [plan.plan_dir / file for file in names]
        for path, data in zip(written, images.values(), strict=True):
            atomic_write_bytes(path, data)
        if clip is not None:
            written.append(save_animation(plan, *clip))
        written.append(plan.plan_dir / REPORT_HTML)
        atomic_write_bytes(written[-1], render_report(plan, images, clip, viewer_html(plan)).encode("utf-8"))
        return written


def rebuild_report(plan_dir: Path | str, animation: bool = True) -> list[Path]:
    """:func:`build_report` in a copy of ``plan_dir`` that then takes its place, so that an error or an
    interrupt leaves the folder as it was; the paths written (in ``plan_dir``)."""
    plan_dir = Path(plan_dir)
    read_plan(plan_dir)  # every problem of the folder, named, before anything is copied
    with atomic_directory(plan_dir) as tmp:
        shutil.copytree(plan_dir, tmp, dirs_exist_ok=True)
        written = build_report(tmp, animation=animation)
    return [plan_dir / path.relative_to(tmp) for path in written]
