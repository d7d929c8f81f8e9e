"""imaging.resize(..., convention="matlab") against resize-right, a pure-numpy resizer that claims MATLAB agreement."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import imaging

skimage_data = pytest.importorskip("skimage.data")
with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # "No PyTorch found": numpy is what we want
    resize_right = pytest.importorskip("resize_right")


def resize_right_matlab(image: np.ndarray, factor: float) -> np.ndarray:
    """resize-right's cubic with antialiasing and 'symmetric' padding, float64 (its MATLAB mode)."""
    return resize_right.resize(image.astype(np.float64), scale_factors=[factor, factor, 1],
                               interp_method=resize_right.interp_methods.cubic, antialiasing=True,
                               pad_mode="symmetric")


def photograph(name: str, side: int = 144) -> np.ndarray:
    image = getattr(skimage_data, name)()[:, :, :3]
    return np.ascontiguousarray(image[:side, :side])


@pytest.mark.parametrize("name", ["astronaut", "chelsea", "coffee"])
@pytest.mark.parametrize("factor", [1 / 4, 1 / 3, 1 / 2, 2, 3, 4])
def test_matlab_convention_matches_resize_right_on_photographs(name, factor):
    """Float64 in: the same numbers to 1e-9 (both are the same sum in float64; only summation order differs).

    uint8 in (uint8 out, resampled in float32 and rounded once): at most one level, on under 0.2 % of the
    values.  Float32 sums of ~4-16 taps carry a relative error of ~1e-6, i.e. ~3e-4 levels at 255, so only a
    value within 3e-4 of a half level can round the other way: about 2 * 3e-4 = 0.06 % of uniformly spread
    fractions; 0.2 % leaves room for the distribution not being uniform.
    """
    image = photograph(name)  # 144 is a multiple of 2, 3 and 4: MATLAB's and our sample positions coincide
    theirs = resize_right_matlab(image, factor)
    ours_float = imaging.resize(image.astype(np.float64), scale=factor, convention="matlab")
    assert ours_float.shape == theirs.shape
    np.testing.assert_allclose(ours_float, theirs, atol=1e-9)
    ours = imaging.resize(image, scale=factor, convention="matlab")
    expected = np.clip(np.floor(theirs + 0.5), 0, 255)
    difference = np.abs(ours.astype(np.float64) - expected)
    assert difference.max() <= 1
    assert np.mean(difference > 0) < 2e-3


def test_matlab_convention_differs_from_pillow_convention_only_near_the_border():
    image = photograph("astronaut", 120)
    matlab = imaging.resize(image.astype(np.float64), scale=0.25, convention="matlab")
    pillow = imaging.resize(image.astype(np.float64), scale=0.25)  # edge renormalisation instead of symmetric
    inner = (slice(2, -2), slice(2, -2))  # a stretched cubic at 1/4 reaches 8 input = 2 output pixels
    np.testing.assert_allclose(matlab[inner], pillow[inner], atol=1e-9)
    assert np.abs(matlab - pillow).max() > 0.1  # the borders do differ


@pytest.mark.parametrize("scale", [2, 3, 4])
def test_the_sr_baseline_with_resize_right_for_imresize_gives_the_same_decibels(scale):
    """The whole sr protocol with resize-right doing both imresize steps and numpy doing Y, shave and PSNR."""
    from imaging import protocol

    image = photograph("chelsea", 150)
    high_res = protocol.mod_crop(image, scale)
    low_theirs = np.clip(np.floor(resize_right_matlab(high_res, 1 / scale) + 0.5), 0, 255)
    back_theirs = np.clip(np.floor(resize_right_matlab(low_theirs, scale) + 0.5), 0, 255)
    luma = lambda rgb: 16 + rgb.astype(np.float64) @ np.array([65.481, 128.553, 24.966]) / 255  # noqa: E731
    reference, result = (luma(x)[scale:-scale, scale:-scale] for x in (high_res, back_theirs))
    theirs = 10 * np.log10(255 ** 2 / np.mean((reference - result) ** 2))
    low = protocol.downscale(high_res, scale, "matlab")
    ours = protocol.score(high_res, imaging.resize(low, scale=scale, convention="matlab"), scale, "sr")
    assert ours.psnr == pytest.approx(theirs, abs=0.01)
