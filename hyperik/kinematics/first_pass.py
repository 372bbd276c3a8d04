"""The search over backbone settings, compiled: every target's settings tried in one call, in a fixed order.

For each target: the reach check, the first setting (a warm start, else the user's own), then with the search
the user's own and the candidates of :func:`candidate_table`, each one attempt on its first start's root,
until one solves it; else the polish from the candidate nearest a modal answer.  An unsolved target's answer
is the latest stage any setting reached (the first of those).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hyperik.jit import njit
from hyperik.kinematics.arm_angles import group_parameters
from hyperik.kinematics.attempt import Attempt, attempt, reach
from hyperik.kinematics.backbone import Quadrature, Rules
from hyperik.kinematics.chain import ArmSpec, chain_frames
from hyperik.kinematics.joint_angles import JointReference
from hyperik.kinematics.outcome import Outcome
from hyperik.kinematics.parameters import RHO_MAX, RHO_MIN, ROW_SIZE, ArmShape
from hyperik.kinematics.polish import polish

MODAL, POLISHED = 0, 1  # how an answer was found (Answers.method)

# (start direction, roll in deg) in the order the search turns them: the user's direction (0) and two tilted
# from +X0 towards the target (1: 40 deg, 2: 65 deg), rolled; measured on 300 targets: most fruitful first.
FRAME_ORDER = np.array(
    [(0, 0), (1, 0), (0, 90), (1, 90), (2, 0), (0, 180), (0, -90), (1, 180), (1, -90), (2, 90), (2, 180), (2, -90)]
)
FRAME_INDEX = FRAME_ORDER[:, 0].copy()
FRAME_ROLL_RAD = np.radians(FRAME_ORDER[:, 1].astype(float))
TILT_RAD = np.radians(np.array([40.0, 65.0]))
LENGTH_OFFSETS = np.array([0.0, 0.6, 1.2, 1.8, -0.6, -1.2])  # in L from the default: longer ones solve more


class Setting(NamedTuple):
    """One setting for the kernels: the backbone ``row`` (6,), the first Newton ``start`` (3,), the arm knobs,
    whether the curve length is the default, and the explicit one (m, NaN for the default)."""

    row: np.ndarray
    start: np.ndarray
    shape: ArmShape
    default_length: bool
    own_length_m: float


class Order(NamedTuple):
    """A target's settings: ``first``, then where ``search`` ``own`` again if ``own_again`` and the candidates
    turned from it, without the own row and, where ``skip_first`` (the same arm knobs), the first's."""

    first: Setting
    own: Setting
    search: bool
    own_again: bool
    skip_first: bool


# The columns of a first pass's answers, packed (a compiled call returns each array at a cost).
OUTCOME, DETAIL, METHOD, TRIED = range(4)
VALUE, DELTA, LENGTH, ROW, COEFFICIENTS, CHECK, NUMBERS = 0, 1, 2, 3, 9, 14, 17


class Answers:
    """The first pass of K targets from its packed arrays: ``outcome`` (K,) SOLVED or the most informative
    failure (``detail``, ``value`` as an attempt's), ``method``, the answer's backbone ``row`` (K, 6), the
    settings ``tried`` (the polish one), then NaN where unsolved ``q`` (K, n), ``points`` (K, M+1, 3),
    ``delta``, ``coefficients`` (K, 5), ``curve_length_m``, ``check`` (K, 3), ``psi`` and ``rho`` (K, G+1)."""

    __slots__ = ("codes", "groups", "numbers", "points", "q")

    def __init__(self, codes: np.ndarray, numbers: np.ndarray, q: np.ndarray, points: np.ndarray, groups: np.ndarray):
        self.codes, self.numbers, self.q, self.points, self.groups = codes, numbers, q, points, groups

    outcome = property(lambda self: self.codes[:, OUTCOME])
    detail = property(lambda self: self.codes[:, DETAIL])
    method = property(lambda self: self.codes[:, METHOD])
    tried = property(lambda self: self.codes[:, TRIED])
    value = property(lambda self: self.numbers[:, VALUE])
    delta = property(lambda self: self.numbers[:, DELTA])
    curve_length_m = property(lambda self: self.numbers[:, LENGTH])
    row = property(lambda self: self.numbers[:, ROW:COEFFICIENTS])
    coefficients = property(lambda self: self.numbers[:, COEFFICIENTS:CHECK])
    check = property(lambda self: self.numbers[:, CHECK:NUMBERS])
    psi = property(lambda self: self.groups[:, 0])
    rho = property(lambda self: self.groups[:, 1])


