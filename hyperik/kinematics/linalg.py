"""Small dense linear algebra, compiled: the Newton steps' solves (3 x 3, 5 x 5), the cross product."""

from __future__ import annotations

import numpy as np

from hyperik.jit import njit


@njit
def solve_into(m: np.ndarray, x: np.ndarray) -> None:
    """Solve ``m x = b`` in place (m (k, k) overwritten, x (k,) b on entry), partial pivoting."""
    size = x.shape[0]
    for col in range(size):
        piv = col
        for row in range(col + 1, size):
            if abs(m[row, col]) > abs(m[piv, col]):
                piv = row
        if piv != col:
            for k in range(size):
                m[col, k], m[piv, k] = m[piv, k], m[col, k]
            x[col], x[piv] = x[piv], x[col]
        for row in range(col + 1, size):
            f = m[row, col] / m[col, col]
            for k in range(col, size):
                m[row, k] -= f * m[col, k]
            x[row] -= f * x[col]
    for row in range(size - 1, -1, -1):
        acc = x[row]
        for k in range(row + 1, size):
            acc -= m[row, k] * x[k]
        x[row] = acc / m[row, row]


def solve(m: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x (k,) with ``m x = b`` for m (k, k), on copies."""
    x = np.array(b, dtype=float)
    solve_into(np.array(m, dtype=float), x)
    return x


@njit
def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b (3,) in numpy's order (numba's ``np.cross`` compiles its error formatting into every caller)."""
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out
