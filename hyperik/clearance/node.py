"""The clearance search at one node (:func:`solve_node`): the modal method's free parameters, on one backbone
after another, turned into distance from the obstacles; around it, the pose check and the unblocking of
:mod:`hyperik.clearance.blocked`.  A node whose search ends clear is answered by the search alone.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from hyperik.clearance.backbones import node_backbones, slack_backbones, warm_backbones
from hyperik.clearance.blocked import blocked_pose, unblock
from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.gradients import clearance_terms
from hyperik.clearance.optimizers import POLISH, differential_evolution, initial_population
from hyperik.clearance.settings import SearchSettings
from hyperik.clearance.trials import PENALTY_M, BackboneTrials, TrialCost, arm_objective
from hyperik.jit import work_clock
from hyperik.kinematics.chain import Chain
from hyperik.kinematics.outcome import Outcome
from hyperik.kinematics.parameters import IKParameters, Target
from hyperik.kinematics.result import IKResult
from hyperik.kinematics.solver import solve, solve_on_backbone, warm_parameters


@dataclass(frozen=True)
class NodeSolution:
    """The answer at one node.

    ``result``: the searched arm (a verified success) or the failure, of least clearance ``clearance_m`` (m;
    +inf without a scene, nan without an arm); ``default_*``: the same for the mission's own parameters;
    ``params`` rebuild ``result`` (:func:`hyperik.kinematics.solver.solve_with`; after a refinement, those of
    the modal arm it started from) and are the next node's ``warm``; ``search_clearance_m``: where the usual
    search ended, before any unblocking (nan where nothing was searched).
    """

    result: IKResult
    clearance_m: float
    default_result: IKResult
    default_clearance_m: float
    params: IKParameters
    evaluations: int
    time_s: float
    backbones: int = 0
    refine_steps: int = 0
    search_clearance_m: float = float("nan")

    @property
    def success(self) -> bool:
        return self.result.success


class NodeProblem(NamedTuple):
    """One node's solve as :func:`solve_node` was given it (its arguments, in their order)."""

    chain: Chain
    target: Target
    scene: CollisionScene
    base: IKParameters
    settings: SearchSettings
    q_previous: np.ndarray | None
    warm: IKParameters | None
    cost: TrialCost | None


def _clearance_of(scene: CollisionScene | None, result: IKResult) -> float:
    if scene is None:
        return float("inf")
    if not result.success or result.p_base_points is None:
        return float("nan")
    return scene.clearance(result.p_base_points)


def _plain_params(result: IKResult, base: IKParameters) -> IKParameters:
    """``base`` on the backbone of a solved result (:func:`hyperik.kinematics.solver.warm_parameters`)."""
    return base if result.parameters is None else warm_parameters(result.parameters, base)


def solve_node(
    chain: Chain,
    target: Target,
    scene: CollisionScene | None,
    base: IKParameters,
    settings: SearchSettings | None,
    q_previous: np.ndarray | None = None,
    warm: IKParameters | None = None,
    cost: TrialCost | None = None,
) -> NodeSolution:
    """Solve one node, searching psi and rho for clearance when both ``scene`` and ``settings`` are given.

    ``base``: the mission's parameters (the default arm's); ``q_previous`` (n,) rad: the previous node's
    joints, the joint branches' and the joint step's reference (else the default arm); ``warm``: the previous
    node's :attr:`NodeSolution.params`, the first backbone and a seed; ``cost``: added to every trial's
    objective.  The search: differential evolution on the first backbone with half the budget; below the
    margin, a first population on each further backbone and differential evolution on the most promising with
    the rest; then the polish of the best, rebuilt (verified) and measured again, unless the default arm
    scores at least as well.  A pose no arm reaches clear fails before it; an answer below the margin is
    unblocked."""
    t_start = work_clock()
    g = chain.layout.n_groups
    n_variables = 0 if settings is None else g * ("psi" in settings.variables) + (
        max(g - 1, 0) * ("rho" in settings.variables)
    )
    if scene is None or settings is None or n_variables == 0:
        plain = solve(chain, target, base, q_reference=q_previous, warm=warm)
        return _default_answer(plain, _clearance_of(scene, plain), base, 1, t_start, 0)
    blocked = blocked_pose(chain, target, scene, settings.margin_m)
    if blocked is not None:
        failed = IKResult.failed(Outcome.BLOCKED, blocked, 0, work_clock() - t_start)
        return NodeSolution(failed, float("nan"), failed, float("nan"), base, 0, work_clock() - t_start)
    node = NodeProblem(chain, target, scene, base, settings, q_previous, warm, cost)
    searched, answer = _search(node, t_start)
    answer = replace(answer, search_clearance_m=answer.clearance_m)
    if not answer.result.success or answer.clearance_m >= settings.margin_m:
        return answer
    found = unblock(node, searched, answer.result, answer.clearance_m)
    if found.result is not None:
        answer = replace(answer, result=found.result, clearance_m=found.clearance_m, params=found.params)
    answer = replace(answer, backbones=answer.backbones + found.backbones, refine_steps=found.refine_steps)
    return replace(answer, evaluations=answer.evaluations + found.evaluations, time_s=work_clock() - t_start)


