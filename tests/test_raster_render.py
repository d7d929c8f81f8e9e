"""Rasterizer properties: coverage, order independence, texel-exact texturing, clipping, bad vertices, fast == reference."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from raster.camera import Camera, pixel_camera
from raster.mesh import flat_mesh as make_mesh  # (the name the tests were written with)
from raster.reference import reference_render
from raster.render import Renderer, RenderSettings
from imaging.compiled import python_callables
from raster import texture as texture_kernels
from raster.texture import build_mipmaps, pack_textures

# The samplers are ``@inner`` numba functions (no Python wrapper of their own): called here through one each.
sample_bilinear = python_callables(texture_kernels).sample_bilinear
sample_nearest = python_callables(texture_kernels).sample_nearest






def coverage_counts(mesh, camera, width, height, cull=False):
    """How many triangles cover each pixel: every triangle rendered on its own, masks summed."""
    counts = np.zeros((height, width), np.int64)
    for tri in range(mesh.triangle_count):
        single = make_mesh(mesh.positions, mesh.triangles[tri:tri + 1])
        frame = Renderer(single, RenderSettings(width=width, height=height, cull_backfaces=cull)).render(
            single.positions, camera, want_depth=True)
        counts += frame.depth < 1.0
    return counts


def jittered_grid(data, columns, rows, x0, y0, x1, y1):
    """A triangulated grid over [x0, x1] x [y0, y1] (world = screen pixels); interior vertices jittered,
    each cell split along a random diagonal, random triangles wound clockwise."""
    xs = np.linspace(x0, x1, columns + 1)
    ys = np.linspace(y0, y1, rows + 1)
    grid_x, grid_y = np.meshgrid(xs, ys)
    jitter = np.array(data.draw(st.lists(st.floats(-0.3, 0.3), min_size=2 * grid_x.size, max_size=2 * grid_x.size)))
    jitter = jitter.reshape(2, *grid_x.shape)
    cell_w, cell_h = (x1 - x0) / columns, (y1 - y0) / rows
    grid_x[1:-1, 1:-1] += jitter[0, 1:-1, 1:-1] * cell_w
    grid_y[1:-1, 1:-1] += jitter[1, 1:-1, 1:-1] * cell_h
    positions = np.stack([grid_x.ravel(), grid_y.ravel(), np.zeros(grid_x.size)], axis=1)
    diagonals = data.draw(st.lists(st.booleans(), min_size=rows * columns, max_size=rows * columns))
    flips = data.draw(st.lists(st.booleans(), min_size=2 * rows * columns, max_size=2 * rows * columns))
    triangles = []
    for r in range(rows):
        for c in range(columns):
            a, b = r * (columns + 1) + c, r * (columns + 1) + c + 1
            d, e = a + columns + 1, b + columns + 1
            cell = [(a, b, e), (a, e, d)] if diagonals[r * columns + c] else [(a, b, d), (b, e, d)]
            triangles.extend(cell)
    # a fold (a vertex pushed across its neighbours' edge) would overlap triangles for real: keep the
    # jittered grid a proper tiling, every cell triangle wound as before the jitter
    corners = positions[np.array(triangles)][:, :, :2]
    edge_1, edge_2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    signed_area = edge_1[:, 0] * edge_2[:, 1] - edge_1[:, 1] * edge_2[:, 0]
    assume(np.all(signed_area > 0.05 * cell_w * cell_h))
    triangles = [(t[0], t[2], t[1]) if flip else t for t, flip in zip(triangles, flips)]
    return positions, np.array(triangles)


@given(data=st.data(), columns=st.integers(1, 4), rows=st.integers(1, 4))
@settings(max_examples=25)
def test_jittered_grid_covers_every_inside_pixel_exactly_once(data, columns, rows):
    width, height = 24, 20
    # outer boundary on pixel edges (integers), never through a pixel centre: inside is unambiguous
    positions, triangles = jittered_grid(data, columns, rows, 3.0, 2.0, 21.0, 17.0)
    counts = coverage_counts(make_mesh(positions, triangles), pixel_camera(width, height), width, height)
    expected = np.zeros((height, width), np.int64)
    expected[height - 17:height - 2, 3:21] = 1  # world y in (2, 17) -> rows height-17 .. height-3
    np.testing.assert_array_equal(counts, expected)


@given(data=st.data())
@settings(max_examples=15)
def test_perspective_grid_has_no_cracks_or_double_hits(data):
    """Tilted grid under perspective: each pixel at most once, and every pixel whose centre lies clearly
    inside the projected outline (convex) exactly once."""
    width, height = 32, 24
    positions, triangles = jittered_grid(data, 3, 3, -1.0, -1.0, 1.0, 1.0)
    tilt = data.draw(st.floats(-60, 60))
    angle = np.deg2rad(tilt)
    positions = positions @ np.array([[1, 0, 0], [0, np.cos(angle), np.sin(angle)], [0, -np.sin(angle), np.cos(angle)]]).T
    camera = Camera(eye=(0.2, 0.1, 3.0), target=(0, 0, 0), fov_y_deg=50, near=0.5, far=10)
    counts = coverage_counts(make_mesh(positions, triangles), camera, width, height)
    assert counts.max() <= 1
    corners = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], float) @ np.array(
        [[1, 0, 0], [0, np.cos(angle), np.sin(angle)], [0, -np.sin(angle), np.cos(angle)]]).T
    clip = np.hstack([corners, np.ones((4, 1))]) @ camera.view_projection(width / height).T
    screen = np.stack([(clip[:, 0] / clip[:, 3] + 1) / 2 * width, (1 - clip[:, 1] / clip[:, 3]) / 2 * height], axis=1)
    px, py = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    signed = []
    for k in range(4):
        (ax, ay), (bx, by) = screen[k], screen[(k + 1) % 4]
        length = np.hypot(bx - ax, by - ay)
        signed.append(((bx - ax) * (py - ay) - (by - ay) * (px - ax)) / length)
    signed = np.array(signed)
    margin = 0.02  # pixels: fixed point moves vertices by at most 1/512 px
    clearly_inside = np.all(signed > margin, axis=0) | np.all(signed < -margin, axis=0)
    assert np.all(counts[clearly_inside] == 1)


@given(data=st.data(), count=st.integers(2, 8))
def test_shuffled_triangle_order_gives_the_same_image(data, count):
    width, height = 20, 16
    coords = st.floats(-4.0, 24.0, allow_nan=False)
    corners = np.array(data.draw(st.lists(st.tuples(coords, coords), min_size=3 * count, max_size=3 * count)))
    depths = np.array(data.draw(st.lists(st.integers(-8, 8), min_size=count, max_size=count, unique=True)), float)
    positions = np.concatenate([corners, np.repeat(depths * 0.5, 3)[:, None]], axis=1)
    triangles = np.arange(3 * count).reshape(count, 3)
    colours = [(37 * k % 256, 91 * k % 256, 200 - 20 * k) for k in range(count)]
    camera = pixel_camera(width, height)
    order = np.array(data.draw(st.permutations(range(count))))
    first = make_mesh(positions, triangles, colours=colours)
    shuffled = make_mesh(positions, triangles[order], colours=[colours[k] for k in order])
    image_a = Renderer(first, RenderSettings(width=width, height=height)).render(first.positions, camera).color
    image_b = Renderer(shuffled, RenderSettings(width=width, height=height)).render(shuffled.positions, camera).color
    np.testing.assert_array_equal(image_a, image_b)


def textured_quad(tex_width, tex_height, x0, y0, x1, y1, texture):
    positions = [[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]]
    uvs = [[0, 0], [1, 0], [1, 1], [0, 1]]
    return make_mesh(positions, [[0, 1, 2], [0, 2, 3]], uvs=uvs, texture=texture)


@given(tex_width=st.integers(1, 12), tex_height=st.integers(1, 12), scale=st.integers(1, 3),
       seed=st.integers(0, 2**31), filter_name=st.sampled_from(["nearest", "bilinear"]))
def test_screen_aligned_quad_reproduces_the_texture_texel_for_texel(tex_width, tex_height, scale, seed, filter_name):
    texture = np.random.default_rng(seed).integers(0, 256, (tex_height, tex_width, 3), dtype=np.uint8)
    width, height = tex_width * scale + 4, tex_height * scale + 2
    mesh = textured_quad(tex_width, tex_height, 2.0, 1.0, 2.0 + tex_width * scale, 1.0 + tex_height * scale, texture)
    frame = Renderer(mesh, RenderSettings(width=width, height=height, texture_filter="nearest")).render(
        mesh.positions, pixel_camera(width, height))
    expected = np.repeat(np.repeat(texture, scale, axis=0), scale, axis=1)
    np.testing.assert_array_equal(frame.color[1:1 + tex_height * scale, 2:2 + tex_width * scale], expected)
    if filter_name == "bilinear" and scale == 1:
        # pixel centres sit on texel centres: bilinear weights are (1, 0, 0, 0)
        frame = Renderer(mesh, RenderSettings(width=width, height=height, texture_filter="bilinear")).render(
            mesh.positions, pixel_camera(width, height))
        np.testing.assert_array_equal(frame.color[1:1 + tex_height, 2:2 + tex_width], texture)


@given(tex_width=st.integers(1, 9), tex_height=st.integers(1, 9), data=st.data())
def test_non_square_textures_sample_the_right_texel(tex_width, tex_height, data):
    texture = np.arange(tex_width * tex_height * 3, dtype=np.int64).reshape(tex_height, tex_width, 3) % 251
    atlas = pack_textures([texture.astype(np.uint8)], mipmaps=False)
    column = data.draw(st.integers(0, tex_width - 1))
    row = data.draw(st.integers(0, tex_height - 1))
    u = (column + 0.5) / tex_width
    v = 1.0 - (row + 0.5) / tex_height  # v grows upwards, row 0 is the top
    assert sample_nearest(atlas.packed, atlas.packed_levels, 0, u, v, 0) == tuple(float(c) for c in texture[row, column])
    assert sample_bilinear(atlas.packed, atlas.packed_levels, 0, u, v, 0) == pytest.approx(tuple(texture[row, column]))
    # repeat: one period away is the same texel; clamp: far outside is the edge texel
    assert sample_nearest(atlas.packed, atlas.packed_levels, 0, u + 3.0, v - 2.0, 0) == sample_nearest(
        atlas.packed, atlas.packed_levels, 0, u, v, 0)
    assert sample_nearest(atlas.packed, atlas.packed_levels, 0, -5.0, 7.0, 1) == tuple(float(c) for c in texture[0, 0])
    assert sample_nearest(atlas.packed, atlas.packed_levels, 0, 9.0, -4.0, 1) == tuple(float(c) for c in texture[-1, -1])


def test_trilinear_minification_reads_the_matching_mip_level():
    """A 64x64 texture on a 4x4-pixel quad: footprint 16 texels, lod 4, the 4x4 level's texel centres."""
    texture = np.random.default_rng(3).integers(0, 256, (64, 64, 3), dtype=np.uint8)
    mesh = textured_quad(64, 64, 2.0, 2.0, 6.0, 6.0, texture)
    frame = Renderer(mesh, RenderSettings(width=8, height=8, texture_filter="trilinear")).render(
        mesh.positions, pixel_camera(8, 8))
    level4 = build_mipmaps(texture)[4]
    assert level4.shape == (4, 4, 3)
    assert np.abs(frame.color[2:6, 2:6].astype(int) - level4).max() <= 1  # rounding of the blend only


