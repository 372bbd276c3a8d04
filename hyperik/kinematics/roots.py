"""Every backbone of one setting: the coefficient roots Newton reaches from all its starts, in the order they
are tried, each built into a sampled curve (:class:`Backbone`) or tried as an attempt (:func:`roots_pass`),
for ``solve_with`` and the clearance search (the search of ``solve`` tries each setting's first root only)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hyperik.kinematics import backbone as bb
from hyperik.kinematics.attempt import (
    SHORT_CURVE,
    SHORT_CURVE_DETAIL,
    Attempt,
    base_points,
    on_curve,
    one_link_fit,
    reach,
)
from hyperik.kinematics.joint_angles import JointReference
from hyperik.kinematics.outcome import Outcome
from hyperik.kinematics.parameters import Target
from hyperik.kinematics.problem import IKProblem
from hyperik.kinematics.reasons import NO_ROOT, reason_of

# The curve lengths searched around the setting's own for a chain without equivalent links, and the root-find.
LENGTH_GRID = 13
LENGTH_SPAN_LINKS = 1.5
LENGTH_XTOL = 1e-14
LENGTH_TOL = 1e-10


@dataclass(frozen=True)
class Backbone:
    """One backbone for one target: ``R_base_bb`` (3, 3), ``coefficients`` (5,) rad, ``root`` their index in
    :func:`setting_roots`, ``p_base_curve`` (K+1, 3) m the sampled curve in the base frame."""

    R_base_bb: np.ndarray
    curve_length_m: float
    coefficients: np.ndarray
    root: int
    p_base_curve: np.ndarray


@dataclass(frozen=True)
class SettingRoots:
    """The roots (R, 5) of a setting for a target in the order to try them, ``R_base_bb``, the target in the
    backbone frame ``p_bb_tip``, whether roots[0] is the first start's; or the (outcome, reason) of none."""

    roots: np.ndarray
    R_base_bb: np.ndarray
    p_bb_tip: np.ndarray
    first: bool
    failure: tuple[Outcome, str] | None = None


def setting_roots(problem: IKProblem, target: Target, first_only: bool = False) -> SettingRoots:
    """Every root of the problem's setting for ``target``: the first start's, then the others nearest the
    guess or by bending energy; with ``first_only``, the first start's alone where it reaches one."""
    row, chain = problem.row, problem.chain
    p, k = target.p_base_tip, target.k_base_tip
    R, e_phi, e_mu, p_bb = bb.frame_problem(row, k, p)
    where, dist = reach(p, k, chain.n_ujoints, chain.link_length_m)
    if where:
        reason = reason_of(chain, Outcome.OUT_OF_REACH, where, dist, np.full(3, np.nan))
        return SettingRoots(np.zeros((0, 5)), R, p_bb, False, (Outcome.OUT_OF_REACH, reason))
    length = float(row[4])
    if length < dist * (1 + SHORT_CURVE):
        reason = reason_of(chain, Outcome.BACKBONE, SHORT_CURVE_DETAIL, length, np.full(3, np.nan))
        return SettingRoots(np.zeros((0, 5)), R, p_bb, False, (Outcome.BACKBONE, reason))
    start = np.concatenate([problem.setting.start, [e_phi, e_mu]])[None, :]
    first, found = bb.first_roots(start, p_bb[None, :], np.array([length]), problem.rules)
    if first_only and found[0]:
        return SettingRoots(first, R, p_bb, True)
    guess = problem.params.coefficients_guess
    starts = bb.default_starts() if guess is None else np.vstack([np.asarray(guess)[None, :], bb.default_starts()])
    roots = bb.solve_coefficients(p_bb, length, e_phi, e_mu, starts)
    if guess is not None and roots.shape[0]:
        roots = roots[np.argsort(np.max(np.abs(roots[:, :3] - np.asarray(guess)), axis=1), kind="stable")]
    if found[0]:
        others = roots[np.max(np.abs(roots - first[0]), axis=1) > bb.ROOT_DEDUP] if roots.shape[0] else roots
        roots = np.vstack([first, others])
    if roots.shape[0] == 0:
        return SettingRoots(roots, R, p_bb, False, (Outcome.BACKBONE, NO_ROOT))
    return SettingRoots(roots, R, p_bb, bool(found[0]))


def build_backbones(
    problem: IKProblem, target: Target, first_only: bool = False
) -> tuple[list[Backbone], tuple[Outcome, str] | None]:
    """The backbones of the problem's setting for ``target``, in order: (backbones, None) or ([], failure)."""
    found = setting_roots(problem, target, first_only)
    order, failure = _tried(problem, found, 0)
    if failure is not None:
        return [], failure
    return [_backbone(problem, target, found, r) for r in order], None


