"""imaging.frame_room: numba's compiles run inside one roomy frame of the interpreter's stack."""
from __future__ import annotations

import sys

import numba
import numpy as np
import pytest
from numba.extending import overload

from imaging.frame_room import COMPILE_ROOM, COMPILE_ROOM_SLOTS, FrameRoom


def _rooms_on_the_stack(room: FrameRoom) -> int:
    """How many of ``room``'s frames the calling thread's stack holds."""
    frame, count = sys._getframe(1), 0
    while frame is not None:
        count += frame.f_code is room._roomy_call.__code__
        frame = frame.f_back
    return count


def test_the_rooms_frame_asks_for_its_slots_of_stack():
    assert COMPILE_ROOM._roomy_call.__code__.co_stacksize >= COMPILE_ROOM_SLOTS
    assert FrameRoom(100)._roomy_call.__code__.co_stacksize >= 100


def test_a_call_in_the_room_gets_its_arguments_and_gives_its_result_and_its_errors():
    room = FrameRoom(1024)
    assert room.call(lambda a, b: (a, b, _rooms_on_the_stack(room)), 1, "b") == (1, "b", 1)
    with pytest.raises(KeyError, match="missing"):
        room.call(lambda: {}["missing"])
    assert room.depth == 0


def test_a_call_made_inside_the_room_stays_in_the_same_room():
    room = FrameRoom(1024)

    def outer():
        return room.call(lambda: _rooms_on_the_stack(room)), _rooms_on_the_stack(room)

    assert room.call(outer) == (1, 1)


def _seen_during_typing():
    """Stands in for a function whose numba implementation is chosen by Python code (an overload)."""


ROOMS_SEEN = []


@overload(_seen_during_typing)
def _typing_of_seen_during_typing():
    ROOMS_SEEN.append(_rooms_on_the_stack(COMPILE_ROOM))
    return lambda: 1


def _uncached(kind, options, compiler):
    """A dispatcher of our ``kind`` that is not cached on disk (so that every run compiles, and types, again)."""
    return lambda function: kind(py_func=function, locals={}, targetoptions=dict(nopython=True, **options),
                                 pipeline_class=compiler)


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with NUMBA_DISABLE_JIT=1 nothing is compiled")
def test_our_kernels_compile_inside_the_room_once_a_compile_nested_or_not():
    """An entry's compile types its call of a function it calls (which compiles that one, nested): both happen
    with exactly one room on the stack."""
    from imaging.compiled import ENTRY_OPTIONS, INNER_OPTIONS, CachedDispatcher, InnerDispatcher
    from imaging.final_module import EntryCompiler, InnerCompiler

    @_uncached(InnerDispatcher, INNER_OPTIONS, InnerCompiler)
    def callee(values):
        return values[0] + _seen_during_typing()

    @_uncached(CachedDispatcher, ENTRY_OPTIONS, EntryCompiler)
    def caller(values):
        return callee(values) + _seen_during_typing()

    ROOMS_SEEN.clear()
    assert caller(np.ones(2)) == 3.0
    assert len(ROOMS_SEEN) >= 2 and set(ROOMS_SEEN) == {1}
    assert COMPILE_ROOM.depth == 0
