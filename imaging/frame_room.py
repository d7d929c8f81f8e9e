"""Room on the interpreter's frame stack for a compile, so that numba's compiles do not map and unmap it.

Python (3.11 and later) keeps the frames of the functions running in a thread on a stack of chunks,
16 KB each: a call that does not fit in the current chunk maps a new one (``mmap``), and when the
function at the bottom of that chunk returns, the chunk is unmapped.  numba's compiler goes up and down
the same depths of its call stack thousands of times (type inference, lowering, nested compiles of the
functions a kernel calls), and where one of those depths falls at the end of a chunk, every call there
maps and unmaps one: in the jeep's cold first frame the command line's way, 13,188 maps and 11,083
unmaps of 16 KB in its two processes together (``strace -f``).  A call across a chunk's end costs ~11 us on
the 2-core machine, ~0.05 us elsewhere (a function called in a loop at each depth of a recursion in turn):
~0.07 s a process at that price, before the page faults of the new chunks (see "Measured" below).

``FrameRoom.call(function, *arguments)`` calls ``function`` through a function whose frame asks for a large
stack (``co_stacksize``: ``slots`` values, which the interpreter reserves and never writes), so that the chunk
mapped for it holds the compile's frames too: a 1 MiB chunk, of which the pages the frames touch are used.
Only the outermost compile of a thread goes through it (``depth``, under numba's compiler lock, which every
compile holds): a nested one is already inside the room.  ``COMPILE_ROOM`` is the one the dispatchers use
(``imaging.compiled.CachedDispatcher``).

Measured there: 13,188 maps of 16 KB in the two processes, 513 with the room; minor page faults 25,500 ->
19,300 in the command's process and 28,500 -> 22,100 in the helper; the two processes' CPU 0.82-1.07x (median
0.93x) and the frame's wall time 0.83-1.05x (median 0.92x), eight alternating pairs.
"""
from __future__ import annotations

import types
from dataclasses import dataclass, field

from numba.core.compiler_lock import global_compiler_lock

#: Stack values the room's frame asks for: 512 KB, so the interpreter maps a chunk of 1 MiB for it, and the
#: compile's frames (a few hundred deep, a few hundred bytes each) fit in the half it leaves.
COMPILE_ROOM_SLOTS = 65536


def _call(function, *arguments):
    return function(*arguments)


@dataclass
class FrameRoom:
    """Calls made through a frame with ``slots`` values of stack, once per thread's outermost call (see the module
    docstring)."""

    slots: int
    depth: int = 0
    _roomy_call: types.FunctionType = field(init=False, repr=False)

    def __post_init__(self):
        code = _call.__code__.replace(co_stacksize=max(_call.__code__.co_stacksize, self.slots))
        self._roomy_call = types.FunctionType(code, _call.__globals__, "roomy_call")

    def call(self, function, *arguments):
        """``function(*arguments)``, inside the room unless this thread is in it already."""
        with global_compiler_lock:
            if self.depth:
                return function(*arguments)
            self.depth += 1
            try:
                return self._roomy_call(function, *arguments)
            finally:
                self.depth -= 1


#: The room numba's compiles run in (``imaging.compiled.CachedDispatcher``).
COMPILE_ROOM = FrameRoom(COMPILE_ROOM_SLOTS)
