"""An independent distance check: points sampled along a segment against the triangles of a mesh (trimesh),
with no use of hyperik's collision code."""

import numpy as np
import trimesh


def _distances_to_triangles(tri: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(P,) distance from points x (P, 3) to the nearest of the triangles (T, 3, 3), by trimesh."""
    i, k = np.meshgrid(np.arange(len(x)), np.arange(len(tri)), indexing="ij")
    closest = trimesh.triangles.closest_point(tri[k.ravel()], x[i.ravel()])
    return np.linalg.norm(closest - x[i.ravel()], axis=1).reshape(len(x), len(tri)).min(axis=1)


def mesh_distance_along_segment(mesh: trimesh.Trimesh, a: np.ndarray, b: np.ndarray) -> float:
    """Least distance (m) from points every 0.5 mm along a-b to the triangles of ``mesh``.

    Points every 5 mm first: their least distance bounds the triangles worth testing, and since a distance
    changes by at most 2.5 mm between them, only the stretches within 5 mm of that least distance are sampled
    finely."""
    tri = mesh.triangles
    coarse_t = np.linspace(0.0, 1.0, int(np.ceil(np.linalg.norm(b - a) / 0.005)) + 1)
    probe = a + coarse_t[::6, None] * (b - a)
    bound = _distances_to_triangles(tri, probe).min()
    lo, hi = np.minimum(a, b) - bound, np.maximum(a, b) + bound
    tri = tri[np.all((tri.max(axis=1) >= lo) & (tri.min(axis=1) <= hi), axis=1)]
    coarse = _distances_to_triangles(tri, a + coarse_t[:, None] * (b - a))
    step = coarse_t[1]
    fine_t = np.concatenate(
        [np.linspace(t - step, t + step, 21) for t in coarse_t[coarse <= coarse.min() + 0.005]]
    )
    fine_t = np.clip(fine_t, 0.0, 1.0)
    return float(_distances_to_triangles(tri, a + fine_t[:, None] * (b - a)).min())
