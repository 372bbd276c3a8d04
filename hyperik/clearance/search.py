"""The clearance search: the modal method's free parameters turned into distance from the obstacles.

At one node the pose (T, k) is fixed; the arm angles psi_1..psi_G and the equivalent links rho_2..rho_G (with
rho_1 what the fitting leaves over) still choose the arm's shape (paper section 4.4).  :func:`solve_node`
maximizes the arm's smallest signed clearance (environment and self, :class:`hyperik.clearance.collision.CollisionScene`)
over them, every trial an exact modal-method solution on a backbone built once:

- a trial refits the backbone joints for its rho (three sphere crossings for 20 DOF), places the arm-angle
  joints for its psi and turns the positions into joint angles; the whole population of a generation is one
  numpy pass (:func:`first_crossings_below`, :func:`place_arm_joints`, :func:`joint_angles_batch`) and one
  :meth:`~hyperik.clearance.collision.CollisionScene.clearance_batch`;
- the objective, in metres, is ``-min(c, cap) + deficit_weight * max(margin - c, 0) + w * |q - q_ref|`` (c the
  clearance, ``|q - q_ref|`` the Euclidean joint step in rad from the previous node, or from the default arm at
  a first node): beyond the cap the search only shortens the step, below the margin clearance counts heavily;
- a trial that cannot be built scores ``10 m`` plus how far it is from feasible (the backbone too short for the
  links in L, rho_1 outside [sqrt 2, 2] in L, joints beyond their limits in rad), so the penalty always slopes
  back towards feasible trials;
- differential evolution (scipy, seeded, the default parameters and the warm start in the first population),
  then a local polish of the best (a batched compass search, or Nelder-Mead);
- the backbones, in order: the previous node's (a slack one with its length following the target's distance),
  the slack backbones (:func:`slack_backbones`: a little longer than the distance to the target, so nearly
  straight along the start direction, where that is shorter than the default length), the default arm's;
  when one cannot be made clear (clearance below the margin), the next ones and those of the other settings
  of :func:`hyperik.kinematics.solver.candidate_parameters` are searched in turn within the evaluation budget;
- the seeds of every backbone include the trial nearest the previous arm (:meth:`BackboneTrials.point_near_arm`:
  its rho shifted together to fit, each psi putting the even joint nearest the previous arm's);
- joints closer than ``joint_margin_rad`` to their limits cost ``LIMIT_WEIGHT_M_PER_RAD`` per radian, so that
  the joint spline through the nodes does not overshoot the limits.

The answer is rebuilt by the library steps (:func:`hyperik.kinematics.solver.solve_on_backbone`, verified) and its clearance
measured again from its joint positions.  With the rho adjustment, (rho_target, rho_2..rho_G) has one
redundant direction (a common shift of rho_2..rho_G with the matching rho_target gives the same arm); the
search therefore varies the rho_2..rho_G the fit uses and lets rho_1 follow, and reports them as
``rho_target = rho_1``, ``rho = rho_2..rho_G``, ``rho_adjust = False``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from itertools import islice
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import differential_evolution, minimize
from scipy.stats import qmc

from hyperik.clearance.collision import CollisionScene
from hyperik.errors import InvalidInputError
from hyperik.kinematics.arm_angles import arm_angle_of
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.joint_angles import wrap_angle
from hyperik.kinematics.layout import Layout
from hyperik.kinematics.modal import Backbone, build_backbones, default_curve_length, fit_odd_joints, fit_tail
from hyperik.kinematics.modal_batch import first_crossings_below, joint_angles_batch, place_arm_joints
from hyperik.kinematics.parameters import RHO_MAX, RHO_MIN, IKParameters, Target
from hyperik.kinematics.result import IKResult
from hyperik.kinematics.solver import (
    arm_angles_of_points,
    candidate_parameters,
    solve,
    solve_on_backbone,
    warm_parameters,
)

if TYPE_CHECKING:  # pragma: no cover
    from hyperik.mission.model import Mission, OptimizeSettings

VARIABLES = ("psi", "rho")
METHODS = ("differential_evolution",)
POLISHES = ("compass", "nelder-mead", "none")
PENALTY_M = 10.0  # objective of an infeasible trial, before its distance from feasibility is added
RHO_EDGE = 1e-6  # keep rho off sqrt 2 and 2 (in L): 2 L is the straight, singular pair
STALL_GENERATIONS = 12  # differential evolution stops when its best has not improved for this many
CAP_MARGINS = 3.0  # the clearance cap of a mission, in clearance margins
LIMIT_WEIGHT_M_PER_RAD = 1.0  # objective per radian a joint goes past its limit less the joint margin
# Backbones a little longer than the distance to the target: nearly straight, they run along the start
# direction instead of bowing out sideways the way the default length does for a target much nearer than the
# arm's length.  The slack is the fraction of the distance added; each with three end-tangent weights.
SLACK_FRACTIONS = (0.01, 0.02, 0.04)
SLACK_WEIGHTS = (1.0, 0.5, 0.0)
SHIFTS = np.linspace(-0.6, 0.6, 49)  # common rho shifts (in L) tried to fit a previous arm's rho to a backbone


@dataclass(frozen=True)
class SearchSettings:
    """How :func:`solve_node` searches one node.

    - ``variables``: a non-empty subset of ``("psi", "rho")``: the arm angles psi_1..psi_G, and the equivalent
      links rho_2..rho_G (in L, each in [sqrt 2, 2], rho_1 following from the fit, also in [sqrt 2, 2]).
    - ``method``: the global stage, ``differential_evolution``; ``polish``: ``compass`` (a batched compass
      search), ``nelder-mead`` or ``none``, run on the best trial with ``polish_fraction`` of the budget.
    - ``seed``: the optimizer's seed (same seed, same answer); ``max_evaluations``: trials per node, all
      backbones and the polish together; ``popsize``: population per variable.
    - ``joint_step_weight_m_per_rad``: metres of clearance one radian of joint step (Euclidean norm) is worth.
    - ``margin_m``: the clearance that counts as clear (a backbone that reaches it ends the search over
      backbones; below it clearance weighs ``1 + deficit_weight``); ``clearance_cap_m``: clearance beyond it is
      not sought (then only the joint step counts).
    - ``max_backbones``: how many backbones (the first settings' roots, then the other candidate settings) may
      be searched.
    - ``joint_margin_rad``: joints nearer their limits than this are penalized in the search (not forbidden).
    """

    variables: tuple[str, ...] = VARIABLES
    method: str = "differential_evolution"
    polish: str = "compass"
    seed: int = 0
    max_evaluations: int = 2000
    popsize: int = 6
    polish_fraction: float = 0.15
    joint_step_weight_m_per_rad: float = 0.01
    margin_m: float = 0.01
    clearance_cap_m: float = 0.03
    deficit_weight: float = 4.0
    max_backbones: int = 12
    joint_margin_rad: float = float(np.radians(2.0))

    def __post_init__(self) -> None:
        variables = tuple(self.variables)
        if not variables or any(v not in VARIABLES for v in variables) or len(set(variables)) != len(variables):
            raise InvalidInputError(f"variables: must be distinct names out of psi, rho, got {self.variables!r}")
        object.__setattr__(self, "variables", variables)
        if self.method not in METHODS:
            raise InvalidInputError(f"method: must be one of {', '.join(METHODS)}, got {self.method!r}")
        if self.polish not in POLISHES:
            raise InvalidInputError(f"polish: must be one of {', '.join(POLISHES)}, got {self.polish!r}")
        for name, low in (("seed", 0), ("max_evaluations", 1), ("popsize", 2), ("max_backbones", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
                raise InvalidInputError(f"{name}: must be a whole number >= {low}, got {v!r}")
            object.__setattr__(self, name, int(v))
        for name in ("joint_step_weight_m_per_rad", "margin_m", "deficit_weight", "joint_margin_rad"):
            v = float(getattr(self, name))
            if not np.isfinite(v) or v < 0:
                raise InvalidInputError(f"{name}: must be a finite number >= 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)
        cap = float(self.clearance_cap_m)
        if not np.isfinite(cap) or cap < self.margin_m:
            raise InvalidInputError(f"clearance_cap_m: must be finite and >= margin_m, got {self.clearance_cap_m!r}")
        object.__setattr__(self, "clearance_cap_m", cap)
        frac = float(self.polish_fraction)
        if not 0.0 <= frac < 1.0:
            raise InvalidInputError(f"polish_fraction: must lie in [0, 1), got {self.polish_fraction!r}")
        object.__setattr__(self, "polish_fraction", frac)

    @classmethod
    def from_optimize(cls, optimize: OptimizeSettings, margin_m: float, **overrides) -> SearchSettings | None:
        """The settings of a mission's ``optimize`` block and clearance margin (the cap at ``CAP_MARGINS``
        margins); None when the search is off (``enabled`` false) or has no clearance in its objective (then the
        plain solve is what it would keep).  ``overrides`` set any other field."""
        if not optimize.enabled or not optimize.clearance:
            return None
        margin = float(margin_m)
        fields = {
            "variables": optimize.variables,
            "method": optimize.method,
            "seed": optimize.seed,
            "max_evaluations": optimize.max_evaluations,
            "margin_m": margin,
            "clearance_cap_m": CAP_MARGINS * margin if margin > 0 else cls.clearance_cap_m,
        }
        fields.update(overrides)
        return cls(**fields)

    @classmethod
    def from_mission(cls, mission: Mission, **overrides) -> SearchSettings | None:
        """:meth:`from_optimize` with the mission's ``optimize`` block and its environment's margin."""
        env = mission.environment
        margin = env.clearance_margin_m if env is not None else 0.0
        return cls.from_optimize(mission.optimize, margin, **overrides)


@dataclass(frozen=True)
class NodeSolution:
    """The answer at one node.

    ``result`` is the searched arm (a verified success) or the failure; ``clearance_m`` its smallest signed
    clearance (environment and self, m; +inf without a scene, nan without an arm); ``default_result`` and
    ``default_clearance_m`` the same for the mission's own parameters (``base``) solved by
    :func:`hyperik.kinematics.solver.solve` with ``q_previous`` (the plain solve with ``warm`` where nothing is searched);
    ``params`` reproduces ``result`` with :func:`hyperik.kinematics.solver.solve_with` and serves as ``warm`` at the next
    node; ``evaluations`` counts the trials, ``backbones`` the backbones searched, ``time_s`` the wall time.
    """

    result: IKResult
    clearance_m: float
    default_result: IKResult
    default_clearance_m: float
    params: IKParameters
    evaluations: int
    time_s: float
    backbones: int = 0

    @property
    def success(self) -> bool:
        return self.result.success


# --------------------------------------------------------------------------------------------------------
# one backbone, its fixed joints and the objective of a batch of trials


def node_objective(
    clearance_m: np.ndarray, q: np.ndarray, q_step: np.ndarray | None, settings: SearchSettings
) -> np.ndarray:
    """The objective (B,) in m of feasible arms: clearance (B,) m, joints (B, n) rad, step reference (n,) or
    None: ``-min(c, cap) + deficit_weight * max(margin - c, 0) + w * |q - q_step|``."""
    s = settings
    c = np.asarray(clearance_m, dtype=float)
    value = -np.minimum(c, s.clearance_cap_m) + s.deficit_weight * np.maximum(s.margin_m - c, 0.0)
    if q_step is not None:
        value = value + s.joint_step_weight_m_per_rad * np.linalg.norm(np.atleast_2d(q) - q_step, axis=1)
    return value


class BackboneTrials:
    """The trials of one backbone for one target: the joints every trial shares (T, U_M, the one-link fits)
    computed once, and the objective of batches of variable vectors ``x`` = (psi_1..psi_G, rho_2..rho_G), as
    far as ``settings.variables`` has them.  ``q_step`` is the joint-step reference, ``q_branch`` the joint
    branch reference; ``evaluations`` counts the trials."""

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
    ) -> None:
        self.chain, self.target, self.backbone, self.knobs = chain, target, backbone, knobs
        self.scene, self.settings, self.q_step, self.q_branch = scene, settings, q_step, q_branch
        self.layout = Layout(chain.n_ujoints)
        g = self.layout.n_groups
        self.n_psi = g if "psi" in settings.variables else 0
        self.n_rho = g - 1 if "rho" in settings.variables and g >= 2 else 0
        self.evaluations = 0
        self.psi_fixed = knobs.psi_values(g)
        self.fixed_points, self.fixed_pos = self._fixed_joints()
        self.rho_fixed: np.ndarray | None = None
        self.fit_fixed: np.ndarray | None = None
        fit = fit_odd_joints(chain, target, backbone, knobs)
        if fit.points is not None and g >= 2:
            self.rho_fixed = knobs.rho_values(g) + (fit.delta or 0.0)
        if self.n_rho == 0 and fit.failure is None:
            self.fit_fixed = fit.points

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
        lo, hi = RHO_MIN + RHO_EDGE, RHO_MAX - RHO_EDGE
        x[..., self.n_psi :] = np.clip(x[..., self.n_psi :], lo, hi)
        return x

    def usable(self) -> bool:
        """Whether any trial can be built: the shared joints exist, and a fixed rho fits where rho is fixed."""
        return self.fixed_points is not None and (self.n_rho > 0 or self.fit_fixed is not None)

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
                fit = fit_odd_joints(self.chain, self.target, self.backbone, params)
                rho = None if fit.points is None else params.rho_values(g) + (fit.delta or 0.0)
            if rho is None:
                return None
            rho = np.clip(rho, RHO_MIN + RHO_EDGE, RHO_MAX - RHO_EDGE)
            return np.concatenate([psi[: self.n_psi], rho])
        return psi[: self.n_psi].copy()

    def point_of_arm(self, q: np.ndarray | None) -> np.ndarray | None:
        """The variable vector (N,) of an arm's own psi and rho_2..rho_G (measured on its joint positions), e.g.
        the previous node's, or None."""
        if q is None:
            return None
        points = forward_kinematics(self.chain, q).p_base_points
        psi = arm_angles_of_points(self.chain, points)[: self.n_psi]
        odd = points[0 : 2 * self.layout.n_groups + 1 : 2]  # U1, U3, .., U_2G+1
        rho = np.linalg.norm(np.diff(odd, axis=0), axis=1)[1:] / self.chain.link_length_m  # rho_2..rho_G
        return self.clamp(np.concatenate([psi, rho[: self.n_rho]]))

    def point_near_arm(self, q: np.ndarray | None) -> np.ndarray | None:
        """The variable vector (N,) of the trial on this backbone nearest an arm ``q`` (n,) rad (the previous
        node's): its rho_2..rho_G are the arm's own, and each psi puts the even joint where it comes nearest the
        arm's.  Unlike the arm's own psi (:meth:`point_of_arm`), this follows the arm's shape where the
        reference planes of the arm angles differ, as they do for a nearly straight backbone through the base.
        None without ``q``, or where the arm's rho does not fit this backbone."""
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

    def _backbone_of(self) -> dict:
        return {
            "start_direction": self.knobs.start_direction,
            "roll_rad": self.knobs.roll_rad,
            "curve_length_m": self.backbone.curve_length_m,
            "end_tangent_weight": self.knobs.end_tangent_weight,
            "root": None,
            "coefficients_guess": tuple(float(c) for c in self.backbone.coefficients[:3]),
        }

    def _fixed_joints(self) -> tuple[np.ndarray | None, float]:
        """Joint positions (M+1, 3), NaN where trials differ, with U_M and the one-link fits placed; and the
        curve position of the last fitted joint.  (None, nan) where the backbone is too short for them."""
        pts, pos = fit_tail(self.chain, self.layout, self.target, self.backbone.p_base_curve)
        return (None, np.nan) if pts is None else (pts, float(pos))

    def arms(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (B, M+1, 3) of trials ``x`` (B, N), and each trial's distance from feasible of the
        fit (B,): 0 where it fits, else (in L) how far rho_1 lies outside [sqrt 2, 2], or more than 2 plus the
        shortfall where the backbone runs out."""
        layout, L = self.layout, self.chain.link_length_m
        g = layout.n_groups
        n_arms = x.shape[0]
        psi = x[:, : self.n_psi] if self.n_psi else np.broadcast_to(self.psi_fixed, (n_arms, g))
        infeasible = np.zeros(n_arms)
        if self.n_rho:
            rho = x[:, self.n_psi :]
            pts = np.broadcast_to(self.fixed_points, (n_arms,) + self.fixed_points.shape).copy()
            pos = np.full(n_arms, self.fixed_pos)
            for k in range(g - 1, 0, -1):
                point, p, found, reach = first_crossings_below(
                    self.backbone.p_base_curve, pts[:, 2 * k + 2], rho[:, k - 1] * L, pos
                )
                failed = ~found & (infeasible == 0)
                infeasible[failed] = 2.0 + k + np.maximum(-reach[failed], 0.0) / L
                pts[:, 2 * k] = np.where(found[:, None], point, pts[:, 2 * k + 2])
                pos = np.where(found, p, pos)
            rho1 = np.linalg.norm(pts[:, 2], axis=1) / L
            off = np.maximum(RHO_MIN - rho1, 0.0) + np.maximum(rho1 - RHO_MAX, 0.0)
            off = np.where(off > 0, off + 1e-6, 0.0)
            infeasible = np.where(infeasible > 0, infeasible, off)
        else:
            pts = np.broadcast_to(self.fit_fixed, (n_arms,) + self.fit_fixed.shape).copy()
        ok = infeasible == 0
        for k in range(g):
            pts[ok, 2 * k + 1] = place_arm_joints(pts[ok, 2 * k], pts[ok, 2 * k + 2], psi[ok, k], L, pts[ok, 0])
        return pts, infeasible

    def evaluate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Objective (B,) and clearance (B,) m (nan where infeasible) of trials ``x`` (B, N)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        self.evaluations += x.shape[0]
        pts, infeasible = self.arms(x)
        objective = np.full(x.shape[0], np.nan)
        clearance = np.full(x.shape[0], np.nan)
        ok = infeasible == 0
        if np.any(ok):
            q, excess = joint_angles_batch(self.chain, pts[ok], self.q_branch)
            in_limits = excess == 0
            idx = np.flatnonzero(ok)
            infeasible[idx[~in_limits]] = excess[~in_limits]
            good = idx[in_limits]
            if good.size:
                c = self.scene.clearance_batch(pts[good])
                clearance[good] = c
                objective[good] = self._score(c, q[in_limits])
                near = np.abs(q[in_limits]) - (self.chain.joint_limit_rad - self.settings.joint_margin_rad)
                objective[good] += LIMIT_WEIGHT_M_PER_RAD * np.maximum(near, 0.0).sum(axis=1)
        bad = infeasible > 0
        objective[bad] = PENALTY_M + infeasible[bad]
        return objective, clearance

    def _score(self, clearance: np.ndarray, q: np.ndarray) -> np.ndarray:
        return node_objective(clearance, q, self.q_step, self.settings)

    def params_of(self, x: np.ndarray) -> IKParameters:
        """IKParameters that rebuild trial ``x`` (N,) with :func:`hyperik.kinematics.solver.solve_with`."""
        psi = x[: self.n_psi] if self.n_psi else self.psi_fixed
        fields = dict(psi_rad=tuple(float(v) for v in psi), **self._backbone_of())
        if self.n_rho:
            pts, _ = self.arms(np.asarray(x, dtype=float)[None])
            rho1 = float(np.linalg.norm(pts[0, 2]) / self.chain.link_length_m)
            fields.update(
                rho_target=min(max(rho1, RHO_MIN), RHO_MAX),
                rho=tuple(float(v) for v in x[self.n_psi :]),
                rho_adjust=False,
            )
        return replace(self.knobs, **fields)


# --------------------------------------------------------------------------------------------------------
# the optimizers


def _initial_population(bounds: np.ndarray, size: int, seeds: list[np.ndarray], seed: int) -> np.ndarray:
    """(size, N) Latin hypercube population in ``bounds`` (N, 2), its first rows replaced by ``seeds``."""
    sampler = qmc.LatinHypercube(d=bounds.shape[0], rng=np.random.default_rng(seed))
    pop = qmc.scale(sampler.random(size), bounds[:, 0], bounds[:, 1])
    for i, s in enumerate(seeds[: size // 2]):
        pop[i] = np.clip(s, bounds[:, 0], bounds[:, 1])
    return pop


def _compass_polish(
    trials: BackboneTrials, x: np.ndarray, f: float, budget: int
) -> tuple[np.ndarray, float]:
    """Compass search from ``x``: the 4N steps of +-s and +-s/3 along each axis are one batch (psi wrapping
    round); move to the best if it improves, else shrink s ninefold; until the budget is spent or s is below
    1e-4 of the bounds."""
    bounds = np.array(trials.bounds)
    width = bounds[:, 1] - bounds[:, 0]
    step = 0.05 * width
    n = x.size
    used = 0
    while used + 4 * n <= budget and np.max(step / width) > 1e-4:
        moves = np.concatenate([np.diag(step), -np.diag(step), np.diag(step / 3), -np.diag(step / 3)])
        polls = trials.clamp(x + moves)
        values = trials.evaluate(polls)[0]
        used += 4 * n
        k = int(np.argmin(values))
        if values[k] < f - 1e-12:
            x, f = polls[k], float(values[k])
        else:
            step = step / 9.0
    return x, f


def _nelder_mead_polish(
    trials: BackboneTrials, x: np.ndarray, f: float, budget: int
) -> tuple[np.ndarray, float]:
    bounds = np.array(trials.bounds)
    res = minimize(
        lambda v: float(trials.evaluate(v[None])[0][0]),
        x,
        method="Nelder-Mead",
        bounds=[tuple(b) for b in bounds],
        options={"maxfev": max(budget, 1), "xatol": 1e-5, "fatol": 1e-7},
    )
    if res.fun < f:
        return np.asarray(res.x, dtype=float), float(res.fun)
    return x, f


POLISH: dict[str, Callable] = {"compass": _compass_polish, "nelder-mead": _nelder_mead_polish}


# --------------------------------------------------------------------------------------------------------
# the node


def _clearance_of(scene: CollisionScene | None, result: IKResult) -> float:
    if scene is None:
        return float("inf")
    if not result.success or result.p_base_points is None:
        return float("nan")
    return scene.clearance(result.p_base_points)


def _knobs(base: IKParameters, warm: IKParameters | None) -> IKParameters:
    """``base`` with the backbone knobs of ``warm`` (its psi and rho left out)."""
    if warm is None:
        return base
    return replace(
        base,
        start_direction=warm.start_direction,
        roll_rad=warm.roll_rad,
        curve_length_m=warm.curve_length_m,
        end_tangent_weight=warm.end_tangent_weight,
        root=None,
        coefficients_guess=warm.coefficients_guess,
    )


def _warm_knobs(
    chain: Chain, target: Target, base: IKParameters, warm: IKParameters | None, q_previous: np.ndarray | None
) -> list[IKParameters]:
    """The backbone settings of the previous node to search first: its own; where that was a slack backbone
    (:func:`slack_backbones`: at most ``1 + max(SLACK_FRACTIONS)`` times the previous arm's distance to its
    tip), first the same one with its curve length following the distance to this target, so that it stays
    as nearly straight for a farther or nearer target."""
    if warm is None:
        return []
    knobs = _knobs(base, warm)
    if warm.curve_length_m is None or q_previous is None:
        return [knobs]
    d_previous = float(np.linalg.norm(forward_kinematics(chain, q_previous).p_base_tip))
    d = float(np.linalg.norm(target.p_base_tip))
    slack = warm.curve_length_m / d_previous - 1.0 if d_previous > 0 else np.inf
    if slack > max(SLACK_FRACTIONS) + 1e-9 or abs(d / d_previous - 1.0) < 1e-9:
        return [knobs]
    return [replace(knobs, curve_length_m=d * (1.0 + max(slack, 0.0))), knobs]


def slack_backbones(chain: Chain, target: Target, base: IKParameters) -> Iterator[IKParameters]:
    """Backbone settings along ``base``'s start direction that are only a little longer than the distance to
    the target (``SLACK_FRACTIONS``), for rolls 0, pi/2, pi, -pi/2 and the end-tangent weights
    ``SLACK_WEIGHTS``; only where that is shorter than the default length (a target nearer than the arm's
    reach) and long enough for the equivalent links at their shortest, sqrt 2 L each."""
    layout = Layout(chain.n_ujoints)
    d = float(np.linalg.norm(target.p_base_tip))
    longest = base.curve_length_m or default_curve_length(chain, base)
    shortest = chain.link_length_m * RHO_MIN * layout.n_groups
    for fraction in SLACK_FRACTIONS:
        length = d * (1.0 + fraction)
        if not shortest <= length < longest:
            continue
        for w in SLACK_WEIGHTS:
            for roll in (0.0, 0.5 * np.pi, np.pi, -0.5 * np.pi):
                yield replace(
                    base, curve_length_m=length, end_tangent_weight=w, roll_rad=base.roll_rad + roll,
                    root=None, coefficients_guess=None,
                )


def _plain_params(result: IKResult, base: IKParameters) -> IKParameters:
    """``base`` with the backbone knobs of a solved result (:func:`hyperik.kinematics.solver.warm_parameters`)."""
    return base if result.parameters is None else warm_parameters(result.parameters, base)


def _backbones(
    chain: Chain, target: Target, base: IKParameters, first: list[IKParameters], max_settings: int
) -> Iterator[tuple[IKParameters, Backbone]]:
    """(knobs, backbone) pairs to search, each backbone once: the roots of the settings in ``first`` (the warm
    start, the slack backbones, the default arm's), then those of :func:`hyperik.kinematics.solver.candidate_parameters`,
    taken in turns from each (start direction, roll) so that the first few differ in shape, not only in length;
    at most ``max_settings`` of the latter are built."""
    seen: list[np.ndarray] = []
    settings = [*first, *islice(_in_turns(candidate_parameters(chain, target, base)), max_settings)]
    for knobs in settings:
        backbones, failure = build_backbones(chain, target, knobs)
        for backbone in backbones if failure is None else []:
            curve = backbone.p_base_curve
            if any(np.allclose(curve, c, rtol=0.0, atol=1e-9) for c in seen):
                continue
            seen.append(curve)
            yield knobs, backbone


def _in_turns(candidates: Iterator[IKParameters]) -> Iterator[IKParameters]:
    """The candidates grouped by (start direction, roll), taken one from each group in turn."""
    groups: dict[tuple, list[IKParameters]] = {}
    for cand in candidates:
        groups.setdefault((cand.start_direction, round(cand.roll_rad, 9)), []).append(cand)
    for rank in range(max(map(len, groups.values()), default=0)):
        for group in groups.values():
            yield from group[rank : rank + 1]


def _differential_evolution(
    trials: BackboneTrials, budget: int, seeds: list[np.ndarray], settings: SearchSettings, seed: int
) -> tuple[np.ndarray, float]:
    """Best variable vector and objective of a seeded, vectorised differential evolution within ``budget``
    trials; it also stops when the best has not improved by 1e-6 m for ``STALL_GENERATIONS``."""
    bounds = np.array(trials.bounds)
    size = min(max(5, settings.popsize * bounds.shape[0]), max(5, budget))
    init = _initial_population(bounds, size, seeds, seed)
    generations = max(budget // size - 1, 0)
    if generations == 0:
        values = trials.evaluate(init)[0]
        k = int(np.argmin(values))
        return init[k], float(values[k])
    history: list[float] = []

    def stalled(intermediate_result) -> bool:
        history.append(float(intermediate_result.fun))
        return len(history) > STALL_GENERATIONS and history[-STALL_GENERATIONS - 1] - history[-1] < 1e-6

    res = differential_evolution(
        lambda xt: trials.evaluate(xt.T)[0],
        bounds=[tuple(b) for b in bounds],
        init=init,
        maxiter=generations,
        rng=np.random.default_rng(seed),
        polish=False,
        vectorized=True,
        updating="deferred",
        tol=0.0,
        atol=1e-7,
        callback=stalled,
    )
    return np.asarray(res.x, dtype=float), float(res.fun)


def solve_node(
    chain: Chain,
    target: Target,
    scene: CollisionScene | None,
    base: IKParameters,
    settings: SearchSettings | None,
    q_previous: np.ndarray | None = None,
    warm: IKParameters | None = None,
) -> NodeSolution:
    """Solve one node, searching psi and rho for clearance when both ``scene`` and ``settings`` are given.

    ``base`` holds the mission's parameters: the default arm is ``solve(chain, target, base, q_previous)``.
    ``q_previous`` (n,) rad, the previous node's joints, picks joint branches and is the reference of the
    joint step (at a first node the default arm is); ``warm``, the previous node's :attr:`NodeSolution.params`,
    gives the backbone searched first and a seed of the search.  Without a scene or settings this is
    :func:`hyperik.kinematics.solver.solve` with ``warm`` and ``q_previous``.

    The search: differential evolution on the first backbone with half the budget; if its best is not clear
    (below ``settings.margin_m``), a first population on each further backbone (up to ``max_backbones``) and
    differential evolution on the most promising one with the rest; then the polish of the best.  The answer
    is the default arm where that scores at least as well.
    """
    t_start = time.perf_counter()
    layout = Layout(chain.n_ujoints)
    g = layout.n_groups
    n_variables = 0 if settings is None else g * ("psi" in settings.variables) + (
        max(g - 1, 0) * ("rho" in settings.variables)
    )
    if scene is None or settings is None or n_variables == 0:
        plain = solve(chain, target, base, q_reference=q_previous, warm=warm)
        clearance = _clearance_of(scene, plain)
        return NodeSolution(
            plain, clearance, plain, clearance, _plain_params(plain, base), 1, time.perf_counter() - t_start
        )
    default = solve(chain, target, base, q_reference=q_previous)
    default_clearance = _clearance_of(scene, default)
    q_step = q_previous if q_previous is not None else (default.q_rad if default.success else None)
    budget = settings.max_evaluations
    polish_budget = int(settings.polish_fraction * budget) if settings.polish != "none" else 0
    search_budget = budget - polish_budget
    first = _warm_knobs(chain, target, base, warm, q_previous)
    first += list(slack_backbones(chain, target, base))
    first.append(_plain_params(default, base) if default.success else base)
    searched: list[BackboneTrials] = []
    candidates: list[tuple[float, np.ndarray, BackboneTrials]] = []  # (objective, x, trials)

    def used() -> int:
        return sum(t.evaluations for t in searched)

    for bb_knobs, backbone in _backbones(chain, target, base, first, 2 * settings.max_backbones):
        if len(searched) >= settings.max_backbones or search_budget - used() < 10:
            break
        trials = BackboneTrials(chain, target, backbone, bb_knobs, scene, settings, q_step, q_previous)
        if not trials.usable():
            continue
        searched.append(trials)
        seeds = [trials.point_near_arm(q_previous), trials.point_of(bb_knobs), trials.point_of(warm),
                 trials.point_of_arm(q_previous)]
        seeds = [p for p in seeds if p is not None]
        seed = settings.seed + len(searched) - 1
        if len(searched) == 1:
            share = search_budget if settings.max_backbones == 1 else search_budget // 2
            x, f = _differential_evolution(trials, share, seeds, settings, seed)
        else:  # a first population only: the seeds and a Latin hypercube
            size = min(max(5, settings.popsize * trials.n_variables), search_budget - used())
            init = _initial_population(np.array(trials.bounds), size, seeds, seed)
            values = trials.evaluate(init)[0]
            x, f = init[int(np.argmin(values))], float(values.min())
        candidates.append((f, x, trials))
        if f < PENALTY_M and _is_clear(trials, x, settings):
            break
    if not candidates:
        return _answer(default, default_clearance, default, default_clearance, base, used(), t_start, 0)
    f, x, trials = min(candidates, key=lambda c: c[0])
    if len(searched) > 1 and search_budget - used() >= 10:  # the rest of the budget on the most promising
        seeds = [trials.point_near_arm(q_previous), trials.point_of(trials.knobs), trials.point_of(warm),
                 trials.point_of_arm(q_previous)]
        seeds = [x] + [p for p in seeds if p is not None]
        x2, f2 = _differential_evolution(trials, search_budget - used(), seeds, settings, settings.seed + 101)
        x, f = (x2, f2) if f2 <= f else (x, f)
    if polish_budget and f < PENALTY_M:
        x, f = POLISH[settings.polish](trials, x, f, min(polish_budget, budget - used()))
    count = len(searched)
    if f >= PENALTY_M:
        return _answer(default, default_clearance, default, default_clearance, base, used(), t_start, count)
    params = trials.params_of(x)
    result = solve_on_backbone(chain, target, trials.backbone, params, params.psi_values(g), q_previous)
    clearance = _clearance_of(scene, result)
    if not result.success or (
        default.success
        and _arm_objective(default, default_clearance, q_step, settings)
        <= _arm_objective(result, clearance, q_step, settings)
    ):
        return _answer(default, default_clearance, default, default_clearance, base, used(), t_start, count)
    return NodeSolution(
        result, clearance, default, default_clearance, params, used(), time.perf_counter() - t_start, count
    )


def _arm_objective(result: IKResult, clearance: float, q_step: np.ndarray | None, settings: SearchSettings) -> float:
    return float(node_objective(np.array([clearance]), result.q_rad[None], q_step, settings)[0])


def _is_clear(trials: BackboneTrials, x: np.ndarray, settings: SearchSettings) -> bool:
    clearance = trials.evaluate(x[None])[1][0]
    return bool(np.isfinite(clearance) and clearance >= settings.margin_m)


def _answer(
    result: IKResult,
    clearance: float,
    default: IKResult,
    default_clearance: float,
    base: IKParameters,
    used: int,
    t_start: float,
    count: int,
) -> NodeSolution:
    return NodeSolution(
        result, clearance, default, default_clearance, _plain_params(result, base), used,
        time.perf_counter() - t_start, count,
    )
