"""The modified modal inverse kinematics: one attempt with explicit parameters, and the search over the freedoms
the method leaves open.

A target is an end point T and an end direction k.  One attempt (:func:`solve_with`) follows the paper's steps
(:mod:`hyperik.kinematics.modal`): backbone coefficients from ``X(1) = T``, U_M released to ``T - L k``, one-link fitting,
equivalent links fitted down the backbone with the rho adjustment done as a root-find on the common shift
Delta, arm-angle joints, closed-form joint angles.  Its knobs are an :class:`IKParameters`.  :func:`solve` keeps
the user's psi and rho and, when the attempt fails, turns the backbone freedoms (start direction, roll, curve
length, end-tangent weight, coefficient root) in a fixed order; each answer is verified by forward kinematics
before it is called a success (:mod:`hyperik.kinematics.result`).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import fields, replace
from itertools import chain as chain_iter

import numpy as np

from hyperik.kinematics import backbone as bb
from hyperik.kinematics import first_pass as fp
from hyperik.kinematics.arm_angles import arm_angle_of
from hyperik.kinematics.chain import Chain
from hyperik.kinematics.first_pass import first_pass_chunk, run_batch_first_pass
from hyperik.kinematics.layout import Layout
from hyperik.kinematics.modal import (
    NO_ROOT,
    Backbone,
    backbone_frame,
    backbone_problem,
    close_joints,
    curve_samples,
    default_curve_length,
    first_root,
    fit_odd_joints,
    make_backbone,
    ordered_roots,
    place_even_joints,
    reach_failure,
)
from hyperik.kinematics.parameters import RHO_MAX, RHO_MIN, IKParameters, Target
from hyperik.kinematics.result import (
    DIRECTION_TOL_RAD,
    POSITION_TOL_M,
    Failure,
    IKResult,
    SolvedParameters,
    checked_result,
    verify,
)

__all__ = [
    "RHO_MAX",
    "RHO_MIN",
    "IKParameters",
    "Target",
    "arm_angles_of_points",
    "backbone_frame",
    "candidate_parameters",
    "default_curve_length",
    "first_pass_result",
    "solve",
    "solve_on_backbone",
    "solve_with",
    "warm_parameters",
]



def solve_with(
    chain: Chain,
    target: Target,
    params: IKParameters = IKParameters(),
    q_reference: np.ndarray | None = None,
) -> IKResult:
    """One modified-modal attempt with explicit parameters, verified.  Tries the coefficient roots in the order
    of :func:`hyperik.kinematics.modal.ordered_roots` (the first start's root, then by bending energy or nearest
    ``params.coefficients_guess``) unless ``params.root`` names one."""
    t_start = time.perf_counter()
    result = _attempt(chain, target, params, q_reference)
    return replace(result, solve_time_s=time.perf_counter() - t_start)


FIRST, REST, ALL = "first", "rest", "all"


def _attempt(
    chain: Chain, target: Target, params: IKParameters, q_reference: np.ndarray | None, roots_tried: str = ALL
) -> IKResult:
    """One attempt on the roots ``roots_tried``: FIRST (the first start's root alone), REST (the others) or
    ALL (both, in that order)."""
    reach = reach_failure(chain, target)
    if reach is not None:
        return IKResult.failed(Failure.OUT_OF_REACH, reach, params)
    layout = Layout(chain.n_ujoints)
    psi = params.psi_values(layout.n_groups)
    params.rho_values(layout.n_groups)  # checks the count before any work
    problem, failure = backbone_problem(chain, target, params)
    if problem is None:
        return IKResult.failed(failure[0], failure[1], params)
    # The root from the first start alone is tried before the other 27 starts are solved at all: it is the
    # one used in most solves (measured: the gentlest root in 90% of random targets).
    first = first_root(problem)
    last: IKResult | None = None
    if roots_tried != REST and first is not None and params.root in (None, 0):
        backbone = make_backbone(chain, target, params, problem, first, 0)
        last = solve_on_backbone(chain, target, backbone, params, psi, q_reference)
        if last.success or params.root == 0:
            return last
    if roots_tried == FIRST:
        return last or IKResult.failed(Failure.BACKBONE, "the first start reaches no backbone coefficients", params)
    roots = ordered_roots(problem, first)
    if roots.shape[0] == 0:
        return IKResult.failed(NO_ROOT[0], NO_ROOT[1], params)
    if params.root is not None:
        if params.root >= roots.shape[0]:
            reason = f"root {params.root} does not exist ({roots.shape[0]} found)"
            return IKResult.failed(Failure.BACKBONE, reason, params)
        indices = [params.root] if params.root > 0 or first is None else []
    else:
        indices = range(0 if first is None else 1, roots.shape[0])
    if not indices and last is None:
        return IKResult.failed(Failure.BACKBONE, "no other backbone coefficients reach the target", params)
    for r in indices:
        backbone = make_backbone(chain, target, params, problem, roots[r], r)
        result = solve_on_backbone(chain, target, backbone, params, psi, q_reference)
        if result.success:
            return result
        last = result
    assert last is not None
    return last


def solve_on_backbone(
    chain: Chain,
    target: Target,
    backbone: Backbone,
    params: IKParameters,
    psi_rad: np.ndarray,
    q_reference: np.ndarray | None = None,
) -> IKResult:
    """Fit, place and close on one built backbone, then verify: the cheap inner step a search repeats."""
    layout = Layout(chain.n_ujoints)
    fit = fit_odd_joints(chain, target, backbone, params)
    points = None
    reason = fit.reason
    failure = fit.failure
    q = None
    if fit.failure is None:
        points = place_even_joints(chain, fit.points, psi_rad)
        q, reason = close_joints(chain, points, q_reference)
        failure = Failure.JOINT_LIMIT if reason else None
    solved = SolvedParameters.from_points(
        psi=psi_rad,
        points=points,
        link_length_m=chain.link_length_m,
        layout=layout,
        delta=fit.delta,
        curve_length_m=backbone.curve_length_m,
        coefficients=backbone.coefficients,
        root=backbone.root,
        params=params,
    )
    if failure is None:
        return verify(chain, target, q, solved, points)
    return IKResult.failed(failure, reason, params, solved)


def warm_parameters(solved: SolvedParameters, base: IKParameters) -> IKParameters:
    """``base`` with the backbone knobs of a solved neighbour, for continuation to the next target."""
    return replace(
        base,
        start_direction=solved.start_direction,
        roll_rad=solved.roll_rad,
        curve_length_m=solved.curve_length_m,
        end_tangent_weight=solved.end_tangent_weight,
        root=None,
        coefficients_guess=tuple(float(x) for x in solved.coefficients[:3]),
    )


def _candidate_knobs(chain: Chain, target: Target, params: IKParameters) -> Iterator[tuple]:
    """(start direction, roll, curve length, end-tangent weight) of each setting after the user's own, in the
    order of :func:`hyperik.kinematics.first_pass.candidate_table`."""
    for row in _candidate_rows(chain, target, params):
        yield _knobs_of(row)


def _candidate_rows(chain: Chain, target: Target, params: IKParameters) -> np.ndarray:
    l0 = params.curve_length_m or default_curve_length(chain, params)
    own = np.nan if params.curve_length_m is None else float(params.curve_length_m)
    return fp.candidate_table(
        target.p_base_tip, np.asarray(params.start_direction, dtype=float), float(params.roll_rad), float(l0),
        chain.link_length_m, float(params.end_tangent_weight), own,
    )


def _with_knobs(params: IKParameters, knobs: tuple) -> IKParameters:
    """``params`` with the backbone knobs of a candidate (values the search made, valid by construction: the
    start direction already normalized as IKParameters stores it, so the copy skips the checks)."""
    unit, roll, length, w = knobs
    return params.with_checked_knobs(start_direction=unit, roll_rad=roll, curve_length_m=length, end_tangent_weight=w)


def candidate_parameters(chain: Chain, target: Target, params: IKParameters) -> Iterator[IKParameters]:
    """The deterministic sequence of backbone settings :func:`solve` tries, the user's own first."""
    yield params
    for knobs in _candidate_knobs(chain, target, params):
        yield _with_knobs(params, knobs)


def solve(
    chain: Chain,
    target: Target,
    params: IKParameters = IKParameters(),
    q_reference: np.ndarray | None = None,
    search: bool = True,
    warm: IKParameters | None = None,
) -> IKResult:
    """Solve a pose target, keeping the user's psi and rho.

    With ``search`` the backbone freedoms are turned (:func:`candidate_parameters`) until an attempt succeeds;
    ``warm`` (the parameters of a solved neighbour, e.g. the previous node) is tried first.  The settings are
    gone through twice: first each one's root from its first Newton start alone (compiled: the first setting
    in one call, the candidates in another, :mod:`hyperik.kinematics.first_pass`), then each one's other roots.  The result of the first success, or of the most informative failure, is returned with the number
    of attempts made.
    """
    t_start = time.perf_counter()
    first_params = warm if warm is not None else params

    def done(result: IKResult, attempts: int) -> IKResult:
        return replace(result, solve_time_s=time.perf_counter() - t_start, attempts=attempts)

    if not search:
        return done(solve_with(chain, target, first_params, q_reference), 1)
    compiled = Layout(chain.n_ujoints).n_groups >= 1  # chains without equivalent links search their length
    plain = warm is None and q_reference is None
    if plain and params.root is None and compiled:
        fast = _plain_first_pass(chain, target, params, t_start)
        if fast is not None:
            return fast
    if params.root is None and first_params.root is None and compiled:
        best, attempts = _first_pass(chain, target, params, first_params, q_reference, not plain)
        if best.success or best.failure is Failure.OUT_OF_REACH:
            return done(best, attempts)
    tried = _resolved(chain, first_params)
    if not (params.root is None and first_params.root is None and compiled):
        best, attempts = None, 0
        for i, cand in enumerate(chain_iter((first_params,), candidate_parameters(chain, target, params))):
            if i > 0 and _resolved(chain, cand) == tried:
                continue
            res = _attempt(chain, target, cand, q_reference, FIRST)
            attempts += 1
            if res.success or res.failure is Failure.OUT_OF_REACH:
                return done(res, attempts)
            best = res if best is None or res.failure.rank > best.failure.rank else best
    if best.success or best.failure is Failure.OUT_OF_REACH:
        return done(best, attempts)
    from_first_pass = True  # at equal rank the second pass's failure says more (every start was tried)
    for i, cand in enumerate(chain_iter((first_params,), candidate_parameters(chain, target, params))):
        if i > 0 and _resolved(chain, cand) == tried:
            continue  # the first setting again (the user's own, its curve length spelled out)
        res = _attempt(chain, target, cand, q_reference, REST)
        attempts += 1
        if res.success:
            return done(res, attempts)
        if res.failure.rank > best.failure.rank or (from_first_pass and res.failure.rank == best.failure.rank):
            best, from_first_pass = res, False
    return done(best, attempts)


NO_FIRST_ROOT = "the first start reaches no backbone coefficients"


def _plain_first_pass(chain: Chain, target: Target, params: IKParameters, t_start: float) -> IKResult | None:
    """The first pass of a search without a warm start or reference joints: the same compiled call as
    :func:`hyperik.kinematics.batch.solve_batch`'s for one target, the answer judged by the call's own forward-kinematics
    check (:func:`hyperik.kinematics.result.checked_result`, the rule :func:`verify` applies).  None where no setting
    solved the target (or it is out of reach): the caller's steps then find the failure and its reason.

    This is the path of most solves, kept to one compiled call and few Python objects: with cold caches (a
    solve between other work) every call and object costs several times its warm price."""
    done, knobs, qs, pts, deltas, coeffs, tried, checks, psi_all, rho = run_batch_first_pass(
        chain, params, target.p_base_tip[None, :], target.k_base_tip[None, :]
    )
    if not done[0]:
        return None
    pos_err, dir_err, worst = checks[0]
    result = first_pass_result(
        chain, params, knobs[0], int(tried[0]), psi_all[0], rho[0], float(deltas[0]), coeffs[0], qs[0], pts[0],
        pos_err, dir_err, worst, time.perf_counter() - t_start,
    )
    return result if result.success else None


def first_pass_result(
    chain: Chain, params: IKParameters, knobs: np.ndarray, tried: int, psi_all: np.ndarray, rho: np.ndarray,
    delta: float, coefficients: np.ndarray, q: np.ndarray, points: np.ndarray, pos_err: float, dir_err: float,
    worst: float, solve_time_s: float,
) -> IKResult:
    """The result of one target's answer from the compiled first pass (:func:`hyperik.kinematics.first_pass.
    batch_first_pass`): its winning knob row (6,), the settings tried (1: the user's own), the measured psi and
    rho, Delta, the coefficients, the joints and joint positions, judged on the forward-kinematics figures
    ``pos_err`` m, ``dir_err`` rad, ``worst`` rad by :func:`hyperik.kinematics.result.checked_result`."""
    cand = params if tried == 1 else _with_knobs(params, _knobs_of(knobs))
    solved = SolvedParameters.measured(psi_all, rho, delta, float(knobs[4]), coefficients, 0, cand)
    return checked_result(
        chain, q, pos_err, dir_err, worst, solved, points, attempts=tried, solve_time_s=solve_time_s
    )


def _first_pass(
    chain: Chain, target: Target, params: IKParameters, first_params: IKParameters, q_reference: np.ndarray | None,
    plain_pass: bool = True,
) -> tuple[IKResult, int]:
    """The first pass of :func:`solve`: (the first success or the most informative failure, attempts).
    ``plain_pass`` False: :func:`_plain_first_pass` has run already without a success."""
    if plain_pass and first_params is params and q_reference is None:
        fast = _plain_first_pass(chain, target, params, time.perf_counter())
        if fast is not None:
            return fast, fast.attempts
        # (no setting solved it: the steps below find the most informative failure and its reason)
    reach = reach_failure(chain, target)
    if reach is not None:
        return IKResult.failed(Failure.OUT_OF_REACH, reach, first_params), 1
    groups = Layout(chain.n_ujoints).n_groups
    for p in (first_params, params):
        p.rho_values(groups)  # checks the counts before any work
    psi = {id(first_params): first_params.psi_values(groups), id(params): params.psi_values(groups)}
    rho0 = {id(first_params): first_params.rho_values(groups), id(params): params.rho_values(groups)}
    # Settings as (base parameters, knobs or None for the base itself), in the order of candidate_parameters
    # after the first setting, none of them the first setting again.
    knob_names = ("start_direction", "roll_rad", "curve_length_m", "end_tangent_weight")
    same_rest = all(
        getattr(first_params, f.name) == getattr(params, f.name) for f in fields(params) if f.name not in knob_names
    )

    layout = Layout(chain.n_ujoints)
    L = chain.link_length_m
    intervals = bb.interval_rule(curve_samples(chain))
    q_ref = np.zeros(chain.dof) if q_reference is None else np.ascontiguousarray(q_reference, dtype=float)

    def segments() -> Iterator[tuple[IKParameters, np.ndarray, bool]]:
        """(base, knob rows (S, 6), whether the first row is the base itself): the first setting alone, then
        (the user's own setting where the first was a warm start and) every candidate, none the first again."""
        yield first_params, np.array([_knob_row(chain, first_params, None)]), True
        rows = []
        if first_params is not params and _resolved(chain, params) != _resolved(chain, first_params):
            rows.append(_knob_row(chain, params, None))
        table = _candidate_rows(chain, target, params)
        # none of the candidates again as the first setting or the user's own (its default length spelled out)
        done = [*rows, _knob_row(chain, first_params, None)] if same_rest else rows
        for row in done:
            table = table[~np.all(table == np.array(row), axis=1)]
        yield params, np.vstack([np.array(rows).reshape(-1, 6), table]), bool(rows)

    best_rank, best_setting = -1, None
    attempts = 0
    for base, knobs, own_first in segments():
        start = np.zeros(3) if base.coefficients_guess is None else np.asarray(base.coefficients_guess)
        starts = np.tile(start, (knobs.shape[0], 1))
        offset = 0
        while offset < knobs.shape[0]:
            won, outcome, q, pts, delta, coeffs, _ = first_pass_chunk(
                knobs[offset:], starts[offset:], target.p_base_tip, target.k_base_tip, L, chain.joint_limit_rad,
                layout.top, layout.n_groups, psi[id(base)], rho0[id(base)], float(base.rho_target),
                bool(base.rho_adjust), RHO_MIN, RHO_MAX, q_ref, q_reference is not None, chain.dh_alpha_rad,
                chain.dh_a_m, bb.COARSE_MODES, bb.FINE_MODES, intervals, POSITION_TOL_M, DIRECTION_TOL_RAD,
            )
            tried_here = won + 1 if won >= 0 else knobs.shape[0] - offset
            attempts += tried_here
            for i in range(tried_here):
                if outcome[i] != fp.SOLVED and fp.RANK[outcome[i]] > best_rank:
                    best_rank, best_setting = fp.RANK[outcome[i]], (base, knobs[offset + i], own_first and i == 0)
            if won < 0:
                break
            row = offset + won
            cand = base if own_first and row == 0 else _with_knobs(base, _knobs_of(knobs[row]))
            solved = SolvedParameters.from_points(
                psi=psi[id(base)], points=pts, link_length_m=L, layout=layout, delta=float(delta),
                curve_length_m=float(knobs[row, 4]), coefficients=coeffs, root=0, params=cand,
            )
            result = verify(chain, target, q, solved, pts)
            if result.success:
                return result, attempts
            # (the compiled check and the library's verification disagree: go on with the next settings)
            if fp.RANK[fp.VERIFY] > best_rank:
                best_rank, best_setting = fp.RANK[fp.VERIFY], (base, knobs[row], own_first and row == 0)
            offset = row + 1
    # No setting solved: the most informative failure, with its reason, from the Python steps.
    base, row, own = best_setting
    cand = base if own else _with_knobs(base, _knobs_of(row))
    return _attempt(chain, target, cand, q_reference, FIRST), attempts


def _knobs_of(row: np.ndarray) -> tuple:
    return (float(row[0]), float(row[1]), float(row[2])), float(row[3]), float(row[4]), float(row[5])


def _knob_row(chain: Chain, base: IKParameters, knobs: tuple | None) -> list[float]:
    """start direction (3), roll, curve length, end-tangent weight of one setting, as first_pass_chunk takes."""
    if knobs is None:
        d = base.start_direction
        return [*d, base.roll_rad, base.curve_length_m or default_curve_length(chain, base), base.end_tangent_weight]
    unit, roll, length, w = knobs
    return [*unit, roll, length, w]


def _resolved(chain: Chain, params: IKParameters) -> tuple:
    """The fields of ``params`` with its default curve length spelled out, so equal settings compare equal."""
    values = {f.name: getattr(params, f.name) for f in fields(params)}
    values["curve_length_m"] = params.curve_length_m or default_curve_length(chain, params)
    return tuple(values.values())


def arm_angles_of_points(chain: Chain, points: np.ndarray) -> np.ndarray:
    """psi_1..psi_G (G,) of a solved arm's joint positions (M+1, 3)."""
    layout = Layout(chain.n_ujoints)
    return np.array(
        [arm_angle_of(points[2 * g], points[2 * g + 2], points[2 * g + 1], points[0]) for g in range(layout.n_groups)]
    )