@given(data=st.data())
@settings(max_examples=30)
def test_near_plane_clipping_matches_the_unclipped_triangle_where_both_are_visible(data):
    """The same textured triangle, same camera, two near planes: with the farther one it crosses the
    near plane (one or two corners behind it).  Its visible part is a subset of the
    unclipped render, with the same texels there, and nothing clearly in front of the plane is lost."""
    width, height = 32, 24
    texture = np.random.default_rng(data.draw(st.integers(0, 1000))).integers(0, 256, (8, 8, 3), dtype=np.uint8)
    xy = st.floats(-3.0, 3.0)
    depth_values = st.floats(-12.0, 2.5)  # eye at z = 3 looking down -z: view depth 0.5 .. 15
    corners = np.array([[data.draw(xy), data.draw(xy), data.draw(depth_values)] for _ in range(3)])
    uvs = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    near_clipped = data.draw(st.floats(1.0, 6.0))
    view_depth = 3.0 - corners[:, 2]
    assume(np.any(view_depth < near_clipped) and np.any(view_depth > near_clipped + 0.5))
    mesh = make_mesh(corners, [[0, 1, 2]], uvs=uvs, texture=texture)
    base = dict(eye=(0, 0, 3.0), target=(0, 0, 0), fov_y_deg=60, far=40.0)
    render_settings = RenderSettings(width=width, height=height, texture_filter="nearest")
    clipped = Renderer(mesh, render_settings).render(mesh.positions, Camera(near=near_clipped, **base), want_depth=True)
    unclipped = Renderer(mesh, render_settings).render(mesh.positions, Camera(near=0.01, **base), want_depth=True)
    covered_clipped = clipped.depth < 1
    covered_unclipped = unclipped.depth < 1
    # the cut edges end at new vertices rounded to 1/256 pixel: a centre right on such an edge may flip
    assert np.sum(covered_clipped & ~covered_unclipped) <= 2
    both = covered_clipped & covered_unclipped
    differing = np.any(clipped.color[both] != unclipped.color[both], axis=1)
    # nearest sampling may flip at a texel border when u, v come through the clipped vertices' rounding
    assert differing.sum() <= max(2, 0.05 * both.sum())
    # eye-space depth of the unclipped pixels (invert the window depth of near=0.01, far=40)
    near0, far0 = 0.01, 40.0
    ndc = unclipped.depth.astype(np.float64) * 2 - 1
    eye_depth = 2 * far0 * near0 / (far0 + near0 - ndc * (far0 - near0))
    clearly_visible = covered_unclipped & (eye_depth > near_clipped * 1.05 + 0.05)
    assert np.sum(clearly_visible & ~covered_clipped) <= 2


