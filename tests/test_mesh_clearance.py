"""Clearance to meshes through their compiled tree: inside, outside and on the surface of a closed mesh, closed
parts that overlap, an open sheet, the depth against analytic values, continuity through contact, units,
cleaning and the cache of models; the tree's queries against brute-force references."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
from mesh_distance import mesh_distance_along_segment

from hyperik.clearance import meshes
from hyperik.clearance.bvh import build_tree
from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.environment import EnvironmentSpec, MeshSpec, Pose, TrussSpec
from hyperik.clearance.mesh_clearance import (
    DISTANCE_SLACK_M,
    mesh_least_clearances,
    mesh_link_clearances,
    point_winding,
)
from hyperik.clearance.mesh_queries import (
    point_distance,
    segment_crossings,
    segment_distance,
    winding_numbers,
)
from hyperik.clearance.scene import truss_mesh
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics

R_LINK = 0.0225


def _scene(tmp_path: Path, mesh: trimesh.Trimesh, name: str = "part.stl", **spec) -> CollisionScene:
    mesh.export(tmp_path / name)
    return CollisionScene(EnvironmentSpec(meshes=(MeshSpec(path=Path(name), **spec),)), R_LINK, tmp_path)


def _link(a, b) -> np.ndarray:
    return np.array([a, b], dtype=float)


def _brute_winding(points: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Generalised winding number as the plain sum of every triangle's solid angle (the reference)."""
    rel = tri[None, :, :, :] - points[:, None, None, :]
    a, b, c = rel[:, :, 0], rel[:, :, 1], rel[:, :, 2]
    la, lb, lc = (np.linalg.norm(v, axis=-1) for v in (a, b, c))
    num = np.einsum("...i,...i", a, np.cross(b, c))
    den = la * lb * lc + np.einsum("...i,...i", a, b) * lc + np.einsum("...i,...i", a, c) * lb
    den += np.einsum("...i,...i", b, c) * la
    return np.arctan2(num, den).sum(axis=1) / (2 * np.pi)


# ---------------------------------------------------------------------------------------------------------
# the tree's queries against references


def test_fast_winding_number_matches_the_brute_force_sum():
    mesh = trimesh.creation.icosphere(subdivisions=4, radius=0.3)
    tree = build_tree(mesh.triangles, closed=True)
    rng = np.random.default_rng(3)
    points = np.concatenate([rng.uniform(-0.6, 0.6, (200, 3)), mesh.vertices[:50] * (1 + rng.normal(0, 0.01, (50, 1)))])
    fast = winding_numbers(tree, points)
    exact = _brute_winding(points, mesh.triangles)
    assert np.max(np.abs(fast - exact)) < 0.05
    assert np.array_equal(fast > 0.5, exact > 0.5)


def test_distances_match_trimesh_on_a_truss_of_long_thin_triangles():
    truss = TrussSpec(bay_size_m=0.5, bays=(2, 1, 1), strut_radius_m=0.01)
    mesh = truss_mesh(truss, sections=96, node_subdivisions=2)
    tree = build_tree(mesh.triangles, closed=True)
    rng = np.random.default_rng(4)
    points = rng.uniform(mesh.bounds[0] - 0.05, mesh.bounds[1] + 0.05, (60, 3))
    tri = mesh.triangles
    reference = [np.linalg.norm(trimesh.triangles.closest_point(tri, np.broadcast_to(x, (len(tri), 3))) - x, axis=1).min()
                 for x in points]
    assert np.allclose([point_distance(tree, x, np.inf, 0.0)[0] for x in points], reference, atol=1e-12)
    ends = points + rng.normal(0, 0.08, points.shape)
    for a, b in zip(points[:12], ends[:12]):
        reference = mesh_distance_along_segment(mesh, a, b)  # sampled every 0.5 mm: at or above the exact one
        exact = segment_distance(tree, a, b, np.inf, 0.0)
        assert exact <= reference + 1e-12 and exact > reference - 1e-4
        # a cutoff below the distance gives the cutoff, one above it the exact value; a slack at most the slack
        assert segment_distance(tree, a, b, 0.5 * exact, 0.0) == 0.5 * exact
        assert segment_distance(tree, a, b, exact + 0.01, 0.0) == exact
        assert exact <= segment_distance(tree, a, b, np.inf, 1e-5) <= exact + 1e-5


