import numpy as np
import pytest

from hyperik.kinematics.chain import Chain, forward_kinematics

# Table 2 of the paper: six nodes of the 12-DOF circle mission, degrees.
PAPER_TABLE2_DEG = np.array(
    [
        [83.54, 47.14, 17.40, -49.27, -19.00, -15.97, -72.16, 24.53, 52.14, -11.43, 71.36, 29.40],
        [79.76, 44.78, 17.23, -44.57, -23.08, -15.23, -71.78, 26.78, 51.75, -10.49, 71.48, 28.58],
        [72.10, 40.58, 18.44, -35.33, -32.40, -13.12, -71.43, 28.86, 51.05, -9.44, 71.65, 27.61],
        [66.82, 37.70, 23.44, -32.23, -38.05, -9.99, -72.04, 25.07, 50.99, -10.58, 71.50, 28.51],
        [65.83, 35.96, 33.36, -36.62, -36.71, -7.32, -73.20, 15.46, 51.61, -13.71, 70.98, 31.13],
        [66.16, 35.34, 39.39, -39.17, -35.27, -6.20, -73.60, 9.57, 51.97, -15.54, 70.67, 32.60],
    ]
)

# Section 5.2: the four nodes of the 20-DOF truss inspection (m, unit directions).
PAPER_TRUSS_NODES = [
    ((0.75, 0.20, 0.10), (0.0, 1 / np.sqrt(2), 1 / np.sqrt(2))),
    ((0.70, 0.15, 0.10), (0.0, 1.0, 0.0)),
    ((0.65, 0.25, 0.10), (0.0, 1.0, 0.0)),
    ((0.65, 0.35, 0.10), (0.0, 1.0, 0.0)),
]


def random_reachable_targets(chain: Chain, count: int, seed: int, half_range_deg: float = 45.0):
    """(count, 3) end points and (count, 3) directions: forward kinematics of uniform random joints."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.radians(half_range_deg), np.radians(half_range_deg), (count, chain.dof))
    pose = forward_kinematics(chain, q)
    return pose.p_base_tip, pose.k_base_tip


@pytest.fixture
def chain20() -> Chain:
    return Chain(20, 0.15)