BAD = [np.nan, np.inf, -np.inf, 1e30, -1e30, 1e15, 0.0, 1.0, -1.0, 3.0, 5.0, 1e-30]


@given(data=st.data(), count=st.integers(1, 6))
@settings(max_examples=40)
def test_degenerate_nan_and_huge_vertices_do_not_crash_and_match_the_reference(data, count):
    values = st.one_of(st.sampled_from(BAD), st.floats(-20, 20))
    corners = np.array(data.draw(st.lists(st.tuples(values, values, values), min_size=3 * count, max_size=3 * count)))
    repeat = data.draw(st.booleans())
    if repeat:  # degenerate: a corner repeated
        corners[1] = corners[0]
    triangles = np.arange(3 * count).reshape(count, 3)
    texture = np.random.default_rng(0).integers(0, 256, (4, 4, 3), dtype=np.uint8)
    uvs = np.array(data.draw(st.lists(st.tuples(values, values), min_size=3 * count, max_size=3 * count)))
    mesh = make_mesh(corners, triangles, uvs=uvs, texture=texture)
    camera = Camera(eye=(0, 0, 4.0), target=(0, 0, 0), fov_y_deg=70, near=0.5, far=30)
    render_settings = RenderSettings(width=12, height=10, texture_filter=data.draw(st.sampled_from(
        ["nearest", "bilinear", "trilinear"])), background=(9, 8, 7))
    with np.errstate(all="ignore"):
        fast = Renderer(mesh, render_settings).render(mesh.positions, camera, want_depth=True)
        slow = reference_render(mesh, mesh.positions, camera, render_settings)
    assert fast.color.shape == (10, 12, 3) and fast.depth.shape == (10, 12)
    np.testing.assert_array_equal(fast.depth < 1, slow.depth < 1)
    np.testing.assert_array_equal(fast.depth, slow.depth)
    assert np.abs(fast.color.astype(int) - slow.color).max() <= 1


