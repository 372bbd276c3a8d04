"""A solve built once for a chain and its parameters (:class:`IKProblem`), and the order of a target's
settings (:func:`order_of`)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from hyperik.kinematics.backbone import Rules, rules
from hyperik.kinematics.chain import Chain
from hyperik.kinematics.first_pass import Answers, Order, Setting, first_pass
from hyperik.kinematics.parameters import IKParameters, resolved_length

# The backbone is sampled with at least 256 intervals and 4 per link (a crossing never hides in one interval);
# 512 gave the same coverage, 8-10% slower.
CURVE_SAMPLES = 256
SAMPLES_PER_LINK = 4


@dataclass(frozen=True, eq=False)
class IKProblem:
    """``params`` on ``chain`` built for the kernels: the user's setting (its curve length resolved) and the
    quadratures, and the setting, chain and quadratures as plain tuples."""

    chain: Chain
    params: IKParameters
    setting: Setting
    rules: Rules
    plain_setting: tuple
    plain_arm: tuple
    plain_rules: tuple

    @property
    def row(self) -> np.ndarray:
        return self.setting.row

    @property
    def searches_length(self) -> bool:
        """Whether the curve length is searched: no equivalent links, the default length."""
        layout = self.chain.layout
        return self.setting.default_length and layout.n_groups == 0 and self.chain.n_ujoints >= 3


def build_problem(chain: Chain, params: IKParameters) -> IKProblem:
    """The problem of ``params`` on ``chain``, built once per (frozen) pair."""
    try:
        return _cached_problem(chain, params)
    except TypeError:  # parameters holding a list or an array, which cannot be hashed: built every time
        return _problem(chain, params)


@lru_cache(maxsize=256)
def _cached_problem(chain: Chain, params: IKParameters) -> IKProblem:
    return _problem(chain, params)


def _problem(chain: Chain, params: IKParameters) -> IKProblem:
    shape = params.arm_shape(chain.layout.n_groups)
    own_length = params.backbone.curve_length_m
    row = params.backbone.row(resolved_length(chain, params))
    guess = params.coefficients_guess
    start = np.zeros(3) if guess is None else np.asarray(guess, dtype=float)  # (a = 0: the straight curve)
    setting = Setting(row, start, shape, own_length is None, np.nan if own_length is None else float(own_length))
    samples = max(CURVE_SAMPLES, SAMPLES_PER_LINK * chain.n_ujoints)
    return IKProblem(chain, params, setting, rules(samples), _plain(setting), _plain_arm(chain), _plain_rules(samples))


@lru_cache(maxsize=16)
def _plain_arm(chain: Chain) -> tuple:
    return _plain(chain.spec)


@lru_cache(maxsize=16)
def _plain_rules(samples: int) -> tuple:
    return _plain(rules(samples))


def _knobs_but_backbone(params: IKParameters) -> tuple:
    return (params.psi_rad, params.rho_target, params.rho, params.rho_adjust, params.root, params.coefficients_guess)


def order_of(first: IKProblem, own: IKProblem, search: bool) -> Order:
    """The order of a target's settings: ``first`` (a warm start, or ``own``), then with ``search`` the own
    where the first is another, and the candidates."""
    if first is own:
        return Order(own.setting, own.setting, search, False, True)
    same_knobs = _knobs_but_backbone(first.params) == _knobs_but_backbone(own.params)
    covered = same_knobs and np.array_equal(first.row, own.row)
    return Order(first.setting, own.setting, search, not covered, same_knobs)


def first_pass_of(
    p_tips: np.ndarray, k_tips: np.ndarray, q_reference: np.ndarray | None, first: IKProblem, own: IKProblem,
    search: bool,
) -> Answers:
    """The compiled first pass of targets ``p_tips``, unit ``k_tips`` (K, 3) with the joint reference
    ``q_reference`` (n,) or none, the settings in the order of :func:`order_of`."""
    p_tips, k_tips = np.ascontiguousarray(p_tips, dtype=float), np.ascontiguousarray(k_tips, dtype=float)
    count = p_tips.shape[0]
    if q_reference is None:
        refs = (np.zeros((count, own.chain.dof)), False)
    else:
        refs = (np.tile(np.ascontiguousarray(q_reference, dtype=float), (count, 1)), True)
    order = order_of(first, own, search)
    plain_order = (first.plain_setting, own.plain_setting, search, order.own_again, order.skip_first)
    out = first_pass(p_tips, k_tips, refs, plain_order, own.plain_arm, own.plain_rules)
    return Answers(*out)


def _plain(value):
    return tuple(_plain(v) for v in value) if isinstance(value, tuple) else value
