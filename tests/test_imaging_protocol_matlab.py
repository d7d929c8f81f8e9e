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