def test_a_line_through_shared_edges_and_corners_crosses_once():
    # through a cube's face centres (on the diagonal edge of the two triangles of each face), through two
    # opposite corners, through a corner and a face centre
    tree = build_tree(trimesh.creation.box(extents=(0.2, 0.2, 0.2)).triangles, closed=True)
    t, s = np.empty(16), np.empty(16, np.int64)
    lines = (([0, -0.3, 0], [0, 0.3, 0]), ([-0.3, -0.3, -0.3], [0.3, 0.3, 0.3]), ([0.2, 0.15, 0.15], [-0.2, -0.05, -0.05]))
    for a, b in lines:
        n, change = segment_crossings(tree, np.array(a, float), np.array(b, float), t, s)
        assert change == 0
        assert n == 2 and sorted(s[:n]) == [-1, 1]
    # along an edge of the cube: it grazes the surface, in and out or not at all
    n, change = segment_crossings(tree, np.array([-0.3, 0.1, 0.1]), np.array([0.3, 0.1, 0.1]), t, s)
    assert change == 0 and n in (0, 2)
    n, change = segment_crossings(tree, np.array([0, -0.3, 0.0]), np.zeros(3), t, s)
    assert (n, change) == (1, 1)


# ---------------------------------------------------------------------------------------------------------
# a closed mesh: inside, outside, on the surface; the depth against analytic values


def test_points_inside_outside_and_on_a_closed_mesh():
    tree = build_tree(trimesh.creation.box(extents=(0.2, 0.2, 0.2)).triangles, closed=True)
    inside = [[0, 0, 0], [0.09, -0.09, 0.05], [0.0999, 0, 0]]
    outside = [[0.1001, 0, 0], [0.3, 0, 0], [0, 0, -0.2], [0.5, 0.5, 0.5]]
    assert [point_winding(tree, np.array(x, float)) for x in inside] == [1, 1, 1]
    assert [point_winding(tree, np.array(x, float)) for x in outside] == [0, 0, 0, 0]


def test_link_on_the_surface_and_apart_from_a_closed_box(tmp_path: Path):
    scene = _scene(tmp_path, trimesh.creation.box(extents=(0.2, 0.2, 0.2)))
    # axis lying on the face x = 0.1: the capsule overlaps by its radius; just off it; farther
    assert np.isclose(scene.link_clearances(_link([0.1, -0.05, 0], [0.1, 0.05, 0]))[0], -R_LINK, atol=1e-9)
    assert np.isclose(scene.link_clearances(_link([0.1 + 1e-6, -0.05, 0], [0.1 + 1e-6, 0.05, 0]))[0], 1e-6 - R_LINK)
    # diagonal to a corner: the distance from the link's end to the corner (0.1, 0.1, 0.1)
    end = np.array([0.2, 0.2, 0.2])
    value = scene.link_clearances(_link(end, end + [0.1, 0.05, 0.2]))[0]
    assert np.isclose(value, np.linalg.norm(end - 0.1) - R_LINK, atol=1e-9)


def test_the_compiled_checks_see_meshes_as_a_tuple_of_trees_and_none_without(tmp_path: Path):
    scene = _scene(tmp_path, trimesh.creation.box(extents=(0.2, 0.2, 0.2)))
    assert scene.obstacles.mesh_count == 1 and scene.obstacles.meshes == (scene.meshes[0].tree,)
    plain = CollisionScene(EnvironmentSpec(truss=TrussSpec(bay_size_m=0.5, bays=(1, 1, 1))), R_LINK)
    assert plain.obstacles.mesh_count == 0 and plain.obstacles.meshes is None  # (no mesh query compiled)


