"""Signed clearance between the arm and its environment, and between the arm's own links.

The arm is given by its axis polyline ``points`` (M+1, 3) in the base frame (m): U1..UM, then the tip T.  Link j
(0-based in arrays) is the segment ``points[j]..points[j+1]``, a capsule of radius ``link_radius_m``.  Names meant
for people count from 1: "link 1" is the first link, "truss strut 1" the first strut of
:func:`hyperik.clearance.scene.truss_struts`, "box 2" the second primitive of the environment when it has no name.

A clearance is the distance between the two surfaces when they are apart and minus the penetration depth when
they overlap; it is continuous through contact and never a sentinel.  How each kind of obstacle is measured:

- truss struts (round struts with a ball of the strut radius at every node, i.e. capsules) and spheres:
  analytic segment-segment distance minus both radii.  Exact; the depth is the translational one (the
  shortest move that separates the two).
- boxes (compiled, :mod:`hyperik.clearance.primitives`): closed form.  Apart: the least of the distances from the link's end points to the box and from the
  link's axis to the 12 box edges.  Axis inside or through the box: the translational depth of the axis
  found on the separating-axis directions (3 face normals, 3 edge x axis crosses), plus the radius.  Exact.
- cylinders (compiled, :mod:`hyperik.clearance.primitives`): apart, the (convex) signed distance of the solid cylinder minimised along the axis by golden
  section (about 1e-11 m); axis through the cylinder, fcl's EPA depth of the capsule (GJK solver GST_INDEP,
  signed distance on; within 1e-6 m of a brute-force minimum over directions).
- meshes, through their own compiled tree (:mod:`hyperik.clearance.mesh_clearance`): apart, the exact distance
  from the link's axis to the triangles minus the radius; touching or inside, minus the deepest point of the
  axis inside (to the nearest surface) minus the radius, within 1e-5 m apart and 4e-5 m inside.  Inside means a winding number of at
  least 1/2 in magnitude, so a mesh of overlapping closed parts (a truss exported as one STL) has the inside of
  their union, and an open sheet has none: its clearance is the axis-to-surface distance minus the radius.
  Where closed parts overlap, the depth is measured to the nearest surface of any of them, which may lie
  inside the union.

Self clearance is between non-adjacent links (|i - j| >= 2), analytic, both radii subtracted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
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
from hyperik.clearance.environment import EnvironmentSpec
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

# How far above a term's bound its finite differences are measured exactly: a perturbed arm's end point moves
# FD_STEP_M, and its links' clearances by as much at most, so a term below the bound stays below this above it
TERM_PAD_M = 10 * FD_STEP_M
DEPTH_MEMO = 4096  # penetrating links whose fcl depth a scene keeps (then it forgets them all)
BATCH_ARMS = 1024  # arms a pass of the capped batch's boxes, cylinders and meshes measures at most
_TINY = 1e-300


def segment_segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Distance (m) between segments p1-q1 and p2-q2, arrays (..., 3) that broadcast; returns (...): the
    compiled :func:`hyperik.clearance.capsules.segment_distances` of each pair.

    The second segment may have zero length (a point); the first must not.
    """
    ends = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (p1, q1, p2, q2)))
    shape = ends[0].shape[:-1]
    flat = [np.ascontiguousarray(x.reshape(-1, 3)) for x in ends]
    return segment_distances(*flat).reshape(shape)


def segment_box_signed_distance(p: np.ndarray, q: np.ndarray, half_m: np.ndarray) -> np.ndarray:
    """Signed distance (m) from segments p-q (..., 3) to boxes |x_i| <= half_m_i (..., 3), in the box frame, arrays
    that broadcast; returns (...): the compiled :func:`hyperik.clearance.primitives.segment_box` of each.

    Positive: the distance between the segment and the box.  Negative: minus the translational penetration
    depth of the segment (the shortest move that takes it out of the box).
    """
    ends = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (p, q, half_m)))
    shape = ends[0].shape[:-1]
    flat = [np.ascontiguousarray(x.reshape(-1, 3)) for x in ends]
    return segment_box_distances(*flat).reshape(shape)


