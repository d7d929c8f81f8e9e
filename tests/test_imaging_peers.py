"""imaging against the libraries people already use, where they compute the same thing.

Which of our boundaries matches each peer (checked here or in the docs):
Pillow's resample == ``edge``; OpenCV's resize (BORDER_REPLICATE) == ``nearest``;
scipy.ndimage.zoom(grid_mode=True): mode 'nearest' == ``nearest``, 'reflect'/'grid-mirror'
== ``reflect``, 'mirror' == ``mirror``, 'grid-wrap' == ``wrap``, 'grid-constant' == ``constant``.
"""
from __future__ import annotations

import numpy as np
import pytest

import imaging
import interp

Image = pytest.importorskip("PIL.Image", reason="Pillow is the reference for antialiased resampling")

SIZES = [(23, 17), (61, 45), (9, 7), (40, 13)]  # from 31x29: up, up, down, mixed


def random_plane(seed, height=29, width=31):
    return np.random.default_rng(seed).random((height, width)).astype(np.float32)


def generated_rgb(height=48, width=64):
    """A smooth gradient with a sharp disc and noise: edges (ringing) and texture (detail)."""
    rows, cols = np.mgrid[0:height, 0:width]
    disc = ((rows - height / 2) ** 2 + (cols - width / 2) ** 2 < (height / 3) ** 2) * 120.0
    noise = np.random.default_rng(7).normal(0, 20, (height, width, 3))
    image = np.stack([cols * 255.0 / width, rows * 255.0 / height, disc + 60], axis=-1) + noise
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


@pytest.mark.parametrize("kernel, pillow_filter", [("catmull-rom", "BICUBIC"), ("linear", "BILINEAR"),
                                                   ("lanczos3", "LANCZOS")])
@pytest.mark.parametrize("size", SIZES)
@pytest.mark.parametrize("seed", [0, 1])
def test_float_planes_equal_pillow_mode_f(kernel, pillow_filter, size, seed):
    plane = random_plane(seed)
    ours = imaging.resize(plane, size=size, kernel=kernel)
    theirs = np.asarray(Image.fromarray(plane, mode="F").resize(size, getattr(Image.Resampling, pillow_filter)))
    # Pillow computes in double weights on float pixels, we in float32: 1e-4 is ~1000 ulps of 1.
    np.testing.assert_allclose(ours, theirs, atol=1e-4)


@pytest.mark.parametrize("size", [(128, 96), (200, 150), (32, 24), (21, 37)])
def test_uint8_rgb_is_within_one_level_of_pillow(size):
    image = generated_rgb()
    pillow_image = Image.fromarray(image)
    linear = imaging.resize(image, size=size, kernel="linear").astype(int)
    pillow_linear = np.asarray(pillow_image.resize(size, Image.Resampling.BILINEAR)).astype(int)
    assert np.abs(linear - pillow_linear).max() <= 1
    cubic = imaging.resize(image, size=size, kernel="catmull-rom").astype(int)
    pillow_cubic = np.asarray(pillow_image.resize(size, Image.Resampling.BICUBIC)).astype(int)
    # Pillow rounds and clips to 8 bits between its passes (we keep float32): where the first pass
    # overshoots past 0 or 255 the clip changes the second pass by a few levels, so only most values
    # agree within one level.
    close = np.abs(cubic - pillow_cubic) <= 1
    assert close.mean() >= 0.99


@pytest.mark.parametrize("size", [(128, 96), (150, 131), (64, 49)])
def test_keys_075_without_antialias_equals_opencv_inter_cubic_upscaling(size):
    cv2 = pytest.importorskip("cv2", reason="OpenCV is the reference for INTER_CUBIC")
    image = generated_rgb()
    ours = imaging.resize(image, size=size, kernel=interp.kernel("keys", a=-0.75), boundary="nearest",
                          antialias=False).astype(int)
    theirs = cv2.resize(image, size, interpolation=cv2.INTER_CUBIC).astype(int)
    # OpenCV works in fixed point (11-bit weights): at most one level apart.
    assert np.abs(ours - theirs).max() <= 1


@pytest.mark.parametrize("boundary, scipy_mode", [("mirror", "mirror"), ("reflect", "reflect"),
                                                  ("reflect", "grid-mirror"), ("nearest", "nearest"),
                                                  ("wrap", "grid-wrap"), ("constant", "grid-constant")])
@pytest.mark.parametrize("size", [(61, 45), (23, 17), (40, 13)])
def test_bspline_interp_equals_scipy_zoom_order_3(boundary, scipy_mode, size):
    ndimage = pytest.importorskip("scipy.ndimage", reason="scipy is the reference for the prefiltered B-spline")
    plane = random_plane(3).astype(np.float64)
    zoom = (size[1] / plane.shape[0], size[0] / plane.shape[1])
    theirs = ndimage.zoom(plane, zoom, order=3, grid_mode=True, mode=scipy_mode)
    ours = imaging.resize(plane, size=size, kernel="bspline-interp", boundary=boundary, antialias=False)
    np.testing.assert_allclose(ours, theirs, atol=1e-5)
    # And in float32, where the prefilter and both passes run in float32.
    ours32 = imaging.resize(plane.astype(np.float32), size=size, kernel="bspline-interp", boundary=boundary,
                            antialias=False)
    np.testing.assert_allclose(ours32, theirs, atol=1e-5)


@pytest.mark.parametrize("size", SIZES)
def test_nearest_point_sampling_equals_pillow_nearest_and_opencv_nearest_exact(size):
    image = generated_rgb(29, 31)
    ours = imaging.resize(image, size=size, kernel="nearest", antialias=False)
    # Both pick the input pixel under the output centre, floor((i + 0.5) * n_in / n_out): identical, not close.
    np.testing.assert_array_equal(ours, np.asarray(Image.fromarray(image).resize(size, Image.Resampling.NEAREST)))
    cv2 = pytest.importorskip("cv2", reason="OpenCV's INTER_NEAREST_EXACT uses the same centres")
    np.testing.assert_array_equal(ours, cv2.resize(image, size, interpolation=cv2.INTER_NEAREST_EXACT))


@pytest.mark.parametrize("size", [(9, 7), (15, 11), (7, 5)])
def test_antialiased_nearest_downscale_is_pillow_box_average(size):
    # Sizes where no input centre lies exactly on an output pixel's edge: there interp's box, [-1/2, 1/2),
    # gives the pixel to the right-hand output and Pillow's, (-1/2, 1/2], to the left-hand one.
    plane = random_plane(4)
    ours = imaging.resize(plane, size=size, kernel="nearest")
    theirs = np.asarray(Image.fromarray(plane, mode="F").resize(size, Image.Resampling.BOX))
    np.testing.assert_allclose(ours, theirs, atol=1e-4)
