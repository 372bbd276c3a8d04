"""The retreat out of the structure (hyperik.planning.retreat): the path starts at q_goal exactly, ends outside
the structure's box (or at q_outside), is clear at the margin on dense samples, keeps the joint limits and is
the same on every run."""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest

from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.environment import EnvironmentSpec, Pose, PrimitiveSpec
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.joint_angles import joint_angles_from_points
from hyperik.mission.load import load_mission
from hyperik.planning.motion_check import segment_samples
from hyperik.planning.retreat import (
    box_clearances_m,
    least_squares_with_inequalities,
    retreat_path,
)

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
CHECK_STEP_RAD = np.radians(0.25)

# Node 0 of the missions as the clearance search solves it (rad): the tool deep in the truss.
TRUSS_Q0 = np.array(
    [
        -0.284757147788662,
        0.6929418102457205,
        -1.4613930284389554,
        -0.01328555751757334,
        -0.6495691830466358,
        0.8434581999108753,
        -0.6753464253944891,
        0.42304557154226785,
        -0.30890782054504634,
        0.4706399829040625,
        0.21044572437116188,
        1.2819341276176732,
        -0.26934011197821894,
        0.4828471333126281,
        0.6316710789313684,
        1.0713533223217997,
        -0.289344492088529,
        0.40943948782966744,
        -0.008006056757144072,
        -0.32205860806284586,
    ]
)
THREAD_Q0 = np.array(
    [
        0.24438165214759042,
        0.6393875754165749,
        -1.3036571478876702,
        -0.29757600588000105,
        -0.6285438578236903,
        0.3642520018614871,
        1.469452432357645,
        0.9400019422852788,
        0.2942695322193915,
        -0.05992766765034855,
        -1.481694300749897,
        -0.45853865349725514,
        0.3551157123719443,
        0.12152125158246964,
        1.3033296419354208,
        -0.4322060312071811,
        0.05848628578776458,
        0.020496228982639773,
        -1.5200165827595955,
        -0.020417154626236403,
        -0.2456755364651432,
        1.395972161293051,
        -1.488735816034751,
        0.26055513908639133,
        -0.09318847190820036,
        1.3772133433210998,
        -1.4573096338882319,
        0.09219065667499976,
        -0.5527381148424176,
        0.14883955625563602,
        1.4465159291413403,
        0.6827809829178136,
        0.2888585411159015,
        -0.08119455288340664,
        -1.3514252546123484,
        -0.3936606310667452,
        0.05946701006177781,
        0.7141277020408026,
        0.0824997511109457,
        -0.11830766382960016,
    ]
)


def _setup(name: str) -> tuple[Chain, CollisionScene, float]:
    mission = load_mission(MISSIONS / name)
    scene = CollisionScene(mission.environment, mission.link_radius_m, mission.source_path.parent)
    return mission.chain, scene, mission.environment.clearance_margin_m


def stowed_coil(chain: Chain, first_deg: float = 75.0, turn_deg: float = 300.0) -> np.ndarray:
    """(n,) rad: the arm coiled in the x-z plane behind its base, the first link ``first_deg`` above the base
    x axis, the links turning ``turn_deg`` in all."""
    m = chain.n_ujoints
    phi = np.radians(first_deg) + np.radians(turn_deg) / (m - 1) * np.arange(m)
    steps = chain.link_length_m * np.column_stack([np.cos(phi), np.zeros(m), np.sin(phi)])
    q, ok = joint_angles_from_points(chain, np.vstack([np.zeros(3), np.cumsum(steps, axis=0)]))
    assert ok
    return q


def dense_clearance_m(chain: Chain, scene: CollisionScene, q_rad: np.ndarray) -> float:
    """The least clearance on samples of the piecewise-linear path through ``q_rad`` (K, n), no joint moving
    more than 0.25 deg between samples, measured here on its own."""
    samples = np.vstack([segment_samples(a, b, CHECK_STEP_RAD) for a, b in pairwise(q_rad)])
    assert np.max(np.abs(np.diff(samples, axis=0))) <= CHECK_STEP_RAD + 1e-12
    return float(scene.clearance_batch(forward_kinematics(chain, samples).p_base_points).min())


@pytest.fixture(scope="module")
def truss():
    chain, scene, margin = _setup("truss_20dof.yaml")
    return chain, scene, margin, retreat_path(chain, scene, TRUSS_Q0, margin)


