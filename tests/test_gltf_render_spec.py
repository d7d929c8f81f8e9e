"""``tweenlab render`` with a spec naming a glTF model's animation."""
from __future__ import annotations

import numpy as np
from PIL import Image

from raster.gltf import find_animation, load_gltf_scene, pose_at
from raster.gltf_writer import Clip, ClipChannel, save_gltf
from raster.jeep import default_jeep_path
from raster.loaders import load_model
from raster.render import RenderSettings, render
from tweenlab.cli import main


def _drive(tmp_path):
    times = np.array([0.0, 1.0])
    clip = Clip("drive", [ClipChannel("root", "translation", times, [[0, 0, 0], [0, 0, -12]])])
    return save_gltf(load_model(default_jeep_path()), tmp_path / "drive.glb", animation=clip)


def test_render_spec_plays_the_files_animation_with_a_fixed_framing_camera(tmp_path):
    model = _drive(tmp_path)
    spec = tmp_path / "drive.toml"
    spec.write_text('model = "drive.glb"\nanimation = "drive"\nfps = 4\nwidth = 64\nheight = 32\nend = 0.5\n')
    out = tmp_path / "frames"
    assert main(["render", str(spec), "--out", str(out), "--quiet", "--jobs", "1"]) == 0
    frames = sorted(out.glob("frame_*.png"))
    assert len(frames) == 3  # t = 0, 0.25, 0.5
    assert (out / "animation.gif").is_file()
    # Frame 2 is the file's animation at t = 0.5, seen by the spec's camera: render it here and compare.
    scene = load_gltf_scene(model)
    animation = find_animation(scene, "drive")
    from raster.camera import default_camera

    sweep = np.concatenate([pose_at(scene, animation, t) for t in np.linspace(0, 0.5, 17)] + [pose_at(scene, animation, 0.0)])
    assert scene.sampler_modes == ("trilinear", "repeat")  # save_gltf's sampler: mipmapped, repeating
    settings = RenderSettings(width=64, height=32, texture_filter="trilinear", texture_wrap="repeat")
    expected = render(scene.mesh, default_camera(sweep, 2.0), settings,
                      verts_world=pose_at(scene, animation, 0.5)).color
    np.testing.assert_array_equal(np.asarray(Image.open(frames[2])), expected)
    assert not np.array_equal(np.asarray(Image.open(frames[0])), expected)


def test_render_spec_errors_name_the_field(tmp_path, capsys):
    _drive(tmp_path)
    spec = tmp_path / "bad.toml"
    for text, field in [('model = "drive.glb"\nanimation = "walk"\n', "no animation 'walk'"),
                        ('model = "drive.glb"\nanimation = "drive"\nspeed = 2\n', "speed: unknown field"),
                        ('model = "drive.glb"\nanimation = "drive"\nstart = 1\nend = 0\n', "end: 0.0 is before start"),
                        ('model = "x.ms3d"\nanimation = "drive"\n', "model: 'x.ms3d'")]:
        spec.write_text(text)
        assert main(["render", str(spec), "--out", str(tmp_path / "o"), "--quiet"]) == 2
        assert field in capsys.readouterr().err


def test_render_spec_frame_count_is_held_to_the_one_frame_limit(tmp_path, capsys):
    from tweenlab.frame_schedule import MAX_FRAMES

    _drive(tmp_path)
    spec = tmp_path / "many.toml"
    out = tmp_path / "o"
    for text, options, fragments in [
        ("fps = 1e140\n", [], ["fps 1e+140 from 0 to 1 s make 1e+140 frames", f"over the limit of {MAX_FRAMES} frames",
                              "tweenlab.frame_schedule.MAX_FRAMES"]),
        ("end = 10\n", ["--fps", "1e308"], ["fps 1e+308 from 0 to 10 s make inf frames"]),
        ("fps = 24\nend = 1000\n", [], ["make 24001 frames", "raise it with --max-frames"]),
        ("fps = 4\nend = 0.5\n", ["--max-frames", "2"], ["make 3 frames, over the limit of 2 frames (--max-frames"]),
    ]:
        spec.write_text('model = "drive.glb"\nanimation = "drive"\nwidth = 16\nheight = 8\n' + text)
        assert main(["render", str(spec), "--out", str(out), "--quiet", *options]) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and all(fragment in lines[0] for fragment in fragments), lines
        assert not list(out.glob("frame_*.png"))


def test_render_spec_huge_numbers_are_named_by_their_field(tmp_path, capsys):
    _drive(tmp_path)
    spec = tmp_path / "huge.toml"
    for text, named in [("[camera]\neye = [1e308, 0.0, 0.0]\n", "camera.eye[0] = 1e+308 is beyond +-1e+150"),
                        ("end = 1" + "0" * 400 + "\n", "end = an integer of 401 digits is beyond +-1e+150")]:
        spec.write_text('model = "drive.glb"\nanimation = "drive"\nwidth = 16\nheight = 8\n' + text)
        assert main(["render", str(spec), "--out", str(tmp_path / "o"), "--quiet"]) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and named in lines[0], lines