@njit
def candidate_table(p_tip: np.ndarray, own: Setting, link_length_m: float) -> np.ndarray:
    """The rows (S, 6) the search turns after the user's ``own``: lengths offset from its row's, directions
    tilted towards the target, frames rolled, the user's own row left out."""
    dist = np.sqrt(p_tip[0] ** 2 + p_tip[1] ** 2 + p_tip[2] ** 2)
    roll_rad, default_length_m, end_tangent_weight = own.row[3], own.row[4], own.row[5]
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
    dirs[0] = own.row[0:3]
    n_dir = 1
    perp = np.array([0.0, p_tip[1], p_tip[2]])  # the target's part perpendicular to +X0
    norm = np.sqrt(perp[1] ** 2 + perp[2] ** 2)
    if norm > 1e-9:
        perp /= norm
        for a in TILT_RAD:
            t = np.array([np.cos(a), 0.0, 0.0]) + np.sin(a) * perp
            dirs[n_dir] = t / np.sqrt(t[0] ** 2 + t[1] ** 2 + t[2] ** 2)
            n_dir += 1
    out = np.empty((n_w * FRAME_INDEX.shape[0] * n_len, ROW_SIZE))
    n = 0
    for iw in range(n_w):
        for f in range(FRAME_INDEX.shape[0]):
            if FRAME_INDEX[f] >= n_dir:
                continue
            d = dirs[FRAME_INDEX[f]]
            roll = roll_rad + FRAME_ROLL_RAD[f]
            for il in range(n_len):
                mine = (
                    FRAME_INDEX[f] == 0 and roll == roll_rad and lengths[il] == own.own_length_m
                    and weights[iw] == end_tangent_weight
                )
                if mine:
                    continue
                out[n, 0:3] = d
                out[n, 3], out[n, 4], out[n, 5] = roll, lengths[il], weights[iw]
                n += 1
    return out[:n]


@njit(inline="always")  # (its one caller is targets_pass)
def settings_of(p_tip: np.ndarray, order: Order, link_length_m: float) -> tuple[np.ndarray, int]:
    """The rows (S, 6) a target is tried with (:class:`Order`), and how many are the first setting's (1)."""
    if not order.search:
        return order.first.row.reshape(1, ROW_SIZE).copy(), 1
    table = candidate_table(p_tip, order.own, link_length_m)
    rows = np.empty((table.shape[0] + 2, ROW_SIZE))
    rows[0] = order.first.row
    n = 1
    if order.own_again:
        rows[n] = order.own.row
        n += 1
    for i in range(table.shape[0]):
        first = order.skip_first and np.array_equal(table[i], order.first.row)
        if np.array_equal(table[i], order.own.row) or first:
            continue
        rows[n] = table[i]
        n += 1
    return rows[:n], 1


@njit
def polish_miss(a: Attempt, limit_rad: float) -> float:
    """How far an attempt is from a modal answer, for the polish's start: its worst joint beyond the limit
    (rad), or 2 pi plus rho_1's miss of [sqrt 2, 2] (L); +inf for the rest."""
    if a.outcome == Outcome.JOINT_LIMIT:
        return a.check[2] - limit_rad
    if a.outcome == Outcome.RHO:
        return 2 * np.pi + max(RHO_MIN - a.value, 0.0) + max(a.value - RHO_MAX, 0.0)
    return np.inf


@njit
def _record(codes: np.ndarray, numbers: np.ndarray, t: int, a: Attempt, row: np.ndarray) -> None:
    codes[t, OUTCOME], codes[t, DETAIL], numbers[t, VALUE] = a.outcome, a.detail, a.value
    numbers[t, ROW:COEFFICIENTS] = row


