"""Transforms, camera, the jeeps end to end, the JIT-free path and the render-model command."""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from PIL import Image

from raster.camera import Camera, CameraError, default_camera, parse_camera
from raster.reference import reference_render
from raster.render import Renderer, RenderSettings
from raster.transforms import (TransformError, look_at, orthographic, part_matrices, perspective, pose_vertices,
                               rotation_x)

finite = st.floats(-50, 50, allow_nan=False)
vectors = st.tuples(finite, finite, finite)


@given(eye=vectors, target=vectors, up=vectors)
def test_look_at_is_orthonormal_and_puts_the_target_on_the_minus_z_axis(eye, target, up):
    eye, target, up = map(np.array, (eye, target, up))
    forward = target - eye
    assume(np.linalg.norm(forward) > 1e-3 and np.linalg.norm(up) > 1e-3)
    assume(np.linalg.norm(np.cross(forward / np.linalg.norm(forward), up / np.linalg.norm(up))) > 1e-3)
    view = look_at(eye, target, up)
    rotation = view[:3, :3]
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-9)
    assert np.linalg.det(rotation) == pytest.approx(1.0, abs=1e-9)  # right-handed, no mirror
    np.testing.assert_allclose(view @ [*eye, 1.0], [0, 0, 0, 1], atol=1e-9 * (1 + np.abs(eye).max()))
    target_view = view @ [*target, 1.0]
    np.testing.assert_allclose(target_view[:2], 0.0, atol=1e-9 * (1 + np.abs(target).max() + np.abs(eye).max()))
    assert target_view[2] == pytest.approx(-np.linalg.norm(forward))
    assert (rotation @ up) @ [0, 1, 0] > 0  # the given up stays up


def test_look_at_refuses_degenerate_views():
    with pytest.raises(TransformError):
        look_at((1, 2, 3), (1, 2, 3))
    with pytest.raises(TransformError):
        look_at((0, 0, 0), (0, 5, 0), (0, 1, 0))


@given(fov=st.floats(5, 170), aspect=st.floats(0.2, 5), near=st.floats(0.01, 10), depth_ratio=st.floats(1.5, 1000))
def test_perspective_maps_near_and_far_to_the_ndc_ends(fov, aspect, near, depth_ratio):
    far = near * depth_ratio
    projection = perspective(fov, aspect, near, far)
    for z_view, expected in ((-near, -1.0), (-far, 1.0)):
        clip = projection @ [0, 0, z_view, 1]
        assert clip[3] == pytest.approx(-z_view)
        assert clip[2] / clip[3] == pytest.approx(expected, abs=1e-9)
    top = projection @ [0, near * np.tan(np.deg2rad(fov) / 2), -near, 1]
    assert top[1] / top[3] == pytest.approx(1.0)


def test_orthographic_maps_its_box_to_the_cube():
    projection = orthographic(-2, 4, -1, 3, 0.5, 10)
    np.testing.assert_allclose(projection @ [-2, -1, -0.5, 1], [-1, -1, -1, 1])
    np.testing.assert_allclose(projection @ [4, 3, -10, 1], [1, 1, 1, 1])


def wheel_mesh():
    """Part 0 'wheel': a ring of points around the axle through (1, 2, 3); part 1 'body': a point."""
    from raster.mesh import Mesh

    angles = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    ring = np.stack([np.full(12, 1.0), 2 + np.cos(angles), 3 + np.sin(angles)], axis=1)
    positions = np.vstack([ring, [[5.0, 5.0, 5.0]]])
    triangles = np.array([[0, 1, 2]], np.int32)
    return Mesh(positions, triangles, np.zeros((1, 3, 2), np.float32), np.zeros((1, 3, 3), np.float32),
                np.zeros(1, np.int32), np.array([0] * 12 + [1], np.int32), ["wheel", "body"],
                np.array([[1.0, 2.0, 3.0], [5.0, 5.0, 5.0]]), np.array([-1, -1], np.int32), [])


