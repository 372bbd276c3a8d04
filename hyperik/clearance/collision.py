"""Signed clearance between the arm and its environment, and between the arm's own links.

The arm is its axis polyline ``points`` (M+1, 3) m in the base frame, link j (0-based)
``points[j]..points[j+1]``, a capsule of radius ``link_radius_m``; names for people count from 1 ("link 1",
"truss strut 1", "box 2").  A clearance is the distance between the surfaces apart and minus the penetration
depth where they overlap: continuous through contact, never a sentinel.  Capsules (struts, spheres) and boxes
are exact; cylinders by golden section apart and fcl's EPA depth of the capsule where the axis enters; meshes
through their own tree (:mod:`hyperik.clearance.mesh_clearance`).  Self clearance is between links at least
two apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from hyperik.clearance.capsules import (
    Capsules,
    capsule_terms,
    capsules,
    least_clearances,
    link_clearances,
    segment_distances,
    self_clearances,
)
from hyperik.clearance.environment import EnvironmentSpec, positive_number
from hyperik.clearance.gradients import FD_STEP_M, end_point_gradients, perturbed_arms
from hyperik.clearance.mesh_clearance import DISTANCE_SLACK_M, mesh_least_clearances, mesh_link_clearances
from hyperik.clearance.primitives import (
    box_distances,
    cylinder_distances,
    least_to_primitives,
    segment_box_distances,
    segment_cylinder_distances,
)
from hyperik.clearance.scene import truss_struts
from hyperik.errors import InvalidInputError

if TYPE_CHECKING:  # fcl (cylinders) and trimesh (meshes) are imported by the scenes that have them
    import fcl

    from hyperik.clearance.meshes import MeshModel

TERM_PAD_M = 10 * FD_STEP_M  # terms are exact this far above their bound (a perturbed end moves FD_STEP_M)
DEPTH_MEMO = 4096  # penetrating links whose fcl depth a scene keeps (then it forgets them all)
BATCH_ARMS = 1024  # arms a pass of the capped batch's boxes, cylinders and meshes measures at most


def _over_rows(kernel, vectors: tuple, scalars: tuple = ()) -> np.ndarray:
    """``kernel`` over the rows of ``vectors`` (..., 3) and ``scalars`` (...), broadcast together: (...)."""
    vectors = [np.asarray(x, dtype=float) for x in vectors]
    scalars = [np.asarray(x, dtype=float) for x in scalars]
    shape = np.broadcast_shapes(*(v.shape[:-1] for v in vectors), *(x.shape for x in scalars))
    flat = [np.ascontiguousarray(np.broadcast_to(v, (*shape, 3)).reshape(-1, 3)) for v in vectors]
    flat += [np.ascontiguousarray(np.broadcast_to(x, shape).reshape(-1)) for x in scalars]
    return kernel(*flat).reshape(shape)


def segment_segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Distance (m) between segments p1-q1 and p2-q2, arrays (..., 3) that broadcast; returns (...).  The second
    segment may be a point, the first not."""
    return _over_rows(segment_distances, (p1, q1, p2, q2))


def segment_box_signed_distance(p: np.ndarray, q: np.ndarray, half_m: np.ndarray) -> np.ndarray:
    """Signed distance (m) from segments p-q (..., 3) to boxes |x_i| <= half_m_i (..., 3) in the box frame,
    arrays that broadcast; returns (...): apart the distance, inside minus the translational depth."""
    return _over_rows(segment_box_distances, (p, q, half_m))


def segment_cylinder_signed_distance(p: np.ndarray, q: np.ndarray, radius_m, half_length_m) -> np.ndarray:
    """The least signed distance (m) of the points of segments p-q (..., 3) to solid cylinders about the z axis,
    centred, of ``radius_m`` and half length ``half_length_m`` (...), negative inside, arrays that broadcast;
    returns (...) (golden section: never below the true least value, within about 1e-12 of the length)."""
    return _over_rows(segment_cylinder_distances, (p, q), (radius_m, half_length_m))


