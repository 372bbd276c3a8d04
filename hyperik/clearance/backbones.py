"""Which backbones the clearance search searches at a node, in order: the previous node's, the slack ones, the
default arm's, then those of the other candidate settings; and the wide ones of a blocked node."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import replace
from functools import lru_cache
from itertools import chain as chain_settings
from itertools import islice

import numpy as np

from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.parameters import RHO_MIN, IKParameters, Target, resolved_length
from hyperik.kinematics.problem import build_problem
from hyperik.kinematics.roots import Backbone, build_backbones
from hyperik.kinematics.solver import candidate_parameters

# Backbones a little longer than the distance to the target (by these fractions of it, each with three
# end-tangent weights): nearly straight, they run along the start direction instead of bowing out sideways the
# way the default length does for a target much nearer than the arm's length.
SLACK_FRACTIONS = (0.01, 0.02, 0.04)
SLACK_WEIGHTS = (1.0, 0.5, 0.0)


def warm_backbones(
    chain: Chain, target: Target, base: IKParameters, warm: IKParameters | None, q_previous: np.ndarray | None
) -> list[IKParameters]:
    """The backbone settings of the previous node's parameters ``warm`` to search first (``base`` on its
    backbone and first Newton start): its own; where that was a slack backbone (at most ``1 +
    max(SLACK_FRACTIONS)`` times the previous arm's distance to its tip), first the same with its length
    following the distance to this target, so that it stays as nearly straight."""
    if warm is None:
        return []
    knobs = replace(base, backbone=warm.backbone, root=None, coefficients_guess=warm.coefficients_guess)
    if warm.backbone.curve_length_m is None or q_previous is None:
        return [knobs]
    d_previous = float(np.linalg.norm(forward_kinematics(chain, q_previous).p_base_tip))
    d = float(np.linalg.norm(target.p_base_tip))
    slack = warm.backbone.curve_length_m / d_previous - 1.0 if d_previous > 0 else np.inf
    if slack > max(SLACK_FRACTIONS) + 1e-9 or abs(d / d_previous - 1.0) < 1e-9:
        return [knobs]
    following = replace(knobs.backbone, curve_length_m=d * (1.0 + max(slack, 0.0)))
    return [replace(knobs, backbone=following), knobs]


def slack_backbones(chain: Chain, target: Target, base: IKParameters) -> Iterator[IKParameters]:
    """Backbone settings along ``base``'s start direction a little longer than the distance to the target
    (``SLACK_FRACTIONS``, ``SLACK_WEIGHTS``, rolls 0, pi/2, pi, -pi/2), where that is shorter than the default
    length and long enough for the equivalent links at their shortest, sqrt 2 L each."""
    d = float(np.linalg.norm(target.p_base_tip))
    longest = resolved_length(chain, base)
    shortest = chain.link_length_m * RHO_MIN * chain.layout.n_groups
    own = base.backbone
    for fraction in SLACK_FRACTIONS:
        length = d * (1.0 + fraction)
        if not shortest <= length < longest:
            continue
        for w in SLACK_WEIGHTS:
            for roll in (0.0, 0.5 * np.pi, np.pi, -0.5 * np.pi):
                backbone = replace(own, curve_length_m=length, end_tangent_weight=w, roll_rad=own.roll_rad + roll)
                yield replace(base, backbone=backbone, root=None, coefficients_guess=None)


def node_backbones(
    chain: Chain, target: Target, base: IKParameters, first: list[IKParameters], max_settings: int
) -> Iterator[tuple[IKParameters, Backbone]]:
    """(knobs, backbone) pairs to search, each backbone once: the roots of the settings in ``first``, then of
    at most ``max_settings`` of :func:`hyperik.kinematics.solver.candidate_parameters`, taken in turns from
    each (start direction, roll) so that the first few differ in shape, not only in length."""
    seen: list[np.ndarray] = []
    # the candidates are listed only where the search gets past the first settings (it mostly stops before)
    later = islice(_in_turns(candidate_parameters(chain, target, base)), max_settings)
    for knobs in chain_settings(first, later):
        backbones, failure = built_backbones(chain, knobs, target)
        for backbone in backbones if failure is None else []:
            curve = backbone.p_base_curve
            if any(same_curve(curve, c) for c in seen):
                continue
            seen.append(curve)
            yield knobs, backbone


def built_backbones(
    chain: Chain, knobs: IKParameters, target: Target, first_only: bool = False
) -> tuple[list[Backbone], tuple | None]:
    """:func:`hyperik.kinematics.roots.build_backbones` of ``knobs`` on ``chain`` for ``target``, kept for the
    last few (a node searched again, or unblocked, builds the same)."""
    try:
        hash((chain, knobs))
    except TypeError:  # knobs holding a list or an array, which cannot be hashed: built every time
        return build_backbones(build_problem(chain, knobs), target, first_only)
    return _built(chain, knobs, _SameTarget(target), first_only)


class _SameTarget:
    """A target as a key: equal where its position and direction are equal to the bit."""

    __slots__ = ("_bits", "target")

    def __init__(self, target: Target) -> None:
        self.target = target
        self._bits = (target.p_base_tip.tobytes(), target.k_base_tip.tobytes())

    def __hash__(self) -> int:
        return hash(self._bits)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _SameTarget) and self._bits == other._bits


@lru_cache(maxsize=256)
def _built(chain: Chain, knobs: IKParameters, target: _SameTarget, first_only: bool) -> tuple:
    return build_backbones(build_problem(chain, knobs), target.target, first_only)


def _in_turns(candidates: Iterator[IKParameters]) -> Iterator[IKParameters]:
    """The candidates grouped by (start direction, roll), taken one from each group in turn."""
    groups: dict[tuple, list[IKParameters]] = {}
    for cand in candidates:
        groups.setdefault((cand.backbone.start_direction, round(cand.backbone.roll_rad, 9)), []).append(cand)
    for rank in range(max(map(len, groups.values()), default=0)):
        for group in groups.values():
            yield from group[rank : rank + 1]


# The wider exploration of a blocked node: start directions tilted from the user's by these angles (deg), at
# WIDE_AZIMUTHS azimuths round it, each rolled by WIDE_ROLLS_DEG: 96 settings over the hemisphere.
WIDE_TILTS_DEG = (30.0, 60.0, 85.0)
WIDE_AZIMUTHS = 8
WIDE_ROLLS_DEG = (0.0, 90.0, 180.0, -90.0)


def wide_settings(base: IKParameters) -> Iterator[IKParameters]:
    """Backbone settings with start directions over the hemisphere round ``base``'s and rolls from its own,
    every direction at one tilt before the next tilt, the rolls of a direction together."""
    own = base.backbone
    d0 = np.asarray(own.start_direction)
    helper = np.array([0.0, 0.0, 1.0]) if abs(d0[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(helper, d0)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d0, e1)
    for tilt in np.radians(WIDE_TILTS_DEG):
        for azimuth in 2.0 * np.pi * np.arange(WIDE_AZIMUTHS) / WIDE_AZIMUTHS:
            d = np.cos(tilt) * d0 + np.sin(tilt) * (np.cos(azimuth) * e1 + np.sin(azimuth) * e2)
            for roll in np.radians(WIDE_ROLLS_DEG):
                backbone = replace(own, start_direction=tuple(float(x) for x in d), roll_rad=own.roll_rad + roll)
                yield replace(base, backbone=backbone, root=None, coefficients_guess=None)


def wide_backbones(
    chain: Chain, target: Target, base: IKParameters, seen: list[np.ndarray]
) -> Iterator[tuple[IKParameters, Backbone]]:
    """(knobs, backbone) pairs of :func:`wide_settings`, each setting's first root, none whose curve is in
    ``seen`` (sampled curves (K+1, 3), extended with those yielded)."""
    for knobs in wide_settings(base):
        backbones, failure = built_backbones(chain, knobs, target, first_only=True)
        if failure is not None or not backbones:
            continue
        curve = backbones[0].p_base_curve
        if any(c.shape == curve.shape and same_curve(curve, c) for c in seen):  # (its middle sample first)
            continue
        seen.append(curve)
        yield knobs, backbones[0]


def same_curve(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two sampled curves (K+1, 3) are the same backbone: ``np.allclose(a, b, rtol=0, atol=1e-9)``,
    the middle sample compared first, as ``np.isclose`` would (it mostly settles it: every curve starts at the
    base)."""
    middle = a.shape[0] // 2
    for x, y in zip(a[middle].tolist(), b[middle].tolist()):
        if not ((abs(x - y) <= 1e-9 and math.isfinite(y)) or x == y):
            return False
    return bool(np.allclose(a, b, rtol=0.0, atol=1e-9))