@given(degrees=st.floats(-720, 720), offset=vectors)
def test_a_part_turns_about_the_x_axis_through_its_pivot(degrees, offset):
    mesh = wheel_mesh()
    posed = pose_vertices(mesh, {"wheel": degrees}, offset)
    pivot = mesh.part_pivots[0] + offset
    radius_before = np.linalg.norm(mesh.positions[:12, 1:] - mesh.part_pivots[0, 1:], axis=1)
    radius_after = np.linalg.norm(posed[:12, 1:] - pivot[1:], axis=1)
    np.testing.assert_allclose(radius_after, radius_before, atol=1e-9)  # round wheels stay round
    np.testing.assert_allclose(posed[:12, 0], mesh.positions[:12, 0] + offset[0], atol=1e-9)  # along the axle: no move
    np.testing.assert_allclose(posed[12], mesh.positions[12] + offset, atol=1e-9)  # other parts only translate
    angle = np.arctan2(posed[0, 2] - pivot[2], posed[0, 1] - pivot[1])
    assert np.isclose(np.cos(angle - np.deg2rad(degrees)), 1.0, atol=1e-9)  # y -> z is the positive sense
    matrices = part_matrices(mesh, {"wheel": degrees}, offset)
    np.testing.assert_allclose((matrices[0] @ [*mesh.positions[5], 1.0])[:3], posed[5], atol=1e-9)


def test_unknown_part_names_the_known_ones():
    with pytest.raises(ValueError, match="wheel, body"):
        pose_vertices(wheel_mesh(), {"spoiler": 10})


def test_rotation_x_turns_y_into_z():
    np.testing.assert_allclose(rotation_x(90) @ [0, 1, 0, 1], [0, 0, 1, 1], atol=1e-12)


def test_parse_camera_round_trips_and_names_bad_fields():
    camera = parse_camera("eye=1,2,3 target=0,1,0 up=0,1,0 fov=40 near=0.5 far=80")
    assert camera.eye == (1, 2, 3) and camera.fov_y_deg == 40 and camera.far == 80
    assert parse_camera(camera.describe()) == camera
    ortho = parse_camera("eye=0,0,5 ortho=3")
    assert ortho.projection == "orthographic" and ortho.ortho_height == 3
    assert parse_camera(ortho.describe()) == ortho
    assert parse_camera("fov=20", base=camera).eye == camera.eye
    for bad, field in [("eye=1,2", "eye"), ("up=0,nan,0", "up"), ("target=1,2,3,4", "target"), ("fov=wide", "fov"), ("zoom=2", "zoom"), ("near", "near"),
                       ("near=5 far=1", "near"), ("eye=0,0,0 target=0,0,0", "eye")]:
        with pytest.raises(CameraError, match=field):
            parse_camera(bad)


@given(seed=st.integers(0, 2**31), aspect=st.floats(0.3, 4.0))
def test_default_camera_frames_every_point(seed, aspect):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(40, 3)) * rng.uniform(0.1, 10, 3) + rng.uniform(-100, 100, 3)
    camera = default_camera(points, aspect)
    clip = np.hstack([points, np.ones((40, 1))]) @ camera.view_projection(aspect).T
    ndc = clip[:, :3] / clip[:, 3:]
    assert np.all(clip[:, 3] > 0) and np.all(np.abs(ndc) <= 1.0)
    assert np.abs(ndc[:, :2]).max() > 0.8  # and it is not a speck in the middle


def _render_tiny_scene_script():
    return textwrap.dedent("""
        import json, sys
        import numpy as np
        from raster.camera import Camera
        from raster.mesh import Material, Mesh
        from raster.render import Renderer, RenderSettings
        rng = np.random.default_rng(7)
        count = 6
        positions = rng.uniform([-3, -3, -6], [3, 3, 3.5], (3 * count, 3))
        triangles = np.arange(3 * count, dtype=np.int32).reshape(count, 3)
        texture = rng.integers(0, 256, (5, 7, 3), dtype=np.uint8)
        mesh = Mesh(positions, triangles, rng.uniform(-1, 2, (count, 3, 2)).astype(np.float32),
                    rng.normal(size=(count, 3, 3)).astype(np.float32), np.zeros(count, np.int32),
                    np.zeros(3 * count, np.int32), ["main"], np.zeros((1, 3)), np.zeros(1, np.int32),
                    [Material("m", texture=texture)])
        camera = Camera(eye=(0, 0, 4), target=(0, 0, 0), fov_y_deg=60, near=1.0, far=12)
        images = []
        for shading, filter_name in [("none", "nearest"), ("phong", "trilinear"), ("gouraud", "bilinear")]:
            frame = Renderer(mesh, RenderSettings(width=18, height=12, shading=shading, texture_filter=filter_name,
                                                  ssaa=2 if shading == "gouraud" else 1)).render(
                positions, camera, want_depth=True)
            images.append([frame.color.tolist(), frame.depth.tolist()])
        json.dump(images, sys.stdout)
    """)


