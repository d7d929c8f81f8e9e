"""tweenlab.compile_ahead: the cold compile split between two processes leaves nothing for the real work to compile."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numba
import pytest

from tweenlab import compile_ahead

REPO = Path(__file__).resolve().parents[1]

#: The part of the subprocess scripts below that records the numba functions compiled from there on, in ``compiled``.
RECORD_COMPILES = textwrap.dedent("""
    compiled = []

    class Listener(event.Listener):
        def on_start(self, ev):
            function = ev.data["dispatcher"].py_func
            compiled.append(function.__module__ + "." + function.__name__)

        def on_end(self, ev):
            pass

    event.register("numba:compile", Listener())
""")

AFTER_WARM_UP = textwrap.dedent("""
    import json, sys
    import numpy as np
    from numba.core import event

    from tweenlab import compile_ahead as ahead
    from tweenlab.compile_ahead import compile_ahead

    if sys.argv[1] == "spawn":
        ahead._can_fork = lambda: False
    assert ahead._can_fork() is (sys.argv[1] == "fork")
    warmed = compile_ahead(("front-end", "ssim"))
""") + RECORD_COMPILES + textwrap.dedent("""
    from imaging import ssim
    from raster.camera import default_camera
    from raster.jeep import load_default_jeep
    from raster.render import Renderer, RenderSettings

    mesh = load_default_jeep()
    frames = [Renderer(mesh, RenderSettings(width=96, height=48, shading=shading)).render(
        mesh.positions, default_camera(mesh.positions, 2.0)).color for shading in ("none", "phong")]
    ssim(frames[0], frames[1])  # compile_ahead waited for all the helper's jobs: SSIM is in the cache
    print(json.dumps({"warmed": warmed, "compiled": compiled}))