@njit
def _answer(out: tuple, t: int, a: Attempt, psi: np.ndarray, top: int, link_length_m: float) -> None:
    _, numbers, q, points, groups = out
    q[t] = a.q
    points[t] = a.points
    numbers[t, DELTA], numbers[t, LENGTH] = a.delta, a.curve_length_m
    numbers[t, COEFFICIENTS:CHECK] = a.coefficients
    numbers[t, CHECK:NUMBERS] = a.check
    groups[t, 0], groups[t, 1] = group_parameters(a.points, psi, top, link_length_m)


@njit
def first_pass(p_tips: np.ndarray, k_tips: np.ndarray, refs: tuple, order: tuple, arm: tuple, rules: tuple) -> tuple:
    """:func:`targets_pass` with its named tuples passed as plain ones: a third of the dispatcher's time."""
    first = Setting(order[0][0], order[0][1], ArmShape(*order[0][2]), order[0][3], order[0][4])
    own = Setting(order[1][0], order[1][1], ArmShape(*order[1][2]), order[1][3], order[1][4])
    return targets_pass(
        p_tips, k_tips, JointReference(*refs), Order(first, own, order[2], order[3], order[4]), ArmSpec(*arm),
        Rules(Quadrature(*rules[0]), Quadrature(*rules[1]), Quadrature(*rules[2])),
    )


@njit(inline="always")  # (inlined into its one caller, first_pass: compiled once)
def targets_pass(
    p_tips: np.ndarray, k_tips: np.ndarray, refs: JointReference, order: Order, arm: ArmSpec, rules: Rules
) -> tuple:
    """The first pass of targets ``p_tips``, unit ``k_tips`` (K, 3): the packed arrays of :class:`Answers`."""
    n_targets = p_tips.shape[0]
    n = arm.alpha.shape[0]
    m = n // 2
    codes = np.zeros((n_targets, 4), dtype=np.int64)
    codes[:, OUTCOME] = Outcome.OUT_OF_REACH
    numbers = np.full((n_targets, NUMBERS), np.nan)
    out = (codes, numbers, np.full((n_targets, n), np.nan), np.full((n_targets, m + 1, 3), np.nan),
           np.full((n_targets, 2, arm.n_groups + 1), np.nan))
    for t in range(n_targets):
        p, k = p_tips[t], k_tips[t]
        ref = JointReference(refs.q[t], refs.given)
        where, dist = reach(p, k, m, arm.link_length_m)
        if where != 0:
            codes[t, DETAIL], numbers[t, VALUE], codes[t, TRIED] = where, dist, 1
            continue
        rows, n_first = settings_of(p, order, arm.link_length_m)
        best_rank = -1
        closest, closest_miss = -1, np.inf
        closest_attempt = Attempt(Outcome.JOINT_LIMIT, 0, 0.0, np.zeros(2 * m), np.zeros((m + 1, 3)), 0.0, np.zeros(5), 0.0, np.zeros(3))
        for i in range(rows.shape[0]):
            s = order.first if i < n_first else order.own
            a = attempt(rows[i], s.start, arm, rules, s.shape, ref, (p, k))
            codes[t, TRIED] = i + 1
            if a.outcome == Outcome.SOLVED:
                _record(codes, numbers, t, a, rows[i])
                _answer(out, t, a, s.shape.psi, arm.top, arm.link_length_m)
                break
            rank = a.outcome + 0  # (an int: numba does not convert an IntEnum by int())
            if rank > best_rank:
                best_rank = rank
                _record(codes, numbers, t, a, rows[i])
            miss = polish_miss(a, arm.limit_rad)
            if miss < closest_miss:
                closest, closest_miss, closest_attempt = i, miss, a
        if codes[t, OUTCOME] == Outcome.SOLVED or closest < 0 or not order.search:
            continue
        ok, q, check = polish(closest_attempt.q, arm, p, k)
        codes[t, TRIED] += 1
        if ok:
            c = closest_attempt
            pts = chain_frames(q.reshape(1, -1), arm.alpha, arm.a)[0, 0::2, :3, 3].copy()
            polished = Attempt(Outcome.SOLVED, 0, np.nan, q, pts, c.delta, c.coefficients, c.curve_length_m, check)
            _record(codes, numbers, t, polished, rows[closest])
            _answer(out, t, polished, np.full(arm.n_groups, np.nan), arm.top, arm.link_length_m)
            codes[t, METHOD] = POLISHED
    return out
