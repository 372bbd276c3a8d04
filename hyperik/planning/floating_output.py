"""What a plan on a free-floating base adds to its files: the base's pose and the tool's inertial pose in
``trajectory.csv``, the drift, the momentum check and the inertial misses in ``summary.json``."""

from __future__ import annotations

import math

import numpy as np

from hyperik.planning.free_floating import FloatingMotion
from hyperik.report.plan_files import BASE_COLUMNS, INERTIAL_TOOL_COLUMNS

COLUMNS = BASE_COLUMNS + INERTIAL_TOOL_COLUMNS


def trajectory_columns(motion: FloatingMotion) -> np.ndarray:
    """(K, 13) the values of :data:`COLUMNS` on the trajectory's rows: the base frame in the inertial frame
    (position m, quaternion w x y z), then the tool's point (m) and direction in the inertial frame."""
    return np.column_stack([motion.poses, motion.p_tip, motion.k_tip])


def summary_block(motion: FloatingMotion, mission) -> dict:
    """The ``free_floating`` block of summary.json."""
    mass = mission.mass
    return {
        "targets_frame": motion.targets_frame,
        "base_mass_kg": mass.base_mass_kg,
        "arm_mass_kg": mass.arm_mass_kg,
        "max_base_attitude_drift_deg": math.degrees(motion.max_attitude_rad),
        "max_base_position_drift_m": motion.max_position_m,
        "max_linear_momentum_kg_m_s": motion.max_linear_momentum,
        "max_angular_momentum_kg_m2_s": motion.max_angular_momentum,
        "max_momentum_ratio": motion.max_momentum_ratio,
        "max_target_position_error_m": motion.max_target_error_m,
        "max_target_direction_error_rad": motion.max_target_error_rad,
        "settle_rounds": motion.settle_rounds,
        "integration_steps": motion.steps,
        "integration_halving_change": motion.halving_change,
        "base_attitude_in_objective": bool(mission.optimize.enabled and mission.optimize.base_attitude),
    }
