"""Signed clearance of capsule links: analytic sweeps through every kind of obstacle, the fcl traps, an
independent check against the scene mesh, self clearance and the batched form."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from mesh_distance import mesh_distance_along_segment

from hyperik.clearance.collision import (
    CollisionScene,
    segment_box_signed_distance,
    segment_cylinder_signed_distance,
    segment_segment_distance,
)
from hyperik.clearance.environment import EnvironmentSpec, MeshSpec, Pose, PrimitiveSpec, TrussSpec
from hyperik.clearance.scene import truss_mesh
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics

R_LINK = 0.0225


def _brute_segment_distance(p1, q1, p2, q2, n=20001):
    """Distance between two segments by dense sampling of the first and exact projection onto the second."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    x = p1 + s * (q1 - p1)
    d2 = q2 - p2
    e = d2 @ d2
    t = np.clip((x - p2) @ d2 / e, 0.0, 1.0)[:, None] if e > 0 else np.zeros((n, 1))
    return np.linalg.norm(x - (p2 + t * d2), axis=1).min()


def _sweep(scene: CollisionScene, make_points, values) -> np.ndarray:
    return np.array([scene.link_clearances(make_points(v))[0] for v in values])


def _assert_continuous(clear: np.ndarray, step_m: float) -> None:
    """A clearance moves at most as fast as the link does (1 m per m of translation), give or take the
    2e-6 m that the fcl-backed values may be off."""
    assert np.all(np.abs(np.diff(clear)) <= step_m + 2e-6)


# ---------------------------------------------------------------------------------------------------------
# pure functions


def test_segment_segment_distance_matches_brute_force():
    rng = np.random.default_rng(3)
    for k in range(150):
        p1, q1, p2, q2 = rng.normal(size=(4, 3)) * 0.2
        if k % 3 == 0:  # nearly parallel
            q2 = p2 + (q1 - p1) * rng.uniform(-2, 2) + rng.normal(size=3) * 10.0 ** rng.uniform(-12, -4)
        if k % 5 == 0:  # a point
            q2 = p2.copy()
        d = segment_segment_distance(p1, q1, p2, q2)
        brute = _brute_segment_distance(p1, q1, p2, q2)
        assert d <= brute + 1e-8
        assert d >= brute - 1e-5  # the sampling error of the brute force, never the other way


def test_segment_segment_distance_known_values():
    a = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    assert segment_segment_distance(a[0], a[1], np.array([0.5, 0.3, -1.0]), np.array([0.5, 0.3, 1.0])) == 0.3
    # parallel and overlapping, parallel and apart end to end, a point beyond the end
    assert np.isclose(segment_segment_distance(a[0], a[1], np.array([0.2, 0.0, 0.4]), np.array([3.0, 0, 0.4])), 0.4)
    assert np.isclose(segment_segment_distance(a[0], a[1], np.array([4.0, 0, 0]), np.array([5.0, 0, 0])), 3.0)
    assert np.isclose(segment_segment_distance(a[0], a[1], np.array([-3.0, 4, 0]), np.array([-3.0, 4, 0])), 5.0)


def _point_cylinder_signed_distance(x, radius_m, half_length_m):
    """Signed distance from points (..., 3) to the solid cylinder about z (negative inside), for the brute force."""
    dr = np.hypot(x[..., 0], x[..., 1]) - radius_m
    dz = np.abs(x[..., 2]) - half_length_m
    return np.hypot(np.maximum(dr, 0.0), np.maximum(dz, 0.0)) + np.minimum(np.maximum(dr, dz), 0.0)


