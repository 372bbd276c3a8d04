"""Which universal joint plays which role in the modified modal method, for any M = n/2.

Positions are numbered 0..M: position j < M is U_{j+1}, position M is the end point T.
- position M-1 (U_M) is released from the backbone: U_M = T - L k (paper eq. 5);
- position M-2 is fitted to the backbone one link from U_M (one-link fitting, eqs. 6-7); where M is odd the
  leftover single U-joint is a group of its own, and position M-3 is fitted one link below it the same way;
- the even positions 0, 2, ..., top are the odd-numbered joints U1, U3, ... on the backbone, consecutive ones
  an equivalent link rho apart (eqs. 12-13); position 0 is U1 at the base origin;
- the odd positions 1, 3, ..., top-1 are the even-numbered joints U2, U4, ..., placed by arm angles psi.

G = top / 2 is the number of equivalent links and of arm angles: rho_1 = |U1 U3| is what the fitting leaves
over, rho_2..rho_G are set (and shifted together by the rho adjustment).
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
        """G: the number of equivalent links rho_1..rho_G, and of arm angles psi_1..psi_G."""
        return self.top // 2

    @property
    def tail_links(self) -> int:
        """Links from position ``top`` to T along the chain."""
        return self.n_ujoints - self.top
