"""One line means one line: bounds, overflow and the command line's error policy (issue 9, items 1 and 6)."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import imaging
import interp
from tweenlab import cli
from tweenlab.frame_schedule import SequenceError, schedule
from tweenlab.spec import SpecError, parse_spec

SPEC = """
width = 64
height = 48
fps = 4
[[keys]]
time = 0.0
translation = [0.0, 0.0, 0.0]
[[keys]]
time = 1.0
translation = [TRANSLATE, 0.0, 0.0]
"""


def spec_file(tmp_path, fps: str = "4", translate: str = "1.0"):
    path = tmp_path / "drive.toml"
    path.write_text(SPEC.replace("fps = 4", f"fps = {fps}").replace("TRANSLATE", translate))
    return path


def run_cli(argv, capsys) -> tuple[int, list[str]]:
    """Exit status and stderr lines of ``tweenlab ARGV`` with every warning an error (none may be printed)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            status = cli.main([str(item) for item in argv])
        except SystemExit as exit_:
            status = exit_.code
    return status, capsys.readouterr().err.splitlines()


def assert_one_line(status, lines, *fragments):
    assert status == 2, lines
    assert len(lines) == 1, lines
    for fragment in fragments:
        assert fragment in lines[0], lines


def test_argparse_errors_are_one_line_pointing_at_help(capsys):
    status, lines = run_cli(["render-model", "--width", "abc", "--out", "x.png"], capsys)
    assert_one_line(status, lines, "--width", "'abc'", "see tweenlab render-model --help")
    status, lines = run_cli(["resize"], capsys)
    assert_one_line(status, lines, "required", "see tweenlab resize --help")


def test_a_file_name_with_a_newline_stays_on_one_line(tmp_path, capsys):
    status, lines = run_cli(["render-model", tmp_path / "two\nlines.ms3d", "--out", tmp_path / "x.png"], capsys)
    assert_one_line(status, lines, "two\\nlines.ms3d")


def test_memory_error_anywhere_is_one_line_and_exit_2(monkeypatch, capsys):
    from tweenlab.commands import render_model

    def exhausted(args):
        np.empty(2**62, np.uint8)  # numpy's _ArrayMemoryError, a MemoryError subclass

    monkeypatch.setattr(render_model, "run", exhausted)
    status, lines = run_cli(["render-model", "--out", "x.png"], capsys)
    assert_one_line(status, lines, "out of memory")


@pytest.mark.parametrize("options, fragment", [
    (["--inbetweens", "1000000000"], "1000000002 frames, over the limit of 5000"),
    (["--fps", "1e12"], "over the limit of 5000 frames"),
    (["--fps", "1e308"], "1e+308 frames"),
    (["--inbetweens", "100", "--max-frames", "50"], "over the limit of 50 frames"),
])
def test_frame_counts_are_bounded_before_any_allocation(tmp_path, capsys, options, fragment):
    status, lines = run_cli(["render", spec_file(tmp_path), "--out", tmp_path / "out", *options], capsys)
    assert_one_line(status, lines, fragment, "--max-frames")
    assert not (tmp_path / "out").exists()


def test_spec_rates_and_inbetweens_have_stated_bounds(tmp_path, capsys):
    status, lines = run_cli(["render", spec_file(tmp_path, fps="1e9"), "--out", tmp_path / "out"], capsys)
    assert_one_line(status, lines, "fps: must be at most 1000")
    with pytest.raises(SpecError, match=r"inbetweens: must be an integer in 0\.\.1000"):
        parse_spec("inbetweens = 10000\n" + SPEC.replace("TRANSLATE", "1.0"))
    assert parse_spec("inbetweens = 1000\n" + SPEC.replace("TRANSLATE", "1.0")).inbetweens == 1000


