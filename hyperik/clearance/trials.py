"""The trials of the clearance search on one backbone (a choice of the arm angles psi_1..psi_G and the
equivalent links rho_2..rho_G, rho_1 following from the fit: paper section 4.4), a batch of them one compiled
pass (:func:`hyperik.kinematics.trial_arms.trial_arms`) and one clearance batch, and their objective (m):

    -min(c, cap) + deficit_weight * max(margin - c, 0) + w * |q - q_ref|

(c the clearance, |q - q_ref| the joint step in rad from the previous node, or the default arm), plus
``LIMIT_WEIGHT_M_PER_RAD`` a radian a joint comes nearer its limit than ``joint_margin_rad`` (so that the
joint spline does not overshoot them) and a caller's ``cost``; an infeasible trial scores ``PENALTY_M`` plus
how far it is from feasible, which slopes back towards feasible trials.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.settings import SearchSettings
from hyperik.jit import njit
from hyperik.kinematics.arm_angles import arm_angle_of, arm_angles_of_points
from hyperik.kinematics.attempt import base_points
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.joint_angles import reference_of, wrap_angle
from hyperik.kinematics.odd_joints import ADJUSTED, fit_down, fit_odd
from hyperik.kinematics.outcome import Outcome
from hyperik.kinematics.parameters import RHO_MAX, RHO_MIN, IKParameters, Target
from hyperik.kinematics.roots import Backbone
from hyperik.kinematics.trial_arms import TrialSpace, trial_arms

PENALTY_M = 10.0  # objective of an infeasible trial, before its distance from feasibility is added
RHO_EDGE = 1e-6  # keep rho off sqrt 2 and 2 (in L): 2 L is the straight, singular pair
LIMIT_WEIGHT_M_PER_RAD = 1.0  # objective per radian a joint goes past its limit less the joint margin
SHIFTS = np.linspace(-0.6, 0.6, 49)  # common rho shifts (in L) tried to fit a previous arm's rho to a backbone

TrialCost = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (joints (B, n), clearance (B,)) -> extra objective


class Weights(NamedTuple):
    """The objective's settings as :func:`objectives` takes them; a limit weight 0: no limit term."""

    cap_m: float
    margin_m: float
    deficit_weight: float
    step_weight_m_per_rad: float
    limit_weight_m_per_rad: float
    soft_limit_rad: float


def weights(settings: SearchSettings, limit_rad: float | None = None) -> Weights:
    """The objective's :class:`Weights` of ``settings``; with the chain's joint limit ``limit_rad`` (rad), the
    joint limits' term, beyond the limit less ``settings.joint_margin_rad``."""
    s = settings
    limit_weight, soft = (0.0, np.inf) if limit_rad is None else (
        LIMIT_WEIGHT_M_PER_RAD, float(limit_rad) - s.joint_margin_rad)
    return Weights(float(s.clearance_cap_m), float(s.margin_m), float(s.deficit_weight),
                   float(s.joint_step_weight_m_per_rad), limit_weight, soft)


@njit
def _block_sum(x: np.ndarray, start: int, n: int) -> float:
    """``x[start:start + n]`` (n <= 128) summed as numpy sums a block: eight running sums, then the rest."""
    if n < 8:
        total = 0.0
        for i in range(n):
            total += x[start + i]
        return total
    r = np.empty(8)
    for k in range(8):
        r[k] = x[start + k]
    i = 8
    while i < n - n % 8:
        for k in range(8):
            r[k] += x[start + i + k]
        i += 8
    total = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        total += x[start + i]
        i += 1
    return total


@njit
def _sum(x: np.ndarray, start: int, n: int) -> float:
    """``x[start:start + n]`` summed in numpy's pairwise order (blocks of at most 128, a longer run halved at
    a multiple of 8), so that a compiled objective is numpy's to the bit.  The halving runs on a stack of its
    own: numba cannot load a cached recursive function."""
    if n <= 128:
        return _block_sum(x, start, n)
    starts, lengths = np.empty(64, np.int64), np.empty(64, np.int64)
    phase, left = np.zeros(64, np.int64), np.zeros(64)
    top, starts[0], lengths[0] = 0, start, n
    total, returning = 0.0, False
    while top >= 0:
        half = lengths[top] // 2
        half -= half % 8
        if not returning:  # a run to halve: its first half next
            phase[top] = 1
            child_start, child_n = starts[top], half
        elif phase[top] == 1:  # its first half summed: the second next
            left[top], phase[top] = total, 2
            child_start, child_n = starts[top] + half, lengths[top] - half
        else:  # both halves summed
            total = left[top] + total
            top -= 1
            continue
        if child_n <= 128:
            total, returning = _block_sum(x, child_start, child_n), True
        else:
            top += 1
            starts[top], lengths[top], returning = child_start, child_n, False
    return total