def test_box_and_cylinder_functions_match_brute_force():
    rng = np.random.default_rng(5)
    half = np.array([0.1, 0.2, 0.05])
    t = np.linspace(0.0, 1.0, 20001)[:, None]
    for _ in range(60):
        c = rng.uniform(-0.3, 0.3, 3)
        d = rng.normal(size=3)
        p, q = c - 0.1 * d, c + 0.1 * d
        x = p + t * (q - p)
        box = segment_box_signed_distance(p, q, half)
        if box > 0:
            outside = np.maximum(np.abs(x) - half, 0.0)
            brute = np.sqrt((outside**2).sum(axis=1)).min()
            assert box <= brute + 1e-12 and box >= brute - 1e-5
        cyl = segment_cylinder_signed_distance(p, q, 0.1, 0.2)
        brute = _point_cylinder_signed_distance(x, 0.1, 0.2).min()
        assert cyl <= brute + 1e-12 and cyl >= brute - 1e-5


# ---------------------------------------------------------------------------------------------------------
# sweeps through each kind of obstacle: analytic value, negative inside, continuous through contact

STEP = 0.002
SWEEP = np.arange(0.30, -0.0005, -STEP)  # from 0.30 m down to 0


def _along_y(x):
    """A short capsule along y (0.06 m) at (x, 0, 0)."""
    return np.array([[x, -0.03, 0.0], [x, 0.03, 0.0]])


def test_sweep_through_box():
    scene = CollisionScene(EnvironmentSpec(primitives=(PrimitiveSpec(kind="box", size_m=(0.2, 0.2, 0.2)),)), R_LINK)
    clear = _sweep(scene, _along_y, SWEEP)
    # the shortest way out is back along +x: depth 0.1 - x, plus the link radius
    assert np.allclose(clear, SWEEP - 0.1 - R_LINK, atol=1e-9)
    assert clear[-1] < -0.1
    _assert_continuous(clear, STEP)


def test_sweep_past_thin_panel_edge():
    """A link that pierces a thin panel: the depth is the way out past the panel's edge."""
    panel = PrimitiveSpec(kind="box", size_m=(0.02, 0.4, 0.4), name="panel")
    scene = CollisionScene(EnvironmentSpec(primitives=(panel,)), R_LINK)
    ys = np.arange(0.1, 0.3, STEP)
    clear = _sweep(scene, lambda y: np.array([[-0.1, y, 0.0], [0.1, y, 0.0]]), ys)
    assert np.allclose(clear, ys - 0.2 - R_LINK, atol=1e-9)
    _assert_continuous(clear, STEP)
    report = scene.worst(np.array([[-0.1, 0.15, 0.0], [0.1, 0.15, 0.0]]))
    assert report.against == "box 'panel'" and report.link == 1
    assert np.isclose(report.clearance_m, -0.05 - R_LINK)


def test_sweep_through_sphere():
    sphere = PrimitiveSpec(kind="sphere", radius_m=0.1, pose=Pose(origin_m=(0.0, 0.0, 0.0)))
    scene = CollisionScene(EnvironmentSpec(primitives=(sphere,)), R_LINK)
    clear = _sweep(scene, _along_y, SWEEP)
    # the nearest axis point to the centre is (x, 0, 0)
    assert np.allclose(clear, SWEEP - 0.1 - R_LINK, atol=1e-12)
    _assert_continuous(clear, STEP)


def test_sweep_through_cylinder():
    cyl = PrimitiveSpec(kind="cylinder", radius_m=0.1, length_m=0.4)
    scene = CollisionScene(EnvironmentSpec(primitives=(cyl,)), R_LINK)
    # across the axis: apart, fcl's GJK alone is off by 0.6 mm at x = 0.13 for this pair
    clear = _sweep(scene, _along_y, SWEEP[SWEEP >= 0.1])
    assert np.allclose(clear, SWEEP[SWEEP >= 0.1] - 0.1 - R_LINK, atol=1e-9)
    # parallel to the axis, into it: the shortest way out is radial, depth 0.1 - x
    clear = _sweep(scene, lambda x: np.array([[x, 0.0, -0.05], [x, 0.0, 0.05]]), SWEEP)
    assert np.allclose(clear, SWEEP - 0.1 - R_LINK, atol=1e-6)
    _assert_continuous(clear, STEP)
    # across the axis near the top cap: the way out is up, depth 0.2 - z
    zs = np.arange(0.3, 0.1, -STEP)
    clear = _sweep(scene, lambda z: np.array([[-0.03, 0.0, z], [0.03, 0.0, z]]), zs)
    assert np.allclose(clear, zs - 0.2 - R_LINK, atol=1e-6)
    assert clear[-1] < -0.1
    _assert_continuous(clear, STEP)


