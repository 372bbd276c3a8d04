"""The free-floating base along a plan: its motion along a timed trajectory (:func:`trajectory_motion`) and
what it adds to the plan's files (:class:`FloatingMotion`): its pose and the tool's inertial pose in
``trajectory.csv``, the drift, the momentum check and the inertial misses in ``summary.json``, the targets in
both frames in ``nodes.csv``."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hyperik.dynamics.base_motion import PathMotion, PathPieces, path_motion
from hyperik.dynamics.mass import Bodies
from hyperik.dynamics.poses import identity_pose
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain
from hyperik.planning.base import BaseMotion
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
    """The base's motion along ``traj`` from ``start`` (7,) (default: the origin), its poses at ``t_s``
    (default: the rows); each part of a joined trajectory integrated over its own path."""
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
class NodeTargets:
    """The inertial targets of a plan's W nodes: points ``p_tip`` (W, 3) m and directions ``k_tip`` (W, 3)."""

    p_tip: np.ndarray
    k_tip: np.ndarray

    def __post_init__(self) -> None:
        if self.p_tip.ndim != 2 or self.p_tip.shape[1] != 3 or self.k_tip.shape != self.p_tip.shape:
            raise InvalidInputError(f"node targets: expected (W, 3) and (W, 3), got {self.p_tip.shape}, "
                                    f"{self.k_tip.shape}")


def _target_columns(nodes, targets: NodeTargets | None) -> tuple[tuple[str, ...], np.ndarray]:
    """The nodes.csv columns of the targets: base-frame (``target_base_*``), inertial where given."""
    base = np.array([np.r_[n.target.p_base_tip, n.target.k_base_tip] for n in nodes]).reshape(-1, 6)
    if targets is None:
        return BASE_TARGET_COLUMNS, base
    return BASE_TARGET_COLUMNS + INERTIAL_TARGET_COLUMNS, np.column_stack([base, targets.p_tip, targets.k_tip])


@dataclass(frozen=True)
class MomentumCheck:
    """The largest total momentum (kg m/s, kg m^2/s), and either against the parts' magnitudes that cancel."""

    max_linear: float
    max_angular: float
    max_ratio: float


@dataclass(frozen=True)
class FloatingTargets(BaseMotion):
    """A free-floating base whose plan failed before its motion was known: the nodes' targets."""

    targets_frame: str
    targets: NodeTargets | None = None

    def summary_block(self, mission) -> dict:
        return {"free_floating": _masses(self.targets_frame, mission)}

    def target_columns(self, nodes) -> tuple[tuple[str, ...], np.ndarray]:
        return _target_columns(nodes, self.targets)


@dataclass(frozen=True)
class FloatingMotion(BaseMotion):
    """The free-floating base along a plan's K trajectory rows: ``motion`` its poses (K, 7) in the inertial
    frame (position m, quaternion w x y z) and drift (:class:`hyperik.dynamics.base_motion.PathMotion`);
    ``p_tip``, ``k_tip`` (K, 3) the tool's inertial pose; ``target_error`` the tool's largest miss (m, rad) of
    the mission's nodes in their targets' frame; ``targets`` the nodes' inertial targets (None for base-frame
    targets); ``phase_turns_rad`` each phase's largest turn of the base from its start (rad)."""

    targets_frame: str
    motion: PathMotion
    p_tip: np.ndarray
    k_tip: np.ndarray
    momentum: MomentumCheck
    target_error: tuple[float, float]
    settle_rounds: int = 0
    targets: NodeTargets | None = None
    phase_turns_rad: tuple[tuple[str, float], ...] = ()

    @property
    def poses(self) -> np.ndarray:
        return self.motion.poses

    @property
    def max_attitude_rad(self) -> float:
        return self.motion.max_attitude_rad

    @property
    def max_position_m(self) -> float:
        return self.motion.max_position_m

    @property
    def max_target_error_m(self) -> float:
        return self.target_error[0]

    @property
    def max_target_error_rad(self) -> float:
        return self.target_error[1]

    def summary_block(self, mission) -> dict:
        return {"free_floating": _masses(self.targets_frame, mission) | {
            "max_base_attitude_drift_deg": math.degrees(self.max_attitude_rad),
            "max_base_position_drift_m": self.max_position_m,
            "max_base_turn_by_phase_deg": {name: math.degrees(turn) for name, turn in self.phase_turns_rad},
            "max_linear_momentum_kg_m_s": self.momentum.max_linear,
            "max_angular_momentum_kg_m2_s": self.momentum.max_angular,
            "max_momentum_ratio": self.momentum.max_ratio,
            "max_target_position_error_m": self.target_error[0],
            "max_target_direction_error_rad": self.target_error[1],
            "settle_rounds": self.settle_rounds,
            "integration_steps": self.motion.steps,
            "integration_halving_change": self.motion.halving_change,
            "base_attitude_in_objective": bool(mission.optimize.enabled and mission.optimize.base_attitude),
        }}

    def trajectory_columns(self, rows: int) -> tuple[tuple[str, ...], np.ndarray]:
        return COLUMNS, np.column_stack([self.poses, self.p_tip, self.k_tip])

    def target_columns(self, nodes) -> tuple[tuple[str, ...], np.ndarray]:
        return _target_columns(nodes, self.targets)


def _masses(targets_frame: str, mission) -> dict:
    return {"targets_frame": targets_frame, "base_mass_kg": mission.mass.base_mass_kg,
            "arm_mass_kg": mission.mass.arm_mass_kg}


def phase_turns_rad(poses: np.ndarray, phases: tuple[str, ...], row_phase: np.ndarray) -> tuple[tuple[str, float], ...]:
    """Each of ``phases`` with rows (``row_phase`` (K,)): the largest turn (rad) of ``poses`` on them."""
    out = []
    for i, name in enumerate(phases):
        rows = np.flatnonzero(row_phase == i)
        if rows.size:
            quats, first = poses[rows, 3:], poses[rows[0], 3:]
            sign = np.where(quats @ first < 0, -1.0, 1.0)[:, None]  # q and -q are one attitude
            gap = np.linalg.norm(quats - sign * first, axis=1)
            out.append((name, float(np.max(4.0 * np.arcsin(np.minimum(gap / 2.0, 1.0))))))
    return tuple(out)