def _search(node: NodeProblem, t_start: float) -> tuple[list[BackboneTrials], NodeSolution]:
    """The usual search of :func:`solve_node` (no pose check, no unblocking): the backbones searched, and the
    answer."""
    chain, target, scene, base, settings, q_previous, warm, cost = node
    default = solve(chain, target, base, q_reference=q_previous)
    default_clearance = _clearance_of(scene, default)
    q_step = q_previous if q_previous is not None else (default.q_rad if default.success else None)
    budget = settings.max_evaluations
    polish_budget = int(settings.polish_fraction * budget) if settings.polish != "none" else 0
    search_budget = budget - polish_budget
    first = warm_backbones(chain, target, base, warm, q_previous)
    first += list(slack_backbones(chain, target, base))
    first.append(_plain_params(default, base) if default.success else base)
    searched: list[BackboneTrials] = []
    candidates: list[tuple[float, np.ndarray, BackboneTrials]] = []  # (objective, x, trials)

    def used() -> int:
        return sum(t.evaluations for t in searched)

    def fallback(count: int) -> tuple[list[BackboneTrials], NodeSolution]:
        return searched, _default_answer(default, default_clearance, base, used(), t_start, count)

    for bb_knobs, backbone in node_backbones(chain, target, base, first, 2 * settings.max_backbones):
        if len(searched) >= settings.max_backbones or search_budget - used() < 10:
            break
        trials = BackboneTrials(chain, target, backbone, bb_knobs, scene, settings, q_step, q_previous, cost=cost)
        if not trials.usable():
            continue
        searched.append(trials)
        seeds = trials.seeds(warm, q_previous)
        seed = settings.seed + len(searched) - 1
        if len(searched) == 1:
            share = search_budget if settings.max_backbones == 1 else search_budget // 2
            x, f = differential_evolution(trials, share, seeds, settings, seed)
        else:  # a first population only: the seeds and a Latin hypercube
            size = min(max(5, settings.popsize * trials.n_variables), search_budget - used())
            init = initial_population(np.array(trials.bounds), size, seeds, seed)
            values = trials.evaluate(init)[0]
            x, f = init[int(np.argmin(values))], float(values.min())
        candidates.append((f, x, trials))
        if f < PENALTY_M and trials.evaluate(x[None])[1][0] >= settings.margin_m:  # clear: no more backbones
            break
    if not candidates:
        return fallback(0)
    f, x, trials = min(candidates, key=lambda c: c[0])
    if len(searched) > 1 and search_budget - used() >= 10:  # the rest of the budget on the most promising
        seeds = [x] + trials.seeds(warm, q_previous)
        x2, f2 = differential_evolution(trials, search_budget - used(), seeds, settings, settings.seed + 101)
        x, f = (x2, f2) if f2 <= f else (x, f)
    if polish_budget and f < PENALTY_M:
        x, f = POLISH[settings.polish](trials, x, f, min(polish_budget, budget - used()))
    count = len(searched)
    if f >= PENALTY_M:
        return fallback(count)
    params = trials.params_of(x)
    result = solve_on_backbone(chain, target, trials.backbone, params, q_previous)
    clearance = _clearance_of(scene, result)
    if not result.success or (
        default.success
        and arm_objective(default.q_rad, default_clearance, q_step, settings, cost)
        <= arm_objective(result.q_rad, clearance, q_step, settings, cost)
    ):
        return fallback(count)
    return searched, NodeSolution(
        result, clearance, default, default_clearance, params, used(), work_clock() - t_start, count
    )


def _default_answer(
    default: IKResult, clearance: float, base: IKParameters, used: int, t_start: float, count: int
) -> NodeSolution:
    """The default arm (or the plain solve) as the answer, ``base`` on its backbone the next warm start."""
    params = _plain_params(default, base)
    return NodeSolution(default, clearance, default, clearance, params, used, work_clock() - t_start, count)


def load_search_kernels(
    chain: Chain, target: Target, scene: CollisionScene, base: IKParameters, settings: SearchSettings
) -> None:
    """Run, once each, the compiled kernels of the clearance search but the first pass's: the backbones of
    ``base``'s setting, a few trials, the best solved on its backbone, and the clearance terms (a first plan
    on a machine runs this while another process compiles the first pass)."""
    clearance_terms(scene, chain, np.zeros(chain.dof))  # (the straight arm)
    for knobs, backbone in node_backbones(chain, target, base, [base], 2):
        trials = BackboneTrials(chain, target, backbone, knobs, scene, settings, None, None)
        if not trials.usable():
            continue
        x = initial_population(np.array(trials.bounds), 8, [], settings.seed)
        best = x[int(np.argmin(trials.evaluate(x)[0]))]
        _clearance_of(scene, solve_on_backbone(chain, target, trials.backbone, trials.params_of(best), None))
        return