def test_sweep_across_truss_strut():
    scene = CollisionScene(EnvironmentSpec(truss=TrussSpec(bay_size_m=0.4, bays=(1, 1, 1))), R_LINK)
    # a link along z at x = 0.2 crossing y = h; strut 1 runs along x from the origin
    hs = np.arange(0.06, -0.08, -STEP)
    clear = _sweep(scene, lambda h: np.array([[0.2, h, -0.05], [0.2, h, 0.05]]), hs)
    assert np.allclose(clear, np.abs(hs) - 0.01 - R_LINK, atol=1e-12)
    assert clear.min() < -0.03
    _assert_continuous(clear, STEP)
    assert scene.worst(np.array([[0.2, 0.0, -0.05], [0.2, 0.0, 0.05]])).against == "truss strut 1"


@pytest.fixture()
def cube_mesh_dir(tmp_path: Path) -> Path:
    trimesh.creation.box(extents=(0.2, 0.2, 0.2)).export(tmp_path / "cube.stl")
    return tmp_path


def test_sweep_through_mesh(cube_mesh_dir: Path):
    scene = CollisionScene(EnvironmentSpec(meshes=(MeshSpec(path=Path("cube.stl")),)), R_LINK, cube_mesh_dir)
    xs = SWEEP[::3]
    clear = _sweep(scene, _along_y, xs)
    # the deepest axis point is (x, 0, 0), at depth 0.1 - x
    assert np.allclose(clear, xs - 0.1 - R_LINK, atol=1e-6)
    _assert_continuous(clear, 3 * STEP)
    assert scene.worst(_along_y(0.05)).against == "mesh cube.stl"


def test_capsule_inside_mesh_is_negative_not_a_sentinel(cube_mesh_dir: Path):
    scene = CollisionScene(EnvironmentSpec(meshes=(MeshSpec(path=Path("cube.stl")),)), R_LINK, cube_mesh_dir)
    # wholly inside, not touching the surface (fcl alone reports +0.0275 here), and crossing it (fcl: -1)
    assert np.isclose(scene.link_clearances(_along_y(0.05))[0], -0.05 - R_LINK, atol=1e-6)
    assert np.isclose(scene.link_clearances(_along_y(0.11))[0], 0.01 - R_LINK, atol=1e-6)
    # along z through the middle: deepest point at the centre, 0.1 below every face
    deep = scene.link_clearances(np.array([[0.0, 0.0, -0.05], [0.0, 0.0, 0.05]]))[0]
    assert np.isclose(deep, -0.1 - R_LINK, atol=1e-6)


def test_open_mesh_is_a_surface(tmp_path: Path):
    sheet = trimesh.Trimesh(
        vertices=[[0, -1, -1], [0, 1, -1], [0, 1, 1], [0, -1, 1]], faces=[[0, 1, 2], [0, 2, 3]]
    )
    sheet.export(tmp_path / "sheet.stl")
    scene = CollisionScene(EnvironmentSpec(meshes=(MeshSpec(path=Path("sheet.stl")),)), R_LINK, tmp_path)
    xs = np.arange(0.1, -0.1, -0.01)
    clear = _sweep(scene, _along_y, xs)
    assert np.allclose(clear, np.abs(xs) - R_LINK, atol=1e-6)


# ---------------------------------------------------------------------------------------------------------
# the fcl traps