@pytest.mark.parametrize("offset_m", [0.0, 0.003, 0.006, 0.0095])
def test_depth_of_a_capsule_in_a_meshed_cylinder(tmp_path: Path, offset_m: float):
    radius, half = 0.01, 0.25
    cylinder = trimesh.creation.cylinder(radius=radius, height=2 * half, sections=256)
    scene = _scene(tmp_path, cylinder)
    # the axis parallel to the cylinder's, offset, wholly inside: deepest radius - offset (the polygon's inner
    # radius is radius cos(pi / 256), 7.5e-7 m less)
    inner = radius * np.cos(np.pi / 256)
    value = scene.link_clearances(_link([offset_m, 0, -0.1], [offset_m, 0, 0.1]))[0]
    assert np.isclose(value, -(inner - offset_m) - R_LINK, atol=1e-5)
    # across it at height 0.05, passing the axis at the offset: deepest nearest the axis, radius - offset deep
    across = scene.link_clearances(_link([-0.1, offset_m, 0.05], [0.1, offset_m, 0.05]))[0]
    assert np.isclose(across, -(inner - offset_m) - R_LINK, atol=2e-5)


def test_depth_of_a_capsule_in_a_meshed_box(tmp_path: Path):
    scene = _scene(tmp_path, trimesh.creation.box(extents=(0.4, 0.2, 0.1)))
    # along x at (y, z): the deepest point is the middle, min(0.1 - |y|, 0.05 - |z|, 0.2 - |x|) deep
    for y, z, length in ((0.0, 0.0, 0.2), (0.06, 0.01, 0.2), (0.02, -0.03, 0.36)):
        value = scene.link_clearances(_link([-length / 2, y, z], [length / 2, y, z]))[0]
        assert np.isclose(value, -min(0.1 - abs(y), 0.05 - abs(z), 0.2) - R_LINK, atol=2e-5)


# ---------------------------------------------------------------------------------------------------------
# continuity through contact


def test_clearance_is_continuous_through_contact_with_a_closed_mesh(tmp_path: Path):
    ball = trimesh.creation.icosphere(subdivisions=5, radius=0.1)
    scene = _scene(tmp_path, ball)
    heights = np.arange(0.2, -0.05, -0.0005)
    values = np.array([scene.link_clearances(_link([-0.15, 0, h], [0.15, 0, h]))[0] for h in heights])
    # apart and inside alike: the axis is |h| - 0.1 from the sphere at its nearest/deepest point
    assert np.allclose(values, np.abs(heights) - 0.1 - R_LINK, atol=2e-4)
    assert np.max(np.abs(np.diff(values))) <= 0.0005 + 1e-6
    assert np.all(np.diff(values[heights > 0]) < 0)


# ---------------------------------------------------------------------------------------------------------
# overlapping closed parts, an open sheet


def test_overlapping_closed_parts_count_as_their_union(tmp_path: Path):
    a = trimesh.creation.box(extents=(0.4, 0.1, 0.1))
    b = trimesh.creation.box(extents=(0.1, 0.1, 0.4))
    ball = trimesh.creation.icosphere(subdivisions=3, radius=0.08)
    union = trimesh.util.concatenate([a, b, ball])
    tree = build_tree(union.triangles, closed=meshes.closed_surface(union.faces))
    assert tree.closed
    points = {(0, 0, 0): 3, (0.15, 0, 0): 1, (0, 0, 0.15): 1, (0.04, 0.03, 0.03): 3, (0.06, 0.03, 0.03): 2, (0, 0.07, 0): 1,
              (0.15, 0.1, 0): 0, (0.3, 0, 0): 0}
    for x, winding in points.items():
        assert point_winding(tree, np.array(x, float)) == winding
    scene = _scene(tmp_path, union)
    # a link in the bar beyond the cross and the ball: 0.05 deep (at x = 0.14, from the bar's sides and end and
    # the ball alike); one that runs from the bar into the ball,
    # crossing inner surfaces only, stays negative all along
    assert np.isclose(scene.link_clearances(_link([0.12, 0, 0], [0.18, 0, 0]))[0], -0.05 - R_LINK, atol=2e-5)
    inner = scene.link_clearances(_link([0.15, 0, 0], [0, 0, 0.15]))[0]
    assert inner < -R_LINK - 0.01
    # apart from all: the distance to the nearest part
    assert np.isclose(scene.link_clearances(_link([0.3, -0.1, 0], [0.3, 0.1, 0]))[0], 0.1 - R_LINK, atol=1e-9)