def _tried(
    problem: IKProblem, found: SettingRoots, skip: int
) -> tuple[list[int], tuple[Outcome, str] | None]:
    """The roots to try from ``skip`` on (only ``params.root`` where it names one), or the failure."""
    n, root = found.roots.shape[0], problem.params.root
    if found.failure is not None:
        return [], found.failure
    if root is None:
        return list(range(skip, n)), None
    if root >= n:
        return [], (Outcome.BACKBONE, f"root {root} does not exist ({n} found)")
    return ([root] if root >= skip else []), None


def _backbone(problem: IKProblem, target: Target, found: SettingRoots, index: int) -> Backbone:
    """The backbone of root ``index`` (on the length :func:`one_link_length` finds where it is searched)."""
    coeffs, length = found.roots[index], float(problem.row[4])
    if problem.searches_length:
        length, coeffs = one_link_length(problem, target, found, coeffs)
    curve = bb.polyline_in_frame(coeffs, length, found.R_base_bb, problem.rules.intervals)
    return Backbone(found.R_base_bb, float(length), np.asarray(coeffs), index, curve)


def one_link_length(
    problem: IKProblem, target: Target, found: SettingRoots, root: np.ndarray
) -> tuple[float, np.ndarray]:
    """(curve length, root) near the setting's own at which the fitting leaves U2 one link from U1 (a chain
    without equivalent links has no other freedom for it), the root followed from ``root`` (5,); or the own.
    The first bracket on a grid of lengths, then scipy's Brent."""
    chain, L = problem.chain, problem.chain.link_length_m
    p, k = target.p_base_tip, target.k_base_tip
    base = base_points(p, k, chain.n_ujoints, L)
    ctx = (np.asarray(root, dtype=float), found.R_base_bb, found.p_bb_tip, problem.rules, base, L, chain.layout.top)
    length0 = float(problem.row[4])
    low = max(float(np.linalg.norm(p)) * 1.001, length0 - LENGTH_SPAN_LINKS * L)
    grid = np.linspace(low, length0 + LENGTH_SPAN_LINKS * L, LENGTH_GRID)
    vals = np.array([one_link_fit(x, ctx)[0] for x in grid])
    for i in range(LENGTH_GRID - 1):
        if np.isfinite(vals[i]) and np.isfinite(vals[i + 1]) and vals[i] * vals[i + 1] <= 0:
            def residual(x: float, fallback: float = vals[i]) -> float:
                value = one_link_fit(x, ctx)[0]  # (a failed fit counts as the bracket's first end)
                return value if np.isfinite(value) else fallback

            from scipy.optimize import brentq  # (imported where a curve length is root-found)

            x = brentq(residual, grid[i], grid[i + 1], xtol=LENGTH_XTOL)
            f, coeffs = one_link_fit(x, ctx)
            if np.isfinite(f) and abs(f) < LENGTH_TOL:
                return float(x), coeffs
    return length0, root


def on_backbone(problem: IKProblem, target: Target, backbone: Backbone, ref: JointReference) -> Attempt:
    """The attempt of the problem's arm knobs on a built backbone."""
    chain = problem.chain
    p, k = target.p_base_tip, target.k_base_tip
    base = base_points(p, k, chain.n_ujoints, chain.link_length_m)
    a = on_curve(backbone.p_base_curve, base, chain.spec, problem.setting.shape, ref, p, k)
    return a._replace(coefficients=backbone.coefficients, curve_length_m=backbone.curve_length_m)


def roots_pass(
    problem: IKProblem, target: Target, ref: JointReference, with_first: bool = False
) -> tuple[int, Attempt | None, tuple[Outcome, str] | None]:
    """The roots of the problem's setting after the first start's (with it where ``with_first``): (the index
    of the first that solves the target, or of the last tried, its attempt, None), or (-1, None, failure)."""
    found = setting_roots(problem, target)
    indices, failure = _tried(problem, found, 1 if found.first and not with_first else 0)
    if failure is None and not indices:
        failure = (Outcome.BACKBONE, "no other backbone coefficients reach the target")
    if failure is not None:
        return -1, None, failure
    a = None
    for r in indices:
        a = on_backbone(problem, target, _backbone(problem, target, found, r), ref)
        if a.outcome == Outcome.SOLVED:
            return r, a, None
    return indices[-1], a, None