def test_far_query_after_close_one_gives_the_larger_value(cube_mesh_dir: Path):
    env = EnvironmentSpec(
        meshes=(MeshSpec(path=Path("cube.stl")),),
        primitives=(PrimitiveSpec(kind="cylinder", radius_m=0.1, length_m=0.4, pose=Pose(origin_m=(0, 5, 0))),),
    )
    scene = CollisionScene(env, R_LINK, cube_mesh_dir)
    for far, near in ((0.5, 0.13), (0.3, 0.05)):
        scene.link_clearances(_along_y(near))
        assert np.isclose(scene.link_clearances(_along_y(far))[0], far - 0.1 - R_LINK, atol=1e-6)
        shift = np.array([0.0, 5.0, 0.0])
        scene.link_clearances(_along_y(near) + shift)
        assert np.isclose(scene.link_clearances(_along_y(far) + shift)[0], far - 0.1 - R_LINK, atol=1e-6)


def test_several_obstacles_all_counted():
    """The nearest obstacle wins even when an earlier one already touches (no stop at the first contact)."""
    env = EnvironmentSpec(
        primitives=(
            PrimitiveSpec(kind="sphere", radius_m=0.1, pose=Pose(origin_m=(0.1, 0, 0))),
            PrimitiveSpec(kind="box", size_m=(0.2, 0.2, 0.2), pose=Pose(origin_m=(-0.05, 0, 0)), name="deep"),
        )
    )
    scene = CollisionScene(env, R_LINK)
    pts = _along_y(0.0)
    # sphere: 0.1 - 0.1 - r; box (x from -0.15 to 0.05): depth 0.05 (the way out along +x) plus r
    assert np.isclose(scene.link_clearances(pts)[0], -0.05 - R_LINK)
    assert scene.worst(pts).against == "box 'deep'"


# ---------------------------------------------------------------------------------------------------------
# independent check against the exported scene mesh


def test_link_clearances_agree_with_scene_mesh_near_truss():
    truss = TrussSpec(bay_size_m=0.4, bays=(3, 1, 1), strut_radius_m=0.01, pose=Pose(origin_m=(-0.2, -0.2, -0.2)))
    scene = CollisionScene(EnvironmentSpec(truss=truss), R_LINK)
    mesh = truss_mesh(truss)
    chain = Chain(dof=20, link_length_m=0.15)
    rng = np.random.default_rng(11)
    compared = []
    for _ in range(8):
        pts = forward_kinematics(chain, rng.uniform(-np.pi / 4, np.pi / 4, chain.dof)).p_base_points
        clear = scene.link_clearances(pts)
        for j in range(chain.n_ujoints):
            if clear[j] > -R_LINK + 1e-3 and clear[j] < 0.1:  # the axis stays outside the struts; near
                expected = mesh_distance_along_segment(mesh, pts[j], pts[j + 1]) - R_LINK
                compared.append((clear[j], expected))
    compared = np.array(compared)
    assert len(compared) >= 20
    assert np.any(compared[:, 0] < 0), "some links should touch the truss"
    assert np.max(np.abs(compared[:, 0] - compared[:, 1])) < 1e-3


def test_truss_exported_as_one_mesh_matches_the_analytic_truss(tmp_path: Path):
    """Overlapping closed parts merged into one STL (not watertight) keep the inside of their union."""
    truss = TrussSpec(bay_size_m=0.4, bays=(3, 1, 1), strut_radius_m=0.01, pose=Pose(origin_m=(-0.2, -0.2, -0.2)))
    truss_mesh(truss).export(tmp_path / "truss.stl")
    as_mesh = CollisionScene(EnvironmentSpec(meshes=(MeshSpec(path=Path("truss.stl")),)), R_LINK, tmp_path)
    analytic = CollisionScene(EnvironmentSpec(truss=truss), R_LINK)
    chain = Chain(dof=20, link_length_m=0.15)
    rng = np.random.default_rng(0)
    mesh_values, exact = [], []
    for _ in range(3):
        pts = forward_kinematics(chain, rng.uniform(-np.pi / 4, np.pi / 4, chain.dof)).p_base_points
        mesh_values.append(as_mesh.link_clearances(pts))
        exact.append(analytic.link_clearances(pts))
    mesh_values, exact = np.concatenate(mesh_values), np.concatenate(exact)
    assert np.any(exact < -R_LINK), "some link axis should enter a strut"
    assert np.max(np.abs(mesh_values - exact)) < 1e-3


