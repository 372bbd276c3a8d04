"""Blocked nodes: a pose no arm can reach clear fails at once (:func:`blocked_pose`), and a node whose search
ends below the margin is explored more widely, then refined in joint space (:func:`unblock`).  A node that
needs neither is solved exactly as without them: nothing here runs for it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hyperik.clearance.backbones import wide_backbones
from hyperik.clearance.optimizers import differential_evolution, initial_population
from hyperik.clearance.refine import RefineSettings, reached, refine
from hyperik.clearance.trials import PENALTY_M, BackboneTrials, arm_objective
from hyperik.kinematics.arm_angles import group_parameters
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.joint_angles import joint_angles_from_points
from hyperik.kinematics.parameters import IKParameters, Target
from hyperik.kinematics.polish import polish
from hyperik.kinematics.reasons import TRY
from hyperik.kinematics.result import JOINT_CLEARANCE, MODAL_CLEARANCE, IKResult, SolvedParameters, verify
from hyperik.kinematics.solver import solve_on_backbone, warm_parameters

WIDE_POPULATION = 8  # trials of the first population on each wide backbone (at least the number of variables)
WIDE_SEARCHED = 2  # wide backbones searched by differential evolution
REFINE_CANDIDATES = 4  # distinct modal arms refined
DISTINCT_M = 0.05  # two arms are distinct where some axis point differs by more than this (m)
TIP_STEP_M = 1e-9  # the tool point as a link this short along the tool direction
RANDOM_STARTS = 24  # random joint-space arms refined where every modal one stays blocked
RANDOM_HALF_RANGE_RAD = float(np.radians(45.0))


class Unblocked(NamedTuple):
    """What :func:`unblock` found: the answer (None where nothing beat the search's), its clearance (m), the
    parameters of its modal arm (the next node's warm start), the trials, wide backbones and refinement
    steps."""

    result: IKResult | None
    clearance_m: float
    params: IKParameters | None
    evaluations: int
    backbones: int
    refine_steps: int


class _Arm(NamedTuple):
    result: IKResult
    clearance_m: float
    params: IKParameters


def blocked_pose(chain: Chain, target: Target, scene, margin_m: float) -> str | None:
    """Why no arm at ``target`` can be clear of ``scene`` by ``margin_m`` (m), or None: the tool point, or the
    last link the pose fixes (from T - L k to T), comes nearer an obstacle than the margin.  The reason names
    the obstacle and what to try."""
    p, k, L = target.p_base_tip, target.k_base_tip, chain.link_length_m
    last = scene.worst(np.array([p - L * k, p]))
    if last is None or last.link is None or not last.clearance_m < margin_m:
        return None
    tip = scene.worst(np.array([p - TIP_STEP_M * k, p]))
    radius = scene.link_radius_m
    where = last.against
    margin_mm, need_mm = margin_m * 1e3, (margin_m - last.clearance_m) * 1e3
    if tip.link is not None and tip.clearance_m < -radius:
        what = f"the tool point lies inside {where} ({(-tip.clearance_m - radius) * 1e3:.1f} mm deep)"
    elif tip.link is not None and tip.clearance_m < margin_m:
        what = (f"the tool point is {(tip.clearance_m + radius) * 1e3:.1f} mm from {where}, nearer than the link "
                f"radius and the margin ({(radius + margin_m) * 1e3:.1f} mm)")
    else:
        what = (f"the last link, fixed by the pose ({L:.4g} m behind the tool point, against the tool direction), "
                f"comes to {last.clearance_m * 1e3:.1f} mm of {where}, within the margin of {margin_mm:g} mm")
    return (f"{what}: no arm reaches this pose clear of it{TRY}move the target at least {need_mm:.1f} mm farther "
            f"from {where} or turn the tool direction away from it, or lower environment.clearance_margin_m")


def unblock(node, searched: list[BackboneTrials], current: IKResult, current_clearance_m: float) -> Unblocked:
    """Explore and refine a node (the :class:`hyperik.clearance.node.NodeProblem` ``node``) whose usual search
    of the backbones ``searched`` ended below the margin at ``current`` (a verified success) of clearance
    ``current_clearance_m`` (m): the wide backbones (:func:`_explore`), a modal arm now clear the answer; else
    the previous arm moved onto this pose and the best few distinct modal arms refined in joint space
    (``modal+clearance``), each kept where it scores better; where all stay below the margin (a link piercing
    a thin panel keeps its depth wherever it pierces), random arms projected onto the pose
    (``joint+clearance``)."""
    chain, target, scene, base, settings, q_previous, _warm, cost = node
    q_step = q_previous if q_previous is not None else current.q_rad
    wide = _explore(node, searched, q_step)
    evaluations = sum(t.evaluations for t in wide)
    arms = _modal_arms(node, [*searched, *wide], current, current_clearance_m, q_step)
    if arms and arms[0].clearance_m >= settings.margin_m:  # a wide backbone holds a clear modal arm
        return Unblocked(*arms[0], evaluations, len(wide), 0)
    goal = RefineSettings(goal_m=settings.clearance_cap_m, joint_margin_rad=settings.joint_margin_rad)
    steps = 0
    best, best_value = None, arm_objective(current.q_rad, current_clearance_m, q_step, settings, cost)
    starts = [(arm.result.q_rad, arm.result, arm.params, MODAL_CLEARANCE) for arm in arms]
    for q0, modal, params, method in _with_random_starts(chain, target, starts, current, base, settings.seed):
        if method == JOINT_CLEARANCE and best is not None and best.clearance_m >= settings.margin_m:
            break  # a refined modal arm is clear: no random start needed
        refined = refine(chain, target, scene, q0, goal)
        steps += refined.steps
        result = refined_result(chain, target, refined.q_rad, modal, q_previous, method)
        if not result.success:
            continue
        clearance = float(scene.clearance(result.p_base_points))
        value = arm_objective(result.q_rad, clearance, q_step, settings, cost)
        if value < best_value:
            best, best_value = _Arm(result, clearance, params), value
        if reached(clearance, goal):
            break
    return Unblocked(*(best or (None, float("nan"), None)), evaluations, len(wide), steps)


def _with_random_starts(chain: Chain, target: Target, starts: list, current: IKResult, base: IKParameters,
                        seed: int):
    """The refinement's starts: ``starts`` (joints, modal result, parameters, method), then, drawn only as far
    as asked for, up to ``RANDOM_STARTS`` random arms (joints uniform in +/-``RANDOM_HALF_RANGE_RAD``) that the
    Newton projection of :func:`hyperik.kinematics.polish.polish` brings onto the pose within the limits, with
    the search's answer ``current`` as their modal reference and its parameters on ``base`` as theirs."""
    yield from starts
    rng = np.random.default_rng([int(seed), 0x5EED])
    params = warm_parameters(current.parameters, base)
    for _ in range(RANDOM_STARTS):
        q = rng.uniform(-RANDOM_HALF_RANGE_RAD, RANDOM_HALF_RANGE_RAD, chain.dof)
        ok, q, _ = polish(np.ascontiguousarray(q), chain.spec, target.p_base_tip, target.k_base_tip)
        if ok:
            yield q, current, params, JOINT_CLEARANCE


def _explore(node, searched: list[BackboneTrials], q_step: np.ndarray | None) -> list[BackboneTrials]:
    """The wide backbones (:func:`hyperik.clearance.backbones.wide_backbones`) not yet searched, each with a
    first population (its own knobs, the trial nearest the previous arm, a Latin hypercube); then differential
    evolution on the ``WIDE_SEARCHED`` most promising with the rest of one search budget."""
    chain, target, scene, base, settings, q_previous, _warm, cost = node
    seen = [t.backbone.p_base_curve for t in searched]
    wide: list[BackboneTrials] = []
    for i, (knobs, backbone) in enumerate(wide_backbones(chain, target, base, seen)):
        trials = BackboneTrials(chain, target, backbone, knobs, scene, settings, q_step, q_previous, cost=cost)
        if not trials.usable():
            continue
        seeds = [x for x in (trials.point_of(knobs), trials.point_near_arm(q_previous)) if x is not None]
        size = max(WIDE_POPULATION, trials.n_variables)
        trials.evaluate(initial_population(np.array(trials.bounds), size, seeds, settings.seed + 200 + i))
        wide.append(trials)
    ranked = sorted(wide, key=lambda t: t.best[0])
    rest = settings.max_evaluations - sum(t.evaluations for t in wide)
    for k, trials in enumerate(ranked[:WIDE_SEARCHED]):
        if trials.best[0] >= PENALTY_M or rest < 10:
            break
        before = trials.evaluations
        differential_evolution(trials, rest // (WIDE_SEARCHED - k), [trials.best[1]], settings,
                               settings.seed + 300 + k)
        rest -= trials.evaluations - before
    return wide


def _modal_arms(
    node, everything: list[BackboneTrials], current: IKResult, current_clearance_m: float,
    q_step: np.ndarray | None,
) -> list[_Arm]:
    """At most ``REFINE_CANDIDATES`` distinct modal arms: the previous node's moved onto this pose, then the
    best trial of every backbone (rebuilt and verified) and the search's answer ``current``, best first."""
    chain, target, scene, base, settings, q_previous, _warm, cost = node
    own = _Arm(current, current_clearance_m, warm_parameters(current.parameters, base))
    found = [(arm_objective(current.q_rad, current_clearance_m, q_step, settings, cost), -1, own)]
    for i, trials in enumerate(everything):
        f, x, _ = trials.best
        if x is None or f >= PENALTY_M:
            continue
        params = trials.params_of(x)
        result = solve_on_backbone(chain, target, trials.backbone, params, q_previous)
        if not result.success:
            continue
        clearance = float(scene.clearance(result.p_base_points))
        found.append((arm_objective(result.q_rad, clearance, q_step, settings, cost), i, _Arm(result, clearance, params)))
    found.sort(key=lambda item: (item[0], item[1]))
    previous = _previous_arm(chain, target, scene, q_previous, own)  # first: the previous arm, on this pose
    arms = [] if previous is None else [previous]
    for _, _, arm in found:
        points = arm.result.p_base_points
        if any(np.max(np.linalg.norm(points - a.result.p_base_points, axis=1)) < DISTINCT_M for a in arms):
            continue
        arms.append(arm)
        if len(arms) == REFINE_CANDIDATES:
            break
    return arms


def _previous_arm(chain: Chain, target: Target, scene, q_previous: np.ndarray | None, own: _Arm) -> _Arm | None:
    """The previous node's arm ``q_previous`` (n,) moved onto this node's pose (Newton projection), with the
    parameters of the search's answer ``own``; None without it or where that leaves the limits."""
    if q_previous is None:
        return None
    ok, q, _ = polish(np.ascontiguousarray(q_previous, dtype=float), chain.spec, target.p_base_tip, target.k_base_tip)
    result = refined_result(chain, target, q, own.result, q_previous) if ok else None
    if result is None or not result.success:
        return None
    return _Arm(result, float(scene.clearance(result.p_base_points)), own.params)


def refined_result(
    chain: Chain, target: Target, q: np.ndarray, modal: IKResult, q_previous: np.ndarray | None,
    method: str = MODAL_CLEARANCE,
) -> IKResult:
    """The verified result of a refined arm ``q`` (n,) rad that started from ``modal`` (for ``joint+clearance``
    the search's answer, whose backbone it records): the joints on the branches nearest ``q_previous`` (n,)
    where both lie inside the limits (the same axis points), psi and rho measured on the arm."""
    points = forward_kinematics(chain, q).p_base_points
    if q_previous is not None:
        q_near, inside = joint_angles_from_points(chain, points, q_previous)
        if inside:
            q = q_near
            points = forward_kinematics(chain, q).p_base_points
    layout, L = chain.layout, chain.link_length_m
    psi, rho = group_parameters(np.ascontiguousarray(points), np.full(layout.n_groups, np.nan), layout.top, L)
    p = modal.parameters
    solved = SolvedParameters(psi, rho, None, p.coefficients, p.root, p.backbone, method)
    return verify(chain, target, q, solved, points)
