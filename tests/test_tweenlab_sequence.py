"""Sequences: frame schedules, GIF/APNG files, rendering with --resume, in parallel, with no half-written files."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tweenlab.motion import pose_mesh
from tweenlab.outputs import OutputError
from tweenlab.animation_files import read_animation, write_animation
from tweenlab.frame_schedule import SequenceError, schedule
from tweenlab.sequence import frame_vertices, key_tracks_pose, load_mesh, render_sequence, spec_cameras, spec_poses
from tweenlab.spec import parse_spec

TINY = """
model = "default"
fps = 8
width = 48
height = 24

[[keys]]
time = 0.0
translation = [0.0, 0.0, 0.0]
rotations = { frw = 0.0, rrw = 0.0, flw = 0.0, rlw = 0.0 }

[[keys]]
time = 0.5
translation = [0.0, 0.0, -2.0]
rotations = { frw = -30.0, rrw = -30.0, flw = -30.0, rlw = -30.0 }

[[keys]]
time = 1.0
translation = [0.0, 0.0, -4.0]
rotations = { frw = -60.0, rrw = -60.0, flw = -60.0, rlw = -60.0 }
"""


def tiny_spec(tmp_path, text=TINY):
    path = tmp_path / "tiny.toml"
    path.write_text(text)
    return parse_spec(text, path)


def test_inbetween_schedule_is_the_seeds():
    frames = schedule([0.0, 1.0, 2.0], inbetweens=3)
    assert frames.times.tolist() == [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0]
    assert frames.is_key.tolist() == [True, False, False, False, True, False, False, False, True]
    np.testing.assert_allclose(frames.durations_ms, 250.0)


def test_fps_schedule_keeps_the_last_key_and_its_durations():
    frames = schedule([0.0, 0.5, 1.0], fps=8)
    assert len(frames) == 9  # 0, 1/8, ..., 1: the span is a whole number of frames
    np.testing.assert_allclose(frames.times, np.arange(9) / 8.0)
    assert frames.is_key.tolist() == [i in (0, 4, 8) for i in range(9)]
    np.testing.assert_allclose(frames.durations_ms, 125.0)
    assert len(schedule([0.0, 1.0], fps=3.5)) == 4  # 0, 2/7, 4/7, 6/7: no frame beyond the last key


def test_schedule_needs_exactly_one_of_inbetweens_and_fps():
    with pytest.raises(SequenceError):
        schedule([0.0, 1.0])
    with pytest.raises(SequenceError):
        schedule([0.0, 1.0], inbetweens=2, fps=10)
    with pytest.raises(SequenceError, match="fps"):
        schedule([0.0, 1.0], fps=0)


def moving_frames(count, size=(20, 30)):
    frames = []
    for index in range(count):
        frame = np.zeros(size + (3,), np.uint8)
        frame[:, index % size[1]] = (255, 40 * (index % 6), 0)
        frames.append(frame)
    return frames


def test_apng_keeps_frame_count_and_millisecond_durations(tmp_path):
    durations = [40, 83, 125, 250, 1000]
    stored = write_animation(moving_frames(5), tmp_path / "a.apng", durations)
    assert stored == 5
    assert read_animation(tmp_path / "a.apng") == (5, durations)


def test_gif_frame_count_and_durations_in_hundredths(tmp_path):
    stored = write_animation(moving_frames(7), tmp_path / "a.gif", 83.3)
    count, durations = read_animation(tmp_path / "a.gif")
    assert stored == count == 7
    assert durations == [80] * 7  # GIF counts in hundredths of a second: 83.3 ms -> 8 cs


def test_gif_merges_identical_frames_and_says_so(tmp_path):
    frames = moving_frames(3)
    frames.insert(1, frames[0].copy())
    stored = write_animation(frames, tmp_path / "still.gif", 100)
    count, durations = read_animation(tmp_path / "still.gif")
    assert stored == count == 3
    assert durations[0] == 200  # the still pair plays as one frame of twice the length


def test_animation_needs_a_known_suffix(tmp_path):
    with pytest.raises(SequenceError, match="gif"):
        write_animation(moving_frames(2), tmp_path / "a.mp4", 100)


def frame_files(folder):
    return sorted(folder.glob("frame_*.png"))


def test_render_then_resume_renders_nothing_that_exists(tmp_path):
    spec = tiny_spec(tmp_path)
    out = tmp_path / "out"
    first = render_sequence(spec, out, method="catmull-rom", inbetweens=1, workers=1, progress=False)
    assert first.rendered == 5 and first.skipped == 0
    files = frame_files(out)
    assert [path.name for path in files] == [f"frame_{index:04d}.png" for index in range(5)]
    stamps = {path.name: path.stat().st_mtime_ns for path in files}
    assert read_animation(first.animation_path)[0] == 5

    again = render_sequence(spec, out, method="catmull-rom", inbetweens=1, resume=True, workers=1, progress=False)
    assert again.rendered == 0 and again.skipped == 5
    assert {path.name: path.stat().st_mtime_ns for path in frame_files(out)} == stamps

    (out / "frame_0002.png").unlink()
    third = render_sequence(spec, out, method="catmull-rom", inbetweens=1, resume=True, workers=1, progress=False)
    assert third.rendered == 1
    assert all(path.stat().st_mtime_ns == stamps[path.name] for path in frame_files(out) if path.name != "frame_0002.png")
    assert not [path for path in out.iterdir() if path.name.startswith(".")], "a temporary file was left behind"

    with pytest.raises(OutputError, match="--force"):
        render_sequence(spec, out, method="catmull-rom", inbetweens=1, workers=1, progress=False)


@pytest.mark.slow  # > 5 s on the shared 2-core machine, warm caches
def test_two_worker_processes_render_the_same_frames_as_one(tmp_path):
    from imaging import load_image

    spec = tiny_spec(tmp_path)
    serial = render_sequence(spec, tmp_path / "serial", method="linear", fps=8, workers=1, progress=False)
    parallel = render_sequence(spec, tmp_path / "parallel", method="linear", fps=8, workers=2, progress=False)
    assert len(serial.frame_paths) == len(parallel.frame_paths) == 9
    for one, two in zip(serial.frame_paths, parallel.frame_paths):
        np.testing.assert_array_equal(load_image(one), load_image(two))
    count, durations = read_animation(parallel.animation_path)
    assert count == 9 and durations == [120] * 9  # 125 ms per frame, in GIF hundredths


def test_pose_interpolation_passes_the_keys_and_keyed_camera_moves(tmp_path):
    from imaging import load_image

    text = TINY + """