""")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the helper is forked on Linux only")
@pytest.mark.parametrize("start", ["fork", "spawn"])
def test_after_compile_ahead_a_frame_and_its_score_compile_nothing(tmp_path, start):
    """The tile kernel's empty-frame warm-up has the real frames' types, and the helper's front end and SSIM
    land in the same cache: a cold process then renders (two shadings) and scores without compiling.  The same
    whether the helper is forked or a new interpreter."""
    env = {key: value for key, value in os.environ.items() if key != "NUMBA_DISABLE_JIT"}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba-cache")
    env["PYTHONPATH"] = str(REPO)
    result = subprocess.run([sys.executable, "-c", AFTER_WARM_UP, start], capture_output=True, text=True, env=env,
                            cwd=tmp_path, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    outcome = json.loads(result.stdout.strip().splitlines()[-1])
    if not outcome["warmed"]:
        pytest.skip("compile_ahead needs two usable cores")
    ours = [name for name in outcome["compiled"] if name.startswith(("raster.", "imaging."))]
    assert ours == [], ours


def test_nothing_to_do_without_the_jit_or_with_an_unknown_job(monkeypatch):
    import numba

    with pytest.raises(ValueError, match="unknown job 'tiles'"):
        compile_ahead.compile_ahead(("tiles",))
    monkeypatch.setattr(numba.config, "DISABLE_JIT", True)
    assert compile_ahead.compile_ahead(("front-end",)) is False


def _fake_helper(code: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, bufsize=0)


def test_waiting_for_the_helper_ends_at_its_line_at_its_end_or_at_the_timeout(monkeypatch):
    import time

    helper = _fake_helper("import time; print('front-end', flush=True); print('visibility', flush=True); time.sleep(30)")
    started = time.monotonic()
    compile_ahead._wait_for_line(helper, "visibility")
    assert time.monotonic() - started < 20  # the line, not the helper's end
    helper.kill()
    helper.wait()
    failed = _fake_helper("raise SystemExit(3)")  # a helper that dies: we go on and compile ourselves
    compile_ahead._wait_for_line(failed, "visibility")
    assert failed.wait() == 3
    monkeypatch.setattr(compile_ahead, "HELPER_TIMEOUT_SECONDS", 0.5)
    silent = _fake_helper("import time; time.sleep(30)")
    started = time.monotonic()
    compile_ahead._wait_for_line(silent, "visibility")
    assert 0.4 < time.monotonic() - started < 10
    assert silent.returncode is not None  # a silent helper is stopped: the next wait and the exit do not wait again
    started = time.monotonic()
    compile_ahead._wait_for_line(silent, "front-end")
    compile_ahead._finish(silent)
    assert time.monotonic() - started < 0.4


def test_at_exit_the_helper_is_waited_for_at_most_the_timeout_and_a_ctrl_c_stops_it(monkeypatch):
    monkeypatch.setattr(compile_ahead, "HELPER_TIMEOUT_SECONDS", 0.5)
    slow = _fake_helper("import time; time.sleep(30)")
    compile_ahead._finish(slow)  # waits at most the timeout, then stops it
    assert slow.returncode is not None
    monkeypatch.setattr(compile_ahead, "HELPER_TIMEOUT_SECONDS", 60)
    interrupted = _fake_helper("import time; time.sleep(30)")
    real_wait = interrupted.wait

    def ctrl_c_while_waiting(timeout=None):
        if timeout is not None:
            raise KeyboardInterrupt
        return real_wait()

    interrupted.wait = ctrl_c_while_waiting
    compile_ahead._finish(interrupted)  # no KeyboardInterrupt out of an atexit handler (a traceback)
    assert interrupted.returncode is not None


def test_no_helper_when_none_can_be_started(monkeypatch):
    """An embedded interpreter naming no Python, one that cannot start, no process to fork or no folder to claim the
    jobs in: compile here, as without the helper."""
    import numba

    import imaging.kernel_cache

    monkeypatch.setattr(numba.config, "DISABLE_JIT", False)  # the checks before the helper only: nothing compiles
    monkeypatch.setattr(imaging.kernel_cache, "is_cached", lambda dispatcher: False)
    monkeypatch.setattr(compile_ahead, "usable_cores", lambda: 2)
    monkeypatch.setattr(compile_ahead, "_can_fork", lambda: False)
    for executable in ("", "/nonexistent/tweenlab-test/python"):
        monkeypatch.setattr(compile_ahead, "_interpreter", lambda: executable)
        assert compile_ahead.compile_ahead(("front-end",)) is False
    monkeypatch.setattr(compile_ahead, "_can_fork", lambda: True)

    def no_process_to_spare():
        raise BlockingIOError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(compile_ahead.os, "fork", no_process_to_spare)
    assert compile_ahead.compile_ahead(("front-end",)) is False

    def no_temporary_folder(prefix):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(compile_ahead.tempfile, "mkdtemp", no_temporary_folder)  # (where the jobs are claimed)
    assert compile_ahead.compile_ahead(("front-end",)) is False


def test_the_helper_is_started_with_the_interpreter_multiprocessing_starts(monkeypatch):
    import multiprocessing.spawn

    assert compile_ahead._interpreter() == sys.executable
    monkeypatch.setattr(multiprocessing.spawn, "get_executable", lambda: None)  # sys.executable None: embedded
    assert compile_ahead._interpreter() == ""


def test_ctrl_c_while_compiling_stops_the_helper_at_once(monkeypatch):
    import time

    import numba

    import imaging.kernel_cache

    started_helpers = []
    real_popen = subprocess.Popen

    def recording_popen(*args, **kwargs):
        started_helpers.append(real_popen(*args, **kwargs))
        return started_helpers[-1]

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(numba.config, "DISABLE_JIT", False)  # (under NUMBA_DISABLE_JIT=1 too): nothing compiles
    monkeypatch.setattr(imaging.kernel_cache, "is_cached", lambda dispatcher: False)  # as on a cold cache
    monkeypatch.setattr(compile_ahead, "usable_cores", lambda: 2)
    monkeypatch.setattr(compile_ahead.subprocess, "Popen", recording_popen)
    monkeypatch.setattr(compile_ahead, "_can_fork", lambda: False)  # (the forked way: test_forked_helper...)
    monkeypatch.setattr(compile_ahead, "_tiny_renderer", interrupted)
    began = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        compile_ahead.compile_ahead(("front-end",))
    assert time.monotonic() - began < 10
    assert len(started_helpers) == 1 and started_helpers[0].returncode is not None


def test_numba_num_threads_1_compiles_in_this_process_only(monkeypatch):
    """The user asked numba for one thread: no helper process (a second core's worth of compiling)."""
    import numba

    import imaging.kernel_cache

    started_helpers = []

    def refused_renderer():
        raise AssertionError("compile_ahead must leave the compiling to the first call, in this process")

    monkeypatch.setattr(numba.config, "DISABLE_JIT", False)  # the checks before the helper only: nothing compiles
    monkeypatch.setattr(imaging.kernel_cache, "is_cached", lambda dispatcher: False)  # as on a cold cache
    monkeypatch.setattr(compile_ahead.os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)
    monkeypatch.setattr(compile_ahead, "_start_helper", lambda jobs, claims: started_helpers.append(jobs))
    monkeypatch.setattr(compile_ahead, "_tiny_renderer", refused_renderer)
    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 2)
    assert compile_ahead.usable_cores() == 2  # two cores and no limit: the helper would start
    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 1)
    assert compile_ahead.usable_cores() == 1
    assert compile_ahead.compile_ahead(("front-end", "ssim")) is False
    assert started_helpers == []


