"""The glTF command hooks: ``tweenlab info``, ``render-model --animation/--at`` and ``--camera gltf:``."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from PIL import Image

from gltf_raw import RawGltf, quad_strip
from raster.gltf_writer import Clip, ClipChannel, save_gltf
from raster.jeep import default_jeep_path
from raster.loaders import load_model
from tweenlab.cli import main


@pytest.fixture()
def driving_jeep(tmp_path):
    jeep = load_model(default_jeep_path())
    times = np.array([0.0, 1.0, 3.0])
    clip = Clip("drive", [ClipChannel("root", "translation", times, [[0, 0, 0], [0, 0, -10], [0, 0, -30]]),
                          ClipChannel("frw", "rotation", times, [[0, 0, 0, 1], [1, 0, 0, 0], [0, 0, 0, 1]], mode="STEP")])
    return save_gltf(jeep, tmp_path / "drive.glb", animation=clip)


def test_info_lists_parts_animations_and_channels(driving_jeep, capsys):
    assert main(["info", str(driving_jeep), "--json"]) == 0
    facts = json.loads(capsys.readouterr().out)
    assert [p["name"] for p in facts["parts"]] == load_model(default_jeep_path()).part_names
    assert sum(p["triangles"] for p in facts["parts"]) == facts["triangles"]
    (animation,) = facts["animations"]
    assert animation["name"] == "drive" and animation["duration"] == pytest.approx(3.0)
    assert [(c["node"], c["path"], c["mode"], c["keys"]) for c in animation["channels"]] == [
        ("root", "translation", "LINEAR", 3), ("frw", "rotation", "STEP", 3)]
    assert main(["info", str(driving_jeep)]) == 0
    text = capsys.readouterr().out
    assert "frw.rotation: STEP, 3 keys" in text and "0: 'drive'" in text


def test_info_on_a_broken_file_is_one_line_and_exit_2(tmp_path, capsys):
    path = tmp_path / "broken.gltf"
    path.write_text(json.dumps({"asset": {"version": "2.0"}, "accessors": [{"count": "many"}]}))
    assert main(["info", str(path)]) == 2
    error = capsys.readouterr().err.strip()
    assert "\n" not in error and "broken.gltf" in error


def test_render_model_poses_the_animation_at_a_time(driving_jeep, tmp_path):
    frames = {}
    for at in ("0", "1"):
        out = tmp_path / f"at{at}.png"
        assert main(["render-model", str(driving_jeep), "--animation", "drive", "--at", at, "--width", "96",
                     "--height", "48", "--out", str(out), "--camera", "eye=0,20,40 target=0,0,-5"]) == 0
        frames[at] = np.asarray(Image.open(out)).astype(int)
    # Ten units further away the jeep covers fewer pixels.
    covered = {at: int(np.any(frame > 0, axis=2).sum()) for at, frame in frames.items()}
    assert 0 < covered["1"] < covered["0"]


def test_render_model_refuses_animation_options_that_cannot_apply(driving_jeep, tmp_path, capsys):
    out = str(tmp_path / "x.png")
    assert main(["render-model", str(default_jeep_path()), "--animation", "drive", "--out", out]) == 2
    assert main(["render-model", str(driving_jeep), "--animation", "walk", "--out", out]) == 2
    assert "no animation 'walk'" in capsys.readouterr().err


def test_render_model_uses_a_camera_from_the_file(tmp_path):
    raw = RawGltf()
    quad_strip(raw, "quad")
    raw.add("cameras", {"name": "front", "type": "perspective", "perspective": {"yfov": 0.9, "znear": 0.1, "zfar": 20}})
    raw.add("nodes", {"name": "eye", "camera": 0, "translation": [0.5, 0.5, 2.0]})
    raw.add("scenes", {"nodes": [0, 1]})
    model = raw.write_glb(tmp_path / "cam.glb")
    out = tmp_path / "cam.png"
    assert main(["render-model", str(model), "--camera", "gltf:front", "--width", "40", "--height", "40",
                 "--out", str(out), "--background", "0,0,0"]) == 0
    image = np.asarray(Image.open(out))
    lit = np.any(image > 0, axis=2)
    # A unit square 2 away seen with a 0.9 rad field of view fills 1 / (2 tan 0.45) / 2 of the height.
    expected = 40 * 1.0 / (2 * 2.0 * math.tan(0.45))
    rows = np.flatnonzero(lit.any(axis=1))
    assert abs((rows[-1] - rows[0] + 1) - expected) <= 2
    assert main(["render-model", str(model), "--camera", "gltf:7", "--out", str(out)]) == 2


def test_an_animated_camera_follows_its_node(tmp_path):
    raw = RawGltf()
    quad_strip(raw, "quad", translation=(-0.5, -0.5, 0.0))
    raw.add("cameras", {"name": "dolly", "type": "perspective", "perspective": {"yfov": 0.9, "znear": 0.1, "zfar": 50}})
    raw.add("nodes", {"name": "eye", "camera": 0, "translation": [0.0, 0.0, 2.0]})
    raw.add("scenes", {"nodes": [0, 1]})
    times = raw.accessor(np.array([0.0, 1.0], np.float32), 5126, "SCALAR")
    moves = raw.accessor(np.array([[0, 0, 2], [0, 0, 8]], np.float32), 5126, "VEC3")
    raw.add("animations", {"name": "back", "samplers": [{"input": times, "output": moves}],
                           "channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}}]})
    model = raw.write_glb(tmp_path / "dolly.glb")
    heights = []
    for at in ("0", "1"):
        out = tmp_path / f"d{at}.png"
        assert main(["render-model", str(model), "--animation", "back", "--at", at, "--camera", "gltf:dolly",
                     "--width", "40", "--height", "40", "--out", str(out)]) == 0
        rows = np.flatnonzero(np.any(np.asarray(Image.open(out)) > 0, axis=2).any(axis=1))
        heights.append(rows[-1] - rows[0] + 1)
    # Four times as far away: a quarter of the height (within a pixel of rasterization).
    assert abs(heights[1] - heights[0] / 4) <= 1.5