[camera]
[[camera.keys]]
time = 0.0
eye = [-30.0, 10.0, -20.0]
target = [0.0, 2.0, -2.0]
[[camera.keys]]
time = 1.0
eye = [-30.0, 10.0, 20.0]
target = [0.0, 2.0, -2.0]
"""
    spec = tiny_spec(tmp_path, text)
    result = render_sequence(spec, tmp_path / "pose", method="catmull-rom", interpolate="pose", inbetweens=1,
                             workers=1, progress=False, animation="apng")
    assert result.animation_path.suffix == ".apng"
    first, last = load_image(result.frame_paths[0]), load_image(result.frame_paths[-1])
    assert not np.array_equal(first, last)
    # The frames' inputs, not only their pixels: at each key time the pose track gives that key's mesh,
    # and the camera is at that camera key's eye (the jeep moving would change the pixels on its own).
    mesh = load_mesh(spec.model)
    poses = spec_poses(spec)
    track = key_tracks_pose(poses, spec.key_times, spec.part_names, "catmull-rom", "extrapolate")
    for key_time, pose in zip(spec.key_times, poses):
        np.testing.assert_allclose(frame_vertices(mesh, track, key_time, "pose", spec.part_names),
                                   pose_mesh(mesh, pose), atol=1e-9)
    key_points = np.concatenate([pose_mesh(mesh, pose) for pose in poses])
    cameras = spec_cameras(spec, result.schedule.times, "catmull-rom", "extrapolate", key_points, 2.0)
    assert cameras[0].eye == spec.camera.keys[0].eye and cameras[-1].eye == spec.camera.keys[-1].eye
    assert cameras[1].eye != cameras[0].eye


@pytest.mark.parametrize("options, message", [
    (dict(method="cubic"), "--method 'cubic'"),
    (dict(ends="mirror"), "--ends 'mirror'"),
    (dict(ends="explicit"), "auxiliary keys"),
    (dict(interpolate="angles"), "--interpolate"),
    (dict(animation="avi"), "--animation"),
])
def test_bad_requests_fail_before_any_file(tmp_path, options, message):
    spec = tiny_spec(tmp_path)
    out = tmp_path / "never"
    with pytest.raises(ValueError, match=message):
        render_sequence(spec, out, **{"method": "linear", "inbetweens": 1, "workers": 1, "progress": False, **options})
    assert not out.exists()


key_gaps = st.lists(st.floats(0.05, 5.0), min_size=1, max_size=6)


@given(key_gaps, st.integers(0, 6))
def test_inbetween_schedule_counts_and_times(gaps, inbetweens):
    """(K-1)(n+1)+1 frames, keys where they belong, every frame shown until the next starts."""
    key_times = np.concatenate([[0.0], np.cumsum(gaps)])
    frames = schedule(key_times, inbetweens=inbetweens)
    assert len(frames) == (len(key_times) - 1) * (inbetweens + 1) + 1
    np.testing.assert_allclose(frames.times[frames.is_key], key_times, rtol=1e-12, atol=1e-12)
    assert np.all(np.diff(frames.times) > 0)
    np.testing.assert_allclose(frames.durations_ms[:-1], np.diff(frames.times) * 1000.0)


@given(key_gaps, st.floats(1.0, 60.0))
def test_fps_schedule_spacing_and_end(gaps, fps):
    key_times = np.concatenate([[0.0], np.cumsum(gaps)])
    frames = schedule(key_times, fps=fps)
    np.testing.assert_allclose(np.diff(frames.times), 1.0 / fps, rtol=1e-9)
    assert frames.times[0] == 0.0 and frames.times[-1] <= key_times[-1] + 1e-9
    assert key_times[-1] - frames.times[-1] < 1.0 / fps + 1e-9  # no frame missing at the end
    np.testing.assert_allclose(frames.durations_ms, 1000.0 / fps, rtol=1e-9)


def test_the_frame_glob_matches_the_frame_names_and_a_render_removes_only_its_outputs():
    """``--force`` removes ``RENDER_OUTPUTS``: every frame name ``FRAME_PATTERN`` makes and the animation files."""
    from fnmatch import fnmatch

    from tweenlab.animation_files import ANIMATION_FORMATS, FRAME_GLOB, FRAME_PATTERN
    from tweenlab.sequence import RENDER_OUTPUTS

    assert all(fnmatch(FRAME_PATTERN.format(index), FRAME_GLOB) for index in (0, 7, 9999, 123456))
    assert not fnmatch("frame_0001.png.tmp", FRAME_GLOB)
    assert set(RENDER_OUTPUTS) == {FRAME_GLOB, *(name for name, _ in ANIMATION_FORMATS.values())}


@pytest.mark.parametrize("fps, seconds_per_unit", [(4.0, 1.0), (3.0, 1.0), (2.5, 2.0), (24.0, 0.5)])
def test_fps_frames_on_keys_are_those_within_a_billionth_of_a_frame_of_one(fps, seconds_per_unit):
    """The keys a frame lands on, against the plain comparison of every frame with every key (in frame units)."""
    rng = np.random.default_rng(5)
    period = 1.0 / (fps * seconds_per_unit)
    on_grid = np.sort(rng.choice(40, size=8, replace=False)) * period
    keys = np.unique(np.concatenate([[0.0, 39 * period], on_grid, rng.uniform(0.0, 39 * period, 6)]))
    frames = schedule(keys, fps=fps, seconds_per_unit=seconds_per_unit)
    frame_positions = (frames.times - keys[0]) / period
    key_positions = (keys - keys[0]) / period
    expected = (np.abs(frame_positions[:, None] - key_positions[None, :]) <= 1e-9).any(axis=1)
    np.testing.assert_array_equal(frames.is_key, expected)
    assert frames.is_key[0] and frames.is_key[-1] and frames.is_key.sum() >= 8  # the grid keys at least


def test_fps_schedule_with_a_tiny_fps_or_many_keys_warns_and_allocates_nothing_extra():
    """Found by hypothesis: fps = 5e-324 made the old tolerance 1e-9 / fps infinite (numpy warned); and the old
    comparison held frames x keys booleans (here 5,000 x 200,000: a gigabyte)."""
    import tracemalloc
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tiny = schedule([0.0, 1.0], fps=5e-324)
    assert len(tiny.times) == 1 and tiny.is_key.tolist() == [True]
    keys = np.arange(199_961) / 40.0  # every 40th lands on a frame at 1 fps (0 .. 4999 time units)
    tracemalloc.start()
    try:
        frames = schedule(keys, fps=1.0)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(frames.times) == 5000 and frames.is_key.all()
    assert peak < 50 * keys.nbytes  # O(keys + frames), not keys x frames
