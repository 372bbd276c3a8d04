"""Clearance evaluations per second for the paper's 20-DOF arm (10 links of 0.15 m, radius 22.5 mm) against a
3 x 1 x 1-bay truss (bay 0.4 m, struts 10 mm, diagonals).  Run: ``python3 benchmarks/clearance_speed.py``."""

from __future__ import annotations

import time

import numpy as np

from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.environment import EnvironmentSpec, Pose, TrussSpec
from hyperik.kinematics.chain import Chain, forward_kinematics


def arm_points(chain: Chain, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, M+1, 3) axis polylines of random configurations (joints uniform in +/-45 deg), placed so that the
    arm starts at the truss's near end and reaches into it."""
    q = rng.uniform(-np.pi / 4, np.pi / 4, size=(n, chain.dof))
    return np.stack([forward_kinematics(chain, qi).p_base_points for qi in q])


def rate(fn, repeats: int) -> float:
    """Calls per second of ``fn()`` over ``repeats`` calls (after one warm-up call)."""
    fn()
    start = time.perf_counter()
    for _ in range(repeats):
        fn()
    return repeats / (time.perf_counter() - start)


def main() -> None:
    chain = Chain(dof=20, link_length_m=0.15)
    truss = TrussSpec(bay_size_m=0.4, bays=(3, 1, 1), strut_radius_m=0.01, diagonals=True,
                      pose=Pose(origin_m=(-0.2, -0.2, -0.2)))
    scene = CollisionScene(EnvironmentSpec(truss=truss), link_radius_m=0.0225)
    rng = np.random.default_rng(0)
    arms = arm_points(chain, 1000, rng)
    print(f"arm: {chain.n_ujoints} links of {chain.link_length_m} m, radius {scene.link_radius_m} m; "
          f"truss {truss.bays} bays of {truss.bay_size_m} m, {len(scene.names)} struts")
    clear = scene.clearance_batch(arms)
    print(f"sample of 1000 arms: {np.mean(clear < 0):.0%} in collision, median clearance {np.median(clear):.4f} m")

    k = iter(range(10**9))
    single = rate(lambda: scene.clearance(arms[next(k) % len(arms)]), 3000)
    k = iter(range(10**9))
    links = rate(lambda: scene.link_clearances(arms[next(k) % len(arms)]), 3000)
    print(f"clearance(points):        {single:9.0f} evaluations/s")
    print(f"link_clearances(points):  {links:9.0f} evaluations/s")
    for batch in (10, 100, 1000):
        group = arms[:batch]
        per_s = rate(lambda group=group: scene.clearance_batch(group), max(3, 2000 // batch)) * batch
        print(f"clearance_batch(B={batch:4d}): {per_s:9.0f} evaluations/s")


if __name__ == "__main__":
    main()
