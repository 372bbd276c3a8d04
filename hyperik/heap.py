"""The objects alive before a piece of work (the report's), kept out of the garbage collector's passes: a
plan's 230,000 objects cost each full pass 0.15-0.4 s of CPU in the truss report's time plots, and freezing
before a fork keeps the child from copying memory pages only to look at their objects."""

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
