"""frozen_heap: the objects alive before the block are left out of the collector's passes, and handed back."""

import gc
import weakref

from hyperik.heap import frozen_heap


class Node:
    def __init__(self) -> None:
        self.other = self  # a reference cycle: only the cyclic collector frees it


def test_the_objects_alive_before_are_frozen_within_and_handed_back_after():
    before = Node()
    assert gc.get_freeze_count() == 0
    with frozen_heap():
        assert gc.get_freeze_count() > 0
        assert not any(o is before for o in gc.get_objects(2))  # in the permanent generation, not in a pass
    assert gc.get_freeze_count() == 0
    assert any(o is before for o in gc.get_objects())


def test_cycles_made_within_the_block_are_still_collected():
    with frozen_heap():
        made = Node()
        alive = weakref.ref(made)
        del made
        gc.collect()
        assert alive() is None


def test_a_heap_frozen_by_the_program_around_is_left_frozen():
    """The block neither freezes again nor hands back a heap the program froze itself.  (Told by objects, not by
    ``gc.get_freeze_count``: a frozen object that another thread frees meanwhile lowers the count.)"""
    frozen_before = Node()
    gc.freeze()
    try:
        made_after = Node()  # tracked, as the program around left it
        with frozen_heap():
            tracked = gc.get_objects()
            assert not any(o is frozen_before for o in tracked)  # still frozen
            assert any(o is made_after for o in tracked)  # not frozen again by the block
        tracked = gc.get_objects()
        assert not any(o is frozen_before for o in tracked)  # not handed back by the block
        assert any(o is made_after for o in tracked)
    finally:
        gc.unfreeze()
