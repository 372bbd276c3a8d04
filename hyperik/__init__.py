"""hyperik: mission planning for hyper-redundant manipulators with the modified modal method."""

__version__ = "0.1.0"
