"""Worker processes that do not outlive the process that started them."""
from __future__ import annotations

import os

#: How often a worker process checks that the process that started it is still alive (seconds).
PARENT_CHECK_SECONDS = 0.25


def exit_with_parent(parent_pid: int) -> None:
    """Worker initializer: a daemon thread that ends this process soon after ``parent_pid`` dies.

    When ``tweenlab render`` is killed (SIGKILL: no cleanup runs), its pool's workers would otherwise
    render their queued frames and then sit idle for minutes holding the terminal's pipes.  The
    thread polls ``os.getppid()`` (the parent's death re-parents us) every ``PARENT_CHECK_SECONDS``;
    it runs between the numba kernels, which are short (one frame's passes), and calls ``os._exit``:
    a frame being written is a temporary file the next ``--resume`` removes.
    NB: Linux's ``prctl(PR_SET_PDEATHSIG)`` would be immediate, but it fires when the parent *thread*
    that forked us ends, and the pool may spawn from a helper thread.
    """
    import threading
    import time

    def watch() -> None:
        while True:
            if os.getppid() != parent_pid:
                os._exit(1)
            time.sleep(PARENT_CHECK_SECONDS)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()
