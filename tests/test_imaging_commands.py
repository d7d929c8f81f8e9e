"""tweenlab resize and compare-upscale, end to end through their command modules."""
from __future__ import annotations

import argparse
import csv
import importlib

import numpy as np
import pytest

import imaging
from imaging.compare import Method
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


QUICK = ["--methods", "linear", "catmull-rom", "bicubic (matlab)", "--quiet"]


def test_compare_upscale_on_a_folder_writes_every_file_it_lists(tmp_path, capsys):
    import json

    dataset = tmp_path / "photos"
    dataset.mkdir()
    rng = np.random.default_rng(1)
    for index in range(2):  # smooth images with some texture, 60x52: not multiples of 4 (mod-crop applies)
        base = imaging.resize(rng.integers(0, 256, (13, 15, 3), dtype=np.uint8), size=(60, 52))
        imaging.save_image(base, dataset / f"p{index}.png")
    out = tmp_path / "report"
    assert run_command("compare_upscale", ["compare-upscale", str(dataset), "--scale", "2", "4", "--out", str(out),
                                           "--peers", "pillow", "--crop", "4,4,16,16", *QUICK]) == 0
    document = json.loads((out / "results.json").read_text())
    assert document["schema"] == "tweenlab.compare-upscale/1" and document["protocol"] == "sr"
    methods = {"linear", "catmull-rom", "bicubic (matlab)", "Pillow BICUBIC", "Pillow LANCZOS"}
    rows = document["rows"]
    assert len(rows) == 2 * 2 * len(methods)  # one row per image, method and scale
    assert {row["method"] for row in rows} == methods
    for row in rows:
        assert {"image", "method", "scale", "psnr", "ssim", "seconds"} <= set(row)
        assert 10 < row["psnr"] < 60 and 0 < row["ssim"] <= 1 and row["seconds"] > 0
    means = [m for m in document["means"] if m["scale"] == 2 and m["method"] == "linear"]
    mine = [r["psnr"] for r in rows if r["scale"] == 2 and r["method"] == "linear"]
    assert means[0]["psnr"] == pytest.approx(np.mean(mine)) and means[0]["images"] == 2
    # Every file results.json names exists and is a picture of the crop's size.
    assert len(document["sheets"]) == 2 and all((out / s["path"]).is_file() for s in document["sheets"])
    kinds = [c["kind"] for c in document["crops"] if c["image"] == "p0"]
    assert kinds == ["chosen", "disagreement", "edge", "texture"]
    for crop in document["crops"]:
        paths = [crop["reference"], crop["low_res"]] + [m[k] for m in crop["methods"]
                                                          for k in ("crop", "difference", "ssim_map")]
        for path in paths:
            assert imaging.load_image(out / path).shape[:2] == (crop["height"], crop["width"])
    for name in ("compare_upscale.md", "compare_upscale.csv", "compare_upscale_means.csv"):
        assert (out / name).stat().st_size > 100
    with open(out / "compare_upscale.csv", newline="") as handle:
        assert len(list(csv.DictReader(handle))) == len(rows)
    text = (out / "compare_upscale.md").read_text()
    assert "## Reading" in text and "wins with" in text and "Ringing" in text
    assert not list(out.rglob(".*.tmp*"))  # no temporary left behind
    # A second run refuses to overwrite without --force, and overwrites with it.
    assert run_command("compare_upscale", ["compare-upscale", str(dataset), "--scale", "2", "--out", str(out),
                                           "--peers", "none", *QUICK]) == 2
    assert run_command("compare_upscale", ["compare-upscale", str(dataset), "--scale", "2", "--out", str(out),
                                           "--peers", "none", "--force", *QUICK]) == 0


def test_compare_upscale_on_the_test_card_scores_each_region(tmp_path):
    from imaging.compare import compare, dataset_means, gather_pictures

    pictures = gather_pictures([])
    methods = [Method("linear", "tweenlab", lambda low, size: imaging.resize(low, size=size, kernel="linear")),
               Method("nearest", "tweenlab", lambda low, size: imaging.resize(low, size=size, kernel="nearest"))]
    comparison = compare(pictures, scales=(4,), methods=methods)
    regions = dataset_means(comparison.rows)[0]["regions"]
    assert set(regions) == {"zone plate", "edges", "text", "flat", "lines and bars"}
    # The flat patch is reconstructed almost exactly; the zone plate's rings beyond the LR Nyquist cannot be.
    assert regions["flat"]["psnr"] > regions["zone plate"]["psnr"] + 5


