"""The one place hyperik imports numba: its compiled hot loops are decorated with :func:`njit` from here.

Compiled functions are cached on disk (``cache=True``: in the package's ``__pycache__``, or numba's user cache
where that is read-only), so only the first run on a machine pays the compilation; a later process loads the
machine code.  Nothing is compiled at import: a function compiles (or loads) on its first call.
"""

from __future__ import annotations

import numba


def njit(func):
    """``numba.njit`` with hyperik's settings: cached, no fast-math (results stay IEEE-exact), GIL released."""
    return numba.njit(cache=True, nogil=True, fastmath=False)(func)
