"""tweenlab.compile_ahead: the cold compile split between two processes leaves nothing for the real work to compile;
the helper's start, lines, end and Ctrl-C. Its plan (who takes which job) is tested in test_compile_ahead_jobs.py."""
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
