"""The clearance terms of an arm and their joint gradients (CollisionScene.clearance_terms,
hyperik.clearance.gradients) against central differences of the terms themselves, for every kind of obstacle:
truss struts, spheres, boxes and cylinders (apart and inside), meshes, and pairs of the arm's own links."""

from pathlib import Path

import numpy as np
import pytest
import trimesh

from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.environment import EnvironmentSpec, MeshSpec, Pose, PrimitiveSpec, TrussSpec
from hyperik.clearance.gradients import clearance_terms
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics

R_LINK = 0.02
CHAIN = Chain(24, 0.12)
Q = np.random.default_rng(1).uniform(-0.5, 0.5, 24)
POINTS = forward_kinematics(CHAIN, Q).p_base_points


def _terms_by_pair(scene, q):
    t = clearance_terms(scene, CHAIN, q)
    return {(int(j), int(o)): v for j, o, v in zip(t.link, t.other, t.values_m)}


def _check_against_differences(scene, below_m=np.inf, h=1e-6, atol=1e-6):
    """Every term below ``below_m``: its gradient against central differences of its own value; returns the
    terms."""
    terms = clearance_terms(scene, CHAIN, Q, below_m)
    assert terms.values_m.size > 0
    fd = np.zeros_like(terms.gradient_m_per_rad)
    for i in range(CHAIN.dof):
        up, down = _terms_by_pair(scene, Q + h * np.eye(24)[i]), _terms_by_pair(scene, Q - h * np.eye(24)[i])
        for r, key in enumerate(zip(terms.link.tolist(), terms.other.tolist())):
            fd[r, i] = (up[key] - down[key]) / (2 * h)
    np.testing.assert_allclose(terms.gradient_m_per_rad, fd, atol=atol)
    return terms


def _primitive(kind, at, **fields):
    return CollisionScene(EnvironmentSpec(primitives=(PrimitiveSpec(kind, pose=Pose(tuple(at), (0.3, 0.2, 0.1)),
                                                                    **fields),)), R_LINK)


def _values(scene, q=Q):
    """Each term's value from the least clearances the scene reports: per link (environment), per pair."""
    points = forward_kinematics(CHAIN, q).p_base_points
    return scene.link_clearances(points), scene.self_clearances(points)


def test_sphere_and_self_pairs_are_analytic():
    scene = _primitive("sphere", POINTS[4] + [0.0, 0.0, 0.06], radius_m=0.05)
    terms = _check_against_differences(scene, atol=1e-8)
    env, own = _values(scene)
    sphere = terms.other == 0
    # the values are the scene's own clearances: each link's to the sphere, each pair's
    np.testing.assert_allclose(terms.values_m[sphere], env[terms.link[sphere]], rtol=0, atol=1e-15)
    pairs = scene.self_pairs(12)
    for j, o, v in zip(terms.link[~sphere], terms.other[~sphere], terms.values_m[~sphere]):
        k = np.flatnonzero((pairs[:, 0] == j) & (pairs[:, 1] == -1 - o))[0]
        assert v == own[k]
    assert (terms.values_m[sphere] < 0).any()  # one link runs through the sphere


def test_truss_struts():
    truss = TrussSpec(bay_size_m=0.3, bays=(2, 1, 1), pose=Pose(tuple(POINTS[6] - [0.1, 0.25, 0.2])))
    scene = CollisionScene(EnvironmentSpec(truss=truss), R_LINK)
    terms = _check_against_differences(scene, below_m=0.1, atol=1e-8)
    assert any(scene.names[o].startswith("truss strut") for o in terms.other if o >= 0)


ACROSS = np.cross(POINTS[7] - POINTS[6], [0.0, 0.0, 1.0]) / np.linalg.norm(np.cross(POINTS[7] - POINTS[6], [0, 0, 1.0]))


@pytest.mark.parametrize("offset", [0.14, 0.03])  # apart (38 mm), and links through the box (-63 mm)
def test_box(offset):
    scene = _primitive("box", POINTS[6] + offset * ACROSS, size_m=(0.1, 0.12, 0.15))
    terms = _check_against_differences(scene, below_m=0.2, atol=1e-6)
    assert (terms.values_m[terms.other == 0].min() < 0) == (offset < 0.1)


@pytest.mark.parametrize("offset", [0.12, 0.03])  # apart (29 mm), and links inside (-53 mm: fcl's depth)
def test_cylinder(offset):
    scene = _primitive("cylinder", POINTS[8] + offset * ACROSS, radius_m=0.06, length_m=0.3)
    terms = _check_against_differences(scene, below_m=0.2, atol=2e-6)
    assert (terms.values_m[terms.other == 0].min() < 0) == (offset < 0.1)


