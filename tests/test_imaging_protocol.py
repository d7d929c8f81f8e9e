"""The super-resolution protocol: BT.601 Y, mod-crop, shave, PSNR/SSIM, checked against independent computations."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import imaging
from imaging import protocol
from imaging.color import YCBCR_MATRIX, rgb_to_ycbcr, y_channel, ycbcr_to_rgb

skimage_data = pytest.importorskip("skimage.data")
PHOTOGRAPHS = ("astronaut", "chelsea", "coffee")


def photograph(name: str, side: int = 192) -> np.ndarray:
    """A centre crop of one of scikit-image's bundled photographs (small, to keep the tests quick)."""
    image = getattr(skimage_data, name)()[:, :, :3]
    top, left = (image.shape[0] - side) // 2, (image.shape[1] - side) // 2
    return np.ascontiguousarray(image[top:top + side, left:left + side])


def test_rgb_to_ycbcr_is_the_published_bt601_matrix():
    # BT.601 from its definition: luma weights Kr = 0.299, Kb = 0.114; 219 levels of luma, 224 of chroma.
    kr, kb = 0.299, 0.114
    kg = 1 - kr - kb
    luma = np.array([kr, kg, kb])
    cb = (np.array([0, 0, 1]) - luma) / (2 * (1 - kb))
    cr = (np.array([1, 0, 0]) - luma) / (2 * (1 - kr))
    derived = np.vstack([219 * luma, 224 * cb, 224 * cr])
    published = np.array([[65.481, 128.553, 24.966], [-37.797, -74.203, 112.0], [112.0, -93.786, -18.214]])
    np.testing.assert_allclose(YCBCR_MATRIX, published, atol=0)
    np.testing.assert_allclose(derived, published, atol=5e-4)  # published to three decimals
    corners = np.array([[[0, 0, 0], [255, 255, 255], [255, 0, 0], [0, 0, 255]]], dtype=np.uint8)
    ycbcr = rgb_to_ycbcr(corners)
    np.testing.assert_allclose(ycbcr[0, 0], [16, 128, 128], atol=1e-12)
    np.testing.assert_allclose(ycbcr[0, 1], [235, 128, 128], atol=1e-9)  # studio range: white is 235
    np.testing.assert_allclose(ycbcr[0, 2], [16 + 65.481, 128 - 37.797, 240], atol=1e-9)
    np.testing.assert_allclose(ycbcr[0, 3, 1], 240, atol=1e-9)
    np.testing.assert_allclose(y_channel(corners), ycbcr[:, :, 0], atol=1e-12)


