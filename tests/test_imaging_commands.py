"""tweenlab resize and compare-upscale, end to end through their command modules."""
from __future__ import annotations

import argparse
import csv
import importlib

import numpy as np
import pytest

import imaging
from imaging.compare import Method, compare_upscale
from imaging.testimages import test_card as make_test_card


def run_command(name: str, argv: list[str]) -> int:
    """Parse and run like tweenlab.cli.main does: ValueError/OSError become exit status 2."""
    parser = argparse.ArgumentParser(prog="tweenlab")
    subparsers = parser.add_subparsers(dest="command")
    importlib.import_module(f"tweenlab.commands.{name}").register(subparsers)
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except (ValueError, OSError):
        return 2


@pytest.fixture
def picture(tmp_path):
    path = tmp_path / "in.png"
    imaging.save_image(make_test_card(64, 48), path)
    return path


def test_resize_writes_the_resized_image(tmp_path, picture, capsys):
    out = tmp_path / "out.png"
    assert run_command("resize", ["resize", str(picture), str(out), "--size", "100x30", "--kernel", "keys:a=-0.75",
                                  "--boundary", "reflect"]) == 0
    written = imaging.load_image(out)
    expected = imaging.resize(imaging.load_image(picture), size=(100, 30), kernel=imaging.kernel_from_text("keys:-0.75"),
                              boundary="reflect")
    np.testing.assert_array_equal(written, expected)
    assert "64x48 -> " in capsys.readouterr().out


def test_resize_options_reach_the_library(tmp_path, picture):
    out = tmp_path / "half.png"
    assert run_command("resize", ["resize", str(picture), str(out), "--scale", "0.5,0.25", "--kernel", "linear",
                                  "--no-antialias", "--linear-light"]) == 0
    expected = imaging.resize(imaging.load_image(picture), scale=(0.5, 0.25), kernel="linear", antialias=False,
                              linear_light=True)
    np.testing.assert_array_equal(imaging.load_image(out), expected)


@pytest.mark.parametrize("extra", [["--scale", "0"], ["--scale", "-2"], ["--size", "0x10"], ["--size", "ten"],
                                   ["--size", "30000x10"], ["--scale", "2", "--kernel", "gauss"],
                                   ["--scale", "2", "--boundary", "bounce"]])
def test_resize_bad_input_exits_2_and_writes_nothing(tmp_path, picture, extra):
    out = tmp_path / "never.png"
    assert run_command("resize", ["resize", str(picture), str(out), *extra]) == 2
    assert not out.exists()


def test_resize_refuses_a_file_that_is_not_an_image(tmp_path):
    bogus = tmp_path / "bogus.png"
    bogus.write_bytes(b"GIF89a but not really")
    assert run_command("resize", ["resize", str(bogus), str(tmp_path / "o.png"), "--scale", "2"]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bogus.png"]


@pytest.mark.slow  # > 5 s on the shared 2-core machine, warm caches
def test_compare_upscale_on_the_generated_card_writes_sorted_tables_and_a_sheet(tmp_path, capsys):
    out = tmp_path / "report"
    assert run_command("compare_upscale", ["compare-upscale", "--factor", "4", "--out", str(out), "--repeats", "1",
                                           "--quiet"]) == 0
    with open(out / "compare_upscale.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    methods = {row["method"] for row in rows}
    assert {"catmull-rom", "bspline-interp", "lanczos3", "Pillow BICUBIC"} <= methods
    scores = [float(row["psnr_db"]) for row in rows]
    assert scores == sorted(scores, reverse=True)  # best first
    # The smoothing B-spline cannot beat the interpolating kernels it blurs.
    rank = {row["method"]: int(row["rank"]) for row in rows}
    assert rank["bspline (smoothing)"] > rank["catmull-rom"]
    assert "| 1 |" in (out / "compare_upscale.md").read_text()
    sheet = imaging.load_image(out / "contact_sheet.png")
    assert sheet.shape[0] > 200 and sheet.shape[1] > 200
    assert "Upscaling by 4" in capsys.readouterr().out
    # A second run refuses to overwrite without --force, and overwrites with it.
    assert run_command("compare_upscale", ["compare-upscale", "--out", str(out), "--quiet", "--repeats", "1"]) == 2
    assert run_command("compare_upscale", ["compare-upscale", "--out", str(out), "--quiet", "--repeats", "1",
                                           "--force"]) == 0


def test_compare_upscale_scores_agree_with_the_metrics(tmp_path):
    image = make_test_card(96, 64)
    identity = Method("exact", "test", lambda low_res, size: image)  # an oracle that knows the answer
    linear = Method("linear", "tweenlab", lambda low_res, size: imaging.resize(low_res, size=size, kernel="linear"))
    comparison = compare_upscale(image, factor=2, repeats=1, methods=[linear, identity])
    assert [score.method for score in comparison.scores] == ["exact", "linear"]
    assert comparison.scores[0].psnr_db == float("inf")
    upscaled = imaging.resize(comparison.low_res, size=(96, 64), kernel="linear")
    assert comparison.scores[1].psnr_db == pytest.approx(imaging.psnr(image, upscaled), abs=1e-12)
    assert comparison.scores[1].ssim == pytest.approx(imaging.ssim(image, upscaled), abs=1e-12)


@pytest.mark.parametrize("factor", [1, 0, 100])
def test_compare_upscale_bad_factor_exits_2(tmp_path, picture, factor):
    assert run_command("compare_upscale", ["compare-upscale", str(picture), "--factor", str(factor),
                                           "--out", str(tmp_path / "r"), "--quiet"]) == 2


@pytest.mark.slow  # > 5 s on the shared 2-core machine, warm caches
def test_through_the_tweenlab_command_errors_are_one_line_and_exit_2(tmp_path, picture):
    """The real entry point (a subprocess, as a user runs it): success, then bad input as one stderr line."""
    import subprocess
    import sys

    out = tmp_path / "via_cli.png"
    done = subprocess.run([sys.executable, "-m", "tweenlab", "resize", str(picture), str(out), "--scale", "1.5"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert imaging.load_image(out).shape == (72, 96, 3)
    bogus = tmp_path / "bogus.jpg"
    bogus.write_text("no pixels here")
    done = subprocess.run([sys.executable, "-m", "tweenlab", "compare-upscale", str(bogus), "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0 and "bogus.jpg" in done.stderr and "Traceback" not in done.stderr


def test_the_contact_sheet_crop_is_where_the_methods_disagree():
    from imaging.compare import telling_crop

    original = np.zeros((64, 96, 3), np.uint8)
    same = original.copy()
    different = original.copy()
    different[40:56, 60:76] = 200  # only here do the two "methods" differ
    row, col = telling_crop(original, [same, different], 32)
    assert row <= 40 and row + 32 >= 56 and col <= 60 and col + 32 >= 76