def _rotation_z_to(d: np.ndarray) -> np.ndarray:
    """(3, 3) rotation whose third column is the unit vector along ``d`` (3,), x from the helper +X (+Y near
    +-X): written out on floats, numpy's cross and norm cost 15 us a call (each norm numpy's own value)."""
    n = math.sqrt(d.dot(d))
    z0, z1, z2 = float(d[0]) / n, float(d[1]) / n, float(d[2]) / n
    x = np.array([0.0, -z2, z1]) if abs(z0) < 0.9 else np.array([z2, 0.0, -z0])  # helper (1, 0, 0), else (0, 1, 0)
    m = math.sqrt(x.dot(x))
    x0, x1, x2 = float(x[0]) / m, float(x[1]) / m, float(x[2]) / m
    return np.array([[x0, z1 * x2 - z2 * x1, z0], [x1, z2 * x0 - z0 * x2, z1], [x2, z0 * x1 - z1 * x0, z2]])


@dataclass(frozen=True)
class ClearanceReport:
    """The worst place of an arm: its clearance (m), the link (1-based; None when nothing is near) and what
    that link meets ("truss strut 12", "box 'panel'", "mesh truss.stl", "link 3")."""

    clearance_m: float
    link: int | None
    against: str

    def __str__(self) -> str:
        if self.link is None:
            return "no obstacle and no pair of non-adjacent links"
        return f"link {self.link} against {self.against}: clearance {self.clearance_m * 1e3:.2f} mm"


class Obstacles(NamedTuple):
    """A scene's obstacles as the compiled functions take them (base frame, m): the capsules, the boxes
    (rotations (K, 3, 3), centres (K, 3), half extents (K, 3)), the cylinders (rotations, centres, radii (K,),
    half lengths (K,)) and the mesh trees: None without meshes (a type of its own, for which no mesh query is
    compiled: a third of the motion check's first compile)."""

    caps: Capsules
    box_R: np.ndarray
    box_c: np.ndarray
    box_half: np.ndarray
    cyl_R: np.ndarray
    cyl_c: np.ndarray
    cyl_radius: np.ndarray
    cyl_half: np.ndarray
    meshes: tuple | None
    mesh_count: int


