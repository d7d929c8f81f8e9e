"""Small things a new student trips over (issue 10, item 6): each one fixed and held."""
from __future__ import annotations

import inspect
import io
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image

import interp
from raster import load_default_jeep, load_model
from raster.render import FrameBuffer
from tweenlab.cli import main as tweenlab

REPO = Path(__file__).resolve().parent.parent


def test_raster_jeep_help_creates_no_folder(tmp_path):
    done = subprocess.run([sys.executable, "-m", "raster.jeep", "--help"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120, env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0 and "usage: python -m raster.jeep" in done.stdout
    assert list(tmp_path.iterdir()) == []


def test_a_model_without_triangles_names_its_file(tmp_path, capsys):
    model = tmp_path / "vertices_only.obj"
    model.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    assert tweenlab(["render-model", str(model), "--out", str(tmp_path / "x.png"), "--width", "16",
                     "--height", "8"]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "vertices_only.obj" in error[0] and "no finite points" in error[0]


def test_warnings_are_one_plain_line(tmp_path, capsys):
    (tmp_path / "tri.mtl").write_text("newmtl a\nmap_Kd missing.png\n")
    model = tmp_path / "tri.obj"
    model.write_text("mtllib tri.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n")
    assert tweenlab(["render-model", str(model), "--out", str(tmp_path / "x.png"), "--width", "16",
                     "--height", "8"]) == 0
    warning_lines = [line for line in capsys.readouterr().err.splitlines() if "warning" in line.lower()]
    assert len(warning_lines) == 1
    assert warning_lines[0].startswith("tweenlab render-model: warning: ") and "missing.png" in warning_lines[0]
    assert ".py:" not in warning_lines[0]


def test_track_signature_shows_public_arguments_only():
    parameters = inspect.signature(interp.Track).parameters
    assert "_kernel_path" not in parameters and list(parameters)[:3] == ["times", "values", "method"]


def test_load_model_default_is_the_embedded_jeep():
    default, embedded = load_model("default"), load_default_jeep()
    assert default.vertex_count == embedded.vertex_count and np.array_equal(default.positions, embedded.positions)


def test_frame_buffer_shows_itself_briefly():
    color = np.random.default_rng(1).integers(0, 256, (30, 40, 3), dtype=np.uint8)
    depth = np.ones((30, 40), np.float32)
    depth[:5] = 0.5
    frame = FrameBuffer(color, depth)
    assert repr(frame) == "FrameBuffer(40x30, depth: 200 pixels drawn)"
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(frame._repr_png_()))), color)
    assert frame.to_image().size == (40, 30)