def test_the_same_image_with_and_without_the_jit():
    script = _render_tiny_scene_script()
    outputs = []
    for disable in ("0", "1"):
        env = dict(os.environ, NUMBA_DISABLE_JIT=disable)
        result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=600)
        assert result.returncode == 0, result.stderr[-2000:]
        outputs.append(json.loads(result.stdout))
    jit, python = outputs
    for (color_jit, depth_jit), (color_py, depth_py) in zip(jit, python):
        np.testing.assert_array_equal(np.array(color_jit), np.array(color_py))
        np.testing.assert_array_equal(np.array(depth_jit), np.array(depth_py))
    assert np.array(jit[0][1]).min() < 1.0  # something was drawn


def _jeep_checks(mesh, size=(196, 91)):
    width, height = size
    camera = default_camera(mesh.positions, width / height)
    frame = Renderer(mesh, RenderSettings(width=width, height=height, texture_filter="trilinear", shading="gouraud")
                     ).render(mesh.positions, camera, want_depth=True)
    covered = frame.depth < 1
    assert 0.15 < covered.mean() < 0.9  # framed: neither a speck nor overflowing
    rows, columns = np.nonzero(covered)
    assert rows.min() <= 6 or columns.min() <= 6  # the framing camera reaches an image edge
    # every part shows up somewhere (nothing missing at part seams)
    for part in range(len(mesh.part_names)):
        only = Renderer(mesh, RenderSettings(width=width, height=height))
        only.tri_material = only.tri_material.copy()
        verts = mesh.positions.copy()
        verts[mesh.vertex_parts != part] = np.nan  # the other parts' triangles are culled as non-finite
        assert np.any(only.render(verts, camera, want_depth=True).depth < 1), mesh.part_names[part]
    return frame


def test_embedded_jeep_renders_framed_with_every_part():
    from raster.jeep import load_default_jeep

    mesh = load_default_jeep()
    frame = _jeep_checks(mesh)
    assert len(np.unique(frame.color.reshape(-1, 3), axis=0)) > 200  # textured, not flat colours


def test_psionic_jeep_renders_and_fast_matches_reference(psionic_jeep_path):
    from raster.ms3d import load_ms3d

    mesh = load_ms3d(psionic_jeep_path)
    _jeep_checks(mesh)
    camera = default_camera(mesh.positions, 2.0)
    small = RenderSettings(width=64, height=32, texture_filter="bilinear", shading="phong")
    fast = Renderer(mesh, small).render(mesh.positions, camera, want_depth=True)
    slow = reference_render(mesh, mesh.positions, camera, small)
    np.testing.assert_array_equal(fast.depth, slow.depth)
    assert np.abs(fast.color.astype(int) - slow.color).max() <= 1


def _command_parser():
    from tweenlab.commands import render_model

    parser = argparse.ArgumentParser(prog="tweenlab")
    render_model.register(parser.add_subparsers(dest="command"))
    return parser


def test_render_model_command_end_to_end(tmp_path, capsys):
    out, depth_out = tmp_path / "frame.png", tmp_path / "depth.png"
    args = _command_parser().parse_args([
        "render-model", "--out", str(out), "--width", "80", "--height", "40", "--shading", "flat",
        "--texture-filter", "trilinear", "--ssaa", "2", "--part-rotate", "frw:30", "--part-rotate", "rlw:-15",
        "--translate", "0,0.5,0", "--background", "10,20,30", "--time", "2", "--depth-out", str(depth_out)])
    assert args.run(args) == 0
    printed = capsys.readouterr().out
    lines = [line for line in printed.splitlines() if line.startswith("median_frame_ms=")]
    assert len(lines) == 1 and float(lines[0].split("=")[1]) > 0
    assert "frw 30 deg" in printed and "80x40" in printed
    image = np.asarray(Image.open(out))
    assert image.shape == (40, 80, 3)
    assert tuple(image[0, 0]) == (10, 20, 30) and np.any(np.any(image != (10, 20, 30), axis=2))
    depth = np.asarray(Image.open(depth_out))
    assert depth.shape == (40, 80) and depth.max() == 65535 and depth.min() < 65535