@njit
def objectives(clearance_m: np.ndarray, q: np.ndarray, infeasible: np.ndarray, q_step: np.ndarray,
               w: Weights) -> np.ndarray:
    """The objective (B,) m of arms with clearance (B,) m, joints (B, n) rad and distance from feasible (B,)
    (see the module; no step term where ``q_step`` is empty), ``PENALTY_M`` plus the distance where
    infeasible: numpy's arithmetic, operation for operation (its minimum, maximum and norm)."""
    n_arms, n = q.shape
    out = np.empty(n_arms)
    row = np.empty(n)
    for b in range(n_arms):
        if infeasible[b] > 0.0:
            out[b] = PENALTY_M + infeasible[b]
            continue
        if infeasible[b] != 0.0:
            out[b] = np.nan
            continue
        c = clearance_m[b]
        short = w.margin_m - c
        value = -(c if c <= w.cap_m or np.isnan(c) else w.cap_m) + w.deficit_weight * (
            short if short >= 0.0 or np.isnan(short) else 0.0)
        if q_step.shape[0]:
            for i in range(n):
                d = q[b, i] - q_step[i]
                row[i] = d * d
            value = value + w.step_weight_m_per_rad * np.sqrt(0.0 + _sum(row, 0, n))
        if w.limit_weight_m_per_rad > 0.0:
            for i in range(n):
                over = abs(q[b, i]) - w.soft_limit_rad
                row[i] = over if over >= 0.0 or np.isnan(over) else 0.0
            value = value + w.limit_weight_m_per_rad * (0.0 + _sum(row, 0, n))
        out[b] = value
    return out


_NO_STEP = np.zeros(0)


def node_objective(
    clearance_m: np.ndarray, q: np.ndarray, q_step: np.ndarray | None, settings: SearchSettings
) -> np.ndarray:
    """The objective (B,) m of feasible arms, without the joint limits' term: clearance (B,) m, joints (B, n)
    rad, step reference (n,) rad or None (:func:`objectives`)."""
    c = np.ascontiguousarray(clearance_m, dtype=float).reshape(-1)
    q = np.ascontiguousarray(np.atleast_2d(q), dtype=float)
    step = _NO_STEP if q_step is None else np.ascontiguousarray(q_step, dtype=float)
    return objectives(c, q, np.zeros(c.shape[0]), step, weights(settings))


def arm_objective(
    q: np.ndarray, clearance_m: float, q_step: np.ndarray | None, settings: SearchSettings,
    cost: TrialCost | None = None,
) -> float:
    """The objective (m) of one arm, joints ``q`` (n,) rad and clearance (m): :func:`node_objective` and the
    caller's ``cost``."""
    value = float(node_objective(np.array([clearance_m]), q[None], q_step, settings)[0])
    return value if cost is None else value + float(cost(q[None], np.array([clearance_m]))[0])


def _fits(outcome: int, detail: int) -> bool:
    """Whether a fit of the backbone joints (:func:`hyperik.kinematics.odd_joints.fit_odd`) placed them: a
    success, or a leftover rho_1 outside [sqrt 2, 2] that is not the nearest of a failed adjustment."""
    return outcome == Outcome.SOLVED or (outcome == Outcome.RHO and detail != ADJUSTED)