def test_open_sheet_has_no_inside_and_warns(tmp_path: Path):
    sheet = trimesh.Trimesh(vertices=[[0, -1, -1], [0, 1, -1], [0, 1, 1], [0, -1, 1]], faces=[[0, 1, 2], [0, 2, 3]])
    scene = _scene(tmp_path, sheet, name="sheet.stl")
    model = scene.meshes[0]
    assert not model.closed and len(model.warnings) == 1 and "sheet.stl" in model.warnings[0]
    assert "open" in model.warnings[0]
    assert not model.tree.closed
    for x in (-0.01, 0.01, 0.5):
        assert point_winding(model.tree, np.array([x, 0.2, 0.3])) == 0
    # crossing it: the axis touches the surface; parallel to it: the distance
    assert np.isclose(scene.link_clearances(_link([-0.1, 0, 0], [0.1, 0, 0]))[0], -R_LINK, atol=1e-9)
    assert np.isclose(scene.link_clearances(_link([0.03, -0.1, 0], [0.03, 0.1, 0]))[0], 0.03 - R_LINK, atol=1e-9)


def test_an_almost_closed_box_keeps_its_inside_and_warns(tmp_path: Path):
    box = trimesh.creation.box(extents=(0.2, 0.2, 0.2))
    keep = np.ones(len(box.faces), bool)
    keep[np.argmax(box.triangles_center[:, 2])] = False  # one triangle of the top face missing
    holed = trimesh.Trimesh(box.vertices, box.faces[keep], process=False)
    scene = _scene(tmp_path, holed, name="holed.stl")
    assert not scene.meshes[0].closed and scene.meshes[0].warnings
    # the winding number in the middle is 1 - (1/12 of the full angle missing): still inside
    assert np.isclose(scene.link_clearances(_link([0, -0.02, 0], [0, 0.02, 0]))[0], -0.1 - R_LINK, atol=2e-5)
    assert np.isclose(scene.link_clearances(_link([0.15, -0.02, 0], [0.15, 0.02, 0]))[0], 0.05 - R_LINK, atol=1e-9)


# ---------------------------------------------------------------------------------------------------------
# cleaning: degenerate, repeated and inverted triangles; units; the cache


def test_degenerate_repeated_and_inverted_triangles_keep_the_inside(tmp_path: Path):
    box = trimesh.creation.box(extents=(0.2, 0.2, 0.2))
    inverted = trimesh.Trimesh(box.vertices, box.faces[:, ::-1], process=False)
    faces = np.concatenate([inverted.faces, inverted.faces[:3], [[0, 0, 1], [2, 2, 2]]])
    dirty = trimesh.Trimesh(box.vertices, faces, process=False)
    scene = _scene(tmp_path, dirty, name="dirty.obj")
    model = scene.meshes[0]
    assert model.closed and not model.warnings
    assert (model.file_triangles, model.triangles) == (17, 12)
    assert np.isclose(scene.link_clearances(_link([0, -0.05, 0], [0, 0.05, 0]))[0], -0.1 - R_LINK, atol=2e-5)
    assert np.isclose(scene.link_clearances(_link([0.15, -0.05, 0], [0.15, 0.05, 0]))[0], 0.05 - R_LINK)


def test_parts_touching_face_to_face_are_one_solid(tmp_path: Path):
    # two cubes sharing the face x = 0, written with shared corners: that face appears twice, once each way
    # round, and bounds nothing (the wall between the parts)
    left = trimesh.creation.box(extents=(0.2, 0.2, 0.2)).apply_translation([-0.1, 0, 0])
    right = left.copy().apply_transform(np.diag([-1.0, 1.0, 1.0, 1.0]))  # its mirror: the same wall triangles
    both = trimesh.util.concatenate([left, right])
    both.merge_vertices()
    scene = _scene(tmp_path, both, name="pair.stl")
    model = scene.meshes[0]
    assert model.closed and (model.file_triangles, model.triangles) == (24, 20)
    # a link lying across the wall, in the middle: 0.1 deep all along (the wall is no surface)
    assert np.isclose(scene.link_clearances(_link([-0.05, 0, 0], [0.05, 0, 0]))[0], -0.1 - R_LINK, atol=4e-5)


