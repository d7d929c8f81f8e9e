"""imaging.placement: a helper of run_chunks on another thread's core moves to the cores it may use that no other
thread of the call is on, once, never the caller, never outside the cores it was allowed; and it takes back the
cores it had when it has no more chunks.  Linux's calls act on the calling thread alone."""
from __future__ import annotations

import os
import threading

import pytest

import imaging.compiled as compiled
from imaging.placement import CoreSpread, core_spread


class FakeOS:
    """One thread's core and cores, as the OS would report them; ``refuse`` makes ``set_affinity`` fail."""

    def __init__(self, core, allowed, refuse=False):
        self.core, self.allowed, self.refuse, self.calls = core, set(allowed), refuse, []

    def set_affinity(self, cores):
        self.calls.append(set(cores))
        if self.refuse:
            raise OSError(22, "Invalid argument")
        self.allowed = set(cores)
        if self.core not in self.allowed:
            self.core = min(self.allowed)  # the OS moves the thread at once

    def spread(self):
        return CoreSpread(lambda: self.core, lambda: set(self.allowed), self.set_affinity)


def test_a_helper_on_the_callers_core_moves_to_the_cores_no_other_thread_is_on():
    fake = FakeOS(core=0, allowed={0, 1, 2, 3})
    cores = {"caller": 0, "other helper": 2}
    restore = fake.spread().keep_apart(cores, "helper", True, None)
    assert fake.calls == [{1, 3}]
    assert restore == {0, 1, 2, 3}  # what it gives back at the end
    assert cores["helper"] == fake.core == 1


def test_a_helper_on_a_core_of_its_own_stays():
    fake = FakeOS(core=1, allowed={0, 1})
    cores = {"caller": 0}
    assert fake.spread().keep_apart(cores, "helper", True, None) is None
    assert fake.calls == [] and cores["helper"] == 1


def test_the_caller_never_moves():
    fake = FakeOS(core=0, allowed={0, 1})
    cores = {"helper": 0}
    assert fake.spread().keep_apart(cores, "caller", False, None) is None
    assert fake.calls == [] and cores["caller"] == 0


def test_a_helper_allowed_only_the_busy_cores_stays_within_them():
    fake = FakeOS(core=0, allowed={0})  # as under taskset -c 0
    cores = {"caller": 0}
    assert fake.spread().keep_apart(cores, "helper", True, None) is None
    assert fake.calls == [] and fake.allowed == {0}


def test_a_helper_moves_once_per_call():
    fake = FakeOS(core=0, allowed={0, 1})
    cores = {"caller": 0}
    restore = fake.spread().keep_apart(cores, "helper", True, None)
    cores["caller"] = 1  # the caller came to the helper's new core
    assert fake.spread().keep_apart(cores, "helper", True, restore) == {0, 1}
    assert fake.calls == [{1}]  # not moved again


def test_a_refused_move_leaves_the_helper_where_it_is_with_nothing_to_give_back():
    fake = FakeOS(core=0, allowed={0, 1}, refuse=True)
    cores = {"caller": 0}
    assert fake.spread().keep_apart(cores, "helper", True, None) is None
    assert cores["helper"] == 0


def test_give_back_survives_a_refusal():
    fake = FakeOS(core=0, allowed={0, 1}, refuse=True)
    fake.spread().give_back({0, 1})  # no error: the OS keeps the thread's cores as they are
    assert fake.calls == [{0, 1}]


def test_core_spread_reports_a_core_the_process_may_run_on():
    spread = core_spread()
    if spread is None:
        pytest.skip("no way to ask a thread's core on this OS")
    assert spread.current_cpu() in os.sched_getaffinity(0)


@pytest.mark.skipif(core_spread() is None or len(os.sched_getaffinity(0)) < 2, reason="needs Linux and two cores")
def test_core_spread_moves_the_calling_thread_alone():
    """A move is the moving thread's own: another thread (here the test's) keeps its cores, and the moved thread
    runs on the core it was given."""
    spread = core_spread()
    before = spread.get_affinity()
    target = max(before)
    seen = []

    def moved_thread():
        spread.set_affinity({target})
        seen.append((spread.get_affinity(), spread.current_cpu()))
        spread.give_back(before)
        seen.append(spread.get_affinity())

    thread = threading.Thread(target=moved_thread)
    thread.start()
    thread.join(timeout=30)
    assert seen == [({target}, target), before]
    assert spread.get_affinity() == before  # this thread was not moved


@pytest.mark.skipif(not hasattr(os, "sched_setaffinity") or len(os.sched_getaffinity(0)) < 2,
                    reason="needs Linux and two cores")
def test_run_chunks_moves_a_helper_off_the_callers_core_for_its_chunks_and_gives_its_cores_back(monkeypatch):
    """Every thread told it is on the caller's core (the OS's placement beside a busy process, made to happen):
    the helpers really move, only while they have chunks, and end with the cores they had."""
    caller_core = min(os.sched_getaffinity(0))
    spread = CoreSpread(lambda: caller_core, lambda: os.sched_getaffinity(0),
                        lambda cores: os.sched_setaffinity(0, cores))
    monkeypatch.setattr(compiled, "core_spread", lambda: spread)
    pool = compiled.helper_threads(1)
    before = pool.submit(lambda: (threading.get_native_id(), os.sched_getaffinity(0))).result()
    seen, started = {}, threading.Barrier(2, timeout=30)

    def work(chunk, _state):
        if chunk < 2:
            started.wait()  # both threads hold a chunk at once: the helper took one
        seen.setdefault(threading.get_ident() == caller, []).append(os.sched_getaffinity(0))

    caller = threading.get_ident()
    compiled.run_chunks(work, 6, workers=2)
    assert all(caller_core in cores for cores in seen[True])  # the caller's cores are the caller's
    assert seen[False] and all(caller_core not in cores for cores in seen[False])
    helper, cores_now = pool.submit(lambda: (threading.get_native_id(), os.sched_getaffinity(0))).result()
    assert (helper, cores_now) == before