def segment_cylinder_signed_distance(p: np.ndarray, q: np.ndarray, radius_m, half_length_m) -> np.ndarray:
    """The least signed distance (m) of the points of segments p-q (..., 3) to solid cylinders about the z axis,
    centred, of ``radius_m`` and half length ``half_length_m`` (...), negative inside, arrays that broadcast;
    returns (...): the compiled :func:`hyperik.clearance.primitives.segment_cylinder` of each (golden section,
    never below the true least value, within about 1e-12 of the segment's length)."""
    p, q = np.broadcast_arrays(np.asarray(p, dtype=float), np.asarray(q, dtype=float))
    shape = np.broadcast_shapes(p.shape[:-1], np.shape(radius_m), np.shape(half_length_m))
    p, q = (np.ascontiguousarray(np.broadcast_to(x, (*shape, 3)).reshape(-1, 3)) for x in (p, q))
    radius = np.ascontiguousarray(np.broadcast_to(np.asarray(radius_m, dtype=float), shape).reshape(-1))
    half = np.ascontiguousarray(np.broadcast_to(np.asarray(half_length_m, dtype=float), shape).reshape(-1))
    return segment_cylinder_distances(p, q, radius, half).reshape(shape)


def _rotation_z_to(d: np.ndarray) -> np.ndarray:
    """(3, 3) rotation whose third column is the unit vector along ``d`` (3,): x = helper x z normalized
    (helper +X, or +Y where z is near +-X), y = z x x (written out on floats: numpy's cross and norm cost some
    15 us a call, and a scene with cylinders takes one for every penetrating link; each norm is numpy's own,
    the square root of the dot product)."""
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
    """A scene's obstacles as the compiled functions take them (base frame, m): the capsules (struts and
    spheres), the boxes (rotations ``box_R`` (K, 3, 3), centres ``box_c`` (K, 3), half extents ``box_half``
    (K, 3)), the cylinders (``cyl_R``, ``cyl_c``, radii ``cyl_radius`` (K,), half lengths ``cyl_half`` (K,)) and
    the ``mesh_count`` trees ``meshes``: a tuple, or None in a scene without meshes (a type of its own, for
    which the compiled functions compile no mesh query at all: a third of the motion check's first compile)."""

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
    """The obstacles of an environment, ready to answer clearance queries for an arm of capsule links.

    ``base_dir`` is the folder that relative mesh paths start from (the mission file's folder).
    """

    def __init__(self, env: EnvironmentSpec, link_radius_m: float, base_dir: Path = Path(".")) -> None:
        radius = float(link_radius_m)
        if not np.isfinite(radius) or radius <= 0:
            raise InvalidInputError(f"link_radius_m: must be a positive finite number, got {link_radius_m!r}")
        self.env = env
        self.link_radius_m = radius
        self._request = None  # fcl's, for the depth inside a cylinder
        self._capsules: dict[float, fcl.CollisionObject] = {}
        self._depths: dict[tuple, float] = {}  # fcl's clearance of a penetrating link, by its ends and cylinder
        self.names: list[str] = []

        caps_a, caps_b, caps_r = [], [], []
        if env.truss is not None:
            ends, radii = truss_struts(env.truss)
            caps_a.extend(ends[:, 0])
            caps_b.extend(ends[:, 1])
            caps_r.extend(radii)
            self.names.extend(f"truss strut {k + 1}" for k in range(len(ends)))
        boxes, cylinders = [], []
        for k, prim in enumerate(env.primitives):
            name = f"{prim.kind} {prim.name!r}" if prim.name else f"{prim.kind} {k + 1}"
            T = prim.pose.T_base_local
            if prim.kind == "sphere":
                caps_a.append(T[:3, 3])
                caps_b.append(T[:3, 3])
                caps_r.append(prim.radius_m)
                self.names.append(name)
            elif prim.kind == "box":
                boxes.append((name, T, np.array(prim.size_m) / 2.0))
            else:
                cylinders.append((name, T, prim.radius_m, prim.length_m))
        self._caps = capsules(np.array(caps_a, dtype=float), np.array(caps_b, dtype=float), np.array(caps_r, dtype=float))

        self._box_offset = len(self.names)
        self.names.extend(b[0] for b in boxes)
        self._box_T = np.array([b[1] for b in boxes], dtype=float).reshape(-1, 4, 4)
        self._box_R = np.ascontiguousarray(self._box_T[:, :3, :3])
        self._box_c = np.ascontiguousarray(self._box_T[:, :3, 3])
        self._box_half = np.array([b[2] for b in boxes], dtype=float).reshape(-1, 3)

        self._cyl_offset = len(self.names)
        self.names.extend(c[0] for c in cylinders)
        self._cyl_T = np.array([c[1] for c in cylinders], dtype=float).reshape(-1, 4, 4)
        self._cyl_R = np.ascontiguousarray(self._cyl_T[:, :3, :3])
        self._cyl_c = np.ascontiguousarray(self._cyl_T[:, :3, 3])
        self._cyl_radius = np.array([c[2] for c in cylinders], dtype=float)
        self._cyl_half = np.array([c[3] for c in cylinders], dtype=float) / 2.0
        self._cyl_objects = []
        if cylinders:
            import fcl

            self._request = fcl.DistanceRequest(
                enable_nearest_points=False, enable_signed_distance=True,
                gjk_solver_type=fcl.GJKSolverType.GST_INDEP,
            )
            self._cyl_objects = [
                fcl.CollisionObject(fcl.Cylinder(c[2], c[3]), fcl.Transform(c[1][:3, :3], c[1][:3, 3]))
                for c in cylinders
            ]

        self._mesh_offset = len(self.names)
        self.meshes: list[MeshModel] = []
        if env.meshes:
            from hyperik.clearance.meshes import mesh_model

            self.meshes = [mesh_model(m, base_dir) for m in env.meshes]
        self.names.extend(f"mesh {m.path}" for m in env.meshes)
        self._self_pairs: dict[int, np.ndarray] = {}

    # ----------------------------------------------------------------------------------------------------
    # public queries

    def link_clearances(self, points: np.ndarray) -> np.ndarray:
        """(M,) signed clearance (m) of each link to the environment; +inf for an empty environment."""
        points = self._check_points(points)
        return self._environment(points[None])[0][0]

    def self_clearances(self, points: np.ndarray) -> np.ndarray:
        """(P,) signed clearance (m) of every pair of non-adjacent links, in the order of :meth:`self_pairs`."""
        points = self._check_points(points)
        return self._self(points[None])[0]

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
        env, which = self._environment(points[None])
        env, which = env[0], which[0]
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
        """(B, M + P) every term the least clearance is the minimum of, for B arms ``points`` (B, M+1, 3): each
        link's clearance to its nearest obstacle (M, +inf for an empty environment), then each pair of
        non-adjacent links (P, in the order of :meth:`self_pairs`).  m."""
        points = np.ascontiguousarray(points, dtype=float)
        if points.ndim != 3 or points.shape[1] < 2 or points.shape[2] != 3:
            raise InvalidInputError(f"points: expected shape (B, M+1, 3), got {points.shape}")
        return np.concatenate([self._environment(points)[0], self._self(points)], axis=1)

    def clearance_terms(
        self, points: np.ndarray, points_jac: np.ndarray, below_m: float = np.inf
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The clearance terms below ``below_m`` (m) of one arm, its axis ``points`` (M+1, 3) m and their Jacobians
        ``points_jac`` (M+1, 3, n) m/rad, each link against each obstacle and each pair of non-adjacent links, and
        their joint gradients (:mod:`hyperik.clearance.gradients`): (values (T,) m, gradients (T, n) m/rad, links
        (T,), what each meets (T,): an index into ``names``, or -1 - i for link i)."""
        points = np.ascontiguousarray(self._check_points(points))
        jac = np.ascontiguousarray(points_jac, dtype=float)
        if jac.ndim != 3 or jac.shape[:2] != points.shape:
            raise InvalidInputError(f"points_jac: expected shape ({points.shape[0]}, 3, n), got {jac.shape}")
        pairs = self.self_pairs(points.shape[0] - 1)
        values, gradients, link, other = capsule_terms(points, jac, self._caps, pairs, self.link_radius_m,
                                                       float(below_m))
        if self._has_other:
            measured = self._other_pairs(perturbed_arms(points), float(below_m) + TERM_PAD_M)
            j, k = np.nonzero(measured[0] < below_m)
            values = np.concatenate([values, measured[0, j, k]])
            gradients = np.concatenate([gradients, end_point_gradients(measured, j, k, jac)])
            link = np.concatenate([link, j])
            other = np.concatenate([other, k + self._box_offset])
        return values, gradients, link, other

    @cached_property
    def obstacles(self) -> Obstacles:
        """The obstacles as the compiled functions take them (:class:`Obstacles`)."""
        return Obstacles(self._caps, self._box_R, self._box_c, np.ascontiguousarray(self._box_half), self._cyl_R,
                         self._cyl_c, np.ascontiguousarray(self._cyl_radius), np.ascontiguousarray(self._cyl_half),
                         tuple(m.tree for m in self.meshes) or None, len(self.meshes))

    @property
    def lipschitz_tolerance_m(self) -> float | None:
        """How far a clearance this scene reports may lie above the true one (m): a clearance moves by at most
        as much as the arm's axis does, to within this, as the motion check's certificate assumes.  None where
        that does not hold: an open mesh, whose inside is approximate and may change away from its surface.
        Capsules and boxes are exact to rounding, cylinders within 1e-12 of a link's length (golden section,
        from above), meshes within ``DISTANCE_SLACK_M``; 1e-9 m covers the rounding."""
        if any(not m.closed for m in self.meshes):
            return None
        return 1e-9 + (DISTANCE_SLACK_M if self.meshes else 0.0)

    @property
    def bounds_m(self) -> np.ndarray | None:
        """(2, 3) the least and greatest corner of the axis-aligned box around every obstacle in the base
        frame (m), surfaces included; None for an empty environment."""
        lows, highs = [], []
        if len(self._caps.radius_m):
            r = self._caps.radius_m[:, None]
            lows.append(np.minimum(self._caps.a, self._caps.b) - r)
            highs.append(np.maximum(self._caps.a, self._caps.b) + r)
        half = [self._box_half, np.column_stack([self._cyl_radius, self._cyl_radius, self._cyl_half])]
        for T, h in zip((self._box_T, self._cyl_T), half):
            corners = np.array(np.meshgrid([-1.0, 1.0], [-1.0, 1.0], [-1.0, 1.0])).reshape(3, -1).T  # (8, 3)
            world = np.einsum("kij,kcj->kci", T[:, :3, :3], corners[None] * h[:, None, :]) + T[:, None, :3, 3]
            lows.append(world.reshape(-1, 3))
            highs.append(world.reshape(-1, 3))
        for model in self.meshes:
            lows.append(model.mesh.bounds[:1])
            highs.append(model.mesh.bounds[1:])
        lows = [x for x in lows if len(x)]
        if not lows:
            return None
        return np.array([np.concatenate(lows).min(axis=0), np.concatenate([x for x in highs if len(x)]).max(axis=0)])

    def clearance_batch(self, points: np.ndarray, cap_m: float = np.inf) -> np.ndarray:
        """(B,) least clearance (m) of each of B arms given as points (B, M+1, 3), or ``cap_m`` where that is
        smaller (the search, which seeks no clearance beyond a cap, need not measure it)."""
        points = np.ascontiguousarray(points, dtype=float)
        if points.ndim != 3 or points.shape[1] < 2 or points.shape[2] != 3:
            raise InvalidInputError(f"points: expected shape (B, M+1, 3), got {points.shape}")
        if not np.isfinite(points).all():  # (fcl would crash on a link with a NaN end)
            raise InvalidInputError("points: every coordinate must be finite")
        pairs = self.self_pairs(points.shape[1] - 1)
        out = least_clearances(points, self._caps, pairs, self.link_radius_m, float(cap_m))
        if self._has_other:  # (in parts: the penetrating links' buffers grow with arms x links x cylinders)
            for start in range(0, len(points), BATCH_ARMS):
                part = slice(start, start + BATCH_ARMS)
                out[part] = self._least_other(points[part], out[part])
        return out

    def _least_other(self, points: np.ndarray, bound: np.ndarray) -> np.ndarray:
        """(B,) the least of ``bound`` (B,) and each arm's clearance to the boxes, cylinders and meshes, exact
        where it goes below (:func:`hyperik.clearance.primitives.least_to_primitives`); a link whose axis enters
        a cylinder gets fcl's depth, measured only where the link's lower bound could still go below the arm's
        least, the arm's deepest axis first."""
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

    # ----------------------------------------------------------------------------------------------------
    # internals

    def _check_points(self, points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, dtype=float)
        if points.ndim != 2 or points.shape[0] < 2 or points.shape[1] != 3:
            raise InvalidInputError(f"points: expected shape (M+1, 3) with M >= 1, got {points.shape}")
        if not np.all(np.isfinite(points)):
            raise InvalidInputError("points: every coordinate must be finite")
        return points

    def _self(self, points: np.ndarray) -> np.ndarray:
        return self_clearances(np.ascontiguousarray(points), self.self_pairs(points.shape[1] - 1), self.link_radius_m)

    @property
    def _has_other(self) -> bool:
        """Whether the scene holds obstacles other than capsules: boxes, cylinders or meshes."""
        return bool(len(self._box_half) or len(self._cyl_radius) or self.meshes)

    def _environment(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Clearance (B, M) of every link to its nearest obstacle and that obstacle's index in ``names``."""
        best, which = link_clearances(np.ascontiguousarray(points), self._caps, self.link_radius_m)
        if self._has_other:
            other, which_other = self._other_obstacles(points)
            better = other < best
            best[better], which[better] = other[better], which_other[better]
        return best, which

    def _other_obstacles(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Clearance (B, M) of every link to its nearest box, cylinder or mesh and that obstacle's index in
        ``names`` (+inf where there is none), every value exact (the capped batch takes :meth:`_least_other`)."""
        shape = (points.shape[0], points.shape[1] - 1)
        best = np.full(shape, np.inf)
        which = np.zeros(shape, dtype=int)

        def merge(values: np.ndarray, offset: int) -> None:
            k = np.argmin(values, axis=-1)
            v = np.take_along_axis(values, k[..., None], axis=-1)[..., 0]
            better = v < best
            best[better] = v[better]
            which[better] = k[better] + offset

        pts = np.ascontiguousarray(points)
        if len(self._box_half):
            merge(self._boxes(pts), self._box_offset)
        if len(self._cyl_radius):
            merge(self._cylinders(pts), self._cyl_offset)
        for k, mesh in enumerate(self.meshes):
            merge(mesh_link_clearances(pts, mesh.tree, self.link_radius_m, DISTANCE_SLACK_M, np.inf)[..., None],
                  self._mesh_offset + k)
        return best, which

    def _boxes(self, points: np.ndarray, enough_m: np.ndarray | None = None) -> np.ndarray:
        """Clearance (B, M, K_box) of the links of the arms ``points`` (B, M+1, 3) to every box; ``enough_m``
        (B,): axis distances at least this need not be exact (:func:`hyperik.clearance.primitives.box_distances`)."""
        enough = np.full(points.shape[0], np.inf) if enough_m is None else np.ascontiguousarray(enough_m, dtype=float)
        return (box_distances(np.ascontiguousarray(points), self._box_R, self._box_c, self._box_half, enough)
                - self.link_radius_m)

    def _other_pairs(self, points: np.ndarray, bound_m: float) -> np.ndarray:
        """Clearance (B, M, K) of every link of the arms ``points`` (B, M+1, 3) to each box, cylinder and mesh, in
        the order of ``names`` from the first box, exact where below ``bound_m`` (elsewhere a value not below it;
        a mesh far from a link then costs a few boxes of its tree, not its nearest triangle); mesh distances
        exact (no slack)."""
        parts = [np.zeros((points.shape[0], points.shape[1] - 1, 0))]
        pts = np.ascontiguousarray(points)
        if len(self._box_half):
            parts.append(self._boxes(pts, np.full(len(pts), bound_m + self.link_radius_m)))
        if len(self._cyl_radius):
            parts.append(self._cylinders(pts))
        parts.extend(mesh_link_clearances(pts, m.tree, self.link_radius_m, 0.0, bound_m)[..., None]
                     for m in self.meshes)
        return np.concatenate(parts, axis=-1)

    def _cylinders(self, points: np.ndarray) -> np.ndarray:
        """(B, M, K) clearance of every link of the arms ``points`` (B, M+1, 3) to every cylinder: the compiled
        distance of its axis less the radius apart, fcl's EPA depth of the capsule where the axis enters."""
        sd = cylinder_distances(points, self._cyl_R, self._cyl_c, self._cyl_radius, self._cyl_half)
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
            if len(self._depths) >= DEPTH_MEMO:
                self._depths.clear()
            value = min(self._fcl_distance(self._capsule(a, e), self._cyl_objects[k]), -self.link_radius_m)
            self._depths[key] = value
        return value

    def _capsule(self, a: np.ndarray, b: np.ndarray) -> fcl.CollisionObject:
        import fcl

        d = b - a
        length = math.sqrt(d.dot(d))  # np.linalg.norm's own value, without its checks
        key = round(length, 12)
        transform = fcl.Transform(_rotation_z_to(d), (a + b) / 2.0)
        if key not in self._capsules:  # one object a link length (an arm has one or two), moved to each link
            self._capsules[key] = fcl.CollisionObject(fcl.Capsule(self.link_radius_m, max(key, 1e-12)), transform)
        else:
            self._capsules[key].setTransform(transform)
        return self._capsules[key]

    def _fcl_distance(self, o1: fcl.CollisionObject, o2: fcl.CollisionObject) -> float:
        import fcl

        return float(fcl.distance(o1, o2, self._request, fcl.DistanceResult()))
