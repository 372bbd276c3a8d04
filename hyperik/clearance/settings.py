"""How the clearance search searches one node (:class:`SearchSettings`), and its settings from a mission."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hyperik.errors import InvalidInputError

VARIABLES = ("psi", "rho")
METHODS = ("differential_evolution",)
POLISHES = ("compass", "nelder-mead", "none")


@dataclass(frozen=True)
class SearchSettings:
    """How :func:`solve_node` searches one node.

    - ``variables``: a non-empty subset of ``("psi", "rho")``: the arm angles psi_1..psi_G, and the equivalent
      links rho_2..rho_G (in L, in [sqrt 2, 2], rho_1 following from the fit).
    - ``method``: the global stage, ``differential_evolution``; ``polish``: ``compass``, ``nelder-mead`` or
      ``none``, run on the best trial with ``polish_fraction`` of the budget.
    - ``seed``: same seed, same answer; ``max_evaluations``: trials per node, all backbones and the polish
      together; ``popsize``: population per variable; ``max_backbones``: backbones searched at most.
    - ``joint_step_weight_m_per_rad``: metres of clearance one radian of joint step (Euclidean norm) is worth.
    - ``margin_m``: the clearance that counts as clear (it ends the search over backbones; below it clearance
      weighs ``1 + deficit_weight``); ``clearance_cap_m``: clearance beyond it is not sought.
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