# ---------------------------------------------------------------------------------------------------------
# self clearance, empty environments, the batched form, input checks


def test_self_clearance_of_folded_arm_goes_negative():
    scene = CollisionScene(EnvironmentSpec(), R_LINK)
    # a Z fold: links 1 and 3 parallel, 0.03 m apart, overlapping along x
    folded = np.array([[0.0, 0, 0], [0.15, 0, 0], [0.0, 0.03, 0], [0.15, 0.03, 0]])
    own = scene.self_clearances(folded)
    assert scene.self_pairs(3).tolist() == [[0, 2]]
    assert np.isclose(own[0], 0.03 - 2 * R_LINK)
    report = scene.worst(folded)
    assert report.link == 1 and report.against == "link 3" and report.clearance_m < 0
    straight = np.column_stack([np.arange(6) * 0.15, np.zeros(6), np.zeros(6)])
    assert np.allclose(scene.self_clearances(straight)[[0, 3, 5]], [0.15 - 2 * R_LINK] * 3)
    assert np.all(scene.link_clearances(straight) == np.inf)
    assert scene.clearance(straight) == pytest.approx(0.15 - 2 * R_LINK)
    assert scene.clearance(straight[:3]) == np.inf
    assert scene.worst(straight[:3]).link is None


def test_coiled_arm_from_forward_kinematics_self_collides():
    chain = Chain(dof=12, link_length_m=0.1)
    q = np.tile([np.pi / 2, 0.0, np.pi / 2, 0.0], 3)  # every pitch joint at its limit: the arm folds on itself
    pts = forward_kinematics(chain, q).p_base_points
    scene = CollisionScene(EnvironmentSpec(), 0.03)
    assert scene.self_clearances(pts).min() < 0


def test_clearance_batch_matches_single_queries(cube_mesh_dir: Path):
    env = EnvironmentSpec(
        truss=TrussSpec(bay_size_m=0.4, bays=(2, 1, 1), pose=Pose(origin_m=(-0.2, -0.2, -0.2))),
        meshes=(MeshSpec(path=Path("cube.stl"), pose=Pose(origin_m=(0.6, 0.5, 0.0))),),
        primitives=(
            PrimitiveSpec(kind="box", size_m=(0.1, 0.1, 0.1), pose=Pose(origin_m=(0.4, -0.4, 0.1))),
            PrimitiveSpec(kind="cylinder", radius_m=0.05, length_m=0.3, pose=Pose(origin_m=(0.3, 0.3, 0.3))),
            PrimitiveSpec(kind="sphere", radius_m=0.05, pose=Pose(origin_m=(0.5, 0.0, -0.4))),
        ),
    )
    scene = CollisionScene(env, R_LINK, cube_mesh_dir)
    chain = Chain(dof=16, link_length_m=0.12)
    rng = np.random.default_rng(2)
    arms = np.stack(
        [forward_kinematics(chain, rng.uniform(-1.2, 1.2, chain.dof)).p_base_points for _ in range(12)]
    )
    single = np.array([min(scene.link_clearances(a).min(), scene.self_clearances(a).min()) for a in arms])
    assert np.allclose(scene.clearance_batch(arms), single, atol=1e-12)
    assert np.allclose([scene.clearance(a) for a in arms], single, atol=1e-12)
    assert np.all(np.isfinite(single))
    worst = scene.worst(arms[0])
    assert worst.clearance_m == pytest.approx(single[0])
    assert worst.against in scene.names or worst.against.startswith("link ")