class CollisionScene:
    """The obstacles of an environment, ready to answer clearance queries for an arm of capsule links;
    ``base_dir`` is the folder relative mesh paths start from (the mission file's).  ``obstacles``: the
    obstacles as the compiled functions take them (:class:`Obstacles`)."""

    def __init__(self, env: EnvironmentSpec, link_radius_m: float, base_dir: Path = Path(".")) -> None:
        self.link_radius_m = positive_number("link_radius_m", link_radius_m)
        self._capsules: dict[float, fcl.CollisionObject] = {}  # one fcl capsule a link length
        self._depths: dict[tuple, float] = {}  # fcl's clearance of penetrating links (by ends and cylinder)
        self._self_pairs: dict[int, np.ndarray] = {}
        ends, radii = truss_struts(env.truss) if env.truss is not None else (np.zeros((0, 2, 3)), np.zeros(0))
        kinds: dict[str, list] = {"sphere": [], "box": [], "cylinder": []}
        for k, prim in enumerate(env.primitives):
            name = f"{prim.kind} {prim.name!r}" if prim.name else f"{prim.kind} {k + 1}"
            kinds[prim.kind].append((name, prim))
        spheres, boxes, cylinders = kinds["sphere"], kinds["box"], kinds["cylinder"]
        self.names = [f"truss strut {k + 1}" for k in range(len(ends))] + [name for name, _ in spheres]
        self._box_offset = len(self.names)  # the boxes, cylinders and meshes follow in ``names``
        self.names += [name for name, _ in boxes + cylinders]
        centres = np.array([p.pose.T_base_local[:3, 3] for _, p in spheres], dtype=float).reshape(-1, 3)
        caps = capsules(
            np.concatenate([ends[:, 0], centres]),
            np.concatenate([ends[:, 1], centres]),
            np.concatenate([radii, [p.radius_m for _, p in spheres]]),
        )
        self._box_T = np.array([p.pose.T_base_local for _, p in boxes], dtype=float).reshape(-1, 4, 4)
        self._cyl_T = np.array([p.pose.T_base_local for _, p in cylinders], dtype=float).reshape(-1, 4, 4)
        self._request = None  # fcl's, for the depth inside a cylinder
        self._cyl_objects = []
        if cylinders:
            import fcl

            self._request = fcl.DistanceRequest(
                enable_nearest_points=False,
                enable_signed_distance=True,
                gjk_solver_type=fcl.GJKSolverType.GST_INDEP,
            )
            self._cyl_objects = [
                fcl.CollisionObject(fcl.Cylinder(p.radius_m, p.length_m), fcl.Transform(T[:3, :3], T[:3, 3]))
                for (_, p), T in zip(cylinders, self._cyl_T)
            ]
        self.meshes: list[MeshModel] = []
        if env.meshes:
            from hyperik.clearance.meshes import mesh_model

            self.meshes = [mesh_model(m, base_dir) for m in env.meshes]
        self.names += [f"mesh {m.path}" for m in env.meshes]
        self.obstacles = Obstacles(
            caps,
            np.ascontiguousarray(self._box_T[:, :3, :3]),
            np.ascontiguousarray(self._box_T[:, :3, 3]),
            np.array([np.array(p.size_m) / 2.0 for _, p in boxes], dtype=float).reshape(-1, 3),
            np.ascontiguousarray(self._cyl_T[:, :3, :3]),
            np.ascontiguousarray(self._cyl_T[:, :3, 3]),
            np.array([p.radius_m for _, p in cylinders], dtype=float),
            np.array([p.length_m for _, p in cylinders], dtype=float) / 2.0,
            tuple(m.tree for m in self.meshes) or None,
            len(self.meshes),
        )
        self._has_other = bool(boxes or cylinders or self.meshes)  # obstacles other than capsules

    def link_clearances(self, points: np.ndarray) -> np.ndarray:
        """(M,) signed clearance (m) of each link to the environment; +inf for an empty environment."""
        return self._environment(self._check_points(points)[None])[0][0]

    def self_clearances(self, points: np.ndarray) -> np.ndarray:
        """(P,) signed clearance (m) of every pair of non-adjacent links, in the order of :meth:`self_pairs`."""
        return self._self(self._check_points(points)[None])[0]

    def self_pairs(self, n_links: int) -> np.ndarray:
        """(P, 2) 0-based link index pairs (i, j), j >= i + 2, that self clearance checks."""
        if n_links not in self._self_pairs:
            i, j = np.triu_indices(n_links, k=2)
            self._self_pairs[n_links] = np.ascontiguousarray(np.column_stack([i, j]), dtype=np.int64)
        return self._self_pairs[n_links]

    def clearance(self, points: np.ndarray) -> float:
        """The least clearance (m) of the arm: to the environment and between non-adjacent links."""
        return float(self.clearance_batch(self._check_points(points)[None])[0])

    def worst(self, points: np.ndarray) -> ClearanceReport:
        """Where the arm is closest to a collision: the clearance, the link and what it meets."""
        points = self._check_points(points)
        (env,), (which,) = self._environment(points[None])
        own = self._self(points[None])[0]
        best = ClearanceReport(np.inf, None, "nothing")
        if len(env) and np.isfinite(env.min()):
            j = int(np.argmin(env))
            best = ClearanceReport(float(env[j]), j + 1, self.names[which[j]])
        if len(own) and own.min() < best.clearance_m:
            k = int(np.argmin(own))
            i, j = self.self_pairs(len(points) - 1)[k]
            best = ClearanceReport(float(own[k]), int(i) + 1, f"link {int(j) + 1}")
        return best

    def clearance_terms_batch(self, points: np.ndarray) -> np.ndarray:
        """(B, M + P) m the terms the least clearance of B arms ``points`` (B, M+1, 3) is the minimum of: each
        link's to its nearest obstacle (+inf for an empty environment), then each of :meth:`self_pairs`."""
        points = _check_arms(points)
        return np.concatenate([self._environment(points)[0], self._self(points)], axis=1)

    def clearance_terms(
        self, points: np.ndarray, points_jac: np.ndarray, below_m: float = np.inf
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The clearance terms below ``below_m`` (m) of one arm, its axis ``points`` (M+1, 3) m with Jacobians
        ``points_jac`` (M+1, 3, n) m/rad, and their joint gradients (:mod:`hyperik.clearance.gradients`):
        values (T,) m, gradients (T, n) m/rad, links (T,), what each meets (T,): an index into ``names``, or
        -1 - i for link i."""
        points = np.ascontiguousarray(self._check_points(points))
        jac = np.ascontiguousarray(points_jac, dtype=float)
        if jac.ndim != 3 or jac.shape[:2] != points.shape:
            raise InvalidInputError(f"points_jac: expected shape ({points.shape[0]}, 3, n), got {jac.shape}")
        pairs, caps, r = self.self_pairs(points.shape[0] - 1), self.obstacles.caps, self.link_radius_m
        values, gradients, link, other = capsule_terms(points, jac, caps, pairs, r, float(below_m))
        if self._has_other:
            measured = self._other_pairs(perturbed_arms(points), float(below_m) + TERM_PAD_M, 0.0)
            j, k = np.nonzero(measured[0] < below_m)
            values = np.concatenate([values, measured[0, j, k]])
            gradients = np.concatenate([gradients, end_point_gradients(measured, j, k, jac)])
            link = np.concatenate([link, j])
            other = np.concatenate([other, k + self._box_offset])
        return values, gradients, link, other

    @property
    def lipschitz_tolerance_m(self) -> float | None:
        """How far a clearance this scene reports may lie above the true one (m), so that it moves at most as
        much as the arm's axis does to within this (the motion check's certificate); None for an open mesh,
        whose inside may change away from its surface.  Capsules and boxes are exact, cylinders within 1e-12
        of a link's length, meshes within ``DISTANCE_SLACK_M``; 1e-9 m covers the rounding."""
        if any(not m.closed for m in self.meshes):
            return None
        return 1e-9 + (DISTANCE_SLACK_M if self.meshes else 0.0)

    @property
    def bounds_m(self) -> np.ndarray | None:
        """(2, 3) the least and greatest corner (m) of the axis-aligned box around every obstacle's surface;
        None for an empty environment."""
        o = self.obstacles
        r = o.caps.radius_m[:, None]
        parts = [(np.minimum(o.caps.a, o.caps.b) - r, np.maximum(o.caps.a, o.caps.b) + r)]
        corners = np.array(np.meshgrid([-1.0, 1.0], [-1.0, 1.0], [-1.0, 1.0])).reshape(3, -1).T  # (8, 3)
        half = [o.box_half, np.column_stack([o.cyl_radius, o.cyl_radius, o.cyl_half])]
        for T, h in zip((self._box_T, self._cyl_T), half):
            world = np.einsum("kij,kcj->kci", T[:, :3, :3], corners[None] * h[:, None, :]) + T[:, None, :3, 3]
            parts.append((world.reshape(-1, 3), world.reshape(-1, 3)))
        parts += [(m.mesh.bounds[:1], m.mesh.bounds[1:]) for m in self.meshes]
        lows, highs = [low for low, _ in parts if len(low)], [high for _, high in parts if len(high)]
        if not lows:
            return None
        return np.array([np.concatenate(lows).min(axis=0), np.concatenate(highs).max(axis=0)])

    def clearance_batch(self, points: np.ndarray, cap_m: float = np.inf) -> np.ndarray:
        """(B,) least clearance (m) of each of B arms ``points`` (B, M+1, 3), or ``cap_m`` where that is
        smaller (the search seeks no clearance beyond a cap)."""
        points = _check_arms(points)
        if not np.isfinite(points).all():  # (fcl would crash on a link with a NaN end)
            raise InvalidInputError("points: every coordinate must be finite")
        pairs = self.self_pairs(points.shape[1] - 1)
        out = least_clearances(points, self.obstacles.caps, pairs, self.link_radius_m, float(cap_m))
        if self._has_other:  # (in parts: the penetrating links' buffers grow with arms x links x cylinders)
            for start in range(0, len(points), BATCH_ARMS):
                part = slice(start, start + BATCH_ARMS)
                out[part] = self._least_other(points[part], out[part])
        return out

    def _least_other(self, points: np.ndarray, bound: np.ndarray) -> np.ndarray:
        """(B,) the least of ``bound`` (B,) and each arm's clearance to the boxes, cylinders and meshes, exact
        where below; fcl's depth of a link into a cylinder is measured only where the link's lower bound could
        still go below the arm's least, the arm's deepest axis first."""
        r = self.link_radius_m
        least, where, depth, box_bound = least_to_primitives(points, self.obstacles, r, np.array(bound, dtype=float))
        if len(where):
            low = (box_bound - r).tolist()
            arms = least.tolist()
            for i in np.lexsort((depth, where[:, 0])).tolist():
                b, j, k = where[i].tolist()
                if low[i] < arms[b]:
                    arms[b] = min(arms[b], self._penetrating(points, b, j, k))
            least = np.array(arms)
        for mesh in self.meshes:
            least = np.minimum(least, mesh_least_clearances(points, mesh.tree, r, least))
        return least

    def _check_points(self, points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, dtype=float)
        if points.ndim != 2 or points.shape[0] < 2 or points.shape[1] != 3:
            raise InvalidInputError(f"points: expected shape (M+1, 3) with M >= 1, got {points.shape}")
        if not np.all(np.isfinite(points)):
            raise InvalidInputError("points: every coordinate must be finite")
        return points

    def _self(self, points: np.ndarray) -> np.ndarray:
        return self_clearances(np.ascontiguousarray(points), self.self_pairs(points.shape[1] - 1), self.link_radius_m)

    def _environment(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each link's clearance (B, M) to its nearest obstacle, exact, and its index in ``names``."""
        best, which = link_clearances(np.ascontiguousarray(points), self.obstacles.caps, self.link_radius_m)
        if self._has_other:
            values = self._other_pairs(points, np.inf, DISTANCE_SLACK_M)
            k = np.argmin(values, axis=-1)
            other = np.take_along_axis(values, k[..., None], axis=-1)[..., 0]
            better = other < best
            best[better], which[better] = other[better], k[better] + self._box_offset
        return best, which

    def _other_pairs(self, points: np.ndarray, bound_m: float, slack_m: float) -> np.ndarray:
        """Clearance (B, M, K) of every link of the arms ``points`` (B, M+1, 3) to each box, cylinder and mesh
        (as in ``names``), exact where below ``bound_m`` (elsewhere a value not below it), mesh distances
        within ``slack_m`` (0: to the nearest triangle, as finite differences want)."""
        o, r = self.obstacles, self.link_radius_m
        pts = np.ascontiguousarray(points)
        parts = [np.zeros((points.shape[0], points.shape[1] - 1, 0))]
        if len(o.box_half):
            enough = np.full(len(pts), bound_m + r)  # (axis distances at least this need not be exact)
            parts.append(box_distances(pts, o.box_R, o.box_c, o.box_half, enough) - r)
        if len(o.cyl_radius):
            parts.append(self._cylinders(pts))
        parts.extend(mesh_link_clearances(pts, m.tree, r, slack_m, bound_m)[..., None] for m in self.meshes)
        return np.concatenate(parts, axis=-1)

    def _cylinders(self, points: np.ndarray) -> np.ndarray:
        """(B, M, K) clearance of every link of the arms ``points`` (B, M+1, 3) to every cylinder."""
        o = self.obstacles
        sd = cylinder_distances(points, o.cyl_R, o.cyl_c, o.cyl_radius, o.cyl_half)
        out = sd - self.link_radius_m
        for b, j, k in np.argwhere(sd < 0.0):
            out[b, j, k] = self._penetrating(points, b, j, k)
        return out

    def _penetrating(self, points: np.ndarray, b: int, j: int, k: int) -> float:
        """Clearance (m) of link j of arm b, whose axis enters cylinder k: minus fcl's EPA depth of the
        capsule (at most minus the link radius)."""
        a, e = points[b, j], points[b, j + 1]
        key = (a.tobytes(), e.tobytes(), k)  # the links every trial of a backbone shares come again and again
        value = self._depths.get(key)
        if value is None:
            import fcl

            if len(self._depths) >= DEPTH_MEMO:
                self._depths.clear()
            d = e - a
            length = round(math.sqrt(d.dot(d)), 12)  # np.linalg.norm's own value, without its checks
            transform = fcl.Transform(_rotation_z_to(d), (a + e) / 2.0)
            capsule = self._capsules.get(length)
            if capsule is None:  # one object a link length (an arm has one or two), moved to each link
                capsule = fcl.CollisionObject(fcl.Capsule(self.link_radius_m, max(length, 1e-12)), transform)
                self._capsules[length] = capsule
            else:
                capsule.setTransform(transform)
            distance = fcl.distance(capsule, self._cyl_objects[k], self._request, fcl.DistanceResult())
            value = min(float(distance), -self.link_radius_m)
            self._depths[key] = value
        return value


def _check_arms(points: np.ndarray) -> np.ndarray:
    points = np.ascontiguousarray(points, dtype=float)
    if points.ndim != 3 or points.shape[1] < 2 or points.shape[2] != 3:
        raise InvalidInputError(f"points: expected shape (B, M+1, 3), got {points.shape}")
    return points