@given(data=st.data(), count=st.integers(1, 6),
       shading=st.sampled_from(["none", "flat", "gouraud", "phong"]),
       filter_name=st.sampled_from(["nearest", "bilinear", "trilinear"]),
       wrap=st.sampled_from(["repeat", "clamp"]), cull=st.booleans())
@settings(max_examples=40)
def test_fast_rasterizer_matches_the_reference(data, count, shading, filter_name, wrap, cull):
    """Random triangles around the view (some crossing the near plane), random UVs and normals."""
    rng = np.random.default_rng(data.draw(st.integers(0, 2**31)))
    corners = rng.uniform([-4, -4, -8], [4, 4, 3.5], (3 * count, 3))
    triangles = np.arange(3 * count).reshape(count, 3)
    tex_shape = (int(rng.integers(1, 17)), int(rng.integers(1, 17)), 3)
    texture = rng.integers(0, 256, tex_shape, dtype=np.uint8)
    mesh = make_mesh(corners, triangles, uvs=rng.uniform(-1.5, 2.5, (3 * count, 2)), texture=texture)
    mesh.corner_normals = rng.normal(size=(count, 3, 3)).astype(np.float32)
    camera = Camera(eye=(0.3, 0.2, 4.0), target=(0, 0, 0), fov_y_deg=65, near=1.0, far=12)
    render_settings = RenderSettings(width=20, height=14, shading=shading, texture_filter=filter_name,
                                     texture_wrap=wrap, cull_backfaces=cull)
    fast = Renderer(mesh, render_settings).render(mesh.positions, camera, want_depth=True)
    slow = reference_render(mesh, mesh.positions, camera, render_settings)
    np.testing.assert_array_equal(fast.depth, slow.depth)
    # colours: identical formulas; a clipped corner's attributes may round differently by one unit
    assert np.abs(fast.color.astype(int) - slow.color).max() <= 1