def test_invalid_inputs(tmp_path: Path):
    with pytest.raises(InvalidInputError, match="missing.stl"):
        CollisionScene(EnvironmentSpec(meshes=(MeshSpec(path=Path("missing.stl")),)), R_LINK, tmp_path)
    with pytest.raises(InvalidInputError, match="link_radius_m"):
        CollisionScene(EnvironmentSpec(), 0.0)
    scene = CollisionScene(EnvironmentSpec(), R_LINK)
    with pytest.raises(InvalidInputError, match="points"):
        scene.link_clearances(np.zeros((1, 3)))
    with pytest.raises(InvalidInputError, match="points"):
        scene.clearance(np.array([[0.0, 0, 0], [np.nan, 0, 0]]))
    with pytest.raises(InvalidInputError, match="points"):
        scene.clearance_batch(np.zeros((4, 3)))


def test_a_box_distance_past_what_is_enough_is_a_lower_bound_and_every_other_is_exact():
    """The exact batch's box distances spare a link far from a box: a lower bound stands for it there; below
    ``enough_m`` every value is the exact one, so the arms' least clearances are too (the capped batch's
    sparing, boxes and cylinders, is checked against every link measured exactly below)."""
    from scipy.spatial.transform import Rotation

    from hyperik.clearance.primitives import box_distances

    rng = np.random.default_rng(7)
    points = np.cumsum(rng.normal(0.0, 0.08, (40, 11, 3)), axis=1)  # 40 random 10-link arms
    R = Rotation.random(3, random_state=1).as_matrix()
    c = rng.normal(0.0, 0.3, (3, 3))
    half = np.array([[0.2, 0.1, 0.01], [0.05, 0.05, 0.05], [0.3, 0.02, 0.1]])
    exact = box_distances(points, R, c, half, np.full(40, np.inf))
    enough = rng.uniform(-0.05, 0.3, 40)
    spared = box_distances(points, R, c, half, enough)
    below = exact < enough[:, None, None]
    assert below.any() and (~below).any()
    np.testing.assert_array_equal(spared[below], exact[below])
    bound = np.broadcast_to(enough[:, None, None], exact.shape)[~below]
    assert np.all(spared[~below] <= exact[~below] + 1e-12) and np.all(spared[~below] >= bound)
    np.testing.assert_array_equal(np.minimum(spared.min(axis=(1, 2)), enough),
                                  np.minimum(exact.min(axis=(1, 2)), enough))


def test_the_capped_batch_gives_each_arm_its_exact_least_clearance_among_penetrating_cylinders_and_boxes():
    """clearance_batch spares exact distances (and fcl's depth of a penetrating link) that cannot be an arm's
    least; each arm's least clearance is still the one its links measured exactly give (issue 19)."""
    spec = EnvironmentSpec(primitives=(
        PrimitiveSpec("cylinder", radius_m=0.15, length_m=0.6, pose=Pose((0.5, 0.0, 0.0), (0.3, 0.2, 0.0)),
                      name="tank"),
        PrimitiveSpec("cylinder", radius_m=0.03, length_m=0.8, pose=Pose((0.3, 0.3, 0.1), (0.0, 1.2, 0.4)),
                      name="post"),
        PrimitiveSpec("box", size_m=(0.5, 0.4, 0.02), pose=Pose((0.4, -0.3, 0.2), (0.5, 0.0, 0.3)), name="panel"),
    ))
    scene = CollisionScene(spec, 0.02)
    rng = np.random.default_rng(3)
    points = np.cumsum(rng.normal(0.0, 0.1, (60, 11, 3)), axis=1) + np.array([0.2, 0.0, 0.0])
    env, _ = scene._environment(points)  # every link exact
    own = scene._self(points)
    exact = np.minimum(env.min(axis=1), own.min(axis=1))
    assert (exact < -0.02).sum() > 10  # many arms with a link through an obstacle
    for cap in (np.inf, 0.03, 0.0, -0.05):
        np.testing.assert_array_equal(scene.clearance_batch(points, cap), np.minimum(exact, cap))
    from hyperik.clearance import collision

    parts = collision.BATCH_ARMS
    try:  # measured in parts of 7 arms, the same
        collision.BATCH_ARMS = 7
        np.testing.assert_array_equal(scene.clearance_batch(points, 0.03), np.minimum(exact, 0.03))
    finally:
        collision.BATCH_ARMS = parts


