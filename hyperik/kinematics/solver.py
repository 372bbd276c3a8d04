"""The modified modal inverse kinematics: :func:`solve` keeps the user's psi and rho and turns the backbone
setting in a fixed order (:mod:`hyperik.kinematics.first_pass`); :func:`solve_with` makes one attempt with the
given parameters, on every coefficient root of its setting in turn.  Every answer is verified."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace

import numpy as np

from hyperik.jit import work_clock
from hyperik.kinematics.arm_angles import group_parameters
from hyperik.kinematics.attempt import SHORT_CURVE_DETAIL, Attempt
from hyperik.kinematics.chain import Chain
from hyperik.kinematics.first_pass import POLISHED, Answers, candidate_table
from hyperik.kinematics.joint_angles import reference_of
from hyperik.kinematics.outcome import Outcome
from hyperik.kinematics.parameters import BackboneSetting, IKParameters, Target, trusted
from hyperik.kinematics.problem import IKProblem, build_problem, first_pass_of
from hyperik.kinematics.reasons import reason_of
from hyperik.kinematics.result import MODAL, MODAL_POLISH, IKResult, SolvedParameters, checked_result
from hyperik.kinematics.roots import Backbone, on_backbone, roots_pass


def solve(
    chain: Chain,
    target: Target,
    params: IKParameters = IKParameters(),
    q_reference: np.ndarray | None = None,
    search: bool = True,
    warm: IKParameters | None = None,
) -> IKResult:
    """Solve a pose target, keeping the user's psi and rho: the first success, or the most informative
    failure.  ``q_reference`` (n,) rad picks each joint's branch nearest it; ``warm`` (a solved neighbour's
    parameters) is tried first.  Without ``search``, or where ``params`` names a root, :func:`solve_with`.
    """
    t_start = work_clock()
    first_params = warm if warm is not None else params
    if not search or params.root is not None:
        return replace(solve_with(chain, target, first_params, q_reference), solve_time_s=work_clock() - t_start)
    own = build_problem(chain, params)
    first = own if warm is None else build_problem(chain, warm)
    answers = first_pass_of(target.p_base_tip[None, :], target.k_base_tip[None, :], q_reference, first, own, True)
    result = answer_of(chain, answers, 0, work_clock() - t_start)
    if not result.success and first.searches_length:
        # (the first pass keeps each setting's curve length: the first setting's roots, its length searched)
        again = solve_with(chain, target, first_params, q_reference)
        if again.success or again.failure.rank > result.failure.rank:
            result = again
        result = replace(result, attempts=int(answers.tried[0]) + 1, solve_time_s=work_clock() - t_start)
    return result


def answer_of(chain: Chain, answers: Answers, i: int, solve_time_s: float) -> IKResult:
    """The result of target ``i`` of a first pass."""
    outcome = Outcome(int(answers.outcome[i]))
    attempts = int(answers.tried[i])
    if outcome is not Outcome.SOLVED:
        reason = reason_of(chain, outcome, int(answers.detail[i]), float(answers.value[i]), answers.check[i])
        return IKResult.failed(outcome, reason, attempts, solve_time_s)
    row = answers.row[i].copy()
    row[4] = answers.curve_length_m[i]
    solved = trusted(
        SolvedParameters, psi_rad=answers.psi[i], rho=answers.rho[i], delta=float(answers.delta[i]),
        coefficients=answers.coefficients[i], root=0, backbone=BackboneSetting.from_row(row),
        method=MODAL_POLISH if answers.method[i] == POLISHED else MODAL,
    )
    return checked_result(chain, answers.q[i], answers.check[i], solved, answers.points[i], attempts, solve_time_s)


def solve_with(
    chain: Chain, target: Target, params: IKParameters = IKParameters(), q_reference: np.ndarray | None = None
) -> IKResult:
    """One modified-modal attempt with explicit parameters, verified, on the setting's roots in the order of
    :func:`hyperik.kinematics.roots.setting_roots` (only ``params.root`` where it names one)."""
    t_start = work_clock()
    problem = build_problem(chain, params)
    first = None
    if params.root in (None, 0) and not problem.searches_length:
        answers = first_pass_of(
            target.p_base_tip[None, :], target.k_base_tip[None, :], q_reference, problem, problem, False
        )
        first = replace(answer_of(chain, answers, 0, 0.0), attempts=1)
        stop = first.failure is Outcome.OUT_OF_REACH or (
            first.failure is Outcome.BACKBONE and answers.detail[0] == SHORT_CURVE_DETAIL
        )
        if first.success or stop or params.root == 0:
            return replace(first, solve_time_s=work_clock() - t_start)
    root, attempt, failure = roots_pass(problem, target, reference_of(chain, q_reference), first is None)
    if attempt is not None:
        result = attempt_result(problem, attempt, root)
    elif first is not None and first.failure is not Outcome.BACKBONE:
        result = first  # the first start's root failed and no other root is left
    else:
        result = IKResult.failed(*failure)
    return replace(result, solve_time_s=work_clock() - t_start)


def attempt_result(problem: IKProblem, a: Attempt, root: int) -> IKResult:
    """The result of one compiled attempt of ``problem`` on its root ``root``."""
    chain = problem.chain
    outcome = Outcome(int(a.outcome))
    if outcome is not Outcome.SOLVED:
        return IKResult.failed(outcome, reason_of(chain, outcome, int(a.detail), float(a.value), a.check))
    layout = chain.layout
    psi, rho = group_parameters(a.points, problem.setting.shape.psi, layout.top, chain.link_length_m)
    row = problem.row.copy()
    row[4] = a.curve_length_m
    solved = SolvedParameters(psi, rho, float(a.delta), a.coefficients, int(root), BackboneSetting.from_row(row))
    return checked_result(chain, a.q, a.check, solved, a.points)


def solve_on_backbone(
    chain: Chain, target: Target, backbone: Backbone, params: IKParameters, q_reference: np.ndarray | None = None
) -> IKResult:
    """The arm knobs of ``params`` on a built backbone, verified (the clearance search's rebuild)."""
    problem = build_problem(chain, params)
    return attempt_result(problem, on_backbone(problem, target, backbone, reference_of(chain, q_reference)), backbone.root)


def warm_parameters(solved: SolvedParameters, base: IKParameters) -> IKParameters:
    """``base`` on a solved neighbour's backbone setting, its coefficients the first Newton start."""
    return replace(
        base, backbone=solved.backbone, root=None, coefficients_guess=tuple(float(x) for x in solved.coefficients[:3])
    )


def candidate_parameters(chain: Chain, target: Target, params: IKParameters) -> Iterator[IKParameters]:
    """The deterministic sequence of backbone settings :func:`solve` tries, the user's own first."""
    yield params
    own = build_problem(chain, params)
    for row in candidate_table(target.p_base_tip, own.setting, chain.link_length_m):
        yield params.with_backbone(BackboneSetting.from_row(row))