def test_wholly_outside_and_behind_the_camera_draws_nothing():
    positions = [[0, 0, 10], [1, 0, 10], [0, 1, 10],  # behind the eye
                 [50, 0, -2], [51, 0, -2], [50, 1, -2],  # far to the right
                 [0, 0, -500], [1, 0, -500], [0, 1, -500]]  # beyond far
    mesh = make_mesh(positions, [[0, 1, 2], [3, 4, 5], [6, 7, 8]], colours=[(255, 0, 0)] * 3)
    frame = Renderer(mesh, RenderSettings(width=16, height=16, background=(1, 2, 3))).render(
        mesh.positions, Camera(eye=(0, 0, 4), target=(0, 0, 0), near=0.5, far=50), want_depth=True)
    assert np.all(frame.color == (1, 2, 3)) and np.all(frame.depth == 1)


def test_backface_culling_drops_clockwise_triangles_only():
    positions = [[2, 2, 0], [8, 2, 0], [2, 8, 0], [10, 10, 0], [10, 15, 0], [15, 10, 0]]
    mesh = make_mesh(positions, [[0, 1, 2], [3, 4, 5]], colours=[(255, 0, 0), (0, 255, 0)])
    camera = pixel_camera(16, 16)
    both = Renderer(mesh, RenderSettings(width=16, height=16)).render(mesh.positions, camera).color
    culled = Renderer(mesh, RenderSettings(width=16, height=16, cull_backfaces=True)).render(mesh.positions, camera).color
    assert np.any(np.all(both == (0, 255, 0), axis=2)) and not np.any(np.all(culled == (0, 255, 0), axis=2))
    np.testing.assert_array_equal(np.all(both == (255, 0, 0), axis=2), np.all(culled == (255, 0, 0), axis=2))