def test_the_link_frame_for_fcl_is_numpys_to_the_bit():
    """_rotation_z_to, written out on floats, gives the frame numpy's norm and the crosses give (fcl's depth of a
    penetrating link is measured in it), the helper axis switching near +-X."""
    from hyperik.clearance.collision import _rotation_z_to

    rng = np.random.default_rng(11)
    ds = np.concatenate([rng.normal(size=(500, 3)) * rng.uniform(1e-3, 2.0, (500, 1)),
                         [[1.0, 0.0, 0.0], [-0.95, 0.1, 0.0], [0.0, 0.0, 1e-6], [0.89, 0.3, 0.3]]])
    for d in ds:
        z = d / np.linalg.norm(d)
        x = np.array([0.0, -z[2], z[1]]) if abs(z[0]) < 0.9 else np.array([z[2], 0.0, -z[0]])
        x /= np.linalg.norm(x)
        y = np.array([z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]])
        assert np.array_equal(_rotation_z_to(d), np.column_stack([x, y, z]))


def test_a_penetrating_link_measured_again_gets_fcls_value_again():
    """The scene keeps fcl's depth of a penetrating link by its ends (the links every trial of a backbone shares
    come again): measured again, or by a fresh scene, every clearance is the same to the bit."""
    spec = EnvironmentSpec(primitives=(
        PrimitiveSpec("cylinder", radius_m=0.15, length_m=0.6, pose=Pose((0.5, 0.0, 0.0), (0.3, 0.2, 0.0))),))
    rng = np.random.default_rng(5)
    points = np.cumsum(rng.normal(0.0, 0.1, (40, 9, 3)), axis=1) + np.array([0.3, 0.0, 0.0])
    points[:, :4] = points[0, :4]  # the first links shared by every arm
    scene = CollisionScene(spec, 0.02)
    first = scene.clearance_batch(points)
    assert (first < -0.02).sum() > 5 and len(scene._depths) > 0
    for again in (scene.clearance_batch(points), CollisionScene(spec, 0.02).clearance_batch(points)):
        np.testing.assert_array_equal(again, first)
    np.testing.assert_array_equal(scene.link_clearances(points[3]), CollisionScene(spec, 0.02).link_clearances(points[3]))


def test_a_batch_with_a_coordinate_not_finite_is_refused_not_crashed():
    """A link with a NaN end whose other end is inside a cylinder reached fcl with a NaN capsule, which crashed
    the process: the batch now refuses it, as the single arm's clearance does."""
    spec = EnvironmentSpec(primitives=(
        PrimitiveSpec("cylinder", radius_m=0.15, length_m=0.6, pose=Pose((0.5, 0.0, 0.0), (0.3, 0.2, 0.0))),))
    scene = CollisionScene(spec, 0.02)
    points = np.array([[[0.5, -0.3, 0.0], [0.5, 0.0, 0.0], [0.5, 0.0, 0.1]]])
    assert scene.clearance_batch(points)[0] < -0.02  # (the link into the cylinder, measured by fcl)
    for bad in (np.nan, np.inf):
        points[0, 2, 2] = bad
        with pytest.raises(InvalidInputError, match="finite"):
            scene.clearance_batch(points)
