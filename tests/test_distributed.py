"""Dask: a 2-worker LocalCluster renders byte-identical frames to the local run, resumes, survives a killed worker."""
from __future__ import annotations

import os
import signal
import sys
import threading
import time

import pytest

from tweenlab.cli import main
from tweenlab.sequence import render_sequence
from tweenlab.spec import parse_spec

SPEC = """
model = "default"
fps = 16
width = 160
height = 80
shading = "gouraud"

[[keys]]
time = 0.0
translation = [0.0, 0.0, 0.0]
rotations = { frw = 0.0, rrw = 0.0, flw = 0.0, rlw = 0.0 }

[[keys]]
time = 1.0
translation = [0.0, 0.0, -6.0]
rotations = { frw = -205.8, rrw = -205.8, flw = -205.8, rlw = -205.8 }
"""


def frame_bytes(folder):
    return {path.name: path.read_bytes() for path in sorted(folder.glob("frame_*.png"))}


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as local:
        yield local


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    folder = tmp_path_factory.mktemp("local")
    spec = parse_spec(SPEC, folder / "spec.toml")
    render_sequence(spec, folder / "out", method="catmull-rom", workers=1, progress=False)
    return spec, frame_bytes(folder / "out")


@pytest.mark.slow
def test_local_cluster_frames_are_byte_identical_and_resume(tmp_path, cluster, reference):
    spec, expected = reference
    out = tmp_path / "dask"
    result = render_sequence(spec, out, method="catmull-rom", progress=False, scheduler=cluster.scheduler_address)
    assert result.rendered == len(expected) == 17
    assert frame_bytes(out) == expected
    for name in ("frame_0003.png", "frame_0011.png"):
        (out / name).unlink()
    stamps = {path.name: path.stat().st_mtime_ns for path in out.glob("frame_*.png")}
    again = render_sequence(spec, out, method="catmull-rom", progress=False, resume=True,
                            scheduler=cluster.scheduler_address)
    assert again.rendered == 2 and again.skipped == 15
    assert frame_bytes(out) == expected
    assert all(path.stat().st_mtime_ns == stamps[path.name] for path in out.glob("frame_*.png") if path.name in stamps)


@pytest.mark.slow
def test_a_worker_killed_mid_run_loses_nothing(tmp_path, cluster):
    import distributed

    # A longer run than the reference fixture's, so the kill lands while frames are still being rendered.
    spec = parse_spec(SPEC.replace("fps = 16", "fps = 48").replace("width = 160", "width = 320")
                      .replace("height = 80", "height = 160"), tmp_path / "long.toml")
    undisturbed = tmp_path / "undisturbed"
    render_sequence(spec, undisturbed, method="catmull-rom", progress=False, scheduler=cluster.scheduler_address)
    expected = frame_bytes(undisturbed)
    out = tmp_path / "killed"
    with distributed.Client(cluster) as client:
        pids = sorted(client.run(os.getpid).values())
    assert len(pids) == 2
    killed = []

    def kill_when_frames_appear():
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not killed:
            done = len(list(out.glob("frame_*.png")))
            if done >= 2:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(done)
            time.sleep(0.005)

    watcher = threading.Thread(target=kill_when_frames_appear, daemon=True)
    watcher.start()
    render_sequence(spec, out, method="catmull-rom", progress=False, scheduler=cluster.scheduler_address)
    watcher.join(timeout=5)
    assert killed and killed[0] < len(expected) - 4, f"the kill came too late to test anything: {killed}"
    assert frame_bytes(out) == expected
    leftovers = [path.name for path in out.iterdir() if path.name.startswith(".")]
    assert len(leftovers) <= 1  # at most the killed worker's temporary file, never a partial frame_*.png


def test_bad_scheduler_and_missing_extra_exit_2(tmp_path, capsys, monkeypatch):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    assert main(["render", str(spec), "--out", str(tmp_path / "a"), "--scheduler", "8786", "--quiet"]) == 2
    assert "expected 'local' or tcp://HOST:PORT" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "distributed", None)
    assert main(["render", str(spec), "--out", str(tmp_path / "b"), "--scheduler", "local", "--quiet"]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "[distributed] extra" in error
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


@pytest.mark.slow
def test_a_sweep_on_the_cluster_gives_the_local_table(tmp_path, cluster):
    import json

    from tweenlab.sweep import run_sweep

    path = tmp_path / "sweep.toml"
    path.write_text('[grid]\nspacings = [1.0, 2.0]\nmethods = ["linear", "catmull-rom"]\n'
                    "[render]\nkeys = 3\nwidth = 160\nheight = 80\n")

    def untimed(folder):
        rows = json.loads((folder / "table.json").read_text())
        return [{key: value for key, value in row.items() if key != "interp_seconds"} for row in rows]

    run_sweep(path, tmp_path / "local", workers=1, progress=False)
    run_sweep(path, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False)
    assert untimed(tmp_path / "dask") == untimed(tmp_path / "local") and len(untimed(tmp_path / "local")) == 24


@pytest.mark.slow
def test_a_gltf_animation_spec_on_the_cluster_gives_the_local_frames(tmp_path, cluster):
    import numpy as np

    from raster.gltf_writer import Clip, ClipChannel, save_gltf
    from raster.jeep import load_default_jeep

    times = np.array([0.0, 1.0])
    clip = Clip("drive", [ClipChannel("root", "translation", times, [[0, 0, 0], [0, 0, -12]])])
    save_gltf(load_default_jeep(), tmp_path / "drive.glb", animation=clip)
    spec = tmp_path / "drive.toml"
    spec.write_text('model = "drive.glb"\nanimation = "drive"\nfps = 4\nwidth = 64\nheight = 32\n')
    assert main(["render", str(spec), "--out", str(tmp_path / "local"), "--jobs", "1", "--quiet"]) == 0
    assert main(["render", str(spec), "--out", str(tmp_path / "dask"), "--scheduler", cluster.scheduler_address,
                 "--quiet"]) == 0
    assert frame_bytes(tmp_path / "dask") == frame_bytes(tmp_path / "local") and len(frame_bytes(tmp_path / "local")) == 5
