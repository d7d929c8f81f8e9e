"""imaging.mse / psnr / ssim: definitions, the reference SSIM, scikit-image as oracle."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import imaging


def noisy_pair(seed, shape=(40, 52, 3), sigma=12.0):
    rng = np.random.default_rng(seed)
    clean = rng.integers(0, 256, shape).astype(np.uint8)
    noisy = np.clip(clean + rng.normal(0, sigma, shape), 0, 255).astype(np.uint8)
    return clean, noisy


def test_psnr_of_identical_images_is_infinite_not_zero():
    image, _ = noisy_pair(0)
    # The seed returned 0 dB here, ranking a perfect frame below every imperfect one.
    assert imaging.mse(image, image) == 0.0
    assert imaging.psnr(image, image) == float("inf")
    assert imaging.ssim(image, image) == pytest.approx(1.0, abs=1e-12)


def test_psnr_follows_its_definition():
    first = np.zeros((4, 4), np.uint8)
    second = first.copy()
    second[0, 0] = 16  # mse = 256 / 16 = 16
    assert imaging.mse(first, second) == 16.0
    assert imaging.psnr(first, second) == pytest.approx(10 * np.log10(255**2 / 16.0), abs=1e-12)
    assert imaging.psnr(first.astype(np.uint16), second.astype(np.uint16)) == pytest.approx(
        10 * np.log10(65535**2 / 16.0), abs=1e-12)


@pytest.mark.parametrize("shape", [(1, 1), (5, 7), (364, 784, 3), (3, 4, 4)])
def test_the_mse_of_8_bit_images_is_the_float64_definition_to_the_last_bit(shape):
    """Integer sums for two uint8 images give exactly the float64 mean of the squared differences (both sum
    integers below 2^53 exactly), down to the extreme differences 0 - 255 and 255 - 0."""
    rng = np.random.default_rng(sum(shape))
    first = rng.integers(0, 256, shape, dtype=np.uint8)
    second = rng.integers(0, 256, shape, dtype=np.uint8)
    first.flat[0], second.flat[0] = 0, 255
    first.flat[-1], second.flat[-1] = 255, 0
    for a, b in ((first, second), (second, first), (first, first)):
        difference = a.astype(np.float64) - b.astype(np.float64)
        assert imaging.mse(a, b) == float(np.mean(difference * difference))
    everything = np.full((64, 64, 3), 255, np.uint8)
    assert imaging.mse(everything, np.zeros_like(everything)) == 255.0 ** 2


@pytest.mark.parametrize("seed", range(4))
def test_mse_and_psnr_equal_scikit_image(seed):
    skimage_metrics = pytest.importorskip("skimage.metrics", reason="scikit-image is the oracle for the metrics")
    clean, noisy = noisy_pair(seed)
    assert imaging.mse(clean, noisy) == pytest.approx(skimage_metrics.mean_squared_error(clean, noisy), abs=1e-9)
    assert imaging.psnr(clean, noisy) == pytest.approx(skimage_metrics.peak_signal_noise_ratio(clean, noisy), abs=1e-9)
    floats = clean / 255.0, noisy / 255.0
    assert imaging.psnr(*floats, data_range=1.0) == pytest.approx(
        skimage_metrics.peak_signal_noise_ratio(*floats, data_range=1.0), abs=1e-9)


@pytest.mark.parametrize("seed, shape, sigma", [(0, (40, 52, 3), 12.0), (1, (33, 27, 3), 40.0), (2, (11, 15), 5.0),
                                                (3, (64, 48, 4), 2.0)])
def test_ssim_equals_scikit_image(seed, shape, sigma):
    skimage_metrics = pytest.importorskip("skimage.metrics", reason="scikit-image is the oracle for SSIM")
    clean, noisy = noisy_pair(seed, shape, sigma)
    channel_axis = -1 if len(shape) == 3 else None
    options = dict(gaussian_weights=True, sigma=1.5, use_sample_covariance=False, channel_axis=channel_axis)
    theirs, their_map = skimage_metrics.structural_similarity(clean, noisy, data_range=255, full=True, **options)
    assert imaging.ssim(clean, noisy) == pytest.approx(theirs, abs=1e-6)
    np.testing.assert_allclose(imaging.ssim_map(clean, noisy), their_map, atol=1e-6)
    floats = clean / 255.0, noisy / 255.0
    assert imaging.ssim(*floats, data_range=1.0) == pytest.approx(
        skimage_metrics.structural_similarity(*floats, data_range=1.0, **options), abs=1e-6)


@settings(max_examples=15)
@given(seed=st.integers(0, 10_000), height=st.integers(11, 20), width=st.integers(11, 20))
def test_fast_ssim_equals_the_direct_window_sum(seed, height, width):
    clean, noisy = noisy_pair(seed, (height, width, 2), 30.0)
    assert imaging.ssim(clean, noisy) == pytest.approx(imaging.reference_ssim(clean, noisy), abs=1e-10)


def test_ssim_per_channel_averages_to_the_whole_image_value_and_drops_with_noise():
    clean, slightly = noisy_pair(5, sigma=3.0)
    _, heavily = noisy_pair(5, sigma=50.0)
    per_channel = imaging.ssim_per_channel(clean, slightly)
    assert per_channel.shape == (3,)
    assert imaging.ssim(clean, slightly) == pytest.approx(per_channel.mean(), abs=1e-15)
    assert imaging.ssim(clean, heavily) < imaging.ssim(clean, slightly) < 1.0


def test_error_images_are_uint8_and_black_where_the_images_agree():
    clean, noisy = noisy_pair(6)
    for picture in (imaging.difference_image(clean, noisy), imaging.ssim_image(clean, noisy)):
        assert picture.dtype == np.uint8 and picture.shape == clean.shape[:2] and picture.max() > 0
    assert imaging.difference_image(clean, clean).max() == 0
    assert imaging.ssim_image(clean, clean).max() == 0


@pytest.mark.parametrize("call, match", [
    (lambda: imaging.psnr(np.zeros((4, 4)), np.ones((4, 4))), "data_range is required"),
    (lambda: imaging.psnr(np.zeros((4, 4), np.uint8), np.zeros((4, 5), np.uint8)), "shape"),
    (lambda: imaging.psnr(np.zeros((4, 4)), np.ones((4, 4)), data_range=-1), "data_range"),
    (lambda: imaging.mse(np.full((4, 4), np.nan), np.ones((4, 4))), "NaN"),
    (lambda: imaging.ssim(np.zeros((10, 30), np.uint8), np.zeros((10, 30), np.uint8)), "11x11"),
])
def test_bad_metric_inputs_raise_image_errors(call, match):
    with pytest.raises(imaging.ImageError, match=match):
        call()


def test_psnr_from_a_measured_mse_is_psnr():
    rng = np.random.default_rng(5)
    first = rng.integers(0, 256, (9, 7, 3), dtype=np.uint8)
    second = np.clip(first.astype(int) + rng.integers(-3, 4, first.shape), 0, 255).astype(np.uint8)
    assert imaging.psnr_from_mse(imaging.mse(first, second), 255) == imaging.psnr(first, second)
    assert imaging.psnr_from_mse(0.0, 255) == float("inf")
    with pytest.raises(imaging.ImageError, match="mse"):
        imaging.psnr_from_mse(-1.0, 255)