@pytest.mark.parametrize("options, message", [
    (["--part-rotate", "frw"], "NAME:DEGREES"),
    (["--part-rotate", "spoiler:10"], "spoiler"),
    (["--camera", "eye=1,2"], "eye"),
    (["--background", "0,0,300"], "background"),
    (["--background", ",,"], r"--background ',,': expected three comma-separated numbers R,G,B$"),
    (["--translate", "1,x,2"], r"--translate '1,x,2': expected three comma-separated numbers X,Y,Z$"),
    (["--width", "0"], "width"),
])
def test_render_model_bad_values_raise_value_errors(tmp_path, options, message):
    args = _command_parser().parse_args(["render-model", "--out", str(tmp_path / "x.png"), *options])
    with pytest.raises(ValueError, match=message):
        args.run(args)
    assert not (tmp_path / "x.png").exists()


def test_render_model_through_the_cli_exits_2_on_bad_input(tmp_path, capsys):
    try:
        from tweenlab import cli

        cli.build_parser()
    except ImportError as error:
        pytest.skip(f"the full CLI is not assembled yet: {error}")
    status = cli.main(["render-model", str(tmp_path / "missing.ms3d"), "--out", str(tmp_path / "x.png")])
    assert status == 2
    error_lines = capsys.readouterr().err.strip().splitlines()
    assert len(error_lines) == 1 and "missing.ms3d" in error_lines[0]


def test_the_cold_cache_notice_prints_once_a_line_and_never_without_the_jit(monkeypatch, capsys):
    import numba

    from imaging import kernel_cache as numba_cache
    from tweenlab import commands
    from tweenlab import compile_ahead

    # the notice's own logic only: the compile it starts is tests/test_compile_ahead.py's (and with
    # NUMBA_DISABLE_JIT=1 the kernels are plain functions, with nothing to compile)
    started = []
    monkeypatch.setattr(compile_ahead, "compile_ahead", lambda jobs: started.append(jobs))
    monkeypatch.setattr(numba_cache, "is_cached", lambda dispatcher: False)
    monkeypatch.setattr(numba.config, "DISABLE_JIT", False)
    assert commands.compile_notice() is True
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("compiling tweenlab's kernels for this machine (once, ~")
    assert started == [("front-end",)]
    monkeypatch.setattr(numba_cache, "is_cached", lambda dispatcher: True)
    assert commands.compile_notice() is False
    from numba.core.dispatcher import Dispatcher
    from raster import tiles

    if isinstance(tiles.raster_tile_list, Dispatcher):  # after an edit to shade_span: it and its callers, by name
        edited = {id(tiles.shade_span), id(tiles.shading_pass)}  # (the tile kernel calls the passes by address)
        monkeypatch.setattr(numba_cache, "is_cached", lambda dispatcher: id(dispatcher) not in edited)
        assert commands.compile_notice() is True
        assert capsys.readouterr().err == ("compiling the 2 numba functions not in the cache (new or changed): "
                                           "tiles.shade_span, tiles.shading_pass\n")
        in_tiles = vars(tiles).values()  # every numba function tiles.py names: more than the line names
        edited = {id(kernel) for kernel in in_tiles if isinstance(kernel, Dispatcher)}
        monkeypatch.setattr(numba_cache, "is_cached", lambda dispatcher: id(dispatcher) not in edited)
        assert commands.compile_notice() is True
        line = capsys.readouterr().err
        assert line.startswith("compiling the ") and line.endswith(" more\n")
        assert line.count(", ") == commands.NAMES_SHOWN
        started[-2:] = []
    monkeypatch.setattr(numba_cache, "is_cached", lambda dispatcher: False)
    monkeypatch.setattr(numba.config, "DISABLE_JIT", True)
    assert commands.compile_notice() is False
    assert capsys.readouterr().err == ""
    assert started == [("front-end",)]  # neither cached nor without the JIT did it compile


def test_is_cached_sees_the_tile_kernel_after_a_render():
    import numba

    from imaging import kernel_cache as numba_cache
    from raster import tiles

    if numba.config.DISABLE_JIT:
        pytest.skip("no machine code to cache without the JIT")
    from raster.jeep import load_default_jeep

    mesh = load_default_jeep()
    Renderer(mesh, RenderSettings(width=32, height=16)).render(mesh.positions, default_camera(mesh.positions, 2.0))
    assert all(numba_cache.is_cached(kernel) for kernel in tiles.TILE_KERNEL)


def test_render_model_without_the_jit_does_not_claim_compilation(tmp_path):
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    result = subprocess.run([sys.executable, "-m", "tweenlab", "render-model", "--width", "40", "--height", "20",
                             "--out", str(tmp_path / "f.png")], env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "numba compilation" not in result.stdout and "NUMBA_DISABLE_JIT=1" in result.stdout
    assert "compiling" not in result.stderr
