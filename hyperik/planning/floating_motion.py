"""The free-floating base along a plan's trajectory: its motion along a timed trajectory, joined ones too
(:func:`trajectory_motion`), and along the plan's rows (:class:`FloatingMotion`, made by
:mod:`hyperik.planning.free_floating`) with what it adds to the plan's files: the base's pose and the tool's
inertial pose in ``trajectory.csv``, the drift, the momentum check and the inertial misses in ``summary.json``,
the nodes' targets in both frames in ``nodes.csv``."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hyperik.dynamics.base_motion import PathMotion, PathPieces, path_motion
from hyperik.dynamics.mass import Bodies
from hyperik.dynamics.poses import identity_pose
from hyperik.kinematics.chain import Chain
from hyperik.planning.trajectory import TimedTrajectory, path_parts
from hyperik.report.plan_files import (
    BASE_COLUMNS,
    BASE_TARGET_COLUMNS,
    INERTIAL_TARGET_COLUMNS,
    INERTIAL_TOOL_COLUMNS,
)

COLUMNS = BASE_COLUMNS + INERTIAL_TOOL_COLUMNS


def trajectory_motion(chain: Chain, bodies: Bodies, traj: TimedTrajectory, t_s: np.ndarray | None = None,
                      start: np.ndarray | None = None) -> PathMotion:
    """The base's motion along the timed trajectory ``traj`` from the pose ``start`` (7,) (default: the inertial
    origin) at its first row: its poses at the times ``t_s`` (default: the rows).  Each part of a joined
    trajectory (approach, mission, retreat) is integrated over its own path and starts where the part before it
    left the base (:func:`hyperik.dynamics.base_motion.path_motion`, steps halved until the poses settle)."""
    t = traj.t_s if t_s is None else np.asarray(t_s, dtype=float).reshape(-1)
    poses = np.empty((t.size, 7))
    pose = identity_pose() if start is None else np.asarray(start, dtype=float)
    attitude, position, change, steps = 0.0, float(np.linalg.norm(pose[:3])), 0.0, 0
    for spline, u, which in path_parts(traj, t):
        if spline is None:  # an arm at rest: the base stays
            poses[which] = pose
            continue
        part = path_motion(chain, bodies, PathPieces(spline.x, spline.c), u, pose)
        poses[which] = part.poses[1:-1]
        pose = part.poses[-1]
        attitude, position = max(attitude, part.max_attitude_rad), max(position, part.max_position_m)
        change, steps = max(change, part.halving_change), steps + part.steps
    return PathMotion(poses, attitude, position, change, steps)


@dataclass(frozen=True)
class FloatingMotion:
    """The free-floating base along a plan's K trajectory rows.

    ``targets_frame`` ``base`` or ``inertial``; ``poses`` (K, 7) the base frame in the inertial frame (position
    m, quaternion w x y z); ``p_tip`` (K, 3) m and ``k_tip`` (K, 3) the tool's inertial pose;
    ``max_attitude_rad`` and ``max_position_m`` the largest drift (over every integration step),
    ``halving_change`` how much the last halving of the integration steps changed the poses (m, rad),
    ``steps`` the steps; ``max_linear_momentum``, ``max_angular_momentum`` the largest norms of the total
    momentum on the rows (kg m/s, kg m^2/s), ``max_momentum_ratio`` the largest of them against the scale of
    the parts that cancel (sum of the bodies' momentum magnitudes); ``max_target_error_m``,
    ``max_target_error_rad`` the tool's largest miss of the mission's nodes in the frame of their targets;
    ``settle_rounds`` the rounds the inertial targets took; ``p_targets``, ``k_targets`` (W, 3) the inertial
    targets of the plan's W nodes (None where the targets are in the base frame)."""

    targets_frame: str
    poses: np.ndarray
    p_tip: np.ndarray
    k_tip: np.ndarray
    max_attitude_rad: float
    max_position_m: float
    halving_change: float
    steps: int
    max_linear_momentum: float
    max_angular_momentum: float
    max_momentum_ratio: float
    max_target_error_m: float
    max_target_error_rad: float
    settle_rounds: int = 0
    p_targets: np.ndarray | None = None
    k_targets: np.ndarray | None = None

    def summary_block(self, mission) -> dict:
        """The ``free_floating`` block of summary.json: the drift, the momentum check, the inertial misses."""
        mass = mission.mass
        return {"free_floating": {
            "targets_frame": self.targets_frame,
            "base_mass_kg": mass.base_mass_kg,
            "arm_mass_kg": mass.arm_mass_kg,
            "max_base_attitude_drift_deg": math.degrees(self.max_attitude_rad),
            "max_base_position_drift_m": self.max_position_m,
            "max_linear_momentum_kg_m_s": self.max_linear_momentum,
            "max_angular_momentum_kg_m2_s": self.max_angular_momentum,
            "max_momentum_ratio": self.max_momentum_ratio,
            "max_target_position_error_m": self.max_target_error_m,
            "max_target_direction_error_rad": self.max_target_error_rad,
            "settle_rounds": self.settle_rounds,
            "integration_steps": self.steps,
            "integration_halving_change": self.halving_change,
            "base_attitude_in_objective": bool(mission.optimize.enabled and mission.optimize.base_attitude),
        }}

    def trajectory_columns(self, rows: int) -> tuple[tuple[str, ...], np.ndarray]:
        """:data:`COLUMNS` and their values (K, 13) on the trajectory's rows: the base frame in the inertial
        frame (position m, quaternion w x y z), then the tool's point (m) and direction in the inertial
        frame."""
        return COLUMNS, np.column_stack([self.poses, self.p_tip, self.k_tip])

    def target_columns(self, nodes) -> tuple[tuple[str, ...], np.ndarray]:
        """The columns of the nodes' targets in nodes.csv and their values (W, c): the base-frame targets the
        IK solved (``target_base_*``) and, for inertial targets, the mission's own (``target_inertial_*``)."""
        base = np.array([np.r_[n.target.p_base_tip, n.target.k_base_tip] for n in nodes]).reshape(-1, 6)
        if self.p_targets is None:
            return BASE_TARGET_COLUMNS, base
        return BASE_TARGET_COLUMNS + INERTIAL_TARGET_COLUMNS, np.column_stack([base, self.p_targets, self.k_targets])
