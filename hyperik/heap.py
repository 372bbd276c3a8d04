"""The objects alive before a piece of work, kept out of the garbage collector's passes meanwhile: the report's.

A plan's process holds about 230,000 objects (numba, scipy, trimesh, matplotlib) by the time its report is
drawn, and matplotlib makes and drops many more: every full pass of Python's cyclic collector walked all of
them, which cost the truss report's four time plots 0.15-0.4 s of CPU (of 0.6-0.9 s).  :func:`frozen_heap` moves the
objects alive at its start into the collector's permanent generation (``gc.freeze``), so its passes walk only
what the report makes, and hands them back at its end (``gc.unfreeze``).  Freezing before a fork is also what
Python's documentation advises: the child then does not touch, and so copy, the parent's memory pages only to
look at their objects.  Where the heap is frozen already (by the program around), it is left as it is.
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator


@contextlib.contextmanager
def frozen_heap() -> Iterator[None]:
    """Within the block, the garbage collector passes over the objects alive at its start."""
    if gc.get_freeze_count():
        yield
        return
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()
