"""Video files: the round trip through PyAV (frame count, duration, decoded PSNR), odd sizes, the missing extra."""
from __future__ import annotations

import sys

import numpy as np
import pytest

from imaging import load_image, psnr
from tweenlab.cli import main
from tweenlab.spec import parse_spec

SPEC = """
model = "default"
fps = 6
width = {width}
height = {height}
shading = "gouraud"
background = [222, 230, 240]

[camera]
eye = [-30.0, 12.0, -14.0]
target = [0.0, 2.5, -3.0]

[[keys]]
time = 0.0
translation = [0.0, 0.0, 0.0]
rotations = {{ frw = 0.0, rrw = 0.0, flw = 0.0, rlw = 0.0 }}

[[keys]]
time = 1.0
translation = [0.0, 0.0, -6.0]
rotations = {{ frw = -205.8, rrw = -205.8, flw = -205.8, rlw = -205.8 }}
"""

#: The stated codec error: decoded vs rendered at the default crf 18 for 320x160 and up (tweenlab/video.py).
MIN_PSNR_DB = 40.0


def write_spec(tmp_path, width=320, height=160, extra=""):
    path = tmp_path / "clip.toml"
    path.write_text(extra + SPEC.format(width=width, height=height))
    return path


@pytest.mark.parametrize("name", ["clip.mp4", "clip.mkv", "clip.webm"])
def test_video_round_trip_frames_duration_and_psnr(tmp_path, name, capsys):
    pytest.importorskip("av")
    from tweenlab.video import probe_video

    out = tmp_path / "out"
    video = tmp_path / name
    assert main(["render", str(write_spec(tmp_path)), "--out", str(out), "--video", str(video), "--quiet", "--jobs", "1"]) == 0
    rendered = [load_image(path) for path in sorted(out.glob("frame_*.png"))]
    assert len(rendered) == 7  # 1 s at 6 fps, both ends
    info, decoded = probe_video(video, keep_frames=True)
    assert info.frames == len(rendered) and info.fps == pytest.approx(6.0)
    assert info.duration == pytest.approx(len(rendered) / 6.0, abs=1e-3)  # Matroska counts in milliseconds
    assert info.codec == ("vp9" if name.endswith(".webm") else "h264")
    assert (info.width, info.height) == (320, 160)
    scores = [psnr(frame, back) for frame, back in zip(rendered, decoded)]
    assert min(scores) >= MIN_PSNR_DB, scores
    assert not [path for path in tmp_path.iterdir() if path.name.startswith(".")], "a temporary file was left behind"


def test_odd_sizes_are_padded_by_one_pixel_and_said(tmp_path, capsys):
    pytest.importorskip("av")
    from tweenlab.video import probe_video

    out = tmp_path / "out"
    spec = write_spec(tmp_path, width=321, height=161, extra='video = { path = "odd.mp4" }\n')
    assert main(["render", str(spec), "--out", str(out), "--quiet", "--jobs", "1"]) == 0
    assert "321x161 padded to 322x162" in capsys.readouterr().err
    info, decoded = probe_video(out / "odd.mp4", keep_frames=True)
    assert (info.width, info.height) == (322, 162) and info.frames == 7
    first = load_image(out / "frame_0000.png")
    assert first.shape[:2] == (161, 321)  # the frames themselves are never resized
    assert psnr(first, decoded[0][:161, :321]) >= MIN_PSNR_DB
    # the padding repeats the edge: the extra column looks like the last one, not black
    assert np.abs(decoded[0][:161, 321].astype(int) - decoded[0][:161, 320].astype(int)).mean() < 8


def test_writer_streams_and_refuses_wrong_frames(tmp_path):
    pytest.importorskip("av")
    from tweenlab.video import VideoError, VideoWriter

    with pytest.raises(VideoError, match=r"frame 1 has shape \(10, 10, 3\)"):
        with VideoWriter(tmp_path / "a.mp4", 16, 8, 10) as video:
            video.add(np.zeros((8, 16, 3), np.uint8))
            video.add(np.zeros((10, 10, 3), np.uint8))
    assert not list(tmp_path.iterdir()), "an aborted video leaves nothing"
    with pytest.raises(VideoError, match=r"must end in one of \.mp4, \.mkv, \.webm"):
        VideoWriter(tmp_path / "a.avi", 16, 8, 10)


def test_without_the_extra_one_line_names_it_and_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "av", None)  # import av now raises ImportError
    out = tmp_path / "out"
    status = main(["render", str(write_spec(tmp_path)), "--out", str(out), "--video", str(tmp_path / "a.mp4"), "--quiet"])
    error = capsys.readouterr().err
    assert status == 2
    assert error.count("\n") == 1 and "[video] extra" in error and "pip install av" in error
    assert not out.exists(), "nothing is rendered before the extra is found missing"


def test_spec_video_field_parses():
    spec = parse_spec('video = { path = "x.webm", crf = 30, codec = "vp9" }\n' + SPEC.format(width=16, height=8), "v.toml")
    assert (spec.animation.video.path, spec.animation.video.crf, spec.animation.video.codec) == ("x.webm", 30, "vp9")
