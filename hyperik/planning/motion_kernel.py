"""Compiled kernels of :class:`hyperik.planning.motion_check.MotionChecker`: whether straight joint motions
are clear on their dense samples ``q_a + (q_b - q_a) k / K``, k = 0..K (K the fewest steps in which no joint
moves more than the check step), certified between samples where the clearance allows.

The certificate.  A joint motion dq moves a point p by at most sum_i |p - o_i| |dq_i| (o_i on joint i's axis),
so link j (moved by U-joints 0..j; joint i is in U-joint k_i = i // 2) and its clearance to a fixed obstacle
by at most ``sum_i ((j + 1 - k_i) L + r) |dq_i|``, r the link radius; links a < b change their distance only
through U-joints a+1..b, by at most ``sum ((b + 1 - k_i) L + r) |dq_i|``.  These bounds are the rows of
``rates`` (m/rad).  Along a motion a term c thus moves at most ``v = rates @ |q_b - q_a|`` per unit of s and
stays above the margin for ``|s' - s| <= (c - margin - tolerance) / v``, the tolerance covering how far a
computed clearance may lie above the true one: samples inside such reaches need not be measured.

The walk measures the last sample, the first, then breadth first the middle of every interval its ends'
certificates do not cover: the dense check's answer, sample for sample, and a motion far from the obstacles
costs its two ends.  A term is measured exactly only up to what would certify its share of the intervals its
sample ends: an obstacle whose cheap lower bound lies beyond is skipped, a mesh queried with it as its cutoff.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from hyperik.clearance.bvh import TriangleTree
from hyperik.clearance.capsules import _distance, _farther, _row
from hyperik.clearance.mesh_clearance import DISTANCE_SLACK_M, link_clearance
from hyperik.clearance.mesh_queries import segment_distance
from hyperik.clearance.primitives import local_point, segment_box, segment_cylinder
from hyperik.jit import njit
from hyperik.kinematics.chain import frames_into

if TYPE_CHECKING:
    from hyperik.clearance.collision import Obstacles

CLEAR = -1  # a motion with no blocked sample
_BOUND_PAD_M = 1e-9
COARSE_SLACK = 0.1  # a mesh far from a link is measured to within this part of the way from margin to cap
UNCHECKED = -2  # a motion of a path after the first blocked one


class MotionModel(NamedTuple):
    """What the kernels need of an arm in its scene: DH ``cos_alpha``, ``sin_alpha``, ``a_m`` (n,);
    ``base_winding`` (meshes,) each mesh's winding number at the base; ``pairs`` (P, 2) the self-clearance
    link pairs; ``rates`` (M + P, n) m/rad (see the module); ``tolerance_m`` how far a computed clearance may
    lie above the true one; ``certify`` whether the certificate may be used; the base's pose in the obstacles'
    frame, ``R_scene_base`` (3, 3), ``p_scene_base`` (3,), applied where ``moved`` (the certificate holds)."""

    cos_alpha: np.ndarray
    sin_alpha: np.ndarray
    a_m: np.ndarray
    obstacles: Obstacles
    base_winding: np.ndarray
    pairs: np.ndarray
    rates: np.ndarray
    radius_m: float
    margin_m: float
    tolerance_m: float
    certify: bool
    limit_rad: float
    R_scene_base: np.ndarray
    p_scene_base: np.ndarray
    moved: bool


class _Scratch(NamedTuple):
    q: np.ndarray  # (n,)
    frames: np.ndarray  # (n + 1, 4, 4)
    points: np.ndarray  # (M + 1, 3)
    centre: np.ndarray  # (M, 3)
    half: np.ndarray  # (M,)
    terms: np.ndarray  # (T,)
    cap: np.ndarray  # (T,)
    winding: np.ndarray  # (meshes,)


@njit
def _scratch(model: MotionModel) -> _Scratch:
    n = model.cos_alpha.shape[0]
    m = n // 2
    return _Scratch(np.empty(n), np.zeros((n + 1, 4, 4)), np.empty((m + 1, 3)), np.empty((m, 3)),
                    np.empty(m), np.empty(model.rates.shape[0]), np.empty(model.rates.shape[0]),
                    np.empty(model.base_winding.shape[0], np.int64))


@njit
def _arm(model: MotionModel, sc: _Scratch) -> None:
    """The axis points of the arm at ``sc.q`` into ``sc.points`` (U-joint k at frame 2k, the tip at n)."""
    n = sc.q.shape[0]
    frames_into(sc.q, model.cos_alpha, model.sin_alpha, model.a_m, sc.frames)
    m = n // 2
    R, t = model.R_scene_base, model.p_scene_base
    for k in range(m + 1):
        f = 2 * k if k < m else n
        if model.moved:
            x0, x1, x2 = sc.frames[f, 0, 3], sc.frames[f, 1, 3], sc.frames[f, 2, 3]
            for r in range(3):
                sc.points[k, r] = R[r, 0] * x0 + R[r, 1] * x1 + R[r, 2] * x2 + t[r]
        else:
            for r in range(3):
                sc.points[k, r] = sc.frames[f, r, 3]


@njit
def _norm(x0: float, x1: float, x2: float) -> float:
    return np.sqrt(x0 * x0 + x1 * x1 + x2 * x2)


@njit
def _terms(model: MotionModel, sc: _Scratch, cap: np.ndarray, bound_floor_m: float) -> float:
    """Every clearance term (links against the environment, then pairs) into ``sc.terms``, exact below its
    ``cap`` (T,), else between the cap and the true one (or a lower bound of at least ``bound_floor_m``:
    :func:`_mesh_term`); returns their least.  (A float floor: numba compiles a kernel per literal flag.)"""
    obs, r = model.obstacles, model.radius_m
    points, centre, half = sc.points, sc.centre, sc.half
    n_links = points.shape[0] - 1
    for j in range(n_links):
        for k in range(3):
            centre[j, k] = 0.5 * (points[j, k] + points[j + 1, k])
        half[j] = 0.5 * _norm(points[j + 1, 0] - points[j, 0], points[j + 1, 1] - points[j, 1],
                              points[j + 1, 2] - points[j, 2])
    for m in range(model.base_winding.shape[0]):
        sc.winding[m] = model.base_winding[m]
    least = np.inf
    caps = obs.caps
    for j in range(n_links):
        best = cap[j]
        p, q, c = _row(points, j), _row(points, j + 1), _row(centre, j)
        for k in range(caps.radius_m.shape[0]):
            if not _farther(c, _row(caps.a, k), _row(caps.b, k), half[j] + r + caps.radius_m[k], best):
                best = min(best, _distance(p, q, _row(caps.a, k), _row(caps.b, k)) - caps.radius_m[k] - r)
        for k in range(obs.box_half.shape[0]):
            h = obs.box_half[k]
            gap = _norm(centre[j, 0] - obs.box_c[k, 0], centre[j, 1] - obs.box_c[k, 1], centre[j, 2] - obs.box_c[k, 2])
            if gap - half[j] - _norm(h[0], h[1], h[2]) - r <= best:
                lp = local_point(p, obs.box_R, obs.box_c, k)
                lq = local_point(q, obs.box_R, obs.box_c, k)
                best = min(best, segment_box(lp, lq, h) - r)
        for k in range(obs.cyl_radius.shape[0]):
            gap = _norm(centre[j, 0] - obs.cyl_c[k, 0], centre[j, 1] - obs.cyl_c[k, 1], centre[j, 2] - obs.cyl_c[k, 2])
            if gap - half[j] - np.hypot(obs.cyl_radius[k], obs.cyl_half[k]) - r <= best:
                lp = local_point(p, obs.cyl_R, obs.cyl_c, k)
                lq = local_point(q, obs.cyl_R, obs.cyl_c, k)
                best = min(best, segment_cylinder(lp, lq, obs.cyl_radius[k], obs.cyl_half[k]) - r)
        best = _mesh_terms(model, obs.meshes, obs.mesh_count, sc, j, best, bound_floor_m)
        sc.terms[j] = best
        least = min(least, best)
    pairs = model.pairs
    for k in range(pairs.shape[0]):
        a, b = pairs[k, 0], pairs[k, 1]
        best = cap[n_links + k]
        if not _farther(_row(centre, a), _row(points, b), _row(points, b + 1), half[a] + 2.0 * r, best):
            best = min(best, _distance(_row(points, a), _row(points, a + 1), _row(points, b), _row(points, b + 1))
                       - 2.0 * r)
        sc.terms[n_links + k] = best
        least = min(least, best)
    return least


@njit
def _mesh_terms(model: MotionModel, meshes: tuple | None, count: int, sc: _Scratch, j: int, best: float,
                bound_floor_m: float) -> float:
    """The least of ``best`` and link j's terms against the first ``count`` trees of ``meshes`` (None: no mesh
    query is compiled), each mesh's winding number at the link's end kept in ``sc.winding``."""
    if meshes is None:
        return best
    for m in range(count):
        value, sc.winding[m] = _mesh_term(model, meshes[m], sc.points[j], sc.points[j + 1], sc.winding[m], best,
                                          bound_floor_m)
        best = min(best, value)
    return best


@njit
def _mesh_term(model: MotionModel, tree: TriangleTree, p: np.ndarray, q: np.ndarray, winding: int, cap: float,
               bound_floor_m: float) -> tuple[float, int]:
    """The clearance (m) of the link p-q to the mesh ``tree``, exact below ``cap``, or a lower bound where
    that is at least ``bound_floor_m``; and the winding number at q given ``winding`` at p.

    Outside a closed mesh a cheap query first finds the distance to within ``COARSE_SLACK`` of the way from
    the margin to the cap; where that, less the slack, keeps the link beyond the floor (or the cap) it is the
    answer, else the exact clearance.  The slack decides only how much is measured (a tenth: the mesh truss's
    transfers simplified in 0.7-1.4 s, against 1.2-2.0 s with a quarter, 3-6 s with none)."""
    r, floor = model.radius_m, model.margin_m + model.tolerance_m
    if tree.closed and winding == 0 and cap > floor:
        slack = max(DISTANCE_SLACK_M, COARSE_SLACK * (cap - floor))
        low = segment_distance(tree, p, q, cap + r + slack, slack) - slack - r
        if low >= min(bound_floor_m, cap):  # apart from the surface, never crossing it: the winding kept
            return min(low, cap), winding
    # beyond its bound a mesh answers some value not below it, but for the rounding of (bound + r) - r: asked
    # with a bound a little above, such an answer stays above ``cap``
    return link_clearance(tree, p, q, winding, r, cap + _BOUND_PAD_M, DISTANCE_SLACK_M)


@njit
def _inside_limits(q: np.ndarray, limit_rad: float) -> bool:
    for j in range(q.shape[0]):
        if abs(q[j]) > limit_rad:
            return False
    return True


@njit
def _at(q_a: np.ndarray, q_b: np.ndarray, k: int, count: int, out: np.ndarray) -> None:
    """Dense sample k of ``count`` steps from q_a to q_b into ``out``, as
    :func:`hyperik.planning.motion_check.segment_samples` computes it."""
    if k == count:
        out[:] = q_b
        return
    s = k * (1.0 / count)
    for j in range(q_a.shape[0]):
        out[j] = q_a[j] + (q_b[j] - q_a[j]) * s


@njit
def _sample(model: MotionModel, sc: _Scratch, speed: np.ndarray, count: int, span: int, reach: np.ndarray) -> bool:
    """Whether the arm at ``sc.q`` is clear by the margin; into ``reach`` (T,) how many of the ``count`` dense
    steps each term certifies from it at ``speed`` (T,) m per unit of s, up to ``span`` (the longest interval
    the sample ends, so a term is measured exactly only below what certifies ``span`` steps)."""
    cap = sc.cap
    for t in range(cap.shape[0]):
        cap[t] = model.margin_m + model.tolerance_m + speed[t] * span / count if model.certify else model.margin_m
    _arm(model, sc)
    least = _terms(model, sc, cap, model.margin_m + model.tolerance_m)
    for t in range(reach.shape[0]):
        spare = sc.terms[t] - model.margin_m - model.tolerance_m
        if not model.certify:
            reach[t] = 0.0
        elif sc.terms[t] >= cap[t]:  # at or above its cap: it reaches over every interval the sample ends
            reach[t] = span
        elif spare < 0.0:
            reach[t] = 0.0
        elif speed[t] == 0.0:
            reach[t] = np.inf
        else:
            reach[t] = spare / speed[t] * count
    return least < model.margin_m


@njit
def _walk(model: MotionModel, sc: _Scratch, q_a: np.ndarray, q_b: np.ndarray, count: int, first: bool
          ) -> tuple[int, int, bool]:
    """The blocked dense sample of the motion q_a -> q_b (n,) of ``count`` steps (the first with ``first``,
    else any) or CLEAR, the samples measured, and whether every step between samples is certified too."""
    n_terms = model.rates.shape[0]
    speed = np.zeros(n_terms)
    for t in range(n_terms):
        for i in range(q_a.shape[0]):
            speed[t] += model.rates[t, i] * abs(q_b[i] - q_a[i])
    best = count + 1  # the first blocked sample found so far (count + 1: none)
    for k in range(count + 1):  # the joint limits on every sample: cheap
        _at(q_a, q_b, k, count, sc.q)
        if not _inside_limits(sc.q, model.limit_rad):
            if not first:
                return k, 0, False
            best = k
            break
    reach = np.empty((count + 1, n_terms))  # rows of the measured samples
    measured = 0
    for k in (count, 0):
        _at(q_a, q_b, k, count, sc.q)
        measured += 1
        if _sample(model, sc, speed, count, (count + 1) // 2, reach[k]):  # the two ends share the motion
            if not first or k == 0:
                return k, measured, False
            best = min(best, k)
    lo_queue = np.empty(2 * count + 2, np.int64)
    hi_queue = np.empty(2 * count + 2, np.int64)
    lo_queue[0], hi_queue[0], head, tail = 0, count, 0, 1
    throughout = True  # no step between two samples left uncertified
    while head < tail:
        lo, hi = lo_queue[head], hi_queue[head]
        head += 1
        if lo >= best:
            continue
        covered = True
        for t in range(n_terms):
            if reach[lo, t] + reach[hi, t] < hi - lo:
                covered = False
                break
        if covered:
            continue
        if hi - lo == 1:  # no sample between: clear as the dense check takes it, not certified
            throughout = False
            continue
        mid = (lo + hi) // 2
        _at(q_a, q_b, mid, count, sc.q)
        measured += 1
        if _sample(model, sc, speed, count, hi - mid, reach[mid]):
            if not first:
                return mid, measured, False
            best = min(best, mid)
        lo_queue[tail], hi_queue[tail] = lo, mid
        lo_queue[tail + 1], hi_queue[tail + 1] = mid, hi
        tail += 2
    if best <= count:
        return best, measured, False
    return CLEAR, measured, throughout


@njit
def walk_motions(model: MotionModel, q_a: np.ndarray, q_b: np.ndarray, counts: np.ndarray, path: bool
                 ) -> tuple[np.ndarray, np.ndarray, int]:
    """The straight motions q_a[s] -> q_b[s] ((S, n) each) of ``counts[s]`` steps: each one's blocked sample
    (CLEAR where none) and whether it is clear throughout, and the samples measured in all.

    ``path``: the motions are one path's pieces in order: each one's first blocked sample is found, and the
    walk ends at the first piece blocked before its end (a piece's end counts to the next, as in
    :func:`hyperik.planning.motion_check.path_samples`); later pieces are UNCHECKED."""
    sc = _scratch(model)
    out = np.full(q_a.shape[0], UNCHECKED, np.int64)
    throughout = np.zeros(q_a.shape[0], np.bool_)
    measured = 0
    for s in range(q_a.shape[0]):
        out[s], m, throughout[s] = _walk(model, sc, q_a[s], q_b[s], counts[s], path)
        measured += m
        if path and out[s] != CLEAR and (out[s] < counts[s] or s == q_a.shape[0] - 1):
            break
    return out, throughout, measured


@njit
def motion_clear(model: MotionModel, q_a: np.ndarray, q_b: np.ndarray, step_rad: float) -> tuple[bool, int]:
    """Whether the straight motion q_a -> q_b (n,) is clear on its dense samples ``step_rad`` apart, and the
    samples measured: one call per edge of the sampling planner."""
    most = 0.0
    for i in range(q_a.shape[0]):
        most = max(most, abs(q_b[i] - q_a[i]))
    count = max(1, int(np.ceil(most / step_rad)))
    blocked, measured, _ = _walk(model, _scratch(model), q_a, q_b, count, False)
    return blocked == CLEAR, measured


@njit
def configurations_clear(model: MotionModel, q: np.ndarray) -> np.ndarray:
    """(B,) whether each configuration q (B, n) is within the joint limits and clear by the margin."""
    sc = _scratch(model)
    cap = np.full(model.rates.shape[0], model.margin_m)
    out = np.zeros(q.shape[0], np.bool_)
    for b in range(q.shape[0]):
        sc.q[:] = q[b]
        if _inside_limits(sc.q, model.limit_rad):
            _arm(model, sc)
            out[b] = _terms(model, sc, cap, model.margin_m + model.tolerance_m) >= model.margin_m
    return out


@njit
def _lower_bound(a: float, b: float, extent: float) -> float:
    """The least a term may reach between samples where it is ``a`` and ``b``, moving ``extent`` m at most."""
    if abs(a - b) >= extent:
        return min(a, b)
    return 0.5 * (a + b - extent)


@njit
def least_on_samples(model: MotionModel, samples: np.ndarray, arcs: np.ndarray) -> tuple[int, int]:
    """The index of the first of ``samples`` (K, n) (a path's dense samples) with the least clearance, and how
    many were measured.  ``arcs`` (K, T) m: how far each term may have moved from the first sample.  Branch
    and bound, breadth first: the samples between two measured ones are measured only where the terms' lower
    bound (:func:`_lower_bound`) less the tolerance is not above the least found, so the answer is that of
    measuring every sample."""
    count = samples.shape[0]
    n_terms = model.rates.shape[0]
    sc = _scratch(model)
    terms = np.empty((count, n_terms))
    cap = np.empty(n_terms)
    least, where, measured = np.inf, -1, 0
    for end in range(2 if count > 1 else 1):
        k = 0 if end == 0 else count - 1
        for t in range(n_terms):  # over the whole span (the first sample: every term exactly)
            cap[t] = least + model.tolerance_m + arcs[count - 1, t] - arcs[0, t]
        sc.q[:] = samples[k]
        _arm(model, sc)
        value = _terms(model, sc, cap, np.inf)
        terms[k] = sc.terms
        measured += 1
        if value < least:
            least, where = value, k
    lo_queue = np.empty(2 * count, np.int64)
    hi_queue = np.empty(2 * count, np.int64)
    lo_queue[0], hi_queue[0], head, tail = 0, count - 1, 0, 1
    while head < tail:
        lo, hi = lo_queue[head], hi_queue[head]
        head += 1
        if hi - lo <= 1:
            continue
        bound = np.inf
        for t in range(n_terms):
            bound = min(bound, _lower_bound(terms[lo, t], terms[hi, t], arcs[hi, t] - arcs[lo, t]))
        if model.certify and bound - model.tolerance_m > least:
            continue
        mid = (lo + hi) // 2
        for t in range(n_terms):
            cap[t] = least + model.tolerance_m + max(arcs[hi, t] - arcs[mid, t], arcs[mid, t] - arcs[lo, t])
        sc.q[:] = samples[mid]
        _arm(model, sc)
        value = _terms(model, sc, cap, np.inf)
        terms[mid] = sc.terms
        measured += 1
        if value < least or (value == least and mid < where):
            least, where = value, mid
        lo_queue[tail], hi_queue[tail] = lo, mid
        lo_queue[tail + 1], hi_queue[tail + 1] = mid, hi
        tail += 2
    return where, measured
