"""``tweenlab render`` of a glTF animation spec claims its folder as ``render_sequence`` does."""
from __future__ import annotations

import json

import numpy as np

from raster.gltf_writer import Clip, ClipChannel, save_gltf
from raster.jeep import default_jeep_path
from raster.loaders import load_model
from tweenlab.cli import main
from tweenlab.outputs import MANIFEST_NAME

SPEC = 'model = "drive.glb"\nanimation = "drive"\nfps = 4\nwidth = 48\nheight = 24\nend = 0.75\n'


def _setup(tmp_path):
    times = np.array([0.0, 1.0])
    clip = Clip("drive", [ClipChannel("root", "translation", times, [[0, 0, 0], [0, 0, -12]])])
    save_gltf(load_model(default_jeep_path()), tmp_path / "drive.glb", animation=clip)
    spec = tmp_path / "drive.toml"
    spec.write_text(SPEC)
    return spec


def _render(spec, out, *options):
    return main(["render", str(spec), "--out", str(out), "--quiet", "--jobs", "1", *options])


def test_resume_keeps_verified_frames_and_rerenders_broken_ones(tmp_path, capsys):
    spec, out = _setup(tmp_path), tmp_path / "frames"
    assert _render(spec, out) == 0
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert manifest["command"] == "render" and manifest["status"] == "complete"
    assert manifest["settings"]["animation"] == "drive" and manifest["settings"]["frames"] == 4
    assert set(manifest["files"]) == {f"frame_{i:04d}.png" for i in range(4)} | {"animation.gif"}
    first = {path.name: path.read_bytes() for path in out.glob("frame_*.png")}
    (out / "frame_0001.png").unlink()  # lost
    (out / "frame_0002.png").write_bytes(first["frame_0002.png"][:40])  # cut short by a crash
    capsys.readouterr()
    assert _render(spec, out, "--resume") == 0
    assert "rendered 2, kept 2" in capsys.readouterr().out
    assert {path.name: path.read_bytes() for path in out.glob("frame_*.png")} == first  # the same frames again


def test_resume_with_other_settings_and_a_second_run_without_force_are_refused(tmp_path, capsys):
    spec, out = _setup(tmp_path), tmp_path / "frames"
    assert _render(spec, out) == 0
    capsys.readouterr()
    spec.write_text(SPEC.replace("width = 48", "width = 40"))
    assert _render(spec, out, "--resume") == 2
    error = capsys.readouterr().err.strip()
    assert "\n" not in error and "--resume with other settings" in error and "size" in error
    assert _render(spec, out) == 2
    assert "not empty; pass --force" in capsys.readouterr().err
    # --force removes only its own files: a note of the user's stays.
    (out / "notes.txt").write_text("mine")
    assert _render(spec, out, "--force") == 0
    assert (out / "notes.txt").read_text() == "mine"
    assert len(list(out.glob("frame_*.png"))) == 4


def test_html_and_a_refused_video_for_an_animation_spec(tmp_path, capsys):
    spec, out = _setup(tmp_path), tmp_path / "frames"
    assert _render(spec, out, "--html") == 0
    page = (out / "report.html").read_text()
    assert "frame_0003.png" in page or "data:image/png" in page
    assert _render(spec, tmp_path / "v", "--video", str(tmp_path / "out.avi")) == 2  # a suffix no codec writes
    assert not (tmp_path / "v").exists()  # refused before the folder was claimed


def test_a_video_of_an_animation_spec_decodes_to_its_frames(tmp_path, capsys):
    import pytest

    pytest.importorskip("av")
    from PIL import Image

    from imaging import psnr
    from tweenlab.video import probe_video

    spec, out, video = _setup(tmp_path), tmp_path / "frames", tmp_path / "drive.mp4"
    assert _render(spec, out, "--video", str(video)) == 0
    info, decoded = probe_video(video, keep_frames=True)
    assert info.frames == 4 and info.fps == 4.0  # one video frame per rendered frame, at the spec's rate
    rendered = [np.asarray(Image.open(out / f"frame_{index:04d}.png").convert("RGB")) for index in range(4)]
    for index, picture in enumerate(decoded):
        scores = [psnr(picture[:frame.shape[0], :frame.shape[1]], frame) for frame in rendered]
        # Each decoded frame is its own rendered frame (the order and timing kept), within the codec's error:
        # yuv420's halved chroma costs more on a 48 x 24 textured frame than test_video's 40 dB at its sizes.
        assert int(np.argmax(scores)) == index and scores[index] >= 30.0, scores


def test_a_bad_scheduler_is_refused_before_the_folder_is_claimed(tmp_path, capsys):
    spec, out = _setup(tmp_path), tmp_path / "frames"
    assert _render(spec, out, "--scheduler", "http://nowhere") == 2
    assert "--scheduler 'http://nowhere'" in capsys.readouterr().err and not out.exists()
