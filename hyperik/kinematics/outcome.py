"""What an attempt at a target came to, for the compiled kernels and the results alike: the values order the
outcomes by how far an attempt got, so the most informative of several failures has the highest."""

from __future__ import annotations

import enum


class Outcome(enum.IntEnum):
    BLOCKED = -1  # the tool's pose itself is not clear: the tip, or the last link it fixes, meets an obstacle
    OUT_OF_REACH = 0  # the tip, or the last U-joint released to T - L k, lies beyond what the links reach
    BACKBONE = 1  # no backbone curve: too short for the target, or no mode coefficients reach it
    FIT = 2  # the backbone runs out before a joint is fitted on it
    RHO = 3  # the equivalent link left over, rho_1, lies outside [sqrt 2, 2] L
    JOINT_LIMIT = 4  # a joint angle lies beyond its limit
    VERIFY = 5  # forward kinematics of the answer misses the target (a bug, never a tolerance)
    SOLVED = 6

    @property
    def label(self) -> str:
        """The outcome in words, as reasons and output files give it ("joint limit")."""
        return "verification" if self is Outcome.VERIFY else self.name.lower().replace("_", " ")

    @property
    def rank(self) -> int:
        return int(self)
