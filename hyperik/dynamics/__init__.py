"""The free-floating servicer: the masses of the base and the arm, the base's reaction to the joint motion by
conservation of momentum, and the base's pose integrated along a joint path."""

from __future__ import annotations

from hyperik.lazy import lazy_names

_MODULES = {
    "mass": "MassModel cylinder_inertia",
    "momentum": "base_twist system_momentum",
    "base_motion": "path_motion straight_path PathMotion",
    "poses": "identity_pose pose_matrix attitude_angle_rad InertialTarget",
}
__getattr__, __all__ = lazy_names(__name__, _MODULES)
