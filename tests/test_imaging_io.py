"""imaging.load_image / save_image: modes converted once and said, bad files refused, atomic writes."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest
from PIL import Image

import imaging


def pattern(height=12, width=17, channels=3):
    return np.random.default_rng(0).integers(0, 256, (height, width, channels)).astype(np.uint8)


@pytest.mark.parametrize("channels, suffix", [(3, ".png"), (4, ".png"), (3, ".bmp"), (4, ".tif")])
def test_save_then_load_round_trips_losslessly(tmp_path, channels, suffix):
    image = pattern(channels=channels)
    path = tmp_path / f"picture{suffix}"
    imaging.save_image(image, path)
    np.testing.assert_array_equal(imaging.load_image(path), image)
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary left behind


def test_grey_images_load_as_rgb_without_a_warning(tmp_path):
    grey = pattern(channels=1)[:, :, 0]
    Image.fromarray(grey).save(tmp_path / "grey.png")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        loaded = imaging.load_image(tmp_path / "grey.png")
    np.testing.assert_array_equal(loaded, np.stack([grey] * 3, axis=-1))


@pytest.mark.parametrize("mode, suffix, transparency, expected_channels", [
    ("P", ".png", None, 3), ("P", ".png", 0, 4), ("CMYK", ".jpg", None, 3)])
def test_palette_and_cmyk_are_converted_and_the_conversion_is_said(tmp_path, mode, suffix, transparency,
                                                                     expected_channels):
    path = tmp_path / f"odd{suffix}"
    converted = Image.fromarray(pattern()).convert(mode)
    # A palette entry marked transparent makes the palette image load as RGBA.
    converted.save(path, **({} if transparency is None else {"transparency": transparency}))
    with pytest.warns(imaging.ImageConversionWarning, match=f"'{mode}' converted"):
        loaded = imaging.load_image(path)
    assert loaded.dtype == np.uint8 and loaded.shape == (12, 17, expected_channels)


def test_other_modes_and_non_images_are_refused_with_the_file_named(tmp_path):
    Image.fromarray(np.zeros((4, 4), np.float32)).save(tmp_path / "float.tif")
    with pytest.raises(imaging.ImageError, match=r"float\.tif.*'F'"):
        imaging.load_image(tmp_path / "float.tif")
    (tmp_path / "text.png").write_text("not a picture")
    with pytest.raises(imaging.ImageError, match=r"text\.png: not an image"):
        imaging.load_image(tmp_path / "text.png")
    with pytest.raises(imaging.ImageError, match="no such file"):
        imaging.load_image(tmp_path / "missing.png")


def test_save_refuses_what_it_cannot_write_and_leaves_the_old_file_alone(tmp_path):
    path = tmp_path / "kept.png"
    imaging.save_image(pattern(), path)
    before = path.read_bytes()
    for array, match in ((np.zeros((4, 4, 3), np.float32), "dtype float32"), (np.zeros((4, 4, 2), np.uint8), "shape")):
        with pytest.raises(imaging.ImageError, match=match):
            imaging.save_image(array, path)
    with pytest.raises(imaging.ImageError, match="suffix"):
        imaging.save_image(pattern(), tmp_path / "picture.unknown")
    assert path.read_bytes() == before


def test_numba_functions_run_as_plain_python(tmp_path):
    """NUMBA_DISABLE_JIT=1: every pass and the SSIM kernel also run uncompiled, with the same results."""
    script = textwrap.dedent("""
        import numpy as np, imaging
        rng = np.random.default_rng(0)
        image = rng.random((6, 7, 3)).astype(np.float32)
        for kernel in ("catmull-rom", "bspline-interp", "bspline"):
            fast = imaging.resize(image, size=(9, 4), kernel=kernel, boundary="reflect")
            slow = imaging.reference_resize(image, (9, 4), kernel, "reflect")
            assert np.abs(fast - slow).max() < 1e-5, kernel
        pixels = rng.integers(0, 256, (6, 7, 3)).astype(np.uint8)
        for kernel, size in (("catmull-rom", (9, 4)), ("bspline-interp", (3, 11))):
            fast = imaging.resize(pixels, size=size, kernel=kernel).astype(float)
            slow = np.clip(imaging.reference_resize(pixels, size, kernel), 0, 255)
            assert np.abs(fast - slow).max() <= 0.5 + 1e-3, kernel  # rounded to the nearest level
        first = rng.integers(0, 256, (12, 13, 2)).astype(np.uint8)
        second = rng.integers(0, 256, (12, 13, 2)).astype(np.uint8)
        assert abs(imaging.ssim(first, second) - imaging.reference_ssim(first, second)) < 1e-10
        print("plain python ok")
    """)
    environment = dict(os.environ, NUMBA_DISABLE_JIT="1")
    done = subprocess.run([sys.executable, "-c", script], env=environment, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "plain python ok" in done.stdout
