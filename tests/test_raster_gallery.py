"""The failure gallery: each switch of the reference renderer shows its defect, and the idea put back removes it.

Every test measures the defect (pixels drawn twice, pixels behind the eye, the warp's
error against the correct texture, the shimmer between two nearby frames) with the
switch off and checks that it is gone with the switch on; the switches live only in
``raster.reference`` (the fast path has none), and all on is the fast path's image.
"""
from __future__ import annotations

import numpy as np
import pytest

from raster.camera import Camera, pixel_camera
from raster.mesh import flat_mesh
from raster.reference import coverage_counts, reference_render
from raster.render import Renderer, RenderSettings






def checker(size, cell):
    index = (np.arange(size) // cell)
    board = ((index[:, None] + index[None, :]) % 2 * 255).astype(np.uint8)
    return np.repeat(board[:, :, None], 3, axis=2)


def receding_floor(texture, repeat=1.0):
    """A square floor y = -1 from z = -1.5 to z = -40, seen from the origin looking down -z (slightly down)."""
    positions = [[-3, -1, -1.5], [3, -1, -1.5], [3, -1, -40], [-3, -1, -40]]
    uvs = [[0, 0], [repeat, 0], [repeat, repeat], [0, repeat]]
    mesh = flat_mesh(positions, [[0, 1, 2], [0, 2, 3]], uvs=uvs, texture=texture)
    return mesh, Camera(eye=(0, 0, 0), target=(0, -0.6, -5), fov_y_deg=60, near=1.0, far=60)


def test_all_switches_on_is_the_fast_path():
    mesh, camera = receding_floor(checker(32, 4))
    settings = RenderSettings(width=40, height=30, texture_filter="trilinear")
    fast = Renderer(mesh, settings).render(mesh.positions, camera, want_depth=True)
    slow = reference_render(mesh, mesh.positions, camera, settings, perspective_correct=True, depth_test=True,
                            fill_rule=True, clip_near=True, mipmaps=True)
    np.testing.assert_array_equal(fast.depth, slow.depth)
    assert np.abs(fast.color.astype(int) - slow.color).max() <= 1


def test_without_perspective_the_texture_warps_on_a_receding_floor_and_not_on_a_facing_quad():
    settings = RenderSettings(width=48, height=36, texture_filter="nearest")
    mesh, camera = receding_floor(checker(32, 4))
    correct = reference_render(mesh, mesh.positions, camera, settings)
    affine = reference_render(mesh, mesh.positions, camera, settings, perspective_correct=False)
    drawn = correct.depth < 1
    np.testing.assert_array_equal(drawn, affine.depth < 1)  # same coverage: only the attributes move
    wrong = np.any(correct.color != affine.color, axis=2) & drawn
    assert wrong.sum() > 0.2 * drawn.sum()  # the warp: a fifth of the floor or more shows the wrong texel
    # facing the camera, w is the same at every corner: screen and clip barycentrics coincide
    quad = flat_mesh([[-1, -1, -4], [1, -1, -4], [1, 1, -4], [-1, 1, -4]], [[0, 1, 2], [0, 2, 3]],
                   uvs=[[0, 0], [1, 0], [1, 1], [0, 1]], texture=checker(32, 4))
    facing = Camera(eye=(0, 0, 0), target=(0, 0, -1), fov_y_deg=40, near=1.0, far=10)
    straight = reference_render(quad, quad.positions, facing, settings)
    flat = reference_render(quad, quad.positions, facing, settings, perspective_correct=False)
    assert np.any(straight.depth < 1)
    # one texel at most where u or v sits within rounding of a cell boundary
    assert np.mean(np.any(straight.color != flat.color, axis=2)) < 0.01


def test_without_the_depth_test_the_last_triangle_submitted_wins():
    near = [[2, 2, 1.0], [14, 2, 1.0], [2, 14, 1.0]]  # z = 1: closer to the eye at z = 10
    far = [[4, 4, -1.0], [18, 4, -1.0], [4, 18, -1.0]]
    mesh = flat_mesh(near + far, [[0, 1, 2], [3, 4, 5]], colours=[(255, 0, 0), (0, 0, 255)])
    settings = RenderSettings(width=20, height=20)
    camera = pixel_camera(20, 20)
    with_z = reference_render(mesh, mesh.positions, camera, settings)
    painter = reference_render(mesh, mesh.positions, camera, settings, depth_test=False)
    red = np.all(with_z.color == (255, 0, 0), axis=2)
    blue_over_red = red & np.all(painter.color == (0, 0, 255), axis=2)
    overlap = (coverage_counts(mesh, mesh.positions, camera, settings) == 2)
    assert overlap.sum() > 20
    np.testing.assert_array_equal(blue_over_red, overlap)  # every shared pixel shows the far, later triangle
    assert not np.any(np.all(with_z.color == (0, 0, 255), axis=2) & overlap)  # the z-buffer keeps the near one


def test_without_the_fill_rule_pixels_on_a_shared_edge_are_drawn_twice():
    # a square split along its diagonal y = x, which passes through the pixel centres (i + 1/2, i + 1/2)
    positions = [[2, 2, 0], [10, 2, 0], [10, 10, 0], [2, 10, 0]]
    mesh = flat_mesh(positions, [[0, 1, 2], [0, 2, 3]])
    settings = RenderSettings(width=12, height=12)
    camera = pixel_camera(12, 12)
    with_rule = coverage_counts(mesh, mesh.positions, camera, settings)
    without = coverage_counts(mesh, mesh.positions, camera, settings, fill_rule=False)
    inside = np.zeros((12, 12), bool)
    inside[2:10, 2:10] = True  # rows 12-10 .. 12-3 are world y 2..10
    np.testing.assert_array_equal(with_rule, inside.astype(np.int64))  # exactly once
    doubled = without == 2
    # the diagonal's centres (x, y) = (i + 1/2, i + 1/2), i = 2..9; world y -> row height - 1 - i
    expected = np.zeros((12, 12), bool)
    expected[11 - np.arange(2, 10), np.arange(2, 10)] = True
    np.testing.assert_array_equal(doubled, expected)
    assert doubled.sum() == 8 and without.max() == 2


def test_without_near_clipping_what_lies_behind_the_near_plane_is_drawn_in_front_of_everything():
    # a floor from behind the eye (z = +2) to z = -6, and a wall at z = -5; eye at the origin, near 1
    floor = [[-4, -0.5, 2.0], [4, -0.5, 2.0], [4, -0.5, -6.0], [-4, -0.5, -6.0]]
    wall = [[-1, -1, -5.0], [1, -1, -5.0], [0, 1, -5.0]]
    mesh = flat_mesh(floor + wall, [[0, 1, 2], [0, 2, 3], [4, 5, 6]], colours=[(90, 90, 90)] * 2 + [(0, 255, 0)])
    camera = Camera(eye=(0, 0, 0), target=(0, 0, -1), fov_y_deg=90, near=1.0, far=20)
    settings = RenderSettings(width=32, height=32)
    clipped = reference_render(mesh, mesh.positions, camera, settings)
    unclipped = reference_render(mesh, mesh.positions, camera, settings, clip_near=False)
    assert np.all(clipped.depth >= 0)
    behind_near = unclipped.depth < 0
    assert behind_near.sum() >= 32  # at least the bottom row: floor between the eye and the near plane
    assert not np.any(clipped.depth[behind_near] < 1)  # with clipping those pixels show nothing
    np.testing.assert_array_equal(clipped.color[~behind_near], unclipped.color[~behind_near])


def test_without_mipmaps_a_receding_checkerboard_shimmers_as_the_camera_moves():
    mesh, camera = receding_floor(checker(256, 1), repeat=4.0)  # one-texel squares, minified far away
    settings = RenderSettings(width=48, height=36, texture_filter="trilinear")
    moved = Camera(eye=(0.013, 0, -0.02), target=(0.013, -0.6, -5.02), fov_y_deg=60, near=1.0, far=60)

    def shimmer(**switches):
        first = reference_render(mesh, mesh.positions, camera, settings, **switches)
        second = reference_render(mesh, mesh.positions, moved, settings, **switches)
        far = (first.depth < 1) & (second.depth < 1) & (first.depth > np.quantile(first.depth[first.depth < 1], 0.5))
        return np.abs(first.color.astype(int) - second.color)[far].mean()

    with_mipmaps, without = shimmer(), shimmer(mipmaps=False)
    assert without > 40  # level 0 read at single texels: black or white by chance, frame to frame
    assert with_mipmaps < 0.25 * without


@pytest.mark.parametrize("name", ["perspective", "depth", "fill-rule", "clip-near", "mipmaps"])
def test_render_model_without_each_idea(tmp_path, name, capsys):
    from tweenlab.cli import main

    out = tmp_path / "frame.png"
    assert main(["render-model", "--renderer", "reference", "--without", name, "--width", "64", "--height", "30",
                 "--out", str(out)]) == 0
    assert out.stat().st_size > 0
    assert f"without {name}" in capsys.readouterr().out
    assert main(["render-model", "--without", name, "--out", str(tmp_path / "fast.png")]) == 2
    assert "--renderer reference" in capsys.readouterr().err
