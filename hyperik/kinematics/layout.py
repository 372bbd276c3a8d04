"""Which universal joint plays which role in the modified modal method, for any M = n/2.

Position j < M is U_{j+1}, M the end point T.  U_M (M-1) is released, U_M = T - L k (eq. 5); M-2 (and M-3
where M is odd) is fitted one link below (eqs. 6-7); the even positions 0, 2, ..., top are U1, U3, ... on the
backbone, an equivalent link rho apart (eqs. 12-13); the odd ones below top are placed by arm angles psi.
rho_1 = |U1 U3| is what the fitting leaves over, rho_2..rho_G are set.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Layout:
    n_ujoints: int

    @property
    def top(self) -> int:
        """The highest backbone-fitted position reached by equivalent links."""
        m = self.n_ujoints
        return max(m - 2 if m % 2 == 0 else m - 3, 0)

    @property
    def n_groups(self) -> int:
        """G: the number of equivalent links rho_1..rho_G and of arm angles psi_1..psi_G."""
        return self.top // 2

    @property
    def tail_links(self) -> int:
        """Links from position ``top`` to T along the chain."""
        return self.n_ujoints - self.top
