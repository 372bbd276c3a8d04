"""The modules of hyperik 0.1's flat layout, which moved into subpackages in 0.2: an old name still imports,
as its new module (the same module object), with a :class:`DeprecationWarning` that names it."""

from __future__ import annotations

import importlib
import importlib.util
import sys
import warnings

MOVED = {
    "hyperik.chain": "hyperik.kinematics.chain",
    "hyperik.layout": "hyperik.kinematics.layout",
    "hyperik.request": "hyperik.kinematics.parameters",
    "hyperik.result": "hyperik.kinematics.result",
    "hyperik.backbone": "hyperik.kinematics.backbone",
    "hyperik.fitting": "hyperik.kinematics.crossing",
    "hyperik.odd_joints": "hyperik.kinematics.odd_joints",
    "hyperik.armangle": "hyperik.kinematics.arm_angles",
    "hyperik.joint_angles": "hyperik.kinematics.joint_angles",
    "hyperik.ik": "hyperik.kinematics",
    "hyperik.batch": "hyperik.kinematics.batch",
    "hyperik.urdf": "hyperik.kinematics.urdf",
    "hyperik.environment": "hyperik.clearance.environment",
    "hyperik.scene": "hyperik.clearance.scene",
    "hyperik.collision": "hyperik.clearance.collision",
    "hyperik.clearance_search": "hyperik.clearance",
    "hyperik.plan": "hyperik.planning.plan",
    "hyperik.plan_output": "hyperik.planning.output",
    "hyperik.timing": "hyperik.planning.timing",
    "hyperik.path_geometry": "hyperik.planning.path_geometry",
    "hyperik.trajectory_export": "hyperik.planning.trajectory_export",
    "hyperik.targets_csv": "hyperik.cli.targets_csv",
}


class MovedModuleFinder:
    """Finds the old module names of :data:`MOVED` and loads each as its new module itself, with a warning
    (an import finder and loader; importlib.abc is left out, whose import costs a command's start-up 20 ms)."""

    def find_spec(self, fullname, path=None, target=None):
        new = MOVED.get(fullname)
        if new is None:
            return None
        warnings.warn(
            f"{fullname} moved to {new}; the old name will be removed in the next version",
            DeprecationWarning,
            stacklevel=2,
        )
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec):
        module = importlib.import_module(MOVED[spec.name])
        spec.loader_state = module.__spec__
        return module

    def exec_module(self, module) -> None:
        # the import system has just given the module the old name's spec: it keeps its own
        module.__spec__ = module.__spec__.loader_state


def install() -> None:
    if not any(isinstance(f, MovedModuleFinder) for f in sys.meta_path):
        sys.meta_path.append(MovedModuleFinder())
