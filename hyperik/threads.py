"""One BLAS and OpenMP thread for hyperik's processes unless the user chose otherwise: its matrices are small,
while OpenBLAS's idle threads spin (5-7% of the CPU of a plan's transfers on 2 cores).  The variables take
effect only before numpy loads its BLAS: the command line sets them first, the sweep's workers inherit them."""

from __future__ import annotations

import os

BLAS_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def one_blas_thread() -> list[str]:
    """Set each of :data:`BLAS_THREAD_VARIABLES` that is not set to 1; return the names set."""
    unset = [v for v in BLAS_THREAD_VARIABLES if v not in os.environ]
    for v in unset:
        os.environ[v] = "1"
    return unset
