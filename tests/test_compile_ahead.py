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

AFTER_WARM_UP = textwrap.dedent("""
    import json, sys
    import numpy as np
    from numba.core import event

    from tweenlab.compile_ahead import compile_ahead

    warmed = compile_ahead(("front-end", "ssim"))
    compiled = []

    class Listener(event.Listener):
        def on_start(self, ev):
            function = ev.data["dispatcher"].py_func
            compiled.append(function.__module__ + "." + function.__name__)

        def on_end(self, ev):
            pass

    event.register("numba:compile", Listener())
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


def test_after_compile_ahead_a_frame_and_its_score_compile_nothing(tmp_path):
    """The tile kernel's empty-frame warm-up has the real frames' types, and the helper's front end and SSIM
    land in the same cache: a cold process then renders (two shadings) and scores without compiling."""
    env = {key: value for key, value in os.environ.items() if key != "NUMBA_DISABLE_JIT"}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba-cache")
    env["PYTHONPATH"] = str(REPO)
    result = subprocess.run([sys.executable, "-c", AFTER_WARM_UP], capture_output=True, text=True, env=env,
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
    """An embedded interpreter naming no Python, or one that cannot start: compile here, as without the helper."""
    import numba

    import imaging.kernel_cache

    monkeypatch.setattr(numba.config, "DISABLE_JIT", False)  # the checks before the helper only: nothing compiles
    monkeypatch.setattr(imaging.kernel_cache, "is_cached", lambda dispatcher: False)
    monkeypatch.setattr(compile_ahead, "usable_cores", lambda: 2)
    for executable in ("", "/nonexistent/tweenlab-test/python"):
        monkeypatch.setattr(compile_ahead, "_interpreter", lambda: executable)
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
    monkeypatch.setattr(compile_ahead.subprocess, "Popen", lambda *args, **kwargs: started_helpers.append(args))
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

    def compile_tile_kernel(self):
        self.record.append("tile kernel")


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with NUMBA_DISABLE_JIT=1 there are no kernels to cache")
@pytest.mark.parametrize("cached, helper_jobs, here", [
    ({"visibility_pass"}, ["front-end"], ["shading_pass", "tile kernel"]),  # an edit to a shading stage
    ({"visibility_pass", "front-end"}, None, []),  # the same, front end cached too: no helper for nothing
    ({"shading_pass", "front-end"}, None, []),  # an edit to the visibility pass: one process's work
    (set(), ["visibility", "front-end"], ["shading_pass", "tile kernel"]),  # a cold cache
])
def test_the_helper_gets_only_the_jobs_with_something_to_compile(monkeypatch, cached, helper_jobs, here):
    import numba

    import imaging.kernel_cache
    from raster import clip, rasterize

    front_end = set(compile_ahead.job_kernels("front-end"))
    assert {clip.project_vertex_range, rasterize.setup_triangle_range, rasterize.bin_chunk} <= front_end

    def is_cached(dispatcher):
        name = dispatcher.py_func.__name__
        return name in cached or ("front-end" in cached and dispatcher in front_end)

    started, record = [], []

    class Helper:
        stdout = None

        def __init__(self, args, **kwargs):
            started.append(args[4:])  # after: python -m tweenlab.compile_ahead PARENT_PID

    monkeypatch.setattr(numba.config, "DISABLE_JIT", False)  # the logic only: nothing compiles
    monkeypatch.setattr(imaging.kernel_cache, "is_cached", is_cached)
    monkeypatch.setattr(compile_ahead, "usable_cores", lambda: 2)
    monkeypatch.setattr(compile_ahead.subprocess, "Popen", Helper)
    monkeypatch.setattr(compile_ahead, "_tiny_renderer", lambda: _RecordingRenderer(record))
    monkeypatch.setattr(compile_ahead, "_wait_for_line", lambda helper, line: record.append(f"wait {line}"))
    monkeypatch.setattr(compile_ahead, "_finish", lambda helper, timeout=None: record.append("finish"))
    assert compile_ahead.compile_ahead(("front-end",)) is (helper_jobs is not None)
    assert started == ([helper_jobs] if helper_jobs else [])
    waits = ["wait visibility"] if helper_jobs and "visibility" in helper_jobs else []
    assert record == (here[:1] + waits + here[1:] + ["finish"] if helper_jobs else [])
