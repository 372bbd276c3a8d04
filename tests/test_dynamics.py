"""The momentum model of a free-floating base against pinocchio (an independent rigid-body library), and the
integration of the base's pose."""

import numpy as np
import pytest

from hyperik.dynamics.base_motion import PathPieces, path_motion, pose_change, straight_path
from hyperik.dynamics.mass import MassModel, cylinder_inertia
from hyperik.dynamics.momentum import base_twist, system_momentum
from hyperik.dynamics.poses import (
    attitude_angle_rad,
    identity_pose,
    pose_matrix,
    rotation_vectors_rad,
    to_base,
    to_inertial,
)
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain

pytest.importorskip("pinocchio", reason="pinocchio (pin, a test dependency) is the independent check")
from pinocchio_model import configuration, free_flyer_model, pin, zero_momentum_twist

SERVICER = {"base_mass_kg": 400.0, "base_inertia_kgm2": [96.0, 113.3, 113.3], "base_com_m": [-0.7, 0.05, -0.02]}


def masses(chain, radius, link_mass_kg=3.0, payload_kg=2.0, inertia=None, **base):
    b = dict(SERVICER, **base)
    return MassModel.of(chain.n_ujoints, chain.link_length_m, radius, b["base_mass_kg"], b["base_inertia_kgm2"],
                        b["base_com_m"], link_mass_kg, inertia, payload_kg)


def test_cylinder_inertia_is_pinocchios():
    turned = pin.Inertia.FromCylinder(3.0, 0.0225, 0.15).se3Action(pin.SE3(pin.utils.rotate("y", np.pi / 2),
                                                                            np.zeros(3)))
    np.testing.assert_allclose(cylinder_inertia(3.0, 0.0225, 0.15), turned.inertia, rtol=0, atol=1e-15)


@pytest.mark.parametrize("dof, per_link, payload, full", [(20, False, 2.0, False), (12, True, 0.0, True),
                                                          (40, True, 5.0, False)])
