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
    gc.freeze()
    try:
        count = gc.get_freeze_count()
        with frozen_heap():
            assert gc.get_freeze_count() == count
        assert gc.get_freeze_count() == count  # not handed back by the block
    finally:
        gc.unfreeze()
