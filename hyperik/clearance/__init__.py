"""What surrounds the arm and how far the arm keeps from it: environment specifications, the scene built from
them, the signed clearance of the collision model, and the search of the method's free parameters for
clearance.  Names are imported from their modules when first used."""

from __future__ import annotations

from hyperik.lazy import lazy_names

_MODULES = {
    "environment": "EnvironmentSpec",
    "collision": "CollisionScene",
    "gradients": "ClearanceTerms clearance_terms",
    "refine": "RefineSettings Refinement",  # (its function refine: the name of the module itself)
    "settings": "SearchSettings",
    "node": "NodeSolution solve_node",
    "trials": "BackboneTrials node_objective PENALTY_M",
    "backbones": "slack_backbones",
}
__getattr__, __all__ = lazy_names(__name__, _MODULES)