def test_base_twist_is_pinocchios(dof, per_link, payload, full):
    chain = Chain(dof, 1.5 / (dof // 2))
    radius = 0.15 * chain.link_length_m
    rng = np.random.default_rng(dof)
    links = rng.uniform(1.0, 4.0, chain.n_ujoints) if per_link else 3.0
    base_inertia = [[96.0, 3.0, -2.0], [3.0, 113.3, 1.5], [-2.0, 1.5, 110.0]] if full else SERVICER[
        "base_inertia_kgm2"]
    link_inertia = [[0.002, 0.0001, 0.0], [0.0001, 0.006, 0.0], [0.0, 0.0, 0.0055]] if full else None
    mass = masses(chain, radius, links, payload, link_inertia, base_inertia_kgm2=base_inertia)
    model, data = free_flyer_model(chain, radius, 400.0, base_inertia, SERVICER["base_com_m"], links, payload,
                                   link_inertia)
    for _ in range(5):
        q = rng.uniform(-1.2, 1.2, dof)
        dq = rng.uniform(-0.5, 0.5, dof)
        pose = np.concatenate([rng.normal(size=3), rng.normal(size=4)])
        pose[3:] /= np.linalg.norm(pose[3:])
        expected = zero_momentum_twist(model, data, configuration(pose, q), dq)
        got = base_twist(chain, mass.bodies, q, dq)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12 * np.abs(expected).max())
        # and the whole momentum of that motion, by pinocchio, vanishes against the arm's own
        v = np.concatenate([got, dq])
        h = pin.computeCentroidalMomentum(model, data, configuration(pose, q), v)
        arm = pin.computeCentroidalMomentum(model, data, configuration(pose, q), np.concatenate([np.zeros(6), dq]))
        assert np.linalg.norm(h.linear) < 1e-12 * np.linalg.norm(arm.linear)
        assert np.linalg.norm(h.angular) < 1e-12 * np.linalg.norm(arm.angular)


def test_body_by_body_momentum_of_the_base_twist_vanishes(chain20):
    mass = masses(chain20, 0.0225)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, dq = rng.uniform(-1.5, 1.5, 20), rng.uniform(-1, 1, 20)
        momentum, scale = system_momentum(q, dq, base_twist(chain20, mass.bodies, q, dq), chain20.spec, mass.bodies)
        assert np.linalg.norm(momentum[:3]) < 1e-14 * scale[0]
        assert np.linalg.norm(momentum[3:]) < 1e-14 * scale[1]
        # a base at rest does not cancel it
        still, _ = system_momentum(q, dq, np.zeros(6), chain20.spec, mass.bodies)
        assert np.linalg.norm(still[:3]) > 1e-3 * scale[0]


def test_a_straight_line_integrates_to_the_pose_pinocchio_integrates(chain20):
    """The base's pose after a straight joint move, hyperik's integrator against small explicit steps of
    pinocchio's free-flyer velocity (pin.integrate, the exponential map), extrapolated."""
    mass = masses(chain20, 0.0225)
    model, data = free_flyer_model(chain20, 0.0225, 400.0, SERVICER["base_inertia_kgm2"], SERVICER["base_com_m"],
                                   3.0, 2.0)
    rng = np.random.default_rng(5)
    q0, q1 = rng.uniform(-0.8, 0.8, 20), rng.uniform(-0.8, 0.8, 20)
    poses = path_motion(chain20, mass.bodies, straight_path(q0, q1), np.array([0.0, 1.0]), identity_pose(), 400).poses[1:]

    def midpoint(steps):  # the explicit midpoint rule on the group: second order
        x = configuration(identity_pose(), q0)
        d = (q1 - q0) / steps
        for k in range(steps):
            base_dq = zero_momentum_twist(model, data, x, d)
            half = pin.integrate(model, x, np.concatenate([base_dq, d]) / 2)
            x = pin.integrate(model, x, np.concatenate([zero_momentum_twist(model, data, half, d), d]))
        return np.concatenate([x[:3], x[6:7], x[3:6]])

    coarse, fine = midpoint(200), midpoint(400)
    richardson = fine + (fine - coarse) / 3  # second order: the error quarters with each halving
    assert pose_change(poses, richardson[None]) < 1e-8
    assert pose_change(poses, fine[None]) > pose_change(poses, richardson[None])


def test_path_motion_halves_its_steps_until_the_pose_settles(chain20):
    mass = masses(chain20, 0.0225)
    rng = np.random.default_rng(8)
    from scipy.interpolate import CubicSpline

    knots = rng.uniform(-1, 1, (4, 20))
    spline = CubicSpline([0.0, 0.3, 0.7, 1.0], knots, bc_type="natural")
    u = np.linspace(0, 1, 57)
    poses, worst, farthest, change, steps = path_motion(chain20, mass.bodies, PathPieces(spline.x, spline.c), u)
    assert change < 1e-9
    assert steps >= u.size - 1
    again, *_ = path_motion(chain20, mass.bodies, PathPieces(spline.x, spline.c), u[::4])
    assert pose_change(poses[::4], again) < 1e-8
    angles = [attitude_angle_rad(p[3:]) for p in poses]
    assert worst >= max(angles) - 1e-12 and worst > 1e-3
    assert farthest >= np.max(np.linalg.norm(poses[:, :3], axis=1)) - 1e-12
    np.testing.assert_array_equal(poses[0], identity_pose())


def test_poses_move_points_and_back():
    rng = np.random.default_rng(1)
    pose = np.concatenate([rng.normal(size=3), rng.normal(size=4)])
    pose[3:] /= np.linalg.norm(pose[3:])
    T = pose_matrix(pose)
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-15)
    p, k = rng.normal(size=3), rng.normal(size=3)
    pb, kb = to_base(pose, to_inertial(pose, p), T[:3, :3] @ k)
    np.testing.assert_allclose(pb, p, atol=1e-14)
    np.testing.assert_allclose(kb, k, atol=1e-14)


@pytest.mark.parametrize("inertia, why", [
    ([1.0, 1.0, 5.0], "no rigid body"), ([[1, 0, 0], [0, 1, 0], [0.5, 0, 1]], "symmetric"),
    ([0.0, 1.0, 1.0], "positive"), ([1.0, 2.0], "3 principal moments"),
])
def test_impossible_inertias_are_refused(inertia, why):
    with pytest.raises(InvalidInputError, match=why):
        MassModel.of(10, 0.15, 0.02, 400.0, inertia)


def test_rotation_vectors_equal_scipys_and_their_norms_the_attitude_angle():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(7)
    quats = rng.normal(size=(200, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    quats[0] = [1.0, 0.0, 0.0, 0.0]
    quats[1] = [-1.0, 0.0, 0.0, 0.0]
    got = rotation_vectors_rad(quats)
    want = Rotation.from_quat(quats[:, [1, 2, 3, 0]]).as_rotvec()  # scipy: x y z w, angle in [0, pi]
    np.testing.assert_allclose(got, want, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(got, axis=1), [attitude_angle_rad(q) for q in quats], atol=1e-12)
