"""Building the report of a plan folder, from the folder's files alone: the plots, the animation, report.html.

:func:`build_report` reads the folder (:mod:`hyperik.report.plan_files`), draws every plot
(:mod:`hyperik.report.plots`) and the animation (:mod:`hyperik.report.animation`) and writes ``report.html``
(:mod:`hyperik.report.html`, with the 3-D view of :mod:`hyperik.report.viewer`), each file atomically.  Files
get the usual mode (0666 less the umask), so the plan folder stays readable.  :func:`rebuild_report` does the
same to a plan folder whole or not at all (``hyperik report``): an interrupted rebuild leaves it as it was.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from hyperik import forked
from hyperik.atomic import atomic_directory, atomic_write_bytes
from hyperik.clearance.capsules import own_links_ceiling_m
from hyperik.heap import frozen_heap
from hyperik.report import floating
from hyperik.report.animation import (
    encode_animation,
    frame_rows,
    render_frames,
    save_animation,
)
from hyperik.report.html import render_report
from hyperik.report.plan_files import PlanFiles, read_plan
from hyperik.report.plots import NodeMarks, plot_clearance, plot_end_effector, plot_joints, plot_velocity
from hyperik.report.png import encode_png, rendered
from hyperik.report.snapshots import node_views, plot_snapshots
from hyperik.report.stage import Stage, plan_stage
from hyperik.report.viewer import viewer_html

REPORT_HTML = "report.html"

TIME_PLOTS = ("joints.png", "end_effector.png", "clearance.png", "velocity.png")
SNAPSHOTS = "snapshots.png"
PICTURES = (*TIME_PLOTS, SNAPSHOTS)
# The pictures drawn in a forked child process of their own (see build_report): the snapshots.  The report
# is three pieces of work of about the same size, on a quiet machine (the truss mission with its approach and
# retreat / the circle): this process's time plots 0.53 / 0.40 s, the animation (its frames drawn 0.26 / 0.20 s
# and encoded 0.26 / 0.24 s) and the snapshots (a still view of the nodes and its picture, 0.27 / 0.19 s).
# With the snapshots after the animation in one child, that child was the last to finish (0.80 / 0.78 s after
# the fork); in two children the three share both cores.
CHILD_PICTURES: tuple[str, ...] = (SNAPSHOTS,)


def time_plots(plan: PlanFiles, files: tuple[str, ...] = TIME_PLOTS) -> dict[str, np.ndarray]:
    """The pixels (H, W, 3) uint8 of the time plots ``files`` (of ``TIME_PLOTS``) of ``plan`` by file name."""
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
    """(t s, clearance m) of the plan's least clearance on its dense check, where summary.json says both (older
    plan folders: None, the plot marks the least of the rows)."""
    t_s, clearance_m = plan.number("min_clearance_t_s"), plan.number("min_clearance_m")
    return None if t_s is None or clearance_m is None else (t_s, clearance_m)


def _own_links_ceiling_m(plan: PlanFiles) -> float | None:
    """The most the plan's clearance can be (:func:`hyperik.clearance.capsules.own_links_ceiling_m`), None
    where summary.json has no link radius."""
    radius = plan.number("link_radius_m")
    return None if radius is None else own_links_ceiling_m(plan.chain.link_length_m, radius)


def snapshots(plan: PlanFiles, stage: Stage | None = None) -> np.ndarray:
    """The pixels (H, W, 3) uint8 of ``snapshots.png``, drawn on ``stage`` (by default the plan's still view of
    its nodes, :func:`hyperik.report.stage.plan_stage` with no trajectory rows: the view holds the arm at the
    nodes and the scene, so the arm is drawn as large as they allow)."""
    stage = stage if stage is not None else plan_stage(plan, [])
    return plot_snapshots(node_views(plan), stage, title=f"The arm at the nodes: {plan.mission_name}").rgb


def _write_png(path: Path, data: bytes) -> bytes:
    atomic_write_bytes(path, data)
    return data


def build_report(plan_dir: Path | str, animation: bool = True) -> list[Path]:
    """Rebuild ``joints.png``, ``end_effector.png``, ``clearance.png``, ``velocity.png``, ``snapshots.png``,
    the animation (``animation.mp4`` or ``animation.gif``, unless ``animation`` is False or the folder has no
    trajectory) and ``report.html`` in ``plan_dir`` from its files; return the paths written.

    The animation (on a still 3-D view of the whole motion, :func:`hyperik.report.stage.plan_stage`, drawn
    once for all its frames) and the pictures of ``CHILD_PICTURES`` (the snapshots, on a still view of the
    nodes) are drawn and encoded in two forked child processes (:mod:`hyperik.forked`; where the platform does
    not fork, here, after the others) while this process draws the other pictures.  Meanwhile the garbage
    collector passes over the objects made here only (:func:`hyperik.heap.frozen_heap`).
    """
    with frozen_heap():
        return _build_report(Path(plan_dir), animation)


def _build_report(plan_dir: Path, animation: bool) -> list[Path]:
    plan = read_plan(plan_dir)
    samples = plan.trajectory.samples
    rows = frame_rows(plan.trajectory.t_s) if samples else []
    animate = animation and samples > 0
    # The animation's still view of the whole motion, drawn here, before the fork: the child starts with
    # matplotlib's 3-D drawing warm (its first still view costs 0.35 s of CPU, a second one 0.1 s).
    stage = plan_stage(plan, rows) if animate else None

    def encoded(files: tuple[str, ...]) -> dict[str, bytes]:
        pictures = time_plots(plan, tuple(file for file in files if file != SNAPSHOTS))
        if SNAPSHOTS in files:
            pictures[SNAPSHOTS] = snapshots(plan)
        return {file: encode_png(rgb) for file, rgb in pictures.items()}

    def animated() -> tuple[str, bytes] | None:
        return encode_animation(plan, list(render_frames(plan, rows, stage))) if animate else None

    jobs = [forked.start(animated), forked.start(lambda: encoded(CHILD_PICTURES))]
    try:
        drawn = encoded(tuple(file for file in _pictures(plan) if file not in CHILD_PICTURES))
        clip, there = (job.result() for job in jobs)
    finally:
        for job in jobs:
            job.stop()
    drawn.update(there)
    images = {file: _write_png(plan.plan_dir / file, drawn[file]) for file in _pictures(plan)}
    written = [plan.plan_dir / name for name in images]
    if clip is not None:
        written.append(save_animation(plan, *clip))
    html_path = plan.plan_dir / REPORT_HTML
    atomic_write_bytes(html_path, render_report(plan, images, clip, viewer_html(plan)).encode("utf-8"))
    return written + [html_path]


def _pictures(plan: PlanFiles) -> tuple[str, ...]:
    """The pictures of ``plan``'s report: ``PICTURES``, and those of a floating base."""
    return (*PICTURES, *floating.base_figures(plan, None))


def rebuild_report(plan_dir: Path | str, animation: bool = True) -> list[Path]:
    """:func:`build_report` of the plan folder ``plan_dir``, whole or not at all: the report is built in a copy
    of the folder, which then takes the folder's place (:func:`hyperik.atomic.atomic_directory`), so that an
    error or an interrupt leaves the folder as it was.  Returns the paths written (in ``plan_dir``)."""
    plan_dir = Path(plan_dir)
    read_plan(plan_dir)  # every problem of the folder, named, before anything is copied
    with atomic_directory(plan_dir) as tmp:
        shutil.copytree(plan_dir, tmp, dirs_exist_ok=True)
        written = build_report(tmp, animation=animation)
    return [plan_dir / path.relative_to(tmp) for path in written]