def test_truss_retreat_starts_at_the_goal_and_ends_outside_clear(truss):
    chain, scene, margin, retreat = truss
    q = retreat.q_rad
    assert retreat.ends == "outside"
    assert np.array_equal(q[0], TRUSS_Q0)
    last = forward_kinematics(chain, q[-1]).p_base_points
    assert np.all(box_clearances_m(scene.bounds_m, last, scene.link_radius_m) >= margin)
    first = forward_kinematics(chain, q[0]).p_base_points
    assert np.any(box_clearances_m(scene.bounds_m, first, scene.link_radius_m) < 0.0)  # it was inside
    assert np.max(np.abs(q)) <= chain.joint_limit_rad
    clearance = dense_clearance_m(chain, scene, q)
    assert clearance >= margin
    assert retreat.clearance_m == pytest.approx(clearance)
    assert retreat.length_rad == pytest.approx(np.linalg.norm(np.diff(q, axis=0), axis=1).sum())


def test_truss_retreat_is_deterministic(truss):
    chain, scene, margin, retreat = truss
    again = retreat_path(chain, scene, TRUSS_Q0.copy(), margin)
    assert np.array_equal(again.q_rad, retreat.q_rad)


def test_thread_retreat_reaches_the_stowed_coil():
    chain, scene, margin = _setup("thread_40dof.yaml")
    coil = stowed_coil(chain)
    k_goal = forward_kinematics(chain, THREAD_Q0).k_base_tip
    retreat = retreat_path(chain, scene, THREAD_Q0, margin, k_goal=k_goal, q_outside=coil)
    q = retreat.q_rad
    assert retreat.ends == "line"
    assert np.array_equal(q[0], THREAD_Q0) and np.array_equal(q[-1], coil)
    assert np.max(np.abs(q)) <= chain.joint_limit_rad
    assert dense_clearance_m(chain, scene, q) >= margin
    # the arm passes outside the box on its way: some waypoint has every link out of it
    outside = [
        np.all(
            box_clearances_m(scene.bounds_m, forward_kinematics(chain, x).p_base_points, scene.link_radius_m)
            >= margin
        )
        for x in q
    ]
    assert any(outside)


def test_a_goal_already_outside_is_the_whole_path():
    chain = Chain(8, 0.1)
    q = np.full(8, 0.1)
    far = CollisionScene(
        EnvironmentSpec(
            primitives=(PrimitiveSpec(kind="box", size_m=(0.1, 0.1, 0.1), pose=Pose((0.0, 1.0, 0.0))),)
        ),
        0.01,
    )
    retreat = retreat_path(chain, far, q, 0.01)
    assert retreat.ends == "outside" and retreat.q_rad.shape == (1, 8)
    near = CollisionScene(EnvironmentSpec(primitives=(PrimitiveSpec(kind="sphere", radius_m=0.05),)), 0.01)
    with pytest.raises(InvalidInputError, match="clearance"):
        retreat_path(chain, near, q, 0.01)  # the sphere sits on the base


def test_bad_inputs_are_refused():
    chain, scene, margin = _setup("truss_20dof.yaml")
    with pytest.raises(InvalidInputError, match="k_goal"):
        retreat_path(chain, scene, TRUSS_Q0, margin, k_goal=np.array([1.0, 0.0, 0.0]))
    with pytest.raises(InvalidInputError, match="limit"):
        retreat_path(chain, scene, np.full(20, 2.0), margin)


def test_least_squares_with_inequalities_matches_the_known_answer():
    # |x - (2, 2)| least with x0 + x1 <= 2 and x0 >= 1.5: the answer (1.5, 0.5)
    A, b = np.eye(2), np.array([2.0, 2.0])
    C, d = np.array([[-1.0, -1.0], [1.0, 0.0]]), np.array([-2.0, 1.5])
    assert least_squares_with_inequalities(A, b, C, d) == pytest.approx([1.5, 0.5])
    # no constraint active: the plain least-squares answer
    assert least_squares_with_inequalities(A, b, C, np.array([-10.0, -10.0])) == pytest.approx([2.0, 2.0])
    # x0 >= 1 and x0 <= 0 together: none
    assert (
        least_squares_with_inequalities(A, b, np.array([[1.0, 0.0], [-1.0, 0.0]]), np.array([1.0, 0.0]))
        is None
    )


def test_scene_terms_and_bounds():
    chain, scene, _ = _setup("thread_40dof.yaml")
    points = forward_kinematics(chain, np.vstack([THREAD_Q0, np.zeros(40)])).p_base_points
    terms = scene.clearance_terms_batch(points)
    assert terms.shape == (2, 20 + len(scene.self_pairs(20)))
    assert terms.min(axis=1) == pytest.approx(scene.clearance_batch(points))
    assert scene.bounds_m == pytest.approx(np.array([[0.29, -0.21, -0.09], [1.51, 0.21, 0.33]]))
