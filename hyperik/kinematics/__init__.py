"""The arm and its inverse kinematics: the PY-YP chain, the modified modal method and its answers.

The names below are the IK's public API; each is imported from its module when first used, so that importing
one module of the subpackage does not load the rest.
"""

from __future__ import annotations

import importlib

_API = {
    "Chain": "chain",
    "ChainPose": "chain",
    "forward_kinematics": "chain",
    "Layout": "layout",
    "Outcome": "outcome",
    "RHO_MIN": "parameters",
    "RHO_MAX": "parameters",
    "Target": "parameters",
    "BackboneSetting": "parameters",
    "IKParameters": "parameters",
    "default_curve_length": "parameters",
    "IKResult": "result",
    "Failure": "result",
    "SolvedParameters": "result",
    "verify": "result",
    "pose_errors": "result",
    "solve": "solver",
    "solve_with": "solver",
    "warm_parameters": "solver",
    "candidate_parameters": "solver",
    "solve_batch": "batch",
    "BatchResult": "batch",
}

__all__ = list(_API)


def __getattr__(name: str):
    if name in _API:
        return getattr(importlib.import_module(f"{__name__}.{_API[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
