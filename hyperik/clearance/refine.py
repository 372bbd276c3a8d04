"""The joint-space refinement of a blocked node: the arm moved in the null space of its tool pose (five
constraints: n - 5 freedoms, of which the modal method reaches a low-dimensional family) until its least
clearance reaches the goal.  Each step solves a linear programme in the joint step ``dq`` and the least
clearance ``t`` it reaches, to first order:

    maximize t  subject to  c_k + g_k dq >= t  for every clearance term k below the goal plus ``reach_m``
                            J_pose dq = 0  (the tip and the tool direction held)
                            |dq_i| <= trust,  the joints inside their limits less the joint margin,  t <= goal

(every term near, so that the least clearance, which is not smooth, is raised as a whole), is projected back
onto the exact pose (:mod:`hyperik.kinematics.polish`) and kept where the measured least clearance rose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from hyperik.clearance.gradients import clearance_terms
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.parameters import Target
from hyperik.kinematics.polish import polish, pose_rows


@dataclass(frozen=True)
class RefineSettings:
    """How the refinement steps: towards ``goal_m`` (m), with the terms below it plus ``reach_m``; the largest
    change of a joint in a step, ``trust_rad`` at first, grown by ``grow`` (up to ``max_trust_rad``) after a
    step that gained at least half its prediction, shrunk by ``shrink`` after one that gained less than a
    quarter or was rejected; it ends below ``min_trust_rad``, after ``max_steps``, at the goal (within
    ``min_gain_m``) or after ``stall_steps`` steps running that gain less; the joints kept
    ``joint_margin_rad`` inside their limits."""

    goal_m: float
    reach_m: float = 0.03
    trust_rad: float = 0.15
    max_trust_rad: float = 0.4
    min_trust_rad: float = 2e-3
    grow: float = 1.6
    shrink: float = 0.35
    max_steps: int = 60
    min_gain_m: float = 2e-4
    stall_steps: int = 6
    joint_margin_rad: float = float(np.radians(2.0))

    def __post_init__(self) -> None:
        for name in ("goal_m", "reach_m", "min_gain_m", "joint_margin_rad", "trust_rad", "max_trust_rad",
                     "min_trust_rad"):
            v = float(getattr(self, name))
            positive = name.endswith("trust_rad")
            if not np.isfinite(v) or (positive and v <= 0) or (name != "goal_m" and v < 0):
                raise InvalidInputError(f"{name}: must be a finite number {'> 0' if positive else '>= 0'}, got {v!r}")
        if not 0 < self.shrink < 1 < self.grow:
            raise InvalidInputError("shrink and grow: need 0 < shrink < 1 < grow")
        if self.max_steps < 1 or self.stall_steps < 1:
            raise InvalidInputError("max_steps and stall_steps: must be at least 1")


@dataclass(frozen=True)
class Refinement:
    """The refined arm: joints ``q_rad`` (n,) on the pose (to 1e-13), its least clearance ``clearance_m`` (m),
    the clearance it started from, the steps taken and those kept."""

    q_rad: np.ndarray
    clearance_m: float
    start_clearance_m: float
    steps: int
    accepted: int


def reached(clearance_m: float, settings: RefineSettings) -> bool:
    """Whether a least clearance (m) has reached the goal, to within ``min_gain_m`` (a step gains no more)."""
    return clearance_m >= settings.goal_m - settings.min_gain_m


def _step(chain: Chain, target: Target, scene, q: np.ndarray, s: RefineSettings, trust: float,
          bounds_rad: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, float] | None:
    """The linear programme's joint step (n,) and the least clearance it predicts, or None where it has none."""
    terms = clearance_terms(scene, chain, q, s.goal_m + s.reach_m)
    if terms.values_m.size == 0:
        return None
    n = chain.dof
    rows = pose_rows(np.ascontiguousarray(q), chain.spec, target.p_base_tip, target.k_base_tip)
    A_eq = np.hstack([rows, np.zeros((5, 1))])
    low, high = bounds_rad
    # c_k + g_k dq >= t  <=>  -g_k dq + t <= c_k
    A_ub = np.hstack([-terms.gradient_m_per_rad, np.ones((terms.values_m.size, 1))])
    bounds = [(max(-trust, low[i] - q[i]), min(trust, high[i] - q[i])) for i in range(n)]
    bounds.append((None, s.goal_m))
    cost = np.r_[np.zeros(n), -1.0]  # maximize t
    res = linprog(cost, A_ub=A_ub, b_ub=terms.values_m, A_eq=A_eq, b_eq=np.zeros(5), bounds=bounds,
                  method="highs")
    if res.status != 0:
        return None
    return np.asarray(res.x[:n]), float(res.x[n])


def refine(chain: Chain, target: Target, scene, q0: np.ndarray, settings: RefineSettings) -> Refinement:
    """Raise the least clearance of the arm at ``q0`` (n,) rad, on ``target``'s pose, towards
    ``settings.goal_m``, measured by ``scene`` (any scene with ``clearance`` and ``clearance_terms``)."""
    s = settings
    q = np.array(chain.check_joints(q0), dtype=float)
    lim = chain.joint_limit_rad
    inner = max(lim - s.joint_margin_rad, 0.0)
    low, high = np.minimum(-inner, q), np.maximum(inner, q)
    least = float(scene.clearance(forward_kinematics(chain, q).p_base_points))
    start = least
    trust = s.trust_rad
    steps = accepted = stalled = 0
    p_tip, k_tip = target.p_base_tip, target.k_base_tip
    while steps < s.max_steps and not reached(least, s) and trust >= s.min_trust_rad and stalled < s.stall_steps:
        steps += 1
        step = _step(chain, target, scene, q, s, trust, (low, high))
        if step is None:
            break
        dq, predicted = step
        ok = predicted > least + 1e-9
        if ok:
            ok, q_new, _ = polish(np.ascontiguousarray(q + dq), chain.spec, p_tip, k_tip)
        value = float(scene.clearance(forward_kinematics(chain, q_new).p_base_points)) if ok else least
        gain = value - least
        if not ok or gain <= 0.0:  # no gain predicted, no step onto the pose, or no gain measured
            trust *= s.shrink
            stalled += 1
            continue
        ratio = gain / (predicted - least)
        q, least = q_new, value
        accepted += 1
        stalled = stalled + 1 if gain < s.min_gain_m else 0
        if ratio >= 0.5:
            trust = min(trust * s.grow, s.max_trust_rad)
        elif ratio < 0.25:
            trust *= s.shrink
    return Refinement(q, least, start, steps, accepted)
