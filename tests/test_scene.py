"""Environment geometry: truss struts, mesh loading, primitives and the exported scene mesh."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from hyperik.clearance.collision import segment_segment_distance
from hyperik.clearance.environment import EnvironmentSpec, MeshSpec, Pose, PrimitiveSpec, TrussSpec
from hyperik.clearance.scene import (
    load_mesh,
    primitive_mesh,
    scene_mesh,
    truss_mesh,
    truss_nodes,
    truss_struts,
)
from hyperik.errors import InvalidInputError


def _undirected(ends: np.ndarray) -> set[tuple]:
    keys = set()
    for a, b in np.round(ends, 9):
        keys.add(tuple(sorted((tuple(a), tuple(b)))))
    return keys


@pytest.mark.parametrize(
    ("bays", "diagonals", "count"),
    [
        # edges: along x 3*2*2, along y 4*1*2, along z 4*2*1; diagonals: 2*(1*1 + 1*3 + 3*1)
        ((3, 1, 1), True, 12 + 8 + 8 + 14),
        ((3, 1, 1), False, 28),
        # edges: 2*3*2 + 3*2*2 + 3*3*1; outer faces: 2*(2*1 + 1*2 + 2*2)
        ((2, 2, 1), True, 12 + 12 + 9 + 16),
        ((1, 1, 1), True, 12 + 6),
    ],
)
def test_truss_strut_count(bays, diagonals, count):
    ends, radii = truss_struts(TrussSpec(bay_size_m=0.4, bays=bays, diagonals=diagonals))
    assert ends.shape == (count, 2, 3)
    assert radii.shape == (count,)
    assert len(_undirected(ends)) == count, "a strut appears twice"


def test_truss_struts_are_bay_edges_and_outer_face_diagonals():
    a = 0.4
    spec = TrussSpec(bay_size_m=a, bays=(2, 2, 1), strut_radius_m=0.01)
    ends, radii = truss_struts(spec)
    assert np.all(radii == 0.01)
    grid = ends / a
    assert np.allclose(grid, np.round(grid)), "every strut ends at a truss node"
    lengths = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
    edge = np.isclose(lengths, a)
    diagonal = np.isclose(lengths, a * np.sqrt(2))
    assert np.all(edge | diagonal)
    assert edge.sum() == 33
    extent = np.array(spec.bays) * a
    for p, q in ends[diagonal]:
        on_outer_plane = [
            np.isclose(p[k], q[k]) and (np.isclose(p[k], 0) or np.isclose(p[k], extent[k])) for k in range(3)
        ]
        assert any(on_outer_plane), f"diagonal {p} -> {q} is not on an outer face"
    # the central vertical edge of the 2 x 2 layout is shared by four bays and present once
    centre = (tuple(np.round([a, a, 0.0], 9)), tuple(np.round([a, a, a], 9)))
    assert centre in _undirected(ends)


def test_truss_pose_moves_struts_and_nodes():
    pose = Pose(origin_m=(1.0, 2.0, 3.0), rpy_rad=(0.0, 0.0, np.pi / 2))
    spec = TrussSpec(bay_size_m=0.4, bays=(3, 1, 1), pose=pose)
    ends, _ = truss_struts(spec)
    pts = ends.reshape(-1, 3)
    # yaw 90 deg maps local x to base y and local y to base -x
    assert np.allclose(pts.min(axis=0), [1.0 - 0.4, 2.0, 3.0])
    assert np.allclose(pts.max(axis=0), [1.0, 2.0 + 1.2, 3.0 + 0.4])
    nodes = truss_nodes(spec)
    assert nodes.shape == (4 * 2 * 2, 3)
    assert np.allclose(nodes.min(axis=0), pts.min(axis=0))


def test_truss_mesh_covers_struts_and_nodes():
    spec = TrussSpec(bay_size_m=0.4, bays=(3, 1, 1), strut_radius_m=0.01)
    mesh = truss_mesh(spec)
    assert np.allclose(mesh.bounds, [[-0.01, -0.01, -0.01], [1.21, 0.41, 0.41]], atol=1e-9)
    # every vertex lies within the strut radius of some strut axis, and the surface reaches that radius
    ends, _ = truss_struts(spec)
    v = mesh.vertices
    d = segment_segment_distance(ends[:, 0], ends[:, 1], v[:, None], v[:, None]).min(axis=1)
    assert np.all(d <= 0.01 + 1e-9)
    assert np.isclose(d.max(), 0.01)


def test_load_mesh_resolves_relative_path_and_poses(tmp_path: Path):
    trimesh.creation.box(extents=(0.2, 0.4, 0.6)).export(tmp_path / "panel.stl")
    spec = MeshSpec(path=Path("panel.stl"), pose=Pose(origin_m=(1.0, 0.0, 0.0), rpy_rad=(0.0, 0.0, np.pi / 2)))
    mesh = load_mesh(spec, tmp_path)
    assert len(mesh.faces) == 12
    assert np.allclose(mesh.bounds, [[0.8, -0.1, -0.3], [1.2, 0.1, 0.3]])


def test_load_mesh_missing_file_names_the_path(tmp_path: Path):
    with pytest.raises(InvalidInputError, match="nothere.stl"):
        load_mesh(MeshSpec(path=Path("nothere.stl")), tmp_path)


def test_load_mesh_unreadable_or_empty_file(tmp_path: Path):
    (tmp_path / "junk.stl").write_bytes(b"\x00\x01 this is not a mesh" * 3)
    with pytest.raises(InvalidInputError, match="junk.stl"):
        load_mesh(MeshSpec(path=Path("junk.stl")), tmp_path)
    (tmp_path / "points.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    with pytest.raises(InvalidInputError, match="points.obj"):
        load_mesh(MeshSpec(path=Path("points.obj")), tmp_path)


def test_primitive_meshes_are_posed():
    pose = Pose(origin_m=(0.5, 0.0, 0.0), rpy_rad=(np.pi / 2, 0.0, 0.0))
    box = primitive_mesh(PrimitiveSpec(kind="box", size_m=(0.1, 0.2, 0.3), pose=pose))
    # roll 90 deg maps local y to base z and local z to base -y
    assert np.allclose(box.bounds, [[0.45, -0.15, -0.1], [0.55, 0.15, 0.1]])
    sphere = primitive_mesh(PrimitiveSpec(kind="sphere", radius_m=0.2, pose=pose))
    assert np.allclose(np.linalg.norm(sphere.vertices - [0.5, 0.0, 0.0], axis=1), 0.2)
    cylinder = primitive_mesh(PrimitiveSpec(kind="cylinder", radius_m=0.1, length_m=0.6, pose=pose))
    assert np.allclose(cylinder.bounds[:, 1], [-0.3, 0.3])
    assert cylinder.is_watertight


def test_scene_mesh_concatenates_everything(tmp_path: Path):
    assert scene_mesh(EnvironmentSpec()) is None
    trimesh.creation.box(extents=(0.1, 0.1, 0.1)).export(tmp_path / "cube.stl")
    truss = TrussSpec(bays=(1, 1, 1))
    env = EnvironmentSpec(
        truss=truss,
        meshes=(MeshSpec(path=Path("cube.stl"), pose=Pose(origin_m=(2.0, 0.0, 0.0))),),
        primitives=(PrimitiveSpec(kind="sphere", radius_m=0.1, pose=Pose(origin_m=(0.0, 0.0, -1.0))),),
    )
    mesh = scene_mesh(env, tmp_path)
    parts = [truss_mesh(truss), load_mesh(env.meshes[0], tmp_path), primitive_mesh(env.primitives[0])]
    assert len(mesh.faces) == sum(len(p.faces) for p in parts)
    assert np.allclose(mesh.bounds, [[-0.1, -0.1, -1.1], [2.05, 0.41, 0.41]], atol=1e-9)
