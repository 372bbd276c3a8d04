"""The geometry around the arm, built from :mod:`hyperik.clearance.environment` specifications with trimesh,
in the base frame (m): the truss's struts (their axes for the collision model; their surface, with a ball of
the strut radius at every node, the same union of round-ended struts, for display and export), meshes,
primitives.
"""

from __future__ import annotations

from itertools import product
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hyperik.clearance.environment import EnvironmentSpec, MeshSpec, PrimitiveSpec, TrussSpec

if TYPE_CHECKING:  # imported by the functions that build surfaces: the struts' axes need no trimesh
    import trimesh

CYLINDER_SECTIONS = 32
SPHERE_SUBDIVISIONS = 3
NODE_SUBDIVISIONS = 2


def transform_points(T_base_local: np.ndarray, p_local: np.ndarray) -> np.ndarray:
    """Map points (..., 3) from a local frame to the base frame with the (4, 4) transform ``T_base_local``."""
    p_local = np.asarray(p_local, dtype=float)
    return p_local @ T_base_local[:3, :3].T + T_base_local[:3, 3]


def truss_struts(spec: TrussSpec) -> tuple[np.ndarray, np.ndarray]:
    """Strut axes of a truss: end points (S, 2, 3) in the base frame (m) and radii (S,) (m).

    The truss fills [0, nx a] x [0, ny a] x [0, nz a] in its local frame, its nodes the grid points (i a, j a,
    k a).  The struts, in this order: every bay edge once, along x, then y, then z, each group by node index
    (i, j, k), i slowest; with ``diagonals``, one across every outer bay face, for the faces normal to x, then
    y, then z, the low side then the high, by the in-face bay indices (u, v) of the cyclic axes (x: y, z; y:
    z, x; z: x, y), zig-zag: u + v even from (low u, low v) to (high u, high v), odd from (high u, low v) to
    (low u, high v).  A 3 x 1 x 1 truss has 28 edges and 14 diagonals."""
    n = np.array(spec.bays)
    a = spec.bay_size_m
    ends_local: list[tuple[np.ndarray, np.ndarray]] = []
    for axis in range(3):
        step = np.eye(3, dtype=int)[axis]
        counts = n + 1
        counts[axis] = n[axis]
        for ijk in product(*(range(c) for c in counts)):
            start = np.array(ijk)
            ends_local.append((start * a, (start + step) * a))
    if spec.diagonals:
        for axis in range(3):
            u_axis, v_axis = (axis + 1) % 3, (axis + 2) % 3
            for side in (0, n[axis]):
                for u, v in product(range(n[u_axis]), range(n[v_axis])):
                    low = np.zeros(3)
                    low[axis], low[u_axis], low[v_axis] = side, u, v
                    du, dv = np.eye(3)[u_axis], np.eye(3)[v_axis]
                    if (u + v) % 2 == 0:
                        ends_local.append((low * a, (low + du + dv) * a))
                    else:
                        ends_local.append(((low + du) * a, (low + dv) * a))
    ends = transform_points(spec.pose.T_base_local, np.array(ends_local, dtype=float))
    return ends, np.full(len(ends), spec.strut_radius_m)


def truss_nodes(spec: TrussSpec) -> np.ndarray:
    """(N, 3) truss node positions in the base frame (m): every grid point (i a, j a, k a), i slowest."""
    n = spec.bays
    grid = np.array(list(product(range(n[0] + 1), range(n[1] + 1), range(n[2] + 1))), dtype=float)
    return transform_points(spec.pose.T_base_local, grid * spec.bay_size_m)


def truss_mesh(
    spec: TrussSpec, sections: int = CYLINDER_SECTIONS, node_subdivisions: int = NODE_SUBDIVISIONS
) -> trimesh.Trimesh:
    """Surface of the truss in the base frame: one closed cylinder of ``sections`` sides per strut and one ball
    (an icosphere of ``node_subdivisions``) of the strut radius per node, overlapping: their union is the
    collision model's round-ended struts within the tessellation (4 ``sections`` triangles a strut, 20 *
    4**``node_subdivisions`` a node)."""
    import trimesh

    ends, radii = truss_struts(spec)
    parts = [trimesh.creation.cylinder(radius=r, segment=seg, sections=sections) for seg, r in zip(ends, radii)]
    ball = trimesh.creation.icosphere(subdivisions=node_subdivisions, radius=spec.strut_radius_m)
    parts += [ball.copy().apply_translation(node) for node in truss_nodes(spec)]
    return trimesh.util.concatenate(parts)


def load_mesh(spec: MeshSpec, base_dir: Path) -> trimesh.Trimesh:
    """The mesh file of ``spec`` (its path from ``base_dir``, the mission file's folder, unless absolute),
    cleaned, in metres and posed: a copy of its cached model (:func:`hyperik.clearance.meshes.mesh_model`)."""
    from hyperik.clearance.meshes import mesh_model

    return mesh_model(spec, base_dir).mesh.copy()


def primitive_mesh(spec: PrimitiveSpec) -> trimesh.Trimesh:
    """Surface of a box, sphere or cylinder primitive, posed in the base frame."""
    import trimesh

    if spec.kind == "box":
        mesh = trimesh.creation.box(extents=spec.size_m)
    elif spec.kind == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIVISIONS, radius=spec.radius_m)
    else:
        mesh = trimesh.creation.cylinder(radius=spec.radius_m, height=spec.length_m, sections=64)
    return mesh.apply_transform(spec.pose.T_base_local)


def scene_mesh(env: EnvironmentSpec, base_dir: Path = Path(".")) -> trimesh.Trimesh | None:
    """Everything in ``env`` as one mesh in the base frame (for export as ``scene.stl``), or None if empty."""
    import trimesh

    parts = [truss_mesh(env.truss)] if env.truss is not None else []
    parts.extend(load_mesh(m, base_dir) for m in env.meshes)
    parts.extend(primitive_mesh(p) for p in env.primitives)
    return trimesh.util.concatenate(parts) if parts else None