def test_ssaa_is_the_box_mean_of_the_large_render():
    positions = [[1.3, 0.7, 0], [13.1, 3.2, 0], [4.4, 14.6, 0]]
    mesh = make_mesh(positions, [[0, 1, 2]], colours=[(250, 120, 10)])
    large = Renderer(mesh, RenderSettings(width=64, height=64)).render(
        mesh.positions, pixel_camera(16, 16)).color.astype(np.float64)
    small = Renderer(mesh, RenderSettings(width=16, height=16, ssaa=4)).render(mesh.positions, pixel_camera(16, 16))
    expected = large.reshape(16, 4, 16, 4, 3).mean(axis=(1, 3))
    assert np.abs(small.color - expected).max() <= 0.5 + 1e-9
    edge_values = small.color[..., 0][(small.color[..., 0] > 0) & (small.color[..., 0] < 250)]
    assert edge_values.size > 0  # antialiased edges: partial coverage shows as intermediate values


def test_depth_buffer_is_window_depth_of_the_plane():
    """An orthographic view of the plane z = 0 from z = 10 with near 1, far 20: window depth (10-1)/(20-1)."""
    mesh = make_mesh([[0, 0, 0], [16, 0, 0], [0, 16, 0]], [[0, 1, 2]], colours=[(1, 1, 1)])
    frame = Renderer(mesh, RenderSettings(width=16, height=16)).render(mesh.positions, pixel_camera(16, 16), want_depth=True)
    drawn = frame.depth < 1
    assert drawn.sum() > 100
    np.testing.assert_allclose(frame.depth[drawn], 9.0 / 19.0, rtol=1e-6)


def test_render_settings_reject_bad_values():
    with pytest.raises(ValueError, match="shading"):
        RenderSettings(shading="toon")
    with pytest.raises(ValueError, match="width"):
        RenderSettings(width=0)
    with pytest.raises(ValueError, match="background"):
        RenderSettings(background=(0, 0, 300))
    mesh = make_mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    with pytest.raises(ValueError, match="verts_world"):
        Renderer(mesh).render(np.zeros((2, 3)), pixel_camera(4, 4))


def random_textured_triangles(seed: int, count: int):
    """``count`` textured triangles scattered in front of (and some behind) a camera, some crossing its near
    plane: ``(mesh, camera)``."""
    rng = np.random.default_rng(seed)
    corners = rng.uniform([-4, -4, -8], [4, 4, 3.5], (3 * count, 3))
    texture = rng.integers(0, 256, (16, 12, 3), dtype=np.uint8)
    mesh = make_mesh(corners, np.arange(3 * count).reshape(count, 3), uvs=rng.uniform(-1, 2, (3 * count, 2)),
                     texture=texture)
    return mesh, Camera(eye=(0.3, 0.2, 4.0), target=(0, 0, 0), fov_y_deg=65, near=1.0, far=12)


def test_image_does_not_depend_on_tile_size_or_thread_count(monkeypatch):
    """Tiles are independent and keep submission order: 8-pixel tiles on one thread give the 64-pixel,
    all-threads image bit for bit (clipped and textured triangles included).  The image has two rows of
    64-pixel tiles, so that with more than one thread ``run_tiles`` really hands out several lists (a row's, or
    the halves of a row)."""
    import numba

    from raster import rasterize, tiles

    mesh, camera = random_textured_triangles(seed=11, count=40)
    render_settings = RenderSettings(width=140, height=90, texture_filter="trilinear")
    lists_rendered = []
    tile_kernel = tiles.raster_tile_list

    def counted(tile_list, *arguments):
        lists_rendered.append(len(tile_list))
        return tile_kernel(tile_list, *arguments)

    monkeypatch.setattr(tiles, "raster_tile_list", counted)
    wide = Renderer(mesh, render_settings).render(mesh.positions, camera, want_depth=True)
    threads = numba.get_num_threads()
    assert sum(lists_rendered) == 3 * 2 and (threads == 1 or len(lists_rendered) >= 2)  # a list per row, or half
    monkeypatch.setattr(rasterize, "tile_size_for", lambda width, height: 8)
    numba.set_num_threads(1)
    try:
        narrow = Renderer(mesh, render_settings).render(mesh.positions, camera, want_depth=True)
    finally:
        numba.set_num_threads(threads)
    assert np.any(wide.depth < 1)
    np.testing.assert_array_equal(wide.color, narrow.color)
    np.testing.assert_array_equal(wide.depth, narrow.depth)


