"""imaging.resize: invariants (hypothesis), fast path against the dense reference, inputs and errors."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import imaging
import interp
from imaging.resample import resample_axis
from imaging.tables import BOUNDARIES, axis_table

KERNELS = ("nearest", "linear", "catmull-rom", "keys", "bspline", "bspline-interp", "lanczos3")
INTERPOLATING = tuple(name for name in KERNELS if interp.kernel(name).interpolating)

sizes = st.integers(min_value=1, max_value=19)
kernels = st.sampled_from(KERNELS)
boundaries = st.sampled_from(BOUNDARIES)


def random_image(seed, height, width, channels=3, dtype=np.float64):
    return np.random.default_rng(seed).random((height, width, channels)).astype(dtype)


@given(in_size=sizes, out_size=st.integers(1, 40), kernel=kernels, boundary=boundaries, antialias=st.booleans())
def test_weight_tables_sum_to_one_and_stay_inside_the_padded_line(in_size, out_size, kernel, boundary, antialias):
    table = axis_table(in_size, out_size, kernel, boundary, antialias)
    # Each output pixel is a weighted mean of its taps: the weights are normalised.
    np.testing.assert_allclose(table.weights.sum(axis=1), 1.0, atol=1e-12)
    line = in_size + table.pad_before + table.pad_after
    assert table.first.min() >= 0
    assert (table.first + table.taps).max() <= line  # no read past the (padded) line, ever


@given(height=sizes, width=sizes, out_width=st.integers(1, 40), out_height=st.integers(1, 40), kernel=kernels,
       boundary=boundaries, antialias=st.booleans(), value=st.floats(-10, 10), dtype=st.sampled_from([np.float32, np.float64]))
def test_a_constant_image_stays_constant(height, width, out_width, out_height, kernel, boundary, antialias, value, dtype):
    image = np.full((height, width, 3), value, dtype=dtype)  # 3 channels: no alpha
    # 'constant' pads with cval: the constant beyond the border is the image's own value here.
    result = imaging.resize(image, size=(out_width, out_height), kernel=kernel, boundary=boundary,
                            antialias=antialias, cval=value)
    assert result.shape == (out_height, out_width, 3)
    # float32 working precision: ~1e-7 relative per multiply-add, tens of them.
    np.testing.assert_allclose(result, value, atol=1e-5 * max(1.0, abs(value)))


@given(height=sizes, width=sizes, kernel=st.sampled_from(INTERPOLATING), boundary=boundaries, seed=st.integers(0, 99))
def test_interpolating_kernels_at_scale_one_return_the_input(height, width, kernel, boundary, seed):
    image = random_image(seed, height, width)
    np.testing.assert_array_equal(imaging.resize(image, size=(width, height), kernel=kernel, boundary=boundary), image)
    # The pass itself (not only the skip) reproduces the samples: only w(0) = 1 is non-zero at integers.
    np.testing.assert_allclose(resample_axis(image, 1, width, kernel, boundary), image, atol=1e-9)
    np.testing.assert_allclose(resample_axis(image, 0, height, kernel, boundary), image, atol=1e-9)


@given(height=st.integers(2, 12), width=st.integers(2, 12), factor=st.sampled_from([3, 5]),
       kernel=st.sampled_from(INTERPOLATING), boundary=boundaries, seed=st.integers(0, 99))
def test_integer_upscale_then_sampling_the_old_centres_returns_the_input(height, width, factor, kernel, boundary, seed):
    image = random_image(seed, height, width)
    upscaled = imaging.resize(image, size=(width * factor, height * factor), kernel=kernel, boundary=boundary)
    # Output pixel i samples (i + 0.5) / factor - 0.5: old centre k is output pixel factor * k + (factor - 1) / 2.
    centre = (factor - 1) // 2
    np.testing.assert_allclose(upscaled[centre::factor, centre::factor], image, atol=1e-9)


@pytest.mark.slow  # > 5 s on the shared 2-core machine, warm caches
@given(height=sizes, width=sizes, out_width=st.integers(1, 30), out_height=st.integers(1, 30), kernel=kernels,
       boundary=boundaries, antialias=st.booleans(), seed=st.integers(0, 99))
def test_the_horizontal_and_vertical_passes_commute(height, width, out_width, out_height, kernel, boundary,
                                                    antialias, seed):
    image = random_image(seed, height, width, channels=1)
    rows_first = resample_axis(resample_axis(image, 1, out_width, kernel, boundary, antialias, 0.5),
                               0, out_height, kernel, boundary, antialias, 0.5)
    columns_first = resample_axis(resample_axis(image, 0, out_height, kernel, boundary, antialias, 0.5),
                                  1, out_width, kernel, boundary, antialias, 0.5)
    np.testing.assert_allclose(rows_first, columns_first, atol=1e-10)


@settings(max_examples=40)
@given(height=sizes, width=sizes, out_width=st.integers(1, 30), out_height=st.integers(1, 30), kernel=kernels,
       boundary=boundaries, antialias=st.booleans(), seed=st.integers(0, 99), dtype=st.sampled_from([np.float32, np.float64]))
def test_fast_path_equals_the_slow_reference(height, width, out_width, out_height, kernel, boundary, antialias, seed, dtype):
    image = random_image(seed, height, width, dtype=dtype)
    fast = imaging.resize(image, size=(out_width, out_height), kernel=kernel, boundary=boundary, antialias=antialias,
                          cval=0.25)
    slow = imaging.reference_resize(image, (out_width, out_height), kernel, boundary, antialias, cval=0.25)
    # Values in [0, 1]; float32 buffers and weights: a few ulps of 1 per tap.  (The fast path skips an
    # unchanged axis for interpolating kernels, the reference always sums: this also checks the skip.)
    np.testing.assert_allclose(fast, slow, atol=1e-5)


@settings(max_examples=30)
@given(height=sizes, width=sizes, out_width=st.integers(1, 30), out_height=st.integers(1, 30), kernel=kernels,
       boundary=boundaries, antialias=st.booleans(), seed=st.integers(0, 99))
def test_uint8_fast_path_is_the_reference_rounded_and_clipped(height, width, out_width, out_height, kernel, boundary,
                                                             antialias, seed):
    pixels = np.random.default_rng(seed).integers(0, 256, (height, width, 3)).astype(np.uint8)
    fast = imaging.resize(pixels, size=(out_width, out_height), kernel=kernel, boundary=boundary, antialias=antialias)
    slow = np.clip(imaging.reference_resize(pixels, (out_width, out_height), kernel, boundary, antialias), 0, 255)
    # Read as uint8 and written rounded by the passes themselves: within half a level of the exact value
    # (plus float32's ~1e-4 levels, which can tip a value lying on a half to the other side).
    assert np.abs(fast.astype(np.float64) - slow).max() <= 0.5 + 1e-3


def test_keys_parameter_passes_through_as_a_kernel_object():
    image = random_image(1, 9, 11)
    opencv_cubic = interp.kernel("keys", a=-0.75)
    by_object = imaging.resize(image, size=(20, 17), kernel=opencv_cubic)
    assert not np.allclose(by_object, imaging.resize(image, size=(20, 17), kernel="catmull-rom"))
    np.testing.assert_allclose(by_object, imaging.reference_resize(image, (20, 17), opencv_cubic), atol=1e-9)


def test_scale_and_size_give_the_same_result_and_unequal_scales_work():
    image = random_image(2, 10, 16)
    np.testing.assert_array_equal(imaging.resize(image, scale=(2.5, 0.5)), imaging.resize(image, size=(40, 5)))
    assert imaging.resize(image, scale=1.3).shape == (13, 21, 3)


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
def test_integer_outputs_are_rounded_and_clipped_float_outputs_are_not(dtype):
    top = np.iinfo(dtype).max
    step = np.zeros((6, 12), dtype=dtype)
    step[:, 6:] = top
    result = imaging.resize(step, size=(37, 6), kernel="lanczos3")
    assert result.dtype == dtype and result.min() == 0 and result.max() == top  # overshoot clipped
    # float32: the same arithmetic as the integer path (which sums in float32), so ties round alike.
    floats = imaging.resize(step.astype(np.float32), size=(37, 6), kernel="lanczos3")
    assert floats.max() > top and floats.min() < 0  # the ringing stays visible in float
    np.testing.assert_array_equal(result, np.clip(np.floor(floats + 0.5), 0, top))  # half up, as Pillow


def test_linear_light_checkerboard_downscales_to_mid_grey_in_light_not_in_code_values():
    board = (np.indices((32, 32)).sum(axis=0) % 2 * 255).astype(np.uint8)
    board = np.stack([board] * 3, axis=-1)
    # wrap: the even-sized board is periodic, so the border pixels see the same pattern as the rest.
    linear = imaging.resize(board, scale=0.5, kernel="linear", boundary="wrap", linear_light=True)
    naive = imaging.resize(board, scale=0.5, kernel="linear", boundary="wrap")
    # Half the light of white is sRGB 0.7354 * 255 = 187.5; averaging code values gives 127.5.
    assert np.all(np.abs(linear.astype(int) - 188) <= 1)
    assert np.all(np.abs(naive.astype(int) - 127.5) <= 0.5)


def test_premultiplied_alpha_keeps_transparent_colour_from_bleeding():
    image = np.zeros((4, 8, 4), dtype=np.uint8)
    image[:, :4] = (255, 0, 0, 255)  # opaque red
    image[:, 4:] = (0, 255, 0, 0)  # fully transparent green: its colour must not show
    result = imaging.resize(image, size=(19, 4), kernel="catmull-rom")
    visible = result[:, :, 3] > 0
    assert np.all(result[visible][:, 0] == 255) and np.all(result[visible][:, 1] == 0)
    assert np.all(result[~visible][:, :3] == 0)  # where alpha is 0 the colour is 0


def test_pil_images_come_back_as_pil_images_of_the_same_mode():
    from PIL import Image

    for mode, array in (("RGB", np.zeros((5, 6, 3), np.uint8)), ("F", np.ones((5, 6), np.float32)),
                        ("L", np.full((5, 6), 7, np.uint8))):
        image = Image.fromarray(array)
        result = imaging.resize(image, size=(9, 4))
        assert isinstance(result, Image.Image) and result.mode == mode and result.size == (9, 4)
    with pytest.raises(imaging.ImageError, match="'P'"):
        imaging.resize(Image.new("P", (4, 4)), size=(2, 2))


@pytest.mark.parametrize("arguments, match", [
    ({"size": (0, 4)}, "width"), ({"size": (4, -1)}, "height"), ({"scale": 0}, "scale x"),
    ({"scale": (1.0, -2.0)}, "scale y"), ({"scale": float("nan")}, "scale"), ({"scale": 0.001}, "no pixel"),
    ({}, "exactly one"), ({"size": (3, 3), "scale": 2}, "exactly one"),
    ({"size": (30_000, 10)}, "limit"), ({"size": (3, 3), "boundary": "bounce"}, "bounce"),
])
def test_bad_arguments_raise_image_errors_naming_the_value(arguments, match):
    with pytest.raises(imaging.ImageError, match=match):
        imaging.resize(np.zeros((8, 8, 3), np.uint8), **arguments)


def test_force_lifts_the_size_limit_and_nan_is_refused():
    wide = imaging.resize(np.zeros((1, 2), np.uint8), size=(20_001, 1), kernel="nearest", force=True)
    assert wide.shape == (1, 20_001)
    image = np.zeros((4, 4), np.float32)
    image[2, 3] = np.nan
    with pytest.raises(imaging.ImageError, match=r"\(2, 3\)"):
        imaging.resize(image, scale=2)
    with pytest.raises(imaging.ImageError, match="int32"):
        imaging.resize(np.zeros((4, 4), np.int32), scale=2)
    with pytest.raises(imaging.ImageError, match="linear_light"):
        imaging.resize(np.zeros((4, 4), np.float32), scale=2, linear_light=True)
    with pytest.raises(ValueError, match="gauss"):
        imaging.resize(np.zeros((4, 4), np.float32), scale=2, kernel="gauss")


@given(size=st.integers(1, 9), before=st.integers(0, 30), after=st.integers(0, 30), boundary=boundaries)
def test_vectorised_boundary_indices_follow_the_rule_sample_by_sample(size, before, after, boundary):
    from imaging.tables import _map_index, boundary_indices

    indices = boundary_indices(size, before, after, boundary)
    rule = "nearest" if boundary == "edge" else boundary  # the prefilter clamps for 'edge'
    expected = [_map_index(k, size, rule) for k in range(-before, size + after)]
    assert indices.tolist() == [-1 if index is None else index for index in expected]


def test_boundary_rules_extend_a_line_as_documented():
    from imaging.tables import _map_index, boundary_indices

    line = [1, 2, 3, 4]  # a b c d, extended by three samples on each side; 9 stands for cval
    expected = {"nearest": [1, 1, 1, 1, 2, 3, 4, 4, 4, 4], "reflect": [3, 2, 1, 1, 2, 3, 4, 4, 3, 2],
                "mirror": [4, 3, 2, 1, 2, 3, 4, 3, 2, 1], "wrap": [2, 3, 4, 1, 2, 3, 4, 1, 2, 3],
                "constant": [9, 9, 9, 1, 2, 3, 4, 9, 9, 9]}
    for boundary, values in expected.items():
        read = [_map_index(k, 4, boundary) for k in range(-3, 7)]
        assert [9 if index is None else line[index] for index in read] == values, boundary
        fast = boundary_indices(4, 3, 3, boundary)
        assert [9 if index < 0 else line[index] for index in fast] == values, boundary


def test_pass_order_skips_unchanged_axes_only_for_interpolating_kernels_and_picks_the_cheaper_order():
    from imaging.resample import pass_order

    catmull_rom, smoothing = interp.kernel("catmull-rom"), interp.kernel("bspline")
    assert pass_order((10, 20, 3), (10, 20), catmull_rom, True) == ()
    assert pass_order((10, 20, 3), (10, 40), catmull_rom, True) == (1,)
    assert pass_order((10, 20, 3), (30, 20), catmull_rom, True) == (0,)
    assert sorted(pass_order((10, 20, 3), (10, 20), smoothing, True)) == [0, 1]  # it blurs even at scale 1
    # Downscaling: the vertical pass first, so the horizontal one runs on 4x fewer rows; upscaling: the reverse.
    assert pass_order((2048, 2048, 3), (512, 512), catmull_rom, True) == (0, 1)
    assert pass_order((512, 512, 3), (2048, 2048), catmull_rom, True) == (1, 0)


def test_float_rgba_and_grey_alpha_are_premultiplied_too():
    image = np.zeros((3, 6, 4), np.float32)
    image[:, :3] = (0.2, 0.4, 0.6, 1.0)  # opaque colour
    image[:, 3:] = (5.0, 5.0, 5.0, 0.0)  # transparent: its (absurd) colour must not leak
    result = imaging.resize(image, size=(13, 3), kernel="lanczos3")
    visible = result[:, :, 3] > 1e-6
    np.testing.assert_allclose(result[visible][:, :3], np.broadcast_to([0.2, 0.4, 0.6], (visible.sum(), 3)), atol=1e-5)
    assert np.all(result[~visible][:, :3] == 0)
    grey_alpha = np.zeros((2, 4, 2), np.uint8)
    grey_alpha[:, :2] = (200, 255)
    grey_alpha[:, 2:] = (0, 0)
    resized = imaging.resize(grey_alpha, size=(9, 2), kernel="catmull-rom")
    assert np.all(resized[resized[:, :, 1] > 0][:, 0] == 200)
