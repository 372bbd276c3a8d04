"""hyperik: mission planning for hyper-redundant manipulators with the modified modal method.

The subpackages, from the bottom up: :mod:`hyperik.kinematics` (the arm and its inverse kinematics),
:mod:`hyperik.clearance` (the environment, the collision model and the clearance search), :mod:`hyperik.mission`
(mission files), :mod:`hyperik.planning` (a mission's plan, its timing and its files), :mod:`hyperik.report`,
:mod:`hyperik.sweep` and :mod:`hyperik.cli`.  See ARCHITECTURE.md.
"""

from hyperik import _moved

__version__ = "0.2.0"

_moved.install()
