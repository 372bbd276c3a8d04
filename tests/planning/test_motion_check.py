"""The motion check (hyperik.planning.motion_check and its kernel): the certificate's bound on how fast each
clearance term changes, motions certified throughout that are clear on samples far finer than the check's,
motions through an obstacle never certified, and answers equal to the plain dense check, sample for sample."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.environment import EnvironmentSpec, MeshSpec, Pose, PrimitiveSpec
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.mission import load_mission
from hyperik.planning.motion_check import (
    CHECK_STEP_RAD,
    MotionChecker,
    certificate_rates,
    path_samples,
    segment_samples,
)

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
MARGIN = 0.01


def clutter_checker(radius_m: float = 0.02) -> MotionChecker:
    """A 12-DOF arm (0.1 m links) among a plate, a ball and a post: every kind of primitive."""
    plate = PrimitiveSpec("box", size_m=(0.3, 0.02, 0.3), pose=Pose(origin_m=(0.35, 0.2, 0.1), rpy_rad=(0.2, 0, 0.3)))
    ball = PrimitiveSpec("sphere", radius_m=0.08, pose=Pose(origin_m=(0.3, -0.2, 0.25)))
    post = PrimitiveSpec("cylinder", radius_m=0.03, length_m=0.6,
                         pose=Pose(origin_m=(0.45, 0.0, 0.0), rpy_rad=(0.3, 0.1, 0.0)))
    env = EnvironmentSpec(primitives=(plate, ball, post), clearance_margin_m=MARGIN)
    return MotionChecker(Chain(12, 0.1), CollisionScene(env, radius_m), MARGIN)


def truss_checker() -> MotionChecker:
    mission = load_mission(MISSIONS / "truss_20dof.yaml")
    scene = CollisionScene(mission.environment, mission.link_radius_m, MISSIONS)
    return MotionChecker(mission.chain, scene, mission.environment.clearance_margin_m)


def mesh_checker(tmp_path: Path, closed: bool = True) -> MotionChecker:
    """A 12-DOF arm before a closed box mesh (or the same box with its top missing: open)."""
    box = trimesh.creation.box(extents=(0.2, 0.3, 0.3))
    box.apply_translation((0.45, 0.0, 0.1))
    if not closed:
        box.update_faces(box.face_normals[:, 2] < 0.9)
    box.export(tmp_path / "box.stl")
    env = EnvironmentSpec(meshes=(MeshSpec(path=Path("box.stl")),), clearance_margin_m=MARGIN)
    return MotionChecker(Chain(12, 0.1), CollisionScene(env, 0.02, tmp_path), MARGIN)


def dense_first_blocked(checker: MotionChecker, waypoints: np.ndarray):
    """The plain dense check: every sample measured, the first not clear (segment, joints), or None."""
    q, segment = path_samples(waypoints)
    inside = np.max(np.abs(q), axis=1) <= checker.chain.joint_limit_rad + 1e-12
    ok = inside & (checker.clearance(q) >= checker.margin_m)
    if ok.all():
        return None
    k = int(np.argmin(ok))
    return int(segment[k]), q[k]


def random_path(rng: np.random.Generator, n: int, pieces: int) -> np.ndarray:
    """Waypoints (pieces + 1, n) rad of a random path: a random start, then random steps (0.3 rad, then
    0.2 rad each joint), inside the joint limits but for rounding."""
    w = [rng.uniform(-0.8, 0.8, n)]
    for k in range(pieces):
        w.append(np.clip(w[-1] + rng.normal(scale=0.3 if k == 0 else 0.2, size=n), -1.6, 1.6))
    return np.array(w)


def random_motions(checker: MotionChecker, count: int, seed: int, spread_rad: float = 0.25):
    """Pairs of clear configurations near the obstacles (the first of each pair clear, the second a random step
    away, clear too)."""
    rng = np.random.default_rng(seed)
    n = checker.chain.dof
    q_a, q_b = [], []
    while len(q_a) < count:
        a = rng.uniform(-0.7, 0.7, n)
        b = np.clip(a + rng.normal(scale=spread_rad, size=n), -1.5, 1.5)
        if checker.clear(np.array([a, b])).all():
            q_a.append(a)
            q_b.append(b)
    return np.array(q_a), np.array(q_b)


# ------------------------------------------------------------------------------------------------------------
# the certificate


@pytest.mark.parametrize("make", [clutter_checker, truss_checker])
def test_no_term_changes_faster_than_its_rates_allow(make):
    # the bound behind the certificate: |c_t(q + dq) - c_t(q)| <= rates_t . |dq| for every term that is apart
    checker = make()
    chain, scene = checker.chain, checker.scene
    rates = certificate_rates(chain, scene.link_radius_m, scene.self_pairs(chain.n_ujoints))
    rng = np.random.default_rng(2)
    q = rng.uniform(-1.0, 1.0, (300, chain.dof))
    dq = rng.normal(size=q.shape) * 10.0 ** rng.uniform(-3, -0.5, (len(q), 1))
    dq[::3, : chain.dof // 2] = 0.0  # some steps of the outer joints only
    terms = scene.clearance_terms_batch(forward_kinematics(chain, np.vstack([q, q + dq])).p_base_points)
    before, after = terms[: len(q)], terms[len(q) :]
    bound = np.abs(dq) @ rates.T
    apart = before > 0.0
    assert np.all((np.abs(after - before) <= bound + 1e-9)[apart])
    # and the bound is not loose beyond reason: for some term it is within a factor 10 of the change
    assert np.any((np.abs(after - before) > 0.1 * bound)[apart])


def test_the_rates_of_a_pair_count_only_the_joints_between_its_links():
    chain = Chain(8, 0.1)  # 4 U-joints, links 0..3
    pairs = np.array([[0, 2], [1, 3], [0, 3]])
    rates = certificate_rates(chain, 0.02, pairs)
    assert rates.shape == (4 + 3, 8)
    # link 0 moves with U-joint 0 only, by its length and radius
    assert np.allclose(rates[0], [0.12, 0.12, 0, 0, 0, 0, 0, 0])
    # link 3 by every joint, farther from the base joints
    assert np.allclose(rates[3], [0.42, 0.42, 0.32, 0.32, 0.22, 0.22, 0.12, 0.12])
    # links 0 and 2 move apart only through U-joints 1 and 2
    assert np.allclose(rates[4], [0, 0, 0.22, 0.22, 0.12, 0.12, 0, 0])
    assert np.allclose(rates[6], [0, 0, 0.32, 0.32, 0.22, 0.22, 0.12, 0.12])


@pytest.mark.parametrize("make", [clutter_checker, truss_checker])
def test_motions_certified_throughout_have_no_fine_sample_below_the_margin(make):
    checker = make()
    q_a, q_b = random_motions(checker, 60, seed=4)
    clear, throughout = checker.motions_checked(q_a, q_b)
    assert np.all(clear[throughout])
    assert throughout.sum() >= 10  # enough of them to say something
    for a, b in zip(q_a[throughout], q_b[throughout]):
        fine = segment_samples(a, b, CHECK_STEP_RAD / 20.0)  # 20 times the check's density
        assert checker.clearance(fine).min() >= checker.margin_m


def test_a_motion_through_an_obstacle_is_never_certified():
    checker = clutter_checker()
    rng = np.random.default_rng(6)
    n = checker.chain.dof
    found = 0
    while found < 20:
        a, b = rng.uniform(-0.9, 0.9, (2, n))
        if not checker.clear(np.array([a, b])).all():
            continue
        fine = segment_samples(a, b, CHECK_STEP_RAD / 10.0)
        if checker.clearance(fine).min() >= checker.margin_m:
            continue  # clear throughout: not this test's case
        found += 1
        for step in (CHECK_STEP_RAD, 0.1, 10.0):  # the dense check, coarse samples, no sample between the ends
            clear, throughout = checker.motions_checked(a, b, step)
            assert not throughout[0]
            if step == CHECK_STEP_RAD and clear[0]:
                # clear on its dense samples, yet it dips below the margin between two: never certified
                assert checker.clearance(segment_samples(a, b)).min() >= checker.margin_m


def test_a_motion_far_from_everything_costs_its_ends():
    checker = clutter_checker()
    q_a = np.zeros(12)
    q_a[1] = -np.pi / 2 + 0.1  # the arm straight up, the obstacles in front
    q_b = q_a.copy()
    q_b[0] = 0.6  # turned about the base's vertical axis
    before = checker.checks
    clear, throughout = checker.motions_checked(q_a, q_b)
    assert clear[0] and throughout[0]
    assert len(segment_samples(q_a, q_b)) > 100 and checker.checks - before <= 3


# ------------------------------------------------------------------------------------------------------------
# the answers are the dense check's


@pytest.mark.parametrize("make", [clutter_checker, truss_checker])
def test_first_blocked_is_the_dense_checks_sample_for_sample(make):
    checker = make()
    rng = np.random.default_rng(8)
    n = checker.chain.dof
    blocked = 0
    for k in range(80):
        w = random_path(rng, n, 1 + k % 2)
        found, dense = checker.first_blocked(w), dense_first_blocked(checker, w)
        assert (found is None) == (dense is None)
        if found is not None:
            blocked += 1
            assert found.segment == dense[0] and np.array_equal(found.q_rad, dense[1])
            assert checker.path_clear(w) is False
        else:
            assert checker.path_clear(w) is True
    assert 10 <= blocked <= 75  # both kinds of answers were tried


def test_configurations_clear_as_their_clearance_and_limits_say():
    checker = clutter_checker()
    rng = np.random.default_rng(9)
    q = rng.uniform(-1.8, 1.8, (400, 12))
    expected = (np.max(np.abs(q), axis=1) <= checker.chain.joint_limit_rad) & (checker.clearance(q) >= MARGIN)
    assert np.array_equal(checker.clear(q), expected)
    assert 20 <= expected.sum() <= 380


def test_a_closed_mesh_is_certified_an_open_one_is_sampled(tmp_path):
    (tmp_path / "closed").mkdir()
    (tmp_path / "open").mkdir()
    closed = mesh_checker(tmp_path / "closed")
    opened = mesh_checker(tmp_path / "open", closed=False)
    assert closed.scene.meshes[0].closed and not opened.scene.meshes[0].closed
    assert closed.scene.lipschitz_tolerance_m == pytest.approx(1e-5 + 1e-9)
    assert opened.scene.lipschitz_tolerance_m is None
    q_a = np.zeros(12)
    q_a[1] = -np.pi / 2 + 0.1
    q_b = q_a.copy()
    q_b[0] = 0.6
    samples = len(segment_samples(q_a, q_b))
    for checker, measured in ((closed, (2, 3)), (opened, (samples, samples))):
        before = checker.checks
        clear, throughout = checker.motions_checked(q_a, q_b)
        assert clear[0] and throughout[0] == (checker is closed)
        # every dense sample measured where no certificate holds
        assert measured[0] <= checker.checks - before <= measured[1]
    # the answers agree with the plain dense check on both
    q_a, q_b = random_motions(closed, 20, seed=10)
    for checker in (closed, opened):
        for a, b in zip(q_a, q_b):
            found, dense = checker.first_blocked(np.array([a, b])), dense_first_blocked(checker, np.array([a, b]))
            assert (found is None) == (dense is None)
            if found is not None:
                assert np.array_equal(found.q_rad, dense[1])


@pytest.mark.parametrize("make", [clutter_checker, truss_checker])
def test_the_least_clearance_on_samples_is_that_of_measuring_every_one(make):
    checker = make()
    rng = np.random.default_rng(12)
    n = checker.chain.dof
    fewer = 0
    for _ in range(30):
        w = random_path(rng, n, 1)
        q = path_samples(w)[0]
        before = checker.checks
        least, where = checker.least_clearance_on(q)
        measured = checker.checks - before
        dense = checker.clearance(q)
        if dense.min() < -checker.scene.link_radius_m:
            continue  # deep inside a cylinder its depth is fcl's, the kernel's ranking may differ (see the module)
        assert least == dense.min() and where == int(np.argmin(dense))
        assert checker.least_clearance_m(w) == least
        fewer += measured < len(q)
    assert fewer >= 5  # the certificate spared samples


def test_a_sampled_scenes_motion_is_clear_as_all_its_samples_say_and_a_blocked_one_stops_early():
    """A scene with no compiled model (the obstacles seen from a drifting base) is checked sample by sample: a
    motion is clear as every one of its dense samples says; its coarse samples are measured first, so a motion
    into an obstacle is refused on a few of them."""
    from hyperik.planning.floating_scene import DriftingScene

    fixed = clutter_checker()
    chain = fixed.chain
    reference = np.array([np.zeros(chain.dof), np.full(chain.dof, 0.3)])
    poses = np.array([[0, 0, 0, 1, 0, 0, 0], [0.01, 0, 0, np.cos(0.02), 0, 0, np.sin(0.02)]])
    scene = DriftingScene(fixed.scene, forward_kinematics(chain, reference).p_base_points, poses)
    checker = MotionChecker(chain, scene, MARGIN)
    assert checker.sampled
    rng = np.random.default_rng(5)
    outcomes, spared = set(), 0
    for _ in range(40):
        a = rng.uniform(-0.7, 0.7, chain.dof)
        b = np.clip(a + rng.normal(scale=0.4, size=chain.dof), -1.5, 1.5)
        samples = segment_samples(a, b)
        every = bool(checker.clear(samples).all())
        before = checker.checks
        assert bool(checker.motions_clear(a, b)[0]) == every
        measured = checker.checks - before
        assert checker.motion_clear(a, b) == every
        if every:
            assert measured == len(samples)
        else:
            spared += measured < len(samples)
        outcomes.add(every)
    assert outcomes == {True, False} and spared >= 5


@pytest.mark.parametrize("make", [clutter_checker, truss_checker])
def test_the_edge_test_reads_its_buffers_when_called_and_answers_as_motion_clear(make):
    """The sampling planner's edge test (its kernel's dispatch resolved once for its two buffers) gives each
    motion written into the buffers the answer and the count of :meth:`MotionChecker.motion_clear`."""
    checker = make()
    a, b = np.empty(checker.chain.dof), np.empty(checker.chain.dof)
    test = checker.edge_test(a, b)
    rng = np.random.default_rng(8)
    answers = set()
    for _ in range(30):
        a[:], b[:] = random_path(rng, checker.chain.dof, 1)
        before = checker.checks
        got = test()
        counted = checker.checks - before
        assert got == checker.motion_clear(a.copy(), b.copy())
        assert counted == checker.checks - before - counted
        answers.add(got)
    assert answers == {True, False}
