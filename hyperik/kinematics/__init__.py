"""The arm and its inverse kinematics: the PY-YP chain, the modified modal method and its answers.  The
public API below is imported from its module when first used, so one module does not load the rest."""

from __future__ import annotations

from hyperik.lazy import lazy_names

_MODULES = {
    "chain": "Chain ChainPose forward_kinematics",
    "layout": "Layout",
    "outcome": "Outcome",
    "parameters": "RHO_MIN RHO_MAX Target BackboneSetting IKParameters default_curve_length",
    "result": "IKResult Failure SolvedParameters verify pose_errors",
    "solver": "solve solve_with warm_parameters candidate_parameters",
    "batch": "solve_batch BatchResult",
}
__getattr__, __all__ = lazy_names(__name__, _MODULES)
