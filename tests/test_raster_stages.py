"""Each stage of the fast rasterizer (raster/stages.py) against its plain twin in raster/reference.py.

The whole-frame tests (test_raster_render.py) hold the pipeline together; these hold
one idea at a time, so a student who edits a stage learns which one broke.
"""
from __future__ import annotations

import numpy as np
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from imaging.compiled import python_callables
from raster import reference
from raster import stages as stage_kernels
from raster import texture as texture_kernels
from raster.clip import SUBPIXEL_ONE
from raster.render import SHADINGS
from raster.texture import FILTERS, WRAPS, pack_textures

#: The stages are ``@inner`` numba functions (no Python wrapper of their own): called here through one each.
stages = python_callables(stage_kernels)
samplers = python_callables(texture_kernels)

# fixed-point corners near a small image, often exactly on pixel centres (ties for the fill rule)
coordinate = st.one_of(st.integers(-300, 12 * SUBPIXEL_ONE + 300),
                       st.integers(-1, 12).map(lambda i: i * SUBPIXEL_ONE + SUBPIXEL_ONE // 2))
corners = st.tuples(*[coordinate] * 6)


def oriented(corners_fixed):
    """The corners with b and c swapped when needed, so that area = E_ab(c) > 0 (as the tile walker does)."""
    ax, ay, bx, by, cx, cy = corners_fixed
    area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    if area < 0:
        return (ax, ay, cx, cy, bx, by), -area
    return corners_fixed, area


def pixel_centres(width, height):
    pixel_x = (np.arange(width, dtype=np.int64) * SUBPIXEL_ONE + SUBPIXEL_ONE // 2)[None, :]
    pixel_y = (np.arange(height, dtype=np.int64) * SUBPIXEL_ONE + SUBPIXEL_ONE // 2)[:, None]
    return pixel_x, pixel_y


#: A "bias" so low that every pixel counts as covered (E >= -2^60 for any edge function): the depth
#: arithmetic of ``depth_test_span`` tested on its own.
EVERY_PIXEL = (2**60, 2**60, 2**60)


def fast_depth_test_row(corners_fixed, area, depth_abc, depth_row, bias=None):
    """``stages.depth_test_span`` over the row of pixels from (0, 0), primitive 7, with the triangle's own
    top-left biases (or ``bias``); returns the visible row."""
    visible_row = np.full(depth_row.shape[0], -1, np.int32)
    edge_first, step_x, _step_y, own_bias, _inv_step_x = stages.triangle_setup(corners_fixed, 0, 0)
    edges = (edge_first, step_x, own_bias if bias is None else bias)
    stages.depth_test_span(edges, 1.0 / area, depth_abc, (0, depth_row.shape[0]), np.int32(7), depth_row, visible_row)
    return visible_row


def reference_depth_window(corners_fixed, area, depth_abc, width):
    """The reference's float32 window depth at the first ``width`` pixel centres of row 0: from exact edges."""
    e_ab, e_bc, e_ca = reference.edge_functions(corners_fixed, *pixel_centres(width, 1))
    inv_area = 1.0 / area
    return ((e_bc * inv_area) * depth_abc[0] + (e_ca * inv_area) * depth_abc[1]
            + (e_ab * inv_area) * depth_abc[2]).astype(np.float32)[0]


@given(corners_fixed=corners)
@settings(max_examples=150)
def test_setup_and_span_coverage_cover_the_reference_pixels_exactly(corners_fixed):
    """Per row: the span holds every covered pixel and at most one more at each end, and the edge test of
    ``depth_test_span`` over it (every depth passing) records exactly the reference's covered pixels."""
    corners_fixed, area = oriented(corners_fixed)
    assume(area > 0)
    width = height = 12
    expected = reference.covered(reference.edge_functions(corners_fixed, *pixel_centres(width, height)),
                                 corners_fixed)
    edge_row, step_x, step_y, bias, inv_step_x = stages.triangle_setup(corners_fixed, 0, 0)
    got = np.zeros((height, width), bool)
    for j in range(height):
        first_k, last_k = stages.span_coverage(edge_row, step_x, inv_step_x, bias, width - 1)
        covered = np.flatnonzero(expected[j])
        if covered.size:
            assert first_k <= covered[0] and covered[-1] <= last_k
            assert covered[0] - first_k <= 1 and last_k - covered[-1] <= 1
        if first_k <= last_k:
            edge_first = tuple(e + first_k * s for e, s in zip(edge_row, step_x))
            depth_row, visible_row = np.full(width, np.inf, np.float32), np.full(width, -1, np.int32)
            stages.depth_test_span((edge_first, step_x, bias), 1.0 / area, (0.5, 0.5, 0.5),
                                   (first_k, last_k - first_k + 1), np.int32(7), depth_row, visible_row)
            got[j] = visible_row == 7
        edge_row = tuple(e + s for e, s in zip(edge_row, step_y))
    np.testing.assert_array_equal(got, expected)


def check_edge_span(edge, step, first, last):
    """``edge_span``'s span holds every k of [first, last] with edge + k step >= 0, and at most one k besides."""
    first_k, last_k = stages.edge_span(edge, step, 1.0 / step if step else 0.0, first, last)
    inside = [k for k in range(first, last + 1) if edge + k * step >= 0]
    assert first <= first_k and last_k <= last  # within the row
    if inside:
        assert first_k <= inside[0] and inside[-1] <= last_k
    assert max(0, last_k - first_k + 1) - len(inside) <= 1


@given(edge=st.integers(-10**9, 10**9), step=st.integers(-10**6, 10**6), first=st.integers(0, 40),
       length=st.integers(-1, 60))
def test_edge_span_holds_the_pixels_the_edge_test_passes(edge, step, first, length):
    check_edge_span(edge, step, first, first + length)


@given(quotient=st.integers(-2**20, 2**20), offset=st.integers(-3, 3), step=st.integers(1, 2**23).map(lambda s: 256 * s),
       sign=st.sampled_from([-1, 1]), first=st.integers(-2**20, 2**20), length=st.integers(-1, 130))
# bounds on a whole number where the float estimate lands past it (found by search): rounded without the
# margin, ceil would cut the first covered pixel, floor the last
@example(quotient=-58131, offset=0, step=268413184, sign=1, first=70, length=20)
@example(quotient=2750, offset=0, step=2130876928, sign=-1, first=60, length=20)
def test_edge_span_holds_the_pixels_at_guard_band_magnitudes(quotient, offset, step, sign, first, length):
    """Edges up to 2^46 whose bound -edge/step falls on, or a few units either side of, a whole number
    (where the float estimate rounds the wrong way), and spans on either side of the bound or across it."""
    step *= sign
    edge = -quotient * step + offset
    assume(abs(edge) < 2**46)
    first = quotient + first % 140 - 70  # spans near the bound, where it matters
    check_edge_span(edge, step, first, first + length)


@given(corners_fixed=corners, seed=st.integers(0, 2**31))
@settings(max_examples=60)
def test_depth_test_span_keeps_the_reference_winners(corners_fixed, seed):
    corners_fixed, area = oriented(corners_fixed)
    assume(area > 0)
    width = 12
    rng = np.random.default_rng(seed)
    depth_abc = tuple(rng.uniform(0, 1, 3))
    depth_row = rng.uniform(0, 1, width).astype(np.float32)
    old_row = depth_row.copy()
    visible_row = fast_depth_test_row(corners_fixed, area, depth_abc, depth_row, bias=EVERY_PIXEL)
    depth_window = reference_depth_window(corners_fixed, area, depth_abc, width)
    every_pixel = np.ones(width, bool)  # every pixel counts as covered: only the z comparison is tested
    wins = reference.depth_test_stage(depth_window, old_row, every_pixel)
    np.testing.assert_array_equal(visible_row == 7, wins)
    np.testing.assert_array_equal(depth_row, np.where(wins, depth_window, old_row))


#: A fixed-point coordinate anywhere in the guard band of the widest image (raster.clip.GUARD_PIXELS past each edge).
guard_coordinate = st.integers(-(8192 + 64) * SUBPIXEL_ONE, (16384 + 8192 + 64) * SUBPIXEL_ONE)


@given(corners_fixed=st.tuples(*[guard_coordinate] * 6), seed=st.integers(0, 2**31))
@settings(max_examples=60)
def test_depth_test_span_is_exact_for_guard_band_sized_triangles(corners_fixed, seed):
    """depth_test_span steps the edge functions in float64: for the largest triangles the guard band lets
    through (edge functions up to ~2^46) its depths are still, bit for bit, the exact integers' ones."""
    corners_fixed, area = oriented(corners_fixed)
    assume(area > 0)
    width = 40
    rng = np.random.default_rng(seed)
    depth_abc = tuple(rng.uniform(0, 1, 3))
    depth_row = np.full(width, np.inf, np.float32)  # every pixel passes: the written depths are compared
    visible_row = fast_depth_test_row(corners_fixed, area, depth_abc, depth_row, bias=EVERY_PIXEL)
    edges = reference.edge_functions(corners_fixed, *pixel_centres(width, 1))
    assert max(abs(int(e)) for edge in edges for e in (edge.max(), edge.min())) < 2**53
    depth_window = reference_depth_window(corners_fixed, area, depth_abc, width)
    finite = np.isfinite(depth_window)
    np.testing.assert_array_equal(depth_row[finite], depth_window[finite])
    assert np.all(visible_row[finite] == 7)


@given(bary=st.tuples(*[st.floats(0.0, 1.0)] * 3), inv_w=st.tuples(*[st.floats(1e-3, 10.0)] * 3))
def test_bary_screen_to_clip_is_the_reference_formula(bary, inv_w):
    assume(sum(bary) > 1e-6)
    bary_clip, inv_q = stages.bary_screen_to_clip(bary, inv_w)
    expected = reference.bary_clip_from_screen(np.array([bary]), np.array(inv_w))[0]
    assert bary_clip == tuple(expected)
    assert abs(sum(bary_clip) - 1.0) < 1e-12
    assert inv_q == 1.0 / (bary[0] * inv_w[0] + bary[1] * inv_w[1] + bary[2] * inv_w[2])


@given(bary=st.tuples(*[st.floats(-2.0, 2.0)] * 3), values=st.tuples(*[st.floats(-100.0, 100.0)] * 3))
def test_interpolate_is_the_reference_sum(bary, values):
    assert stages.interpolate(bary, values) == reference.interpolate(np.array([bary]), np.array(values))[0]


@given(bary=st.lists(st.tuples(*[st.floats(-2.0, 2.0)] * 3), min_size=0, max_size=9),
       values=st.tuples(*[st.floats(-100.0, 100.0)] * 3))
def test_interpolate_span_is_interpolate_at_every_pixel(bary, values):
    """The span loop writes ``interpolate`` of each pixel's bary_clip column, bit for bit, and nothing past the run."""
    count = len(bary)
    bary_clip = np.zeros((3, 9))
    bary_clip[:, :count] = np.array(bary).reshape(-1, 3).T
    out = np.full(9, np.nan)
    stages.interpolate_span(bary_clip, values, count, out)
    for k in range(count):
        assert out[k] == stages.interpolate(tuple(bary_clip[:, k]), values)
    assert np.all(np.isnan(out[count:]))


@given(tex_width=st.integers(1, 9), tex_height=st.integers(1, 9), seed=st.integers(0, 2**31),
       filter_name=st.sampled_from(["nearest", "bilinear"]), wrap=st.sampled_from(list(WRAPS)),
       u=st.floats(-3.0, 3.0), v=st.floats(-3.0, 3.0))
def test_fetch_texel_reads_what_the_reference_samples(tex_width, tex_height, seed, filter_name, wrap, u, v):
    texture = np.random.default_rng(seed).integers(0, 256, (tex_height, tex_width, 3), dtype=np.uint8)
    atlas = pack_textures([texture], mipmaps=False)
    sampling = (0, 1, FILTERS.index(filter_name), WRAPS.index(wrap))
    got = stages.fetch_texel(atlas.packed, atlas.packed_levels, sampling, u, v, (0.0,) * 6, 1.0)
    expected = reference.sample([texture], np.zeros(1, np.int64), np.array([u]), np.array([v]), filter_name, wrap)[0]
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)


@given(corners_fixed=corners, inv_w=st.tuples(*[st.floats(1e-3, 10.0)] * 3), i=st.integers(0, 11),
       j=st.integers(0, 11), count=st.integers(0, 12))
def test_bary_clip_span_is_the_per_pixel_formula_at_every_pixel(corners_fixed, inv_w, i, j, count):
    """The span's stepped exact edges give, bit for bit, bary_screen_to_clip of the reference's edge functions."""
    corners_fixed, area = oriented(corners_fixed)
    assume(area > 0)
    pixel_x, pixel_y = pixel_centres(i + count, j + 1)
    e_ab, e_bc, e_ca = reference.edge_functions(corners_fixed, pixel_x[:, i:], pixel_y[j:j + 1])
    inv_area = 1.0 / area
    bary_clip, inv_q = np.full((3, 12), np.nan), np.full(12, np.nan)
    edge, step = stages.bary_screen_span(corners_fixed, i, j)
    stages.bary_clip_span(edge, step, inv_area, inv_w, count, bary_clip, inv_q)
    for k in range(count):
        bary_screen = (e_bc[0, k] * inv_area, e_ca[0, k] * inv_area, e_ab[0, k] * inv_area)
        expected, expected_inv_q = stages.bary_screen_to_clip(bary_screen, inv_w)
        assert tuple(bary_clip[:, k]) == expected and inv_q[k] == expected_inv_q
    assert np.all(np.isnan(inv_q[count:]))  # nothing written past the span


@given(tex_width=st.integers(1, 9), tex_height=st.integers(1, 9), seed=st.integers(0, 2**31),
       wrap=st.sampled_from(list(WRAPS)), uv=st.lists(st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0)),
                                                       min_size=0, max_size=9))
def test_bilinear_span_is_sample_bilinear_at_every_pixel(tex_width, tex_height, seed, wrap, uv):
    """The vectorised loops (taps, gathers, blends) give the scalar sampler's numbers exactly, and the reference's."""
    texture = np.random.default_rng(seed).integers(0, 256, (tex_height, tex_width, 3), dtype=np.uint8)
    atlas = pack_textures([texture], mipmaps=False)
    count = len(uv)
    uv_rows = np.zeros((2, 9))
    uv_rows[:, :count] = np.array(uv).reshape(-1, 2).T
    scratch = (np.zeros((4, 9), np.int64), np.zeros((2, 9)), np.zeros((4, 9), np.uint32))
    rgb = np.full((3, 9), -1.0)
    geometry = samplers.level_geometry(atlas.packed_levels, 0)
    samplers.bilinear_span(atlas.packed, geometry, WRAPS.index(wrap), uv_rows, count, scratch, rgb)
    for k, (u, v) in enumerate(uv):
        assert tuple(rgb[:, k]) == samplers.sample_bilinear(atlas.packed, atlas.packed_levels, 0, u, v, WRAPS.index(wrap))
    expected = reference.sample([texture], np.zeros(count, np.int64), uv_rows[0, :count], uv_rows[1, :count],
                                "bilinear", wrap)
    np.testing.assert_allclose(rgb[:, :count].T, expected.reshape(count, 3), rtol=0, atol=1e-9)
    assert np.all(rgb[:, count:] == -1.0)


@given(shading=st.sampled_from(SHADINGS), seed=st.integers(0, 2**31))
def test_shade_intensity_is_the_reference_light(shading, seed):
    rng = np.random.default_rng(seed)
    bary_clip = rng.dirichlet(np.ones(3))
    normals = rng.normal(size=(3, 3))  # corners x components
    corner_intensity = rng.uniform(0, 1, 3)
    light = rng.normal(size=3)
    light /= np.linalg.norm(light)
    ambient = float(rng.uniform(0, 1))
    flat = float(rng.uniform(0, 1))
    code = {"none": stages.SHADE_NONE, "flat": stages.SHADE_FLAT, "gouraud": stages.SHADE_GOURAUD,
            "phong": stages.SHADE_PHONG}[shading]
    shade_channels = (tuple(corner_intensity), (0.0,) * 3, (0.0,) * 3) if shading == "gouraud" else tuple(
        tuple(normals[:, k]) for k in range(3))
    got = stages.shade_intensity(code, (*light, ambient), tuple(bary_clip), flat, shade_channels)
    expected = reference.shade(shading, bary_clip[None], flat, corner_intensity, normals, light, ambient)[0]
    assert abs(got - expected) <= 1e-12


def test_clamp_byte_rounds_and_saturates():
    for value, expected in ((-3.0, 0), (np.nan, 0), (0.49, 0), (0.5, 1), (254.4, 254), (254.6, 255), (1e9, 255)):
        assert stages.clamp_byte(value) == expected
