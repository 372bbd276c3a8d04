"""The dense check of a timed mission path: the tool's deviation from its Cartesian path between the nodes,
the joint limits and the clearance on the rows and samples between them (no joint moving more than
:data:`hyperik.planning.motion_check.CHECK_STEP_RAD` between two); each bad segment, and why."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Self

import numpy as np

from hyperik.clearance.collision import ClearanceReport
from hyperik.kinematics.chain import forward_kinematics
from hyperik.planning.failure import CLEARANCE, DEVIATION, JOINT_LIMIT
from hyperik.planning.motion_check import CHECK_STEP_RAD
from hyperik.planning.nodes import NodeSolver
from hyperik.planning.path_geometry import distance_to_arc, distance_to_segment
from hyperik.planning.result import MISSION, NodePlan
from hyperik.planning.trajectory import TimedTrajectory, evaluate


class WorstClearance(str):
    """Where a plan's clearance is least, as text the files write
    (``t = 27.085 s (retreat): link 10 against truss strut 15: clearance 11.99 mm``), keeping its parts so
    that it can move onto a joined trajectory's clock (:meth:`later`)."""

    t_s: float
    phase: str
    what: str

    def __new__(cls, t_s: float, phase: str, what: str) -> Self:
        text = super().__new__(cls, f"t = {t_s:.3f} s ({phase}): {what}")
        text.t_s, text.phase, text.what = float(t_s), str(phase), str(what)
        return text

    def __reduce__(self):
        return (WorstClearance, (self.t_s, self.phase, self.what))

    def later(self, shift_s: float) -> WorstClearance:
        return WorstClearance(self.t_s + shift_s, self.phase, self.what)


@dataclass(frozen=True)
class BadSegment:
    """Why a segment of a timed path is bad: its ``kind`` (:mod:`hyperik.planning.failure`), what was
    ``measured`` against what is ``allowed`` (m, or rad for a joint angle), at ``t_s``; for a clearance what
    it meets (``near``), for a joint limit the joint (1-based)."""

    kind: str
    measured: float
    allowed: float
    t_s: float
    near: ClearanceReport | None = None
    joint: int | None = None

    def __str__(self) -> str:
        if self.kind == DEVIATION:
            return f"the tool leaves its path by {1e3 * self.measured:.2f} mm > {1e3 * self.allowed:.2f} mm"
        if self.kind == JOINT_LIMIT:
            return (f"joint {self.joint} overshoots its limit between the nodes "
                    f"({np.degrees(self.measured):.3f} deg at t = {self.t_s:.3f} s)")
        return (f"clearance {1e3 * self.measured:.2f} mm < margin {1e3 * self.allowed:.2f} mm at "
                f"t = {self.t_s:.3f} s ({self.near})")


@dataclass(frozen=True)
class PathCheck:
    """The check of a timed path with K rows: the tool's pose ``p_tip``, ``k_tip`` (K, 3) and the clearance
    (K,) on the rows, the largest deviation, the least clearance (``worst``: where), the bad segments."""

    p_tip: np.ndarray
    k_tip: np.ndarray
    clearance_rows: np.ndarray
    max_deviation_m: float
    min_clearance_m: float
    worst: WorstClearance | None
    bad_segments: dict[int, BadSegment]


def check_path(solver: NodeSolver, nodes: list[NodePlan], traj: TimedTrajectory) -> PathCheck:
    """Forward kinematics, deviation, joint limits and clearance on the rows and between them."""
    chain = solver.chain
    # the rows, the midpoints between them, and a grid no joint moves more than CHECK_STEP_RAD across
    t_mid = 0.5 * (traj.t_s[1:] + traj.t_s[:-1])
    step_s = CHECK_STEP_RAD / solver.mission.max_joint_velocity_rad_s
    t_grid = np.arange(traj.t_s[0], traj.t_s[-1], step_s)[1:]
    t_mid = np.unique(np.concatenate([t_mid, t_grid]))
    t_mid = t_mid[~np.isin(t_mid, traj.t_s)]
    t_all = np.concatenate([traj.t_s, t_mid])
    order = np.argsort(t_all, kind="stable")
    rows = np.argsort(order, kind="stable")[: traj.t_s.size]  # where each row is among the samples
    t_all = t_all[order]
    q_all = np.concatenate([traj.q_rad, evaluate(traj, t_mid)[0]])[order]
    arms = forward_kinematics(chain, q_all)
    p_all, pts_all = arms.p_base_tip, arms.p_base_points
    node_t = traj.t_s[traj.node_rows]
    seg = np.clip(np.searchsorted(node_t, t_all, side="right") - 1, 0, len(nodes) - 2)
    bad: dict[int, BadSegment] = {}
    ends = np.array([n.target.p_base_tip for n in nodes])
    pts_all, p_all, ends = solver.base.samples_in_environment(traj, nodes, t_all, pts_all, p_all, ends)
    # Deviation of the tool from the Cartesian path between nodes.
    dev = np.zeros(t_all.size)
    for i in range(len(nodes) - 1):
        sel, a, b = seg == i, ends[i], ends[i + 1]
        dev[sel] = (distance_to_segment(p_all[sel], a, b) if solver.circle is None
                    else distance_to_arc(p_all[sel], solver.circle, a, b))
    limit_dev = solver.mission.max_path_deviation_m
    if limit_dev is not None:
        for i in np.unique(seg[dev > limit_dev]):
            k = int(np.argmax(np.where(seg == i, dev, -np.inf)))
            bad[int(i)] = BadSegment(DEVIATION, float(dev[k]), limit_dev, float(t_all[k]))
    # Joint limits between the nodes (the spline can overshoot).
    angle = np.abs(q_all)
    over = np.max(angle, axis=1) > chain.joint_limit_rad + 1e-12
    for i in np.unique(seg[over]):
        k, j = np.unravel_index(np.argmax(np.where((seg == i)[:, None], angle, -np.inf)), angle.shape)
        bad.setdefault(int(i), BadSegment(JOINT_LIMIT, float(angle[k, j]), chain.joint_limit_rad,
                                          float(t_all[k]), joint=int(j) + 1))
    clearance_rows = np.full(traj.t_s.size, np.inf)
    min_clear = float("inf")
    worst = None
    if solver.scene is not None:
        clear_all = solver.scene.clearance_batch(pts_all)
        clearance_rows = clear_all[rows]
        j = int(np.argmin(clear_all))
        min_clear = float(clear_all[j])
        worst = WorstClearance(t_all[j], MISSION, str(solver.scene.worst(pts_all[j])))
        low = clear_all < solver.margin_m
        for i in np.unique(seg[low]):
            k = int(np.argmin(np.where(seg == i, clear_all, np.inf)))
            bad.setdefault(int(i), BadSegment(CLEARANCE, float(clear_all[k]), solver.margin_m,
                                              float(t_all[k]), near=solver.scene.worst(pts_all[k])))
    return PathCheck(arms.p_base_tip[rows], arms.k_base_tip[rows], clearance_rows, float(dev.max(initial=0.0)),
                     min_clear, worst, bad)
