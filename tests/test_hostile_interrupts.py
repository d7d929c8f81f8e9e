"""Interrupted and repeated work, and concurrency (issue 9, items 4 and 5): SIGKILL then --resume,
output folders claimed with a lock and a manifest, two experiments racing, two threads on one Renderer."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from raster.camera import default_camera
from raster.jeep import build_jeep
from raster.render import Renderer, RendererBusyError, RenderSettings
from tweenlab import cli
from tweenlab.outputs import (LOCK_NAME, MANIFEST_NAME, OutputError, claim_output_dir, claimed_output_dir,
                              remove_temporaries, verify_image)

REPO = Path(__file__).resolve().parent.parent
linux_only = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads process parents from /proc")

SPEC = """
width = 64
height = 48
[[keys]]
time = 0.0
translation = [0.0, 0.0, 0.0]
rotations = { frw = 0.0 }
[[keys]]
time = 1.0
translation = [0.0, 0.0, -2.0]
rotations = { frw = 90.0 }
"""


def environment() -> dict:
    return {**os.environ, "PYTHONPATH": str(REPO)}


def children_of(pid: int) -> list[int]:
    """Process ids whose parent is ``pid`` (from /proc/*/stat: field 4 after the parenthesised name)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                text = (entry / "stat").read_text()
            except OSError:
                continue
            if int(text.rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry.name))
    return found


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


# ------------------------------------------------------------------ SIGKILL, then --resume


@pytest.fixture(scope="module")
def jeep_scene():
    mesh = build_jeep()
    verts = np.asarray(mesh.positions, np.float64)
    return mesh, verts, default_camera(verts, 64 / 48)


@linux_only
def test_sigkill_of_render_stops_its_workers_and_resume_finishes_cleanly(tmp_path, jeep_scene):
    # Compile (or load) the kernels here once, so that the workers load them from numba's cache
    # instead of compiling side by side on a cold cache (CI's bounds-checked pass).
    mesh, verts, camera = jeep_scene
    Renderer(mesh, RenderSettings(width=64, height=48)).render(verts, camera)
    spec = tmp_path / "drive.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "tweenlab", "render", str(spec), "--out", str(out), "--inbetweens", "149",
               "--jobs", "2", "--quiet"]
    process = subprocess.Popen(command, env=environment(), cwd=tmp_path, stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 240
        while not list(out.glob("frame_*.png")) and time.monotonic() < deadline and process.poll() is None:
            time.sleep(0.05)
        workers = children_of(process.pid)
        assert process.poll() is None, "the render ended before it could be interrupted"
        process.send_signal(signal.SIGKILL)  # the main process only: no cleanup runs
        process.wait(timeout=10)
        # Workers poll their parent every 0.25 s between kernels: 5 s is 20 periods of slack.
        deadline = time.monotonic() + 5
        while any(alive(pid) for pid in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert workers and not [pid for pid in workers if alive(pid)], "worker processes outlived their parent"
    finally:
        with_group = process.pid
        try:
            os.killpg(with_group, signal.SIGKILL)
        except OSError:
            pass
    frames_before = sorted(out.glob("frame_*.png"))
    assert len(frames_before) < 151
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert manifest["status"] == "running" and manifest["settings"]["method"] == "catmull-rom"
    # What a SIGKILL of the whole group leaves: an empty temporary and a truncated frame.
    (out / ".frame_0099.png.k9x2m4q1.tmp.png").write_bytes(b"")
    first = frames_before[0]
    first.write_bytes(first.read_bytes()[:40])

    result = subprocess.run(command + ["--resume"], env=environment(), cwd=tmp_path, capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    assert f"rendered {151 - len(frames_before) + 1}, kept {len(frames_before) - 1}" in result.stdout
    frames = sorted(out.glob("frame_*.png"))
    assert len(frames) == 151 and all(verify_image(path, (64, 48)) for path in frames)
    assert not [path.name for path in out.iterdir() if path.name.startswith(".")]
    assert json.loads((out / MANIFEST_NAME).read_text())["status"] == "complete"

    # A different method would keep frames another method made: refused, in one line.
    refused = subprocess.run(command + ["--resume", "--method", "linear"], env=environment(), cwd=tmp_path,
                             capture_output=True, text=True, timeout=120)
    assert refused.returncode == 2
    assert refused.stderr.count("\n") == 1 and "method: was 'catmull-rom', now 'linear'" in refused.stderr


# ------------------------------------------------------------------ output folders


def test_a_folder_is_claimed_once_and_released(tmp_path):
    out = tmp_path / "out"
    claim = claim_output_dir(out, "render", {"method": "linear"})
    assert (out / LOCK_NAME).exists()
    with pytest.raises(OutputError, match="in use by another tweenlab run"):
        claim_output_dir(out, "render", {"method": "linear"})
    (out / "frame_0000.png").write_bytes(b"x")
    claim.finish()
    assert not (out / LOCK_NAME).exists()
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert manifest["files"] == [] and manifest["status"] == "complete"  # no patterns given: nothing claimed
    with pytest.raises(OutputError, match="--force"):
        claim_output_dir(out, "render", {"method": "linear"})
    with pytest.raises(OutputError, match="method: was 'linear', now 'cubic'"):
        claim_output_dir(out, "render", {"method": "cubic"}, resume=True)
    with pytest.raises(OutputError, match="written by 'tweenlab render'"):
        claim_output_dir(out, "experiment", {"method": "linear"}, resume=True)
    claim_output_dir(out, "render", {"method": "linear"}, resume=True).finish()


def test_resume_without_a_manifest_is_refused(tmp_path):
    (tmp_path / "frame_0000.png").write_bytes(b"old")
    with pytest.raises(OutputError, match="no tweenlab-output.json"):
        claim_output_dir(tmp_path, "render", {}, resume=True)


def test_force_removes_only_what_the_previous_run_wrote(tmp_path):
    out = tmp_path / "out"
    with claimed_output_dir(out, "experiment", {"methods": ["a", "b"]}, own_patterns=("frames/*/frame_*.png",)):
        for method in ("a", "b"):
            (out / "frames" / method).mkdir(parents=True)
            (out / "frames" / method / "frame_0000.png").write_bytes(b"png")
    (out / "notes.txt").write_text("mine")
    (out / "frames" / "a" / "frame_keep.jpg").write_bytes(b"mine too")
    claim = claim_output_dir(out, "experiment", {"methods": ["a"]}, force=True, own_patterns=("frames/*/frame_*.png",))
    assert sorted(path.relative_to(out).as_posix() for path in claim.removed) == [
        "frames/a/frame_0000.png", "frames/b/frame_0000.png"]
    assert not (out / "frames" / "b").exists()  # emptied by the removal, so removed
    assert (out / "notes.txt").read_text() == "mine" and (out / "frames" / "a" / "frame_keep.jpg").exists()
    claim.abandon()


def test_a_failed_run_leaves_no_folder_it_created(tmp_path):
    with pytest.raises(RuntimeError):
        with claimed_output_dir(tmp_path / "new", "render", {}):
            raise RuntimeError("the work failed")
    assert not (tmp_path / "new").exists()


def test_only_our_temporary_names_are_cleaned(tmp_path):
    ours = [tmp_path / ".frame_0001.png.ab_c9z01.tmp.png", tmp_path / "sub" / ".results.json.0123abcd.tmp.json"]
    theirs = [tmp_path / ".notes.txt", tmp_path / ".frame_0001.png.tmp.png", tmp_path / "frame.tmp.png"]
    (tmp_path / "sub").mkdir()
    for path in ours + theirs:
        path.write_bytes(b"")
    assert sorted(remove_temporaries(tmp_path)) == sorted(ours)
    assert all(path.exists() for path in theirs)


EXPERIMENT = ["experiment", "--width", "64", "--height", "48", "--keys", "2", "--inbetweens", "1", "--quiet"]


def test_two_experiments_racing_on_one_folder_do_not_mix(tmp_path):
    out = tmp_path / "shared"
    runs = [subprocess.Popen([sys.executable, "-m", "tweenlab", *EXPERIMENT, "--out", str(out), "--methods", methods],
                             env=environment(), cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             text=True) for methods in ("linear", "catmull-rom,bspline")]
    outcomes = [(run.wait(timeout=300), run.stderr.read()) for run in runs]
    assert sorted(status for status, _ in outcomes) == [0, 2], outcomes
    loser = next(text for status, text in outcomes if status == 2)
    assert loser.count("\n") == 1 and ("in use by another tweenlab run" in loser or "--force" in loser), loser
    results = json.loads((out / "results.json").read_text())
    method_names = sorted(entry["method"] if isinstance(entry, dict) else entry for entry in results["methods"])
    assert sorted(path.name for path in (out / "frames").iterdir()) == method_names


def test_a_sequential_force_leaves_no_stale_method(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main([*EXPERIMENT, "--out", str(out), "--methods", "linear,catmull-rom"]) == 0
    assert cli.main([*EXPERIMENT, "--out", str(out), "--methods", "linear", "--force"]) == 0
    assert sorted(path.name for path in (out / "frames").iterdir()) == ["linear"]
    assert not (out / "catmull-rom.gif").exists()
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert "frames/linear/frame_0000.png" in manifest["files"] and manifest["settings"]["methods"] == ["linear"]


# ------------------------------------------------------------------ one Renderer, two threads


def test_a_second_thread_on_a_busy_renderer_is_refused(jeep_scene):
    mesh, verts, camera = jeep_scene
    renderer = Renderer(mesh, RenderSettings(width=64, height=48))
    expected = renderer.render(verts, camera).color.copy()
    inside, release = threading.Event(), threading.Event()
    original = renderer._scratch_arrays

    def slow_scratch():
        inside.set()
        release.wait(10)
        return original()

    renderer._scratch_arrays = slow_scratch
    results = {}
    worker = threading.Thread(target=lambda: results.setdefault("frame", renderer.render(verts, camera)))
    worker.start()
    assert inside.wait(10)
    with pytest.raises(RendererBusyError, match="give each thread its own Renderer"):
        renderer.render(verts, camera)
    release.set()
    worker.join(10)
    assert np.array_equal(results["frame"].color, expected)  # the first call was not disturbed
    renderer._scratch_arrays = original
    assert np.array_equal(renderer.render(verts, camera).color, expected)  # usable again


def test_threads_sharing_a_renderer_get_right_frames_or_a_clear_error(jeep_scene):
    mesh, verts, camera = jeep_scene
    renderer = Renderer(mesh, RenderSettings(width=64, height=48))
    moved = verts + np.array([0.5, 0.0, 0.0])
    expected = {0: renderer.render(verts, camera).color.copy(), 1: renderer.render(moved, camera).color.copy()}
    wrong, refused, done = [], [], []

    def loop(which: int) -> None:
        for _ in range(40):
            try:
                frame = renderer.render(verts if which == 0 else moved, camera).color
            except RendererBusyError:
                refused.append(which)
                continue
            done.append(which)
            if not np.array_equal(frame, expected[which]):
                wrong.append(which)

    threads = [threading.Thread(target=loop, args=(which,)) for which in (0, 1)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(60)
    assert not wrong and len(done) + len(refused) == 80