def test_schedule_and_inbetween_times_refuse_huge_counts_quickly():
    with pytest.raises(interp.TrackError, match="max_frames"):
        interp.inbetween_times([0, 1, 2], 10**9)
    with pytest.raises(SequenceError, match="frames"):
        schedule([0.0, 1.0], fps=1e300)
    assert len(interp.inbetween_times([0, 1, 2], 10, max_frames=23)[0]) == 23  # (3 - 1)(10 + 1) + 1
    with pytest.raises(interp.TrackError, match="23 frames, over max_frames=22"):
        interp.inbetween_times([0, 1, 2], 10, max_frames=22)


@pytest.mark.parametrize("options, fragment", [
    (["--translate", "1e308,0,0"], "--translate"),
    (["--camera", "eye=1e308,0,0"], "camera field eye"),
    (["--camera", "near=1e200"], "camera field near"),
])
def test_huge_finite_values_are_named_in_one_line_without_runtime_warnings(tmp_path, capsys, options, fragment):
    status, lines = run_cli(["render-model", "--out", tmp_path / "x.png", "--width", "64", "--height", "48", *options],
                            capsys)
    assert_one_line(status, lines, fragment, "overflow")


def test_a_spec_translation_of_1e308_is_one_line(tmp_path, capsys):
    status, lines = run_cli(["render", spec_file(tmp_path, translate="1e308"), "--out", tmp_path / "out"], capsys)
    assert status == 2 and len(lines) == 1, lines
    assert "1e+308" in lines[0] and "overflow" in lines[0]
    # named by the spec's own field, at parse time (not as "the points to frame" of a camera)
    assert "drive.toml: keys[1].translation[0] = 1e+308 is beyond +-1e+150" in lines[0], lines


@pytest.mark.parametrize("data_range", [1e308, [1, 2], "wide", float("nan"), 0])
def test_ssim_data_range_errors_are_image_errors(data_range):
    image = np.zeros((16, 16))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(imaging.ImageError, match="data_range"):
            imaging.ssim(image, image, data_range=data_range)


def _method_options(method: str, key_count: int) -> dict:
    """What a method needs besides times and values: zero end slopes (clamped), zero tangents (hermite)."""
    if method == "clamped":
        return {"slopes": (0.0, 0.0)}
    if method == "hermite":
        return {"tangents": (np.zeros(key_count), np.zeros(key_count))}
    return {}


@pytest.mark.parametrize("method", interp.METHODS)
@pytest.mark.parametrize("times, values, fragment", [
    ([0.0, 1.0, 2.0], [0.0, 1e308, 0.0], r"overflows? float64"),
    ([0.0, 1.0, 2.0], [0.0, 1e307, -1e307], r"overflows? float64"),
    ([0.0, 1e-320, 2e-320], [0.0, 1.0, 2.0], r"overflows? float64"),
    ([-1e308, 0.0, 1e308], [0.0, 1.0, 2.0], r"overflows? float64"),
])
def test_tracks_name_the_overflow_instead_of_returning_nan(method, times, values, fragment):
    options = _method_options(method, len(times))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(interp.TrackError, match=fragment):
            interp.Track(times, values, method=method, **options)


@pytest.mark.parametrize("method", interp.METHODS)
def test_large_but_safe_tracks_stay_finite(method):
    options = _method_options(method, 4)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        track = interp.Track([0.0, 1.0, 2.0, 3.0], [1e300, -1e300, 1e300, -1e300], method=method, **options)
        assert np.isfinite(track(np.linspace(0.0, 3.0, 31))).all()


def test_render_model_refuses_depth_over_colour_and_an_existing_file(tmp_path, capsys):
    out = tmp_path / "frame.png"
    status, lines = run_cli(["render-model", "--out", out, "--depth-out", tmp_path / "." / "frame.png"], capsys)
    assert_one_line(status, lines, "--depth-out", "same file as --out")
    out.write_bytes(b"precious")
    status, lines = run_cli(["render-model", "--out", out, "--width", "64", "--height", "48"], capsys)
    assert_one_line(status, lines, "exists", "--force")
    assert out.read_bytes() == b"precious"
    status, _ = run_cli(["render-model", "--out", out, "--width", "64", "--height", "48", "--force"], capsys)
    assert status == 0 and imaging.load_image(out).shape == (48, 64, 3)
