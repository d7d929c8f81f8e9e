"""imaging.compiled's threads: run_parts runs every part once, on the pool's threads and the caller's, and returns or
raises only when every part has ended; run_chunks hands every chunk out once, one state per thread that takes one,
does not wait for a helper the OS has not run, and starts no chunk after a failure."""
from __future__ import annotations

import threading

import pytest

from imaging.compiled import run_parts


@pytest.mark.parametrize("parts", [1, 2, 3])
def test_run_parts_runs_each_part_once_with_the_part_count(parts):
    calls, threads = [], set()
    lock = threading.Lock()

    def kernel(label, part, count):
        with lock:
            calls.append((label, part, count))
            threads.add(threading.get_ident())

    run_parts(kernel, ("x",), parts)
    assert sorted(calls) == [("x", part, parts) for part in range(parts)]
    assert threading.get_ident() in threads  # the caller takes part 0


def test_run_parts_raises_a_parts_error():
    def kernel(part, count):
        if part == count - 1:
            raise ValueError(f"part {part} failed")

    with pytest.raises(ValueError, match="part 1 failed"):
        run_parts(kernel, (), 2)


def test_run_parts_returns_or_raises_only_when_every_part_has_ended():
    import time

    ended = []

    def kernel(part, count):
        if part == 0:
            raise ValueError("part 0 failed")
        time.sleep(0.2)
        ended.append(part)

    with pytest.raises(ValueError, match="part 0 failed"):
        run_parts(kernel, (), 2)
    assert ended == [1]  # the caller's error waited for the part still writing into its arrays


@pytest.mark.parametrize("workers, chunk_count", [(1, 5), (2, 1), (2, 9), (3, 2), (2, 0)])
def test_run_chunks_does_every_chunk_once_with_one_state_per_thread_that_took_one(workers, chunk_count):
    from imaging.compiled import run_chunks

    done, states = [], []

    def make_state():
        states.append(threading.get_ident())
        return threading.get_ident()

    def work(chunk, state):
        assert state == threading.get_ident()  # this thread's own state
        done.append((chunk, state))

    run_chunks(work, chunk_count, per_thread=make_state, workers=workers)
    assert sorted(chunk for chunk, _ in done) == list(range(chunk_count))
    assert sorted(states) == sorted({state for _, state in done})  # made once by each thread that took a chunk


def test_run_chunks_returns_without_waiting_for_a_helper_that_has_not_started():
    """The pool's thread is held (as the OS holds a thread whose core another process has): the caller does
    every chunk itself and returns; the helper, when it runs, finds nothing left."""
    from imaging.compiled import helper_threads, run_chunks

    release, done = threading.Event(), []
    blocker = helper_threads(1).submit(release.wait, 10)
    try:
        run_chunks(lambda chunk, _: done.append((chunk, threading.current_thread() is threading.main_thread())),
                   6, workers=2)
        assert sorted(done) == [(chunk, True) for chunk in range(6)]
        assert not blocker.done()  # returned while the pool thread was still held
    finally:
        release.set()
    blocker.result(timeout=10)


def test_run_chunks_raises_a_helpers_error_and_starts_no_chunk_after_it():
    import time

    from imaging.compiled import run_chunks

    started = []

    def work(chunk, _):
        started.append(chunk)
        if threading.current_thread() is not threading.main_thread():
            raise ValueError(f"chunk {chunk} failed")
        time.sleep(0.05)

    with pytest.raises(ValueError, match=r"chunk \d+ failed"):
        run_chunks(work, 50, workers=2)
    assert len(started) < 50  # the failure stopped the chunks
