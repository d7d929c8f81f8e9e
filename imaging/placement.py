"""Where the pool's threads run: a helper thread of ``compiled.run_chunks`` that finds itself on the core
another thread of the same call is working on moves itself to one of the process's other cores, for as long
as it has chunks, and then takes back the cores it was allowed before.

Why: Linux may wake a thread on the core of the thread that woke it when no core is idle.  Beside a process
spinning on one of two cores, the pool's thread, woken by the calling thread, so came to share the calling
thread's core, and the spinner kept the other core to itself: the two threads of a frame got one core between
them, not one and a half.  Traced (each tile list's core, ten 2-thread frames of 200k triangles beside a
spinner), the two threads were on the same core for the whole frame in five of the ten; the OS's balancer left
them so (by count, two threads on one core and one on the other is as even as the other way round: our reading of
why, not measured).
Measured beside the spinner, a 2-thread frame's time over its quiet time, with and without the move in
alternating rounds in one process (24 Dec 2026, Zen 5): the jeep at 784x364 2.27 -> 1.35, at 1920x1080
1.91 -> 1.37, 200k triangles 1.60 -> 1.36, where a fair share of two cores between three threads gives 1.33
(``docs/raster-speed.md``, the fourteenth session, has the benchmark's busy table).  On a quiet machine the
threads wake on different cores and nothing moves (0 and 1 moves in those rounds' quiet frames).

Only the helpers move, never the calling thread (the caller's own thread, whose cores are the caller's
business), and only within the cores the helper was allowed (a process run with ``taskset`` keeps to them).
Where the OS offers no way to ask a thread's core (not Linux), ``core_spread`` is None and nothing moves.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable


@dataclass(frozen=True)
class CoreSpread:
    """The OS's calls for a thread's own core and cores: ``current_cpu()`` (the core it runs on now),
    ``get_affinity()`` and ``set_affinity(cores)`` (the cores it may run on)."""

    current_cpu: Callable[[], int]
    get_affinity: Callable[[], set]
    set_affinity: Callable[[set], None]

    def keep_apart(self, cores: dict, thread: int, may_move: bool, restore: set | None) -> set | None:
        """Record in ``cores`` (thread -> core of the chunk it is running) the core ``thread`` is on; if
        ``may_move``, it has not moved yet (``restore`` is None) and another thread of the call is on the same
        core, move it to the cores it may use that no other thread is on.  Returns the cores to give back
        when it has no more chunks (``restore`` as it was where it did not move)."""
        core = self.current_cpu()
        if may_move and restore is None:
            others = {other_core for other, other_core in cores.items() if other != thread}
            if core in others:
                allowed = self.get_affinity()
                elsewhere = allowed - others
                if elsewhere:
                    try:
                        self.set_affinity(elsewhere)
                    except OSError:  # the cores changed under us, or the OS refuses: stay
                        pass
                    else:
                        restore, core = allowed, self.current_cpu()
        cores[thread] = core
        return restore

    def give_back(self, restore: set) -> None:
        """The cores a moved thread was allowed before (``keep_apart``'s ``restore``)."""
        try:
            self.set_affinity(restore)
        except OSError:  # the OS refuses (a core gone offline, say): the thread keeps the cores it has
            pass


@lru_cache(maxsize=1)
def core_spread() -> CoreSpread | None:
    """Linux's calls (libc's ``sched_getcpu``, ``os.sched_getaffinity`` / ``os.sched_setaffinity`` of the
    calling thread), or None where there are none."""
    if not hasattr(os, "sched_setaffinity"):
        return None
    try:
        import ctypes

        sched_getcpu = ctypes.CDLL(None).sched_getcpu
    except (OSError, AttributeError):
        return None
    sched_getcpu.restype, sched_getcpu.argtypes = ctypes.c_int, []
    if sched_getcpu() < 0:
        return None
    return CoreSpread(sched_getcpu, lambda: os.sched_getaffinity(0), lambda cores: os.sched_setaffinity(0, cores))