class BackboneTrials:
    """The trials of one backbone (built with ``knobs``) for one target, their shared joints computed once: the
    objective of batches of ``x`` = (psi_1..psi_G, rho_2..rho_G) as far as ``settings.variables`` has them;
    ``evaluations`` counts the trials, ``best`` is the best (objective, x, clearance; x None before any)."""

    def __init__(
        self,
        chain: Chain,
        target: Target,
        backbone: Backbone,
        knobs: IKParameters,
        scene: CollisionScene,
        settings: SearchSettings,
        q_step: np.ndarray | None = None,
        q_branch: np.ndarray | None = None,
        *,
        cost: TrialCost | None = None,
    ) -> None:
        self.chain, self.target, self.backbone, self.knobs = chain, target, backbone, knobs
        self.scene, self.settings, self.q_step, self.cost = scene, settings, q_step, cost
        self.ref = reference_of(chain, q_branch)
        self._step = _NO_STEP if q_step is None else np.ascontiguousarray(q_step, dtype=float)
        self._weights = weights(settings, chain.joint_limit_rad)
        self.layout = chain.layout
        g = self.layout.n_groups
        self.n_psi = g if "psi" in settings.variables else 0
        self.n_rho = g - 1 if "rho" in settings.variables and g >= 2 else 0
        self.evaluations = 0
        self._seeds: dict[tuple, tuple] = {}  # (id of warm, id of q_previous) -> (warm, q_previous, seeds)
        self.best: tuple[float, np.ndarray | None, float] = (np.inf, None, np.nan)  # (objective, x, clearance)
        L = chain.link_length_m
        shared = base_points(target.p_base_tip, target.k_base_tip, chain.n_ujoints, L)  # the one-link fits
        ran_out, shared_pos = fit_down(backbone.p_base_curve, shared, L, self.layout.top, np.zeros(0))
        outcome, delta, points, joint, _ = self._fit(knobs)
        self._usable = ran_out == 0 and (self.n_rho > 0 or outcome == Outcome.SOLVED)
        self.rho_fixed = knobs.rho_values(g) + delta if _fits(outcome, joint) and g >= 2 else None
        fitted = points if self.n_rho == 0 else np.full_like(shared, np.nan)
        psi_fixed = np.ascontiguousarray(knobs.psi_values(g), dtype=float)
        self.space = TrialSpace(backbone.p_base_curve, shared, float(shared_pos), fitted, psi_fixed, self.n_psi,
                                self.n_rho)

    def _fit(self, params: IKParameters) -> tuple:
        chain, target = self.chain, self.target
        base = base_points(target.p_base_tip, target.k_base_tip, chain.n_ujoints, chain.link_length_m)
        shape = params.arm_shape(self.layout.n_groups)
        return fit_odd(self.backbone.p_base_curve, base, chain.link_length_m, self.layout.top, shape)

    @property
    def n_variables(self) -> int:
        return self.n_psi + self.n_rho

    @property
    def bounds(self) -> list[tuple[float, float]]:
        return [(-np.pi, np.pi)] * self.n_psi + [(RHO_MIN + RHO_EDGE, RHO_MAX - RHO_EDGE)] * self.n_rho

    def clamp(self, x: np.ndarray) -> np.ndarray:
        """Trials ``x`` (..., N) brought into the bounds: psi wrapped into [-pi, pi), rho clipped."""
        x = np.array(x, dtype=float)
        x[..., : self.n_psi] = wrap_angle(x[..., : self.n_psi])
        x[..., self.n_psi :] = np.clip(x[..., self.n_psi :], RHO_MIN + RHO_EDGE, RHO_MAX - RHO_EDGE)
        return x

    def usable(self) -> bool:
        """Whether any trial can be built: the shared joints exist, and a fixed rho fits."""
        return bool(self._usable)

    def point_of(self, params: IKParameters | None) -> np.ndarray | None:
        """The variable vector (N,) of ``params``' psi and of the rho_2..rho_G its fit uses, or None."""
        g = self.layout.n_groups
        if params is None:
            return None
        psi = wrap_angle(params.psi_values(g))
        if self.n_rho:
            if params is self.knobs:
                rho = self.rho_fixed
            else:
                outcome, delta, _, joint, _ = self._fit(params)
                rho = params.rho_values(g) + delta if _fits(outcome, joint) else None
            if rho is None:
                return None
            rho = np.clip(rho, RHO_MIN + RHO_EDGE, RHO_MAX - RHO_EDGE)
            return np.concatenate([psi[: self.n_psi], rho])
        return psi[: self.n_psi].copy()

    def point_of_arm(self, q: np.ndarray | None) -> np.ndarray | None:
        """The variable vector (N,) of an arm's own psi and rho_2..rho_G, measured on it, or None."""
        if q is None:
            return None
        points = forward_kinematics(self.chain, q).p_base_points
        layout, L = self.layout, self.chain.link_length_m
        psi = arm_angles_of_points(points, layout.n_groups, layout.top, L)[: self.n_psi]
        odd = points[0 : 2 * layout.n_groups + 1 : 2]  # U1, U3, .., U_2G+1
        rho = np.linalg.norm(np.diff(odd, axis=0), axis=1)[1:] / L  # rho_2..rho_G
        return self.clamp(np.concatenate([psi, rho[: self.n_rho]]))

    def seeds(self, warm: IKParameters | None, q_previous: np.ndarray | None) -> list[np.ndarray]:
        """The seeds of a search on this backbone, where they exist: the trial nearest the previous arm
        ``q_previous``, the backbone's own knobs', ``warm``'s and the previous arm's own; found once."""
        key = (id(warm), id(q_previous))
        if key not in self._seeds:
            found = (self.point_near_arm(q_previous), self.point_of(self.knobs), self.point_of(warm),
                     self.point_of_arm(q_previous))
            self._seeds[key] = (warm, q_previous, [p for p in found if p is not None])  # (the keys' objects held)
        return list(self._seeds[key][2])

    def point_near_arm(self, q: np.ndarray | None) -> np.ndarray | None:
        """The variable vector (N,) of the trial on this backbone nearest an arm ``q`` (n,) rad: the arm's rho
        (shifted to fit), each psi putting the even joint nearest the arm's.  Unlike :meth:`point_of_arm`,
        this follows the arm's shape where the arm angles' reference planes differ (a nearly straight backbone
        through the base).  None without ``q``, or where the arm's rho does not fit this backbone."""
        x = self.point_of_arm(q)
        if x is None or self.n_psi == 0:
            return x
        previous = forward_kinematics(self.chain, q).p_base_points
        if self.n_rho:
            # The arm's rho shifted together (the rho adjustment's freedom) so that rho_1 comes nearest the
            # arm's own: a backbone for a nearer or farther target leaves another length to rho_1.
            shifts = self.clamp(x[None] + np.concatenate(
                [np.zeros((SHIFTS.size, self.n_psi)), np.repeat(SHIFTS[:, None], self.n_rho, axis=1)], axis=1
            ))
            pts, infeasible = self.arms(shifts)
            rho1 = np.linalg.norm(pts[:, 2], axis=1) / self.chain.link_length_m
            want = np.linalg.norm(previous[2]) / self.chain.link_length_m
            miss = np.where(infeasible == 0, np.abs(rho1 - want), np.inf)
            best = int(np.argmin(miss))
            if not np.isfinite(miss[best]):
                return None
            x, pts = shifts[best], pts[best]
        else:
            pts = self.arms(x[None])[0][0]
        for k in range(self.n_psi):
            x[k] = arm_angle_of(pts[2 * k], pts[2 * k + 2], previous[2 * k + 1], pts[0])
        return self.clamp(x)

    def _trials(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return trial_arms(self.space, np.ascontiguousarray(x, dtype=float), self.chain.spec, self.ref)

    def arms(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (B, M+1, 3) of trials ``x`` (B, N) and their distances from feasible (B,)."""
        pts, _, infeasible = self._trials(x)
        return pts, infeasible

    def evaluate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Objective (B,) and clearance (B,) m of trials ``x`` (B, N): nan where infeasible, the clearance cap
        where the clearance is larger."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        self.evaluations += x.shape[0]
        pts, q, infeasible = self._trials(x)
        clearance = np.full(x.shape[0], np.nan)
        good = np.flatnonzero(infeasible == 0)
        if good.size:
            every = good.size == x.shape[0]  # (mostly: then no copies of the feasible ones)
            c = self.scene.clearance_batch(pts if every else pts[good], self.settings.clearance_cap_m)
            clearance[good] = c
        objective = objectives(clearance, q, infeasible, self._step, self._weights)
        if self.cost is not None and good.size:
            objective[good] += self.cost(q if every else q[good], c)
        k = int(np.argmin(objective))
        if objective[k] < self.best[0]:
            self.best = (float(objective[k]), x[k].copy(), float(clearance[k]))
        return objective, clearance

    def params_of(self, x: np.ndarray) -> IKParameters:
        """IKParameters that rebuild trial ``x`` (N,) with :func:`hyperik.kinematics.solver.solve_with`."""
        psi = x[: self.n_psi] if self.n_psi else self.space.psi_fixed
        backbone = replace(self.knobs.backbone, curve_length_m=self.backbone.curve_length_m)
        fields = {
            "psi_rad": tuple(float(v) for v in psi), "backbone": backbone, "root": None,
            "coefficients_guess": tuple(float(c) for c in self.backbone.coefficients[:3]),
        }
        if self.n_rho:
            pts, _ = self.arms(np.asarray(x, dtype=float)[None])
            rho1 = float(np.linalg.norm(pts[0, 2]) / self.chain.link_length_m)
            fields.update(
                rho_target=min(max(rho1, RHO_MIN), RHO_MAX), rho=tuple(float(v) for v in x[self.n_psi :]),
                rho_adjust=False,
            )
        return replace(self.knobs, **fields)