def test_compare_upscale_scores_agree_with_the_protocol():
    from imaging.compare import Picture, compare
    from imaging.protocol import downscale, mod_crop, score

    image = make_test_card(96, 64)
    exact = Method("exact", "test", lambda low_res, size: image)  # an oracle that knows the answer
    linear = Method("linear", "tweenlab", lambda low_res, size: imaging.resize(low_res, size=size, kernel="linear"))
    comparison = compare([Picture("card", "set", image)], scales=(2,), methods=[linear, exact])
    rows = {row["method"]: row for row in comparison.rows}
    assert rows["exact"]["psnr"] == float("inf") and rows["exact"]["overshoot"] == 0
    high_res = mod_crop(image, 2)
    upscaled = imaging.resize(downscale(high_res, 2, "matlab"), size=(96, 64), kernel="linear")
    expected = score(high_res, upscaled, 2, "sr")
    assert rows["linear"]["psnr"] == pytest.approx(expected.psnr, abs=1e-12)
    assert rows["linear"]["ssim"] == pytest.approx(expected.ssim, abs=1e-12)
    assert 0 < rows["linear"]["high_band"] < 1  # linear blurs: it keeps less than all of the high band


def test_compare_upscale_bad_inputs_exit_2_with_one_line_and_write_nothing(tmp_path, picture):
    import subprocess
    import sys

    tiny = tmp_path / "tiny.png"
    imaging.save_image(np.zeros((3, 3, 3), np.uint8), tiny)
    empty = tmp_path / "empty"
    empty.mkdir()
    cases = [([str(tiny), "--scale", "4"], "tiny"), ([str(empty)], "no images"),
             ([str(picture), "--peers", "pillow,gimp"], "gimp"), ([str(picture), "--scale", "1"], "scale"),
             ([str(picture), "--peers", ",,"], "an empty name between commas"),
             ([str(picture), "--methods", "magic"], "magic"), ([str(picture), "--crop", "1,2,3"], "--crop"),
             ([str(picture), "--crop", "40,40,30,30"], "does not fit")]
    for arguments, word in cases:
        out = tmp_path / "never"
        peers = [] if "--peers" in arguments else ["--peers", "none"]
        done = subprocess.run([sys.executable, "-m", "tweenlab", "compare-upscale", *arguments, *peers,
                               "--out", str(out), "--quiet"], capture_output=True, text=True, timeout=300)
        assert done.returncode == 2, (arguments, done.stderr)
        assert done.stderr.strip().count("\n") == 0 and word in done.stderr and "Traceback" not in done.stderr
        assert not out.exists(), arguments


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


def test_the_disagreement_crop_is_where_the_methods_disagree():
    from imaging.sheet import choose_crops

    rng = np.random.default_rng(0)
    original = rng.integers(0, 256, (64, 96, 3), dtype=np.uint8)
    same = original.copy()
    different = original.copy()
    different[40:56, 60:76] = 200  # only here do the two "methods" differ
    crops = choose_crops(original, [same, different], 2, "sr", count=3, size=24)
    first = crops[0]
    assert first.kind == "disagreement"
    assert first.y <= 40 and first.y + 24 >= 56 and first.x <= 60 and first.x + 24 >= 76
    boxes = [(c.x, c.y, c.x + c.width, c.y + c.height) for c in crops]
    for index, a in enumerate(boxes):  # the crops never overlap and stay inside the scored area
        assert 2 <= a[0] and a[2] <= 94 and 2 <= a[1] and a[3] <= 62
        for b in boxes[index + 1:]:
            assert a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]


def test_the_edge_crop_holds_the_strongest_edge():
    from imaging.sheet import choose_crops

    image = np.full((80, 80, 3), 100, np.uint8)
    image[:, 50:] = 110  # a weak edge
    image[10:30, 20:30] = 250  # the strongest edges: the sides of this bright block
    crops = choose_crops(image, [image, image], 2, "sr", count=3, size=16)
    edge = next(c for c in crops if c.kind == "edge")
    assert edge.x <= 30 and edge.x + 16 >= 20 and edge.y <= 30 and edge.y + 16 >= 10
