"""The objects alive before a piece of work (the report's), kept out of the garbage collector's passes.

A plan's process holds about 230,000 objects by the time its report is drawn, and every full pass of the
cyclic collector walked them all (0.15-0.4 s of CPU for the truss report's time plots).  Freezing before a
fork also keeps the child from copying the parent's memory pages only to look at their objects.
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator


@contextlib.contextmanager
def frozen_heap() -> Iterator[None]:
    """Within the block, the garbage collector passes over the objects alive at its start (unless the heap
    is frozen already, by the program around)."""
    if gc.get_freeze_count():
        yield
        return
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()
