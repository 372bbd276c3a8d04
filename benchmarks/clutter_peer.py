"""The peer of ``benchmarks/clutter.py``: a plain joint-space optimization, node by node.

For one node: scipy's SLSQP over the joints q (n,) and a slack t (m), from random starts (joints uniform in
+/-45 deg, fixed seeds):

- maximize t, the least clearance, up to the mission's clearance cap (3 margins, 30 mm: the clearance hyperik's
  search seeks, no more);
- subject to every clearance term of the mission's :class:`hyperik.clearance.collision.CollisionScene` (each
  link against its nearest obstacle, every pair of non-adjacent links) >= t: the same clearance model as
  hyperik's, the least clearance made smooth by its slack;
- the tool pose as equality constraints: the position (3) and the direction (2: its components across the
  target direction), with the direction's component along the target kept positive;
- the joint limits as bounds.

Gradients: the pose's analytic (the geometric Jacobian of the DH frames); the clearance terms' by forward
differences, all n + 1 configurations of one Jacobian measured in one batch call.  SLSQP's equality tolerance is
not 1e-9, so its answer is projected onto the pose by Gauss-Newton steps (minimum-norm, at most 20) before it is
judged: a node succeeds where the projected joints are within their limits, the tool within 1e-9 m and 1e-9 rad
of the target (by the library's forward kinematics), and the least clearance (the same scene) at least the
margin.  Starts are tried in turn until one succeeds (at most ``starts``); the node's time is that of all the
starts it took.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.parameters import Target

STARTS = 8
START_SPREAD_RAD = np.radians(45.0)
FD_STEP_RAD = 1e-6
TERM_CAP_M = 0.5  # clearance terms beyond this are held at it (their gradient is then zero)
MAX_ITER = 200
POSE_TOL_M = 1e-9
POSE_TOL_RAD = 1e-9


@dataclass(frozen=True)
class PeerNode:
    """One node's outcome: ``found`` (clear and exact), its least clearance (m), the starts tried, the time (s,
    wall and CPU), the tool's position and direction errors, SLSQP's iterations over all starts, and what the
    best start came to where none succeeded (the exact one within the limits of most clearance, else the one
    nearest the pose)."""

    found: bool
    clearance_m: float
    starts: int
    time_s: float
    cpu_s: float
    position_error_m: float
    direction_error_rad: float
    iterations: int
    why: str
    q_rad: np.ndarray | None = None  # the found joints (n,), or the best start's


class NodeProblem:
    """The pose, clearance and limits of one node, with one cache of forward kinematics and clearance terms."""

    def __init__(self, chain: Chain, scene, target: Target) -> None:
        self.chain, self.scene = chain, scene
        self.p_t = np.asarray(target.p_base_tip, dtype=float)
        self.k_t = np.asarray(target.k_base_tip, dtype=float)
        helper = np.array([1.0, 0.0, 0.0]) if abs(self.k_t[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        e1 = np.cross(self.k_t, helper)
        self.e1 = e1 / np.linalg.norm(e1)
        self.e2 = np.cross(self.k_t, self.e1)
        self.n = chain.dof
        self._key = None

    def _frames(self, q: np.ndarray):
        key = q.tobytes()
        if key != self._key:
            pose = forward_kinematics(self.chain, q)
            T = pose.T_base_frame
            z, o = T[:-1, :3, 2], T[:-1, :3, 3]
            p, k = T[-1, :3, 3], T[-1, :3, 0]
            self._cache = (p, k, np.cross(z, p - o).T, np.cross(z, k).T, pose.p_base_points)
            self._key = key
        return self._cache

    def terms(self, q: np.ndarray) -> np.ndarray:
        """(B, T) the clearance terms of configurations q (B, n), capped at TERM_CAP_M."""
        pts = forward_kinematics(self.chain, np.atleast_2d(q)).p_base_points
        return np.minimum(self.scene.clearance_terms_batch(pts), TERM_CAP_M)

    def pose_residual(self, q: np.ndarray) -> np.ndarray:
        p, k, _, _, _ = self._frames(q)
        return np.concatenate([p - self.p_t, [k @ self.e1, k @ self.e2]])

    def pose_jacobian(self, q: np.ndarray) -> np.ndarray:
        _, _, jp, jk, _ = self._frames(q)
        return np.vstack([jp, self.e1 @ jk, self.e2 @ jk])

    def errors(self, q: np.ndarray) -> tuple[float, float]:
        pose = forward_kinematics(self.chain, q)
        k = pose.k_base_tip / np.linalg.norm(pose.k_base_tip)
        return (
            float(np.linalg.norm(pose.p_base_tip - self.p_t)),
            float(np.arctan2(np.linalg.norm(np.cross(k, self.k_t)), k @ self.k_t)),
        )

    def project(self, q: np.ndarray, steps: int = 20) -> np.ndarray:
        """q moved onto the pose by minimum-norm Gauss-Newton steps, until the errors are below 1e-13."""
        q = q.copy()
        for _ in range(steps):
            p_err, k_err = self.errors(q)
            if p_err < 1e-13 and k_err < 1e-13:
                break
            q -= np.linalg.lstsq(self.pose_jacobian(q), self.pose_residual(q), rcond=None)[0]
        return q


def solve_node_slsqp(
    chain: Chain,
    scene,
    target: Target,
    margin_m: float,
    cap_m: float,
    seed,
    starts: int = STARTS,
    q_first: np.ndarray | None = None,
) -> PeerNode:
    """The peer at one node (see the module); ``seed`` seeds its random starts (anything numpy's
    ``default_rng`` takes); ``q_first`` (n,) rad, where given, is the first start instead of a random one (the
    benchmark gives none: its starts are all random)."""
    prob = NodeProblem(chain, scene, target)
    n, lim = chain.dof, chain.joint_limit_rad
    rng = np.random.default_rng(seed)
    t0, c0 = time.perf_counter(), time.process_time()
    iterations = 0
    jac_cache: dict = {}

    def ineq(x):
        return np.concatenate([prob.terms(x[:n])[0] - x[n], [prob._frames(x[:n])[1] @ prob.k_t]])

    def ineq_jac(x):
        q = x[:n]
        key = q.tobytes()
        if jac_cache.get("key") != key:
            batch = np.vstack([q, q + FD_STEP_RAD * np.eye(n)])
            vals = prob.terms(batch)
            jac_cache["key"], jac_cache["J"] = key, ((vals[1:] - vals[0]) / FD_STEP_RAD).T
        J = jac_cache["J"]
        rows = np.hstack([J, -np.ones((J.shape[0], 1))])
        _, _, _, jk, _ = prob._frames(q)
        return np.vstack([rows, np.append(prob.k_t @ jk, 0.0)])

    constraints = [
        {
            "type": "eq",
            "fun": lambda x: prob.pose_residual(x[:n]),
            "jac": lambda x: np.hstack([prob.pose_jacobian(x[:n]), np.zeros((5, 1))]),
        },
        {"type": "ineq", "fun": ineq, "jac": ineq_jac},
    ]
    bounds = [(-lim, lim)] * n + [(-1.0, cap_m)]
    grad = np.zeros(n + 1)
    grad[n] = -1.0
    best = None

    def outcome(found, clearance, count, p_err, k_err, why, q) -> PeerNode:
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return PeerNode(found, clearance, count, wall, cpu, p_err, k_err, iterations, why, q)

    for start in range(1, starts + 1):
        q0 = rng.uniform(-START_SPREAD_RAD, START_SPREAD_RAD, n)
        if start == 1 and q_first is not None:
            q0 = np.asarray(q_first, dtype=float)
        x0 = np.append(q0, min(float(prob.terms(q0)[0].min()), cap_m))
        res = minimize(
            lambda x: -x[n],
            x0,
            jac=lambda x: grad,
            method="SLSQP",
            bounds=bounds,
            constraints=constraints,
            options={"maxiter": MAX_ITER, "ftol": 1e-10},
        )
        iterations += int(res.nit)
        q = prob.project(res.x[:n])
        p_err, k_err = prob.errors(q)
        within = bool(np.abs(q).max() <= lim + 1e-12)
        clearance = float(scene.clearance(forward_kinematics(chain, q).p_base_points))
        exact = p_err <= POSE_TOL_M and k_err <= POSE_TOL_RAD
        if exact and within and clearance >= margin_m:
            return outcome(True, clearance, start, p_err, k_err, "", q)
        why = (
            "the pose is not met"
            if not exact
            else "a joint beyond its limit"
            if not within
            else f"clearance {1e3 * clearance:.1f} mm below the margin"
        ) + f" (SLSQP: {res.message})"
        rank = (exact and within, clearance if exact and within else -p_err)
        if best is None or rank > best[0]:
            best = (rank, clearance, p_err, k_err, why, q)
    return outcome(False, best[1], starts, *best[2:])
