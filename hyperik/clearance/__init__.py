"""What surrounds the arm and how far the arm keeps from it: environment specifications, the scene built from
them, the signed clearance of the collision model, and the search of the method's free parameters for
clearance.  Names are imported from their modules when first used."""

from __future__ import annotations

import importlib

_API = {
    "EnvironmentSpec": "environment",
    "CollisionScene": "collision",
    "SearchSettings": "settings",
    "NodeSolution": "node",
    "solve_node": "node",
    "BackboneTrials": "trials",
    "node_objective": "trials",
    "PENALTY_M": "trials",
    "slack_backbones": "backbones",
}

__all__ = list(_API)


def __getattr__(name: str):
    if name in _API:
        return getattr(importlib.import_module(f"{__name__}.{_API[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