def test_mesh(tmp_path: Path):
    trimesh.creation.icosphere(subdivisions=3, radius=0.12).export(tmp_path / "ball.stl")
    spec = MeshSpec(path=Path("ball.stl"), pose=Pose(tuple(POINTS[11] + [0.05, 0.013, 0.021])))
    scene = CollisionScene(EnvironmentSpec(meshes=(spec,)), R_LINK, tmp_path)
    terms = clearance_terms(scene, CHAIN, Q, 0.2)
    mesh = terms.other == 0
    assert (terms.values_m[mesh] > 0).any() and (terms.values_m[mesh] < 0).any()
    # the links apart from the ball and those inside it (deepest at an end, off the facets' edges): against differences
    _check_against_differences(scene, below_m=0.2, atol=1e-6)
    # the values are the scene's own to within its distance slack (the gradient's are exact)
    env = scene.link_clearances(POINTS)
    assert np.all(np.abs(terms.values_m[mesh] - env[terms.link[mesh]]) <= 4e-5)


def test_bound_leaves_out_far_terms_and_gradients_vanish_for_pairs_of_a_rigid_link():
    scene = _primitive("sphere", POINTS[4] + [0.0, 0.0, 0.06], radius_m=0.05)
    everything = clearance_terms(scene, CHAIN, Q)
    near = clearance_terms(scene, CHAIN, Q, 0.05)
    assert near.values_m.size < everything.values_m.size and np.all(near.values_m < 0.05)
    assert near.least_m == everything.least_m == pytest.approx(float(scene.clearance(POINTS)), abs=1e-15)
    # links i and i + 2 are nearest across link i + 1: its length never changes, nor does that distance
    for j, o, g in zip(everything.link, everything.other, everything.gradient_m_per_rad):
        if o == -1 - (j + 2) and abs(everything.values_m[(everything.link == j) & (everything.other == o)][0]
                                     - (CHAIN.link_length_m - 2 * R_LINK)) < 1e-12:
            assert np.abs(g).max() < 1e-12


@pytest.mark.parametrize("below_m", [0.0, 0.03, 0.2])
def test_a_bound_measures_the_terms_below_it_as_without_one(tmp_path: Path, below_m):
    trimesh.creation.icosphere(subdivisions=3, radius=0.12).export(tmp_path / "ball.stl")
    ball = MeshSpec(path=Path("ball.stl"), pose=Pose(tuple(POINTS[11] + [0.05, 0.013, 0.021])))
    box = PrimitiveSpec("box", pose=Pose(tuple(POINTS[5] + [0.0, 0.08, 0.0])), size_m=(0.1, 0.1, 0.1))
    scene = CollisionScene(EnvironmentSpec(meshes=(ball,), primitives=(box,)), R_LINK, tmp_path)
    everything, near = clearance_terms(scene, CHAIN, Q), clearance_terms(scene, CHAIN, Q, below_m)
    keep = everything.values_m < below_m
    assert near.values_m.size == int(keep.sum()) and (near.other >= 0).any()  # (the mesh's and the box's among them)
    order = np.lexsort((everything.other[keep], everything.link[keep]))
    mine = np.lexsort((near.other, near.link))
    # bit for bit: the far links were measured only far enough to be left out
    assert np.array_equal(near.values_m[mine], everything.values_m[keep][order])
    assert np.array_equal(near.gradient_m_per_rad[mine], everything.gradient_m_per_rad[keep][order])


def test_terms_check_their_input():
    scene = _primitive("sphere", (0.3, 0, 0), radius_m=0.05)
    with pytest.raises(InvalidInputError, match="points_jac"):
        scene.clearance_terms(POINTS, np.zeros((12, 3, 24)))


def test_a_moved_scene_turns_the_gradients_into_its_frame():
    from hyperik.planning.floating_scene import MovedScene

    angle = 0.4
    pose = np.array([0.05, -0.02, 0.03, np.cos(angle / 2), 0.0, np.sin(angle / 2), 0.0])  # turned about y
    inertial = _primitive("box", POINTS[6] + 0.03 * ACROSS, size_m=(0.1, 0.12, 0.15))
    moved = MovedScene(inertial, pose)
    terms = _check_against_differences(moved, below_m=0.2, atol=1e-6)
    assert terms.values_m.size and moved.link_radius_m == R_LINK
    empty = clearance_terms(MovedScene(None, pose), CHAIN, Q)
    assert empty.values_m.size == 0 and empty.gradient_m_per_rad.shape == (0, 24)


def test_clearance_terms_refuse_arrays_that_do_not_agree():
    from hyperik.clearance.gradients import ClearanceTerms

    points, jac = np.zeros((5, 3)), np.zeros((5, 3, 8))
    good = {"values_m": np.zeros(2), "gradient_m_per_rad": np.zeros((2, 8)), "link": np.zeros(2, int),
            "other": np.zeros(2, int)}
    assert ClearanceTerms(points, jac, **good).least_m == 0.0
    with pytest.raises(ValueError, match="agree in length"):
        ClearanceTerms(points, jac, **(good | {"gradient_m_per_rad": np.zeros((2, 7))}))
    with pytest.raises(ValueError, match="Jacobians"):
        ClearanceTerms(np.zeros((4, 3)), jac, **good)