def test_trilinear_with_infinite_uvs_matches_the_reference():
    """Found by hypothesis (15 Dec 2026): with infinite corner UVs the fast footprint was +inf (coarsest level), the
    reference's NaN (level 0).  Both now clamp the corners first (``texture.clamp_uvs``)."""
    corners = [(0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]
    uvs = [(1e30, 1e30), (np.inf, np.inf), (1e30, 1e30)]
    texture = np.random.default_rng(0).integers(0, 256, (4, 4, 3), dtype=np.uint8)
    mesh = make_mesh(corners, [[0, 1, 2]], uvs=uvs, texture=texture)
    camera = Camera(eye=(0, 0, 4.0), target=(0, 0, 0), fov_y_deg=70, near=0.5, far=30)
    settings = RenderSettings(width=12, height=10, texture_filter="trilinear", background=(9, 8, 7))
    with np.errstate(all="ignore"):
        fast = Renderer(mesh, settings).render(mesh.positions, camera, want_depth=True)
        slow = reference_render(mesh, mesh.positions, camera, settings)
    assert np.any(fast.depth < 1)
    assert np.abs(fast.color.astype(int) - slow.color).max() <= 1


def _lists_handed_out(monkeypatch, counts, tile_rows, tiles_x):
    """The tile lists ``run_tiles`` hands out with two threads, in order, for ``counts`` binned primitives per tile."""
    import raster.tile_lists as tile_lists

    tile_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    bins = (tile_start, np.zeros(int(tile_start[-1]), np.int64), tiles_x, 64)
    handed_out = []
    monkeypatch.setattr(tile_lists.tiles, "raster_tile_list", lambda tile_list, *rest: handed_out.append(tile_list))
    monkeypatch.setattr(tile_lists, "get_num_threads", lambda: 2)

    def in_order(work, chunk_count, per_thread=None, workers=None):  # one thread, in the order given
        for chunk in range(chunk_count):
            work(chunk, per_thread())

    monkeypatch.setattr(tile_lists, "run_chunks", in_order)
    tile_lists.run_tiles(tile_rows * tiles_x, (0, 0), (bins, None, None, None, None, None))
    return handed_out


@pytest.mark.parametrize("tile_rows, tiles_x", [(6, 13), (17, 30), (2, 1), (3, 2), (9, 15)])
@pytest.mark.parametrize("spread", ["even", "middle rows"])
def test_tile_lists_are_runs_of_a_row_each_tile_once_the_most_work_first(monkeypatch, tile_rows, tiles_x, spread):
    """With two threads ``run_tiles`` hands out every tile exactly once, in lists whose tiles lie side by side: in each
    row a list touches, the same run of columns (a list never holds two tiles that are not neighbours in a row, or
    their copies in the rows below); the lists with the most binned primitives come first.  Row lists are cut in
    halves when whole ones would leave a thread more than ``UNBALANCED`` over an even share, and only then."""
    import raster.tile_lists as tile_lists

    rng = np.random.default_rng(tile_rows * 100 + tiles_x)
    counts = rng.integers(40, 50, (tile_rows, tiles_x))
    if spread == "middle rows":  # most of the work in the middle three rows, as a model in the middle of the frame:
        counts[abs(np.arange(tile_rows) - tile_rows // 2) > 1] //= 20  # whole rows cannot share it out evenly
    counts = counts.ravel()
    handed_out = _lists_handed_out(monkeypatch, counts, tile_rows, tiles_x)
    assert sorted(np.concatenate(handed_out).tolist()) == list(range(tile_rows * tiles_x))
    for tile_list in handed_out:
        rows, columns = np.divmod(tile_list, tiles_x)
        runs = {row: sorted(columns[rows == row].tolist()) for row in set(rows.tolist())}
        first = next(iter(runs.values()))
        assert first == list(range(first[0], first[-1] + 1))  # neighbours in a row
        assert all(run == first for run in runs.values())  # the same columns in every row of the list
    work = [int(counts[tile_list].sum()) for tile_list in handed_out]
    assert work == sorted(work, reverse=True)
    row_lists = min(tile_rows, 8)
    whole = [int(counts.reshape(tile_rows, tiles_x)[start::row_lists].sum()) for start in range(row_lists)]
    cut = tiles_x > 1 and tile_lists.list_makespan(whole, 2) > (1 + tile_lists.UNBALANCED) * sum(whole) / 2
    assert len(handed_out) == row_lists * (2 if cut else 1)
    if spread == "middle rows" and tile_rows == 6:
        assert cut  # three heavy rows and three light ones: whole rows leave one thread two of the heavy ones
    if spread == "even" and tile_rows == 6:
        assert not cut  # six rows of about the same work: three each


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(0, 10_000), max_size=30), st.integers(1, 4))
def test_list_makespan_is_within_grahams_bound(work, workers):
    """The busiest thread of the greedy hand-out has at least an even share and the largest list, and at most an
    even share plus the largest list (Graham's bound for lists taken as threads come free); its work is one of the
    sums the lists can make."""
    from raster.tile_lists import list_makespan

    makespan = list_makespan(work, workers)
    largest = max(work, default=0)
    assert max(largest, sum(work) / workers) <= makespan <= sum(work) / workers + largest
    if workers == 1:
        assert makespan == sum(work)


def test_run_tiles_raises_only_when_every_thread_has_ended(monkeypatch):
    """A failure in the calling thread's tile list waits for the pool thread still writing into the frame."""
    import threading
    import time

    import raster.tile_lists as tile_lists

    started, ended = threading.Event(), []

    def tile_list_kernel(tile_list, *bundles_and_scratch):
        if threading.current_thread() is threading.main_thread():
            assert started.wait(10), "the pool thread never took a list"
            raise ValueError("the caller's list failed")
        started.set()
        time.sleep(0.2)
        ended.append(len(tile_list))

    monkeypatch.setattr(tile_lists.tiles, "raster_tile_list", tile_list_kernel)
    monkeypatch.setattr(tile_lists, "get_num_threads", lambda: 2)
    tile_start = np.zeros(4 * 2 + 1, np.int64)  # 2 x 4 tiles, nothing binned
    bins = (tile_start, np.zeros(0, np.int64), 2, 64)
    with pytest.raises(ValueError, match="the caller's list failed"):
        tile_lists.run_tiles(8, (0, 0), (bins, None, None, None, None, None))
    assert ended  # the pool thread's list was finished before the error reached us


def test_the_depth_image_is_made_only_when_wanted_and_changes_nothing_else():
    """Tiles keep their depths in their own buffers and copy them out only for ``want_depth``: the colour is
    the same either way, and the depth image is the reference's."""
    mesh, camera = random_textured_triangles(seed=3, count=30)
    renderer = Renderer(mesh, RenderSettings(width=150, height=70))  # three tile columns, two rows, edge tiles
    without = renderer.render(mesh.positions, camera)
    with_depth = renderer.render(mesh.positions, camera, want_depth=True)
    assert without.depth is None
    np.testing.assert_array_equal(without.color, with_depth.color)
    expected = reference_render(mesh, mesh.positions, camera, RenderSettings(width=150, height=70))
    drawn = expected.depth < 1.0
    assert drawn.mean() > 0.2
    np.testing.assert_array_equal(with_depth.depth < 1.0, drawn)
    np.testing.assert_allclose(with_depth.depth[drawn], expected.depth[drawn], rtol=0, atol=1e-6)
