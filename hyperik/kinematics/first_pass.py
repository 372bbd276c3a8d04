"""The search's first pass, compiled: one cheap attempt per backbone setting, many settings per call.

An attempt here is the whole modified-modal solution on the root its first Newton start reaches
(:func:`hyperik.kinematics.modal.first_root`): backbone frame and end coefficients, the Newton solve, the sampled curve,
the odd joints with the rho adjustment (:func:`hyperik.kinematics.odd_joints.fit_odd`), the arm-angle joints, the
closed-form joint angles and a forward-kinematics check, the same steps as :func:`hyperik.kinematics.solver.solve_on_backbone`
takes in Python, from the same compiled pieces.  :func:`first_pass_chunk` goes through the settings in order
and stops at the first whose answer passes the check; the caller verifies that answer again with
:func:`hyperik.kinematics.result.verify` before calling it a success.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from hyperik.jit import njit
from hyperik.kinematics import backbone as bb
from hyperik.kinematics.arm_angles import group_parameters, place_arm_joints
from hyperik.kinematics.chain import Chain, tip_errors
from hyperik.kinematics.joint_angles import close_chain
from hyperik.kinematics.layout import Layout
from hyperik.kinematics.modal import curve_samples, default_curve_length, frame_problem
from hyperik.kinematics.odd_joints import FIT_LEFTOVER_OUT, FIT_NO_RHO, FIT_OK, fit_odd
from hyperik.kinematics.parameters import RHO_MAX, RHO_MIN, IKParameters
from hyperik.kinematics.result import DIRECTION_TOL_RAD, POSITION_TOL_M

# outcome of each setting, in the order of hyperik.kinematics.result.Failure's rank (0 = solved)
SOLVED, SHORT_CURVE, NO_FIRST_ROOT, FIT, RHO, JOINT_LIMIT, VERIFY = range(7)
RANK = np.array([99, 1, 1, 2, 3, 4, 5])  # Failure.rank of each outcome


@njit
def first_pass_chunk(
    knobs: np.ndarray, starts: np.ndarray, p_tip: np.ndarray, k_tip: np.ndarray, link_length_m: float,
    limit_rad: float, top: int, n_groups: int, psi: np.ndarray, rho0: np.ndarray, rho_target: float,
    rho_adjust: bool, rho_min: float, rho_max: float, q_reference: np.ndarray, has_reference: bool,
    alpha: np.ndarray, a: np.ndarray, coarse: tuple, fine: tuple, intervals: tuple, pos_tol_m: float,
    dir_tol_rad: float,
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, float, np.ndarray, np.ndarray]:
    """Attempts for C settings ``knobs`` (C, 6): start direction (3), roll (rad), curve length (m), end-tangent
    weight; ``starts`` (C, 3) the first Newton start of each.  ``coarse`` and ``fine`` are
    :data:`hyperik.kinematics.backbone.COARSE_MODES` and ``FINE_MODES``, ``intervals`` the curve's
    :func:`hyperik.kinematics.backbone.interval_rule`.

    Returns (index of the first solved setting or -1, outcome (C,) of every setting up to it, joint angles
    (n,), joint positions (M+1, 3), Delta, mode coefficients (5,), its check (3,): position error m, direction
    error rad, largest |q_i| rad) - the last five only meaningful for a solved setting.
    """
    n_set = knobs.shape[0]
    m = alpha.shape[0] // 2
    outcome = np.full(n_set, -1, dtype=np.int64)
    dist = np.sqrt(p_tip[0] ** 2 + p_tip[1] ** 2 + p_tip[2] ** 2)
    cm1, cm2, cw, cweights = coarse
    fm1, fm2, fw, fweights = fine
    im1, im2, iw, iweights = intervals
    base = np.full((m + 1, 3), np.nan)
    base[0] = 0.0
    base[m] = p_tip
    base[m - 1] = p_tip - link_length_m * k_tip
    row = np.empty((1, 5))
    for i in range(n_set):
        # Each setting's Newton start is solved only when its turn comes: the search stops at the first success.
        if knobs[i, 4] < dist * (1 + 1e-6):
            outcome[i] = SHORT_CURVE
            continue
        R, e_phi, e_mu, target_bb = frame_problem(knobs[i, 0:3].copy(), knobs[i, 3], k_tip, knobs[i, 5], p_tip)
        row[0, 0:3] = starts[i]
        row[0, 3], row[0, 4] = e_phi, e_mu
        roots, found = bb.first_roots_rows(
            row, target_bb.reshape(1, 3), knobs[i, 4:5].copy(), cm1, cm2, cw, cweights, fm1, fm2, fw, fweights
        )
        if not found[0]:
            outcome[i] = NO_FIRST_ROOT
            continue
        root = roots[0]
        curve = bb.polyline_in_frame(root, knobs[i, 4], R, im1, im2, iw, iweights)
        fit, delta, pts, _, _ = fit_odd(
            curve, base, link_length_m, top, n_groups, rho0, rho_target, rho_adjust, rho_min, rho_max
        )
        if fit != FIT_OK:
            outcome[i] = RHO if fit == FIT_NO_RHO or fit == FIT_LEFTOVER_OUT else FIT
            continue
        place_arm_joints(pts, psi, link_length_m)
        q, inside = close_chain(pts, link_length_m, limit_rad, q_reference, has_reference)
        if not inside:
            outcome[i] = JOINT_LIMIT
            continue
        pos_err, dir_err = tip_errors(q.reshape(1, -1), alpha, a, p_tip.reshape(1, 3), k_tip.reshape(1, 3))
        if pos_err[0] > pos_tol_m or dir_err[0] > dir_tol_rad or np.max(np.abs(q)) > limit_rad:
            outcome[i] = VERIFY
            continue
        outcome[i] = SOLVED
        return i, outcome, q, pts, delta, root, np.array([pos_err[0], dir_err[0], np.max(np.abs(q))])
    return -1, outcome, np.zeros(2 * m), base, np.nan, np.full(5, np.nan), np.full(3, np.nan)


# (start direction, roll in deg) in the order the search turns them: the user's start direction (0) and the two
# tilted from +X0 towards the target (1: 40 deg, 2: 65 deg), rolled by 0, 90, 180, -90 deg.  Measured on 300
# random targets at 12, 20 and 40 DOF: the targets the user's frame does not solve are mostly solved by
# direction 1 unrolled or by the user's direction rolled 90 deg, so those come next (and every frame before
# any other end-tangent weight).
FRAME_ORDER = np.array(
    [(0, 0), (1, 0), (0, 90), (1, 90), (2, 0), (0, 180), (0, -90), (1, 180), (1, -90), (2, 90), (2, 180), (2, -90)]
)
FRAME_INDEX = FRAME_ORDER[:, 0].copy()
FRAME_ROLL_RAD = np.radians(FRAME_ORDER[:, 1].astype(float))
TILT_RAD = np.radians(np.array([40.0, 65.0]))
# Curve lengths tried, in link lengths from the default: measured, the successes come mostly from curves longer
# than the default.
LENGTH_OFFSETS = np.array([0.0, 0.6, 1.2, 1.8, -0.6, -1.2])


@njit
def candidate_table(
    p_tip: np.ndarray, start_direction: np.ndarray, roll_rad: float, default_length_m: float,
    link_length_m: float, end_tangent_weight: float, own_length_m: float,
) -> np.ndarray:
    """The settings the search turns after the user's own, in order: rows (S, 6) of start direction (3),
    roll (rad), curve length (m), end-tangent weight.

    ``start_direction`` is the user's (unit), ``default_length_m`` the curve length the offsets start from,
    ``own_length_m`` the user's explicit curve length (NaN for the default): the row equal to the user's own
    setting is left out.
    """
    dist = np.sqrt(p_tip[0] ** 2 + p_tip[1] ** 2 + p_tip[2] ** 2)
    lengths = np.empty(LENGTH_OFFSETS.shape[0])
    n_len = 0
    for o in LENGTH_OFFSETS:
        x = default_length_m + link_length_m * o
        if x > dist * 1.02:
            lengths[n_len] = x
            n_len += 1
    if n_len == 0:
        lengths[0], lengths[1] = dist * 1.05, dist * 1.15
        n_len = 2
    weights = np.empty(3)
    weights[0] = end_tangent_weight
    n_w = 1
    for w in (0.5, 0.0):
        if w != end_tangent_weight:
            weights[n_w] = w
            n_w += 1
    dirs = np.empty((3, 3))
    dirs[0] = start_direction
    n_dir = 1
    perp = np.array([0.0, p_tip[1], p_tip[2]])  # the target's part perpendicular to +X0
    norm = np.sqrt(perp[1] ** 2 + perp[2] ** 2)
    if norm > 1e-9:
        perp /= norm
        for a in TILT_RAD:
            t = np.array([np.cos(a), 0.0, 0.0]) + np.sin(a) * perp
            dirs[n_dir] = t / np.sqrt(t[0] ** 2 + t[1] ** 2 + t[2] ** 2)
            n_dir += 1
    out = np.empty((n_w * FRAME_INDEX.shape[0] * n_len, 6))
    n = 0
    for iw in range(n_w):
        for f in range(FRAME_INDEX.shape[0]):
            if FRAME_INDEX[f] >= n_dir:
                continue
            d = dirs[FRAME_INDEX[f]]
            roll = roll_rad + FRAME_ROLL_RAD[f]
            for il in range(n_len):
                own = (
                    FRAME_INDEX[f] == 0 and roll == roll_rad and lengths[il] == own_length_m
                    and weights[iw] == end_tangent_weight
                )
                if own:
                    continue
                out[n, 0:3] = d
                out[n, 3], out[n, 4], out[n, 5] = roll, lengths[il], weights[iw]
                n += 1
    return out[:n]


@njit
def batch_first_pass(
    p_tips: np.ndarray, k_tips: np.ndarray, own: np.ndarray, own_length_m: float, start: np.ndarray,
    link_length_m: float, limit_rad: float, top: int, n_groups: int, psi: np.ndarray, rho0: np.ndarray,
    rho_target: float, rho_adjust: bool, rho_min: float, rho_max: float, alpha: np.ndarray, a: np.ndarray,
    coarse: tuple, fine: tuple, intervals: tuple, pos_tol_m: float, dir_tol_rad: float,
) -> tuple[np.ndarray, ...]:
    """The first pass for K targets ``p_tips``, ``k_tips`` (K, 3) with the same parameters, no reference
    joints: the user's own setting ``own`` (6,) (its curve length resolved; ``own_length_m`` NaN where it is
    the default), then :func:`candidate_table`, each target on its own.

    Returns (solved (K,), the knob row of the winning setting (K, 6), joint angles (K, n), joint positions
    (K, M+1, 3), Delta (K,), mode coefficients (K, 5), settings tried (K,), the check of each answer (K, 3):
    position error m, direction error rad, largest |q_i| rad, and the arm's measured psi and rho (K, G+1) each
    (:func:`hyperik.kinematics.arm_angles.group_parameters`)); rows of unsolved targets (out of reach, or no setting solved:
    the caller takes them through the whole search) hold NaN.
    """
    n_targets = p_tips.shape[0]
    n = alpha.shape[0]
    m = n // 2
    solved = np.zeros(n_targets, dtype=np.bool_)
    won_knobs = np.full((n_targets, 6), np.nan)
    qs = np.full((n_targets, n), np.nan)
    points = np.full((n_targets, m + 1, 3), np.nan)
    deltas = np.full(n_targets, np.nan)
    coeffs = np.full((n_targets, 5), np.nan)
    attempts = np.zeros(n_targets, dtype=np.int64)
    checks = np.full((n_targets, 3), np.nan)
    psi_meas = np.full((n_targets, n_groups + 1), np.nan)
    rho_meas = np.full((n_targets, n_groups + 1), np.nan)
    q_ref = np.zeros(n)
    for t in range(n_targets):
        p, k = p_tips[t], k_tips[t]
        dist = np.sqrt(p[0] ** 2 + p[1] ** 2 + p[2] ** 2)
        w = p - link_length_m * k
        wrist = np.sqrt(w[0] ** 2 + w[1] ** 2 + w[2] ** 2)
        if dist > m * link_length_m * (1 + 1e-12) or wrist > (m - 1) * link_length_m * (1 + 1e-12):
            attempts[t] = 1
            continue
        table = candidate_table(p, own[0:3].copy(), own[3], own[4], link_length_m, own[5], own_length_m)
        rows = np.empty((table.shape[0] + 1, 6))
        rows[0] = own
        n_rows = 1
        for i in range(table.shape[0]):
            same = True
            for j in range(6):
                if table[i, j] != own[j]:
                    same = False
            if not same:
                rows[n_rows] = table[i]
                n_rows += 1
        starts = np.empty((n_rows, 3))
        for i in range(n_rows):
            starts[i] = start
        won, _, q, pts, delta, c, check = first_pass_chunk(
            rows[:n_rows], starts, p, k, link_length_m, limit_rad, top, n_groups, psi, rho0, rho_target,
            rho_adjust, rho_min, rho_max, q_ref, False, alpha, a, coarse, fine, intervals, pos_tol_m, dir_tol_rad,
        )
        attempts[t] = won + 1 if won >= 0 else n_rows
        if won >= 0:
            solved[t] = True
            won_knobs[t] = rows[won]
            qs[t] = q
            points[t] = pts
            deltas[t] = delta
            coeffs[t] = c
            checks[t] = check
            psi_meas[t], rho_meas[t] = group_parameters(pts, psi, top, link_length_m)
    return solved, won_knobs, qs, points, deltas, coeffs, attempts, checks, psi_meas, rho_meas


def run_batch_first_pass(
    chain: Chain, params: IKParameters, p_base_tip: np.ndarray, k_base_tip: np.ndarray
) -> tuple[np.ndarray, ...]:
    """:func:`batch_first_pass` for targets ``p_base_tip``, ``k_base_tip`` (K, 3) (unit directions) and the
    parameters of a search without a warm start or reference joints (``params.root`` None, G >= 1)."""
    key = (id(chain), id(params))
    hit = _LAST_ARGUMENTS.get(key)
    if hit is None or hit[0] is not chain or hit[1] is not params:
        if len(_LAST_ARGUMENTS) >= 64:
            _LAST_ARGUMENTS.clear()
        hit = _LAST_ARGUMENTS[key] = (chain, params, _fixed_arguments(chain, params))
    return batch_first_pass(
        np.ascontiguousarray(p_base_tip, dtype=float), np.ascontiguousarray(k_base_tip, dtype=float), *hit[2]
    )


# The arguments of the chains and parameters used last, by identity: a solve in a loop over targets finds its
# own objects here without hashing them (the entries hold the objects, so their ids are not reused meanwhile).
_LAST_ARGUMENTS: dict[tuple[int, int], tuple] = {}


@lru_cache(maxsize=64)
def _fixed_arguments(chain: Chain, params: IKParameters) -> tuple:
    """The arguments of :func:`batch_first_pass` after the targets, for one chain and one set of parameters
    (both frozen: a single-target solve pays for them once, not per call).  The arrays are read only."""
    layout = Layout(chain.n_ujoints)
    length = params.curve_length_m or default_curve_length(chain, params)
    own = np.array([*params.start_direction, params.roll_rad, length, params.end_tangent_weight], dtype=float)
    start = np.zeros(3) if params.coefficients_guess is None else np.asarray(params.coefficients_guess, float)
    psi, rho0 = params.psi_values(layout.n_groups), params.rho_values(layout.n_groups)
    for array in (own, start, psi, rho0):
        array.flags.writeable = False
    return (
        own, np.nan if params.curve_length_m is None else float(params.curve_length_m), start,
        chain.link_length_m, chain.joint_limit_rad, layout.top, layout.n_groups, psi, rho0,
        float(params.rho_target), bool(params.rho_adjust), RHO_MIN, RHO_MAX, chain.dh_alpha_rad, chain.dh_a_m,
        bb.COARSE_MODES, bb.FINE_MODES, bb.interval_rule(curve_samples(chain)), POSITION_TOL_M, DIRECTION_TOL_RAD,
    )
