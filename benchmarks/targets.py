"""Benchmark chains and reachable targets, shared by every benchmark script.

A benchmark arm has n = 2M joints and is ``ARM_LENGTH_M`` long whatever n is (L = 1.5 m / M).  Its targets
are the forward kinematics of joint vectors drawn uniformly in +/- ``SPREAD_RAD`` with a fixed seed, so every
target is reachable inside the joint limits and every run sees the same targets.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics

ARM_LENGTH_M = 1.5
SPREAD_RAD = np.radians(45.0)
DEFAULT_SEED = 20170601


def bench_chain(dof: int, arm_length_m: float = ARM_LENGTH_M) -> Chain:
    """The n-DOF PY-YP chain of total length ``arm_length_m`` (m): link length L = arm_length_m / (n/2)."""
    return Chain(dof, arm_length_m / (dof // 2))


@dataclass(frozen=True)
class TargetSet:
    """K targets for one chain.

    ``q_rad`` (K, n): the joint vectors that generated them (rad); ``T_base_tip`` (K, 4, 4): the end frame of
    each, metres.  The end point is its origin, the end direction its x-axis.
    """

    chain: Chain
    q_rad: np.ndarray
    T_base_tip: np.ndarray

    def __post_init__(self) -> None:
        k = self.q_rad.shape[0]
        if self.q_rad.shape != (k, self.chain.dof):
            raise InvalidInputError(f"q_rad: expected shape (K, {self.chain.dof}), got {self.q_rad.shape}")
        if self.T_base_tip.shape != (k, 4, 4):
            raise InvalidInputError(f"T_base_tip: expected shape ({k}, 4, 4), got {self.T_base_tip.shape}")

    def __len__(self) -> int:
        return self.q_rad.shape[0]

    @property
    def p_base_tip(self) -> np.ndarray:
        """(K, 3) end points, metres."""
        return self.T_base_tip[:, :3, 3]

    @property
    def k_base_tip(self) -> np.ndarray:
        """(K, 3) unit end directions."""
        return self.T_base_tip[:, :3, 0]


def random_targets(
    chain: Chain, count: int, seed: int = DEFAULT_SEED, spread_rad: float = SPREAD_RAD
) -> TargetSet:
    """``count`` targets from joint vectors uniform in +/- ``spread_rad`` (rad), drawn with ``seed``.

    The generator is seeded with (seed, n), so each size has its own fixed targets.
    """
    if count < 1:
        raise InvalidInputError(f"count: must be at least 1, got {count}")
    if not 0 < spread_rad <= chain.joint_limit_rad:
        raise InvalidInputError(f"spread_rad: must lie in (0, joint limit], got {spread_rad}")
    rng = np.random.default_rng([seed, chain.dof])
    q = rng.uniform(-spread_rad, spread_rad, size=(count, chain.dof))
    pose = forward_kinematics(chain, q)
    return TargetSet(chain=chain, q_rad=q, T_base_tip=pose.T_base_frame[:, -1].copy())