def test_numba_num_threads_is_read_from_the_environment():
    env = dict(os.environ, NUMBA_NUM_THREADS="1", PYTHONPATH=str(REPO))
    result = subprocess.run([sys.executable, "-c", "from tweenlab.compile_ahead import usable_cores; print(usable_cores())"],
                            capture_output=True, text=True, env=env, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "1"


class _RecordingRenderer:
    """Stands in for ``_tiny_renderer()``: records what would compile, compiles nothing."""

    def __init__(self, record):
        self.record = record

    def compile_tile_pass(self, name):
        self.record.append(name)

    def compile_tile_driver(self):
        self.record.append("tile kernel")

    def compile_front_end_kernel(self, name):
        self.record.append(name)


#: What the helper's tile-kernel jobs compile, by name.
VISIBILITY_STAGES = {"primitive_corners", "pixel_bbox", "triangle_setup", "span_coverage", "depth_test_span"}
SHADING_STAGES = {"primitive_corners", "level_geometry", "bilinear_span"}
#: What this process compiles first, before it takes the shared jobs.
HERE = ["clear_tile", "store_depth", "shading_pass"]
#: The shared jobs of a cold cache, in the order both processes go through them.
SHARED = ["binning", "projection", "tile-kernel", "visibility-pass", "triangle-setup"]
#: What this process compiles for each shared job, by the job's name.
COMPILED_FOR = {"binning": "bin_chunk", "projection": "project_vertex_range", "triangle-setup": "setup_triangle_range",
                "tile-kernel": "tile kernel", "visibility-pass": "visibility_pass"}
#: The tile kernel and what it links, cached after an edit to a stage (it calls the passes by address).
TILE_DRIVER = {"raster_tile_list", "clear_tile", "store_depth"}


def _plan_compile_ahead(monkeypatch, cached, record, start_helper, jobs=("front-end",)):
    """``compile_ahead(jobs)`` with the kernels named in ``cached`` in the cache (``"front-end"``: the front end's
    three), nothing compiled (``record`` gets what would be), the helper ``start_helper(jobs, claims)``."""
    import imaging.kernel_cache

    front_end = set(compile_ahead.job_kernels("front-end"))

    def is_cached(dispatcher):
        return dispatcher.py_func.__name__ in cached or ("front-end" in cached and dispatcher in front_end)

    monkeypatch.setattr(numba.config, "DISABLE_JIT", False)  # the logic only: nothing compiles
    monkeypatch.setattr(imaging.kernel_cache, "is_cached", is_cached)
    monkeypatch.setattr(compile_ahead, "usable_cores", lambda: 2)
    monkeypatch.setattr(compile_ahead, "_start_helper", start_helper)
    monkeypatch.setattr(compile_ahead, "_tiny_renderer", lambda: _RecordingRenderer(record))
    monkeypatch.setattr(compile_ahead, "_wait_for_line", lambda helper, line: record.append(f"wait {line}"))
    monkeypatch.setattr(compile_ahead, "_finish", lambda helper, timeout=None: record.append("finish"))
    monkeypatch.setitem(compile_ahead.HELPER_JOBS, "ssim", lambda: record.append("ssim"))
    return compile_ahead.compile_ahead(jobs)


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with NUMBA_DISABLE_JIT=1 there are no kernels to cache")
@pytest.mark.parametrize("cached, helper_jobs", [
    # an edit to a shading stage: the front end for the helper while this process compiles the shading pass
    (VISIBILITY_STAGES | SHADING_STAGES | TILE_DRIVER | {"visibility_pass"}, ["binning", "projection", "triangle-setup"]),
    (VISIBILITY_STAGES | SHADING_STAGES | TILE_DRIVER | {"visibility_pass", "front-end"}, None),  # the same, the
    # front end cached: no helper for nothing
    (VISIBILITY_STAGES | SHADING_STAGES | TILE_DRIVER | {"front-end"}, ["visibility-pass"]),  # both passes to compile
    ({"shading_pass", "front-end"} | SHADING_STAGES | TILE_DRIVER, None),  # an edit to a visibility stage: its pass
    # waits for it, one process's work
    (VISIBILITY_STAGES | TILE_DRIVER | {"front-end", "visibility_pass"}, ["shading-stages"]),  # a texture stage
    (set(), ["shading-stages", "visibility-stages", *SHARED]),  # a cold cache
])
def test_the_helper_gets_only_the_jobs_with_something_to_compile(monkeypatch, cached, helper_jobs):
    """Only jobs with something to compile, the helper's first then the shared ones in their order, and no helper
    where one process has all the work (a chain of jobs each waiting for the one before)."""
    from raster import clip, rasterize

    assert {clip.project_vertex_range, rasterize.setup_triangle_range, rasterize.bin_chunk} == set(
        compile_ahead.job_kernels("front-end"))
    started, record = [], []

    def start_helper(jobs, claims):
        started.append(jobs)
        for job in jobs:  # it has begun them all: this process takes none
            assert compile_ahead.claim(claims, job)
        return object()

    assert _plan_compile_ahead(monkeypatch, cached, record, start_helper) is (helper_jobs is not None)
    assert started == ([helper_jobs] if helper_jobs else [])
    waits = ["wait visibility-stages"] if helper_jobs and "visibility-stages" in helper_jobs else []
    assert record == ([*HERE, *waits, "finish"] if helper_jobs else [])


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with NUMBA_DISABLE_JIT=1 there are no kernels to cache")
@pytest.mark.parametrize("begun", range(len(SHARED) + 1))
def test_each_shared_job_is_compiled_by_the_process_that_comes_to_it_first(monkeypatch, begun):
    """The helper, done with its first jobs, has begun the first ``begun`` shared jobs when this process is done
    with the shading pass: this process takes the rest, in the same order (the visibility pass once the helper has
    said its stages are done), and leaves the helper's to it."""
    record = []

    def start_helper(jobs, claims):
        assert jobs == ["shading-stages", "visibility-stages", *SHARED]
        for job in jobs[:2 + begun]:
            assert compile_ahead.claim(claims, job)
        return object()

    assert _plan_compile_ahead(monkeypatch, set(), record, start_helper) is True
    ours = []
    for job in SHARED[begun:]:
        ours += (["wait visibility-stages"] if job == "visibility-pass" else []) + [COMPILED_FOR[job]]
    if "visibility-pass" in SHARED[:begun]:
        ours = ["wait visibility-stages", *ours]  # (it waits before it looks whether the pass is taken)
    assert record == [*HERE, *ours, "finish"]


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with NUMBA_DISABLE_JIT=1 there are no kernels to cache")
def test_the_experiments_ssim_is_shared_first_and_the_helper_skips_what_this_process_took(monkeypatch, tmp_path):
    """SSIM, the longest job, is the first shared one: a helper still on its stages when this process is done with the
    shading pass leaves it and the rest to this process; the helper then skips what was taken, and the tile kernel
    while what it links is not in the cache."""
    record = []

    def start_helper(jobs, claims):
        assert jobs == ["shading-stages", "visibility-stages", "ssim", *SHARED]
        assert compile_ahead.claim(claims, "shading-stages") and compile_ahead.claim(claims, "visibility-stages")
        return object()

    assert _plan_compile_ahead(monkeypatch, set(), record, start_helper, jobs=("ssim", "front-end")) is True
    assert record == [*HERE, "ssim", "bin_chunk", "project_vertex_range", "tile kernel", "wait visibility-stages",
                      "visibility_pass", "setup_triangle_range", "finish"]

    for ready, done in ((False, ["binning", "projection"]), (True, ["binning", "tile-kernel", "projection"])):
        claims = tmp_path / f"ready {ready}"
        claims.mkdir()
        assert compile_ahead.claim(str(claims), "ssim")  # taken by this process
        said, compiled = [], []
        monkeypatch.setattr(compile_ahead, "_tile_driver_ready", lambda ready=ready: ready)
        for job in ("ssim", "binning", "tile-kernel", "projection"):
            monkeypatch.setitem(compile_ahead.HELPER_JOBS, job, lambda job=job: compiled.append(job))
        compile_ahead.run_helper_jobs(["ssim", "binning", "tile-kernel", "projection"], str(claims), said.append)
        assert said == compiled == done
        assert compile_ahead.claim(str(claims), "tile-kernel") is not ready  # this process may take it if skipped


def test_every_job_is_the_helpers_first_or_shared_and_a_group_names_shared_jobs():
    assert set(compile_ahead.TILE_KERNEL_JOBS) | set(compile_ahead.EITHER_PROCESS) == set(compile_ahead.HELPER_JOBS)
    assert not set(compile_ahead.TILE_KERNEL_JOBS) & set(compile_ahead.EITHER_PROCESS)
    assert len(set(compile_ahead.EITHER_PROCESS)) == len(compile_ahead.EITHER_PROCESS)
    assert set(compile_ahead.TILE_KERNEL_REST) <= set(compile_ahead.EITHER_PROCESS)
    for parts in compile_ahead.JOB_GROUPS.values():
        assert set(parts) <= set(compile_ahead.EITHER_PROCESS)
    with pytest.raises(ValueError, match="unknown job 'tiles'"):
        compile_ahead.job_kernels("tiles")


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with NUMBA_DISABLE_JIT=1 there are no kernels to cache")
def test_the_helper_is_ready_for_the_tile_kernel_once_the_clear_and_the_store_are_cached(monkeypatch):
    import imaging.kernel_cache
    from raster import tiles

    for cached, ready in (({tiles.clear_tile, tiles.store_depth}, True), ({tiles.clear_tile}, False), (set(), False)):
        monkeypatch.setattr(imaging.kernel_cache, "is_cached", lambda dispatcher, cached=cached: dispatcher in cached)
        assert compile_ahead._tile_driver_ready() is ready


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with NUMBA_DISABLE_JIT=1 there are no kernels to cache")
@pytest.mark.parametrize("frozen_before", [False, True])
def test_the_objects_frozen_for_the_compiles_go_back_to_the_collector_after(monkeypatch, frozen_before):
    """Setting numba up for the helper freezes this process's objects (``gc.freeze``: the compiles' collections do
    not walk them); when ``compile_ahead`` is done they are the collector's again, unless they were frozen before."""
    import gc

    import imaging.kernel_cache

    def start_helper(jobs, claims):
        compile_ahead._set_up_numba()  # as the forked helper is started
        assert gc.get_freeze_count() > 0
        for job in jobs:
            assert compile_ahead.claim(claims, job)
        return object()

    monkeypatch.setattr(numba.config, "DISABLE_JIT", False)  # the logic only: nothing compiles
    monkeypatch.setattr(imaging.kernel_cache, "is_cached", lambda dispatcher: False)
    monkeypatch.setattr(compile_ahead, "usable_cores", lambda: 2)
    monkeypatch.setattr(compile_ahead, "_start_helper", start_helper)
    monkeypatch.setattr(compile_ahead, "_tiny_renderer", lambda: _RecordingRenderer([]))
    monkeypatch.setattr(compile_ahead, "_wait_for_line", lambda helper, line: None)
    monkeypatch.setattr(compile_ahead, "_finish", lambda helper, timeout=None: None)
    if frozen_before:
        gc.freeze()
    try:
        assert compile_ahead.compile_ahead(("front-end",))
        assert (gc.get_freeze_count() > 0) is frozen_before
    finally:
        gc.unfreeze()


FORKED_HELPER = textwrap.dedent("""
    import atexit, json, os, subprocess, sys, time

    from tweenlab import compile_ahead

    def failing():
        raise RuntimeError("a job that fails")

    parents_file = open(sys.argv[1] + "/the parent's file", "w")  # (an output folder's lock, say)

    def parents_file_closed():
        try:
            os.fstat(parents_file.fileno())
        except OSError:
            return
        raise RuntimeError("the child has the parent's file open")

    compile_ahead.HELPER_JOBS.update(quick=lambda: None, slow=lambda: time.sleep(60), failing=failing,
                                     chatty=lambda: print("the child's own output", flush=True),
                                     closed=parents_file_closed)
    atexit.register(lambda: print("this process's exit handler"))
    print("written before the fork, not flushed", end=" ")  # stdout is a pipe: block-buffered
    outcome = {}
    claims = sys.argv[1]
    os.mkdir(claims + "/a")
    done = compile_ahead.ForkedHelper(["quick", "chatty", "closed", "quick"], claims + "/a")  # 2nd quick: taken
    outcome["lines"] = [done.stdout.readline().decode() for _ in range(4)]
    outcome["done"] = done.wait()
    os.mkdir(claims + "/b")
    compile_ahead.claim(claims + "/b", "failing")  # taken by this process: the helper skips it
    skipping = compile_ahead.ForkedHelper(["failing", "quick"], claims + "/b")
    outcome["skipping"] = [skipping.stdout.read().decode(), skipping.wait()]
    os.mkdir(claims + "/c")
    slow = compile_ahead.ForkedHelper(["quick", "slow"], claims + "/c")
    outcome["first"] = slow.stdout.readline().decode()
    began = time.monotonic()
    try:
        slow.wait(timeout=0.3)
    except subprocess.TimeoutExpired:
        outcome["timed out after"] = time.monotonic() - began
    slow.kill()
    outcome["killed"] = slow.wait()
    slow.kill()  # already ended: nothing happens
    os.mkdir(claims + "/d")
    failed = compile_ahead.ForkedHelper(["failing", "quick"], claims + "/d")
    outcome["failed"] = failed.wait()
    outcome["after failure"] = failed.stdout.read().decode()
    print(json.dumps(outcome))
""")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the helper is forked on Linux only")
def test_forked_helper_says_each_job_ends_with_its_status_and_leaves_this_process_alone(tmp_path):
    """The forked helper's protocol is the spawned one's (a line per job done; ``wait`` with a timeout, ``kill``),
    a failed job ends it with status 1 and no more lines, and it writes nothing of its own or of this process's:
    its output goes to the null device, this process's unflushed output and exit handlers run once, here, and it
    has none of this process's files open."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    result = subprocess.run([sys.executable, "-c", FORKED_HELPER, str(tmp_path)], capture_output=True, text=True,
                            env=env, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    outcome_line, exit_line = result.stdout.splitlines()  # this process's output once, the children's none
    assert outcome_line.startswith("written before the fork, not flushed {")
    assert exit_line == "this process's exit handler"
    assert "the child's own output" not in result.stderr
    outcome = json.loads(outcome_line.removeprefix("written before the fork, not flushed "))
    assert outcome["lines"] == ["quick\n", "chatty\n", "closed\n", ""] and outcome["done"] == 0
    assert outcome["skipping"] == ["quick\n", 0]
    assert outcome["first"] == "quick\n" and 0.25 < outcome["timed out after"] < 10
    assert outcome["killed"] == -9
    assert outcome["failed"] == 1 and outcome["after failure"] == ""


def test_the_helper_is_forked_only_from_a_process_of_one_thread(monkeypatch):
    import threading

    monkeypatch.setattr(compile_ahead.sys, "platform", "linux")
    monkeypatch.setattr(threading, "active_count", lambda: 1)
    assert compile_ahead._can_fork() is True
    monkeypatch.setattr(threading, "active_count", lambda: 2)  # a fork would copy this thread only
    assert compile_ahead._can_fork() is False
    monkeypatch.setattr(threading, "active_count", lambda: 1)
    monkeypatch.setattr(compile_ahead.sys, "platform", "darwin")
    assert compile_ahead._can_fork() is False


SPLIT_TYPES = textwrap.dedent("""
    import json
    from numba.core import event

    from tweenlab.compile_ahead import HELPER_JOBS, HERE_FIRST, _tiny_renderer

    HELPER_JOBS["shading-stages"]()
    HELPER_JOBS["visibility-stages"]()
""") + RECORD_COMPILES + textwrap.dedent("""
    renderer = _tiny_renderer()
    for name in HERE_FIRST:
        renderer.compile_tile_pass(name)
    shading = list(compiled)
    renderer.compile_tile_pass("visibility_pass")
    visibility = compiled[len(shading):]
    renderer.compile_tile_driver()
    driver = compiled[len(shading) + len(visibility):]
    renderer._back_end(renderer._front_end(None, None, 1, 1), renderer.mesh.positions, None, False)  # a frame's back end
    print(json.dumps({"shading": shading, "visibility": visibility, "tile kernel": driver,
                      "then": compiled[len(shading) + len(visibility) + len(driver):]}))
""")


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with NUMBA_DISABLE_JIT=1 nothing compiles")
def test_the_split_compiles_for_the_types_the_shading_pass_and_the_tile_kernel_give(tmp_path):
    """The helper's shading stages are compiled for the argument types the shading pass gives them
    (``tiles.compile_shading_stages`` states them apart from the calls), its visibility stages for those the
    visibility pass gives them (``tiles.compile_visibility_stages``), and this process's tile clear and store for
    those the tile kernel gives them: after both processes' parts, in one process with an empty cache, the shading
    pass compiles no texture stage nor the primitive's corners, the visibility pass none of raster's functions but
    itself, and the tile kernel alone (``compile_tile_driver``) nothing of raster.tiles but itself, for the types the
    back end then gives it (which compiles nothing more)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"), PYTHONPATH=str(REPO))
    result = subprocess.run([sys.executable, "-c", SPLIT_TYPES], capture_output=True, text=True, env=env,
                            timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    outcome = json.loads(result.stdout.strip().splitlines()[-1])
    assert "raster.tiles.shade_span" in outcome["shading"]  # the shading pass did compile here
    assert [name for name in outcome["shading"] if name.startswith("raster.texture.")
            or name in ("raster.stages.fetch_texel", "raster.tiles.primitive_corners")] == []
    assert [name for name in outcome["visibility"] if name.startswith("raster.")] == ["raster.tiles.visibility_pass"]
    assert "raster.tiles.raster_tile_list" in outcome["tile kernel"]
    assert [name for name in outcome["tile kernel"] if name.startswith("raster.tiles.")] == [
        "raster.tiles.raster_tile_list"]
    assert outcome["then"] == []  # the tile kernel alone was compiled for the types the back end gives it


def test_compile_tile_pass_names_what_the_tile_kernel_calls():
    with pytest.raises(ValueError, match="'shade_span' is not called by raster.tiles.raster_tile_list"):
        compile_ahead._tiny_renderer().compile_tile_pass("shade_span")


def test_compile_front_end_kernel_names_the_front_ends_kernels():
    with pytest.raises(ValueError, match="'clip_triangles' is not one of project_vertex_range, setup_triangle_range"):
        compile_ahead._tiny_renderer().compile_front_end_kernel("clip_triangles")
