"""The exception hierarchy of hyperik: one root, a few precise children."""

from __future__ import annotations


class HyperikError(Exception):
    """Root of every error hyperik raises on purpose."""


class InvalidInputError(HyperikError, ValueError):
    """A value given by the caller is malformed or out of its allowed range (the message names the field)."""


class SolverError(HyperikError):
    """A numerical backend failed in a way the caller cannot fix by changing input."""
