"""hyperik: mission planning for hyper-redundant manipulators with the modified modal method (the
subpackages: see ARCHITECTURE.md)."""

from hyperik import _moved

__version__ = "0.2.0"

_moved.install()