def test_rgb_to_ycbcr_agrees_with_scikit_image():
    from skimage.color import rgb2ycbcr

    image = photograph("coffee", 64)
    np.testing.assert_allclose(rgb_to_ycbcr(image), rgb2ycbcr(image), atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(arrays(np.float64, (3, 5, 3), elements=st.floats(0, 255)))
def test_ycbcr_to_rgb_inverts_rgb_to_ycbcr(rgb):
    np.testing.assert_allclose(ycbcr_to_rgb(rgb_to_ycbcr(rgb)), rgb, atol=1e-9)


def independent_protocol(high_res: np.ndarray, scale: int) -> tuple[float, float]:
    """The protocol written again from its description, with Pillow's bicubic both ways and numpy:
    mod-crop, shrink, enlarge, Y = 16 + (65.481 R + 128.553 G + 24.966 B) / 255, shave, PSNR; SSIM by
    scikit-image (Gaussian sigma 1.5, population covariance, L = 255)."""
    from PIL import Image
    from skimage.metrics import structural_similarity

    height, width = high_res.shape[0] // scale * scale, high_res.shape[1] // scale * scale
    cropped = high_res[:height, :width]
    small = Image.fromarray(cropped).resize((width // scale, height // scale), Image.Resampling.BICUBIC)
    back = np.asarray(small.resize((width, height), Image.Resampling.BICUBIC))

    def luma(rgb):
        rgb = rgb.astype(np.float64)
        return 16 + (65.481 * rgb[..., 0] + 128.553 * rgb[..., 1] + 24.966 * rgb[..., 2]) / 255

    reference = luma(cropped)[scale:-scale, scale:-scale]
    result = luma(back)[scale:-scale, scale:-scale]
    psnr = 10 * np.log10(255 ** 2 / np.mean((reference - result) ** 2))
    ssim = structural_similarity(reference, result, data_range=255, gaussian_weights=True, sigma=1.5,
                                 use_sample_covariance=False)
    return psnr, ssim


@pytest.mark.parametrize("name", PHOTOGRAPHS)
@pytest.mark.parametrize("scale", [2, 3, 4])
def test_protocol_agrees_with_an_independent_pillow_and_numpy_version(name, scale):
    """Ours with Pillow's conventions (catmull-rom, edge border) both ways against Pillow itself: 0.01 dB.

    The residual is Pillow's 8-bit rounding between its two passes and its fixed-point weights (at most one
    level on a few per cent of pixels; imaging.resample's NB), which moves a ~30 dB PSNR by ~0.001 dB.
    """
    image = photograph(name, 190)  # not a multiple of 3 or 4: the mod-crop matters
    high_res = protocol.mod_crop(image, scale)
    low_res = protocol.downscale(high_res, scale, "catmull-rom")
    upscaled = imaging.resize(low_res, size=(high_res.shape[1], high_res.shape[0]), kernel="catmull-rom")
    ours = protocol.score(high_res, upscaled, scale, "sr")
    psnr, ssim = independent_protocol(image, scale)
    assert ours.psnr == pytest.approx(psnr, abs=0.01)
    assert ours.ssim == pytest.approx(ssim, abs=1e-3)
    assert 18 < ours.psnr < 45  # a real photograph's bicubic figure, not a degenerate one


def test_score_shaves_exactly_scale_pixels_and_uses_y():
    rng = np.random.default_rng(3)
    reference = rng.integers(0, 256, (40, 44, 3), dtype=np.uint8)
    damaged = reference.copy()
    damaged[:3, :] = 0  # damage only inside the 3-pixel border: the x3 protocol never sees it
    damaged[:, -3:] = 255
    assert protocol.score(reference, damaged, 3, "sr").psnr == float("inf")
    assert protocol.score(reference, damaged, 2, "sr").psnr < 40
    assert protocol.score(reference, damaged, 3, "rgb").psnr == pytest.approx(imaging.psnr(reference, damaged))
    # A chroma-only change that keeps Y is invisible to sr: swap in a colour of the same Y.
    grey = np.full((30, 30, 3), 128, np.uint8)
    tinted = grey.copy()
    tinted[..., 0], tinted[..., 2] = 128 + 24, 128 - int(round(24 * 65.481 / 24.966))
    y_change = abs(y_channel(tinted) - y_channel(grey)).max()
    assert y_change < 0.5 and protocol.score(grey, tinted, 2, "rgb").psnr < 30


def test_mod_crop_is_the_top_left_multiple_and_refuses_small_images():
    image = np.zeros((37, 50, 3), np.uint8)
    assert protocol.mod_crop(image, 4).shape == (36, 48, 3)
    with pytest.raises(imaging.ImageError, match="tiny.*too small for scale 4"):
        protocol.mod_crop(np.zeros((3, 3, 3), np.uint8), 4, "tiny")
    with pytest.raises(imaging.ImageError, match="scale must be an integer"):
        protocol.mod_crop(image, 1)


def test_the_matlab_downscale_of_a_constant_stays_constant_and_sizes_by_ceil():
    flat = np.full((30, 42, 3), 77, np.uint8)
    assert np.array_equal(protocol.downscale(flat, 3, "matlab"), np.full((10, 14, 3), 77, np.uint8))
    # ceil(n * s): 10 * 0.45 = 4.5 -> 5 (MATLAB), where Pillow's rounding gives 5 too but 11 * 0.5 = 5.5 -> 6 vs 6;
    # the rules part at 7 * 0.3 = 2.1 -> 3 (ceil) against 2 (round).
    assert imaging.resize(np.zeros((7, 7), np.float32), scale=0.3, convention="matlab").shape == (3, 3)
    assert imaging.resize(np.zeros((7, 7), np.float32), scale=0.3).shape == (2, 2)
    assert imaging.resize(np.zeros((255, 255), np.float32), scale=1 / 3, convention="matlab").shape == (85, 85)


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 4), st.integers(0, 3), st.integers(0, 3), st.integers(0, 2**32 - 1))
def test_score_is_the_shaved_y_psnr_for_any_image(scale, extra_rows, extra_cols, seed):
    rng = np.random.default_rng(seed)
    shape = (12 * scale // 2 + 2 * scale + extra_rows, 12 * scale // 2 + 2 * scale + extra_cols, 3)
    high_res = protocol.mod_crop(rng.integers(0, 256, shape, dtype=np.uint8), scale)
    assert high_res.shape[0] % scale == 0 and high_res.shape[0] > shape[0] - scale
    noisy = np.clip(high_res.astype(np.int16) + rng.integers(-9, 10, high_res.shape), 0, 255).astype(np.uint8)
    weights = np.array([65.481, 128.553, 24.966]) / 255
    inner = (slice(scale, -scale), slice(scale, -scale))
    difference = (high_res.astype(np.float64) @ weights - noisy.astype(np.float64) @ weights)[inner]
    expected = 10 * np.log10(255 ** 2 / np.mean(difference ** 2)) if np.any(difference) else float("inf")
    assert protocol.score(high_res, noisy, scale, "sr").psnr == pytest.approx(expected, abs=1e-9)