def test_a_file_in_millimetres(tmp_path: Path):
    box_mm = trimesh.creation.box(extents=(200.0, 200.0, 200.0))
    pose = Pose(origin_m=(0.5, 0.0, 0.0))
    in_mm = _scene(tmp_path, box_mm, name="box_mm.stl", unit="mm", pose=pose)
    in_m = _scene(tmp_path, trimesh.creation.box(extents=(0.2, 0.2, 0.2)), name="box_m.stl", pose=pose)
    links = [_link([0.5, -0.05, 0], [0.5, 0.05, 0]), _link([0.75, -0.05, 0.1], [0.8, 0.05, 0.1])]
    for pts in links:
        assert np.isclose(in_mm.link_clearances(pts)[0], in_m.link_clearances(pts)[0], atol=1e-9)
    assert np.isclose(in_mm.link_clearances(links[1])[0], 0.15 - R_LINK, atol=1e-9)
    assert in_mm.meshes[0].record()["unit"] == "mm"
    with pytest.raises(InvalidInputError, match="unit: must be one of m, mm, in, got 'ft'"):
        MeshSpec(path=Path("box_mm.stl"), unit="ft")


def test_bounds_of_a_mesh_are_in_metres_and_placed(tmp_path: Path):
    # the box around the obstacles (the guided retreat leaves it) reads the mesh as placed and scaled
    scene = _scene(tmp_path, trimesh.creation.box(extents=(200.0, 100.0, 50.0)), name="box_mm.stl", unit="mm",
                   pose=Pose(origin_m=(0.5, 0.0, 0.2)))
    assert scene.bounds_m == pytest.approx(np.array([[0.4, -0.05, 0.175], [0.6, 0.05, 0.225]]), abs=1e-12)


def test_models_are_cached_by_content_pose_and_unit(tmp_path: Path):
    trimesh.creation.box(extents=(0.2, 0.2, 0.2)).export(tmp_path / "box.stl")
    spec = MeshSpec(path=Path("box.stl"))
    first = meshes.mesh_model(spec, tmp_path)
    assert meshes.mesh_model(MeshSpec(path=tmp_path / "box.stl"), tmp_path) is first
    assert meshes.mesh_model(MeshSpec(path=Path("box.stl"), unit="mm"), tmp_path) is not first
    moved = meshes.mesh_model(MeshSpec(path=Path("box.stl"), pose=Pose(origin_m=(1, 0, 0))), tmp_path)
    assert np.allclose(moved.mesh.bounds, first.mesh.bounds + [1, 0, 0])
    trimesh.creation.box(extents=(0.4, 0.2, 0.2)).export(tmp_path / "box.stl")  # the file changes
    changed = meshes.mesh_model(spec, tmp_path)
    assert changed is not first and np.allclose(changed.mesh.extents, [0.4, 0.2, 0.2])


# ---------------------------------------------------------------------------------------------------------
# the batched queries of arms


def test_least_clearance_of_arms_is_exact_below_the_bound():
    truss = TrussSpec(bay_size_m=0.5, bays=(2, 1, 1), strut_radius_m=0.01, pose=Pose(origin_m=(0.35, -0.1, -0.15)))
    tree = build_tree(truss_mesh(truss, sections=64, node_subdivisions=2).triangles, closed=True)
    chain = Chain(dof=20, link_length_m=0.15)
    rng = np.random.default_rng(5)
    arms = np.stack([forward_kinematics(chain, q).p_base_points for q in rng.uniform(-0.8, 0.8, (40, 20))])
    links = mesh_link_clearances(arms, tree, R_LINK, DISTANCE_SLACK_M, np.inf)
    for cap in (0.03, 0.0, -0.02, np.inf):
        least = mesh_least_clearances(arms, tree, R_LINK, np.full(len(arms), cap))
        assert np.allclose(least, np.minimum(links.min(axis=1), cap), atol=1e-12)
