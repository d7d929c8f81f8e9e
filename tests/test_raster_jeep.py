"""The project's own jeep: parts, wheel geometry measured from the vertices, closed outward-facing
solids, a texture on which a turning wheel shows, and a committed asset that matches the code."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from raster.jeep import (PART_NAMES, REGIONS, WHEEL_CENTRES, build_jeep, default_jeep_path, load_default_jeep,
                         paint_texture)
from raster.mesh import mesh_differences
from raster.ms3d import load_ms3d

WHEELS = ("frw", "rrw", "flw", "rlw")
# The Psionic jeep's table (shared README): wheel centres, radius about 1.67, overall extent.
PSIONIC_WHEEL_CENTRES = {"frw": (4.58, 1.66, -5.00), "rrw": (4.58, 1.66, 5.58),
                         "flw": (-4.58, 1.66, -5.00), "rlw": (-4.58, 1.66, 5.58)}


@pytest.fixture(scope="module")
def jeep():
    return build_jeep()


def part_vertices(mesh, name):
    return mesh.positions[mesh.vertex_parts == mesh.part_index(name)]


def test_seven_named_parts_each_with_triangles_and_one_material(jeep):
    assert jeep.part_names == list(PART_NAMES) == ["frw", "rrw", "flw", "rlw", "rsteer", "lsteer", "main"]
    for part in range(7):
        assert (jeep.triangle_parts == part).sum() > 0
    assert np.array_equal(jeep.vertex_parts[jeep.triangles], np.repeat(jeep.triangle_parts[:, None], 3, axis=1))
    (material,) = jeep.materials
    assert list(jeep.part_materials) == [0] * 7 and material.texture.shape == (512, 512, 3)


@pytest.mark.parametrize("wheel", WHEELS)
def test_wheels_are_cylinders_with_axles_parallel_to_x_placed_like_the_psionic_jeep(jeep, wheel):
    vertices = part_vertices(jeep, wheel)
    pivot = jeep.part_pivots[jeep.part_index(wheel)]
    # Axle parallel to x: the vertices lie on two planes x = const (the two rims and their hubs) ...
    rims = np.unique(np.round(vertices[:, 0], 5))
    assert len(rims) == 2
    # ... and every vertex is at the same distance from the line through the pivot along x (or on it: the hubs).
    radial = np.hypot(vertices[:, 1] - pivot[1], vertices[:, 2] - pivot[2])
    on_rim = radial > 1e-6
    radius = radial[on_rim].mean()
    assert np.ptp(radial[on_rim]) < 1e-5  # float32 positions: 1e-5 is a few ulps at 5 units
    assert abs(radius - 1.67) < 0.02
    # Placement like the Psionic table, to the 0.01 the table is written in.
    assert np.allclose(pivot, PSIONIC_WHEEL_CENTRES[wheel], atol=0.01)
    assert np.allclose(pivot, WHEEL_CENTRES[wheel], atol=1e-6)
    # Width about that of the Psionic wheels (2.2 including their hubcaps).
    assert 1.5 < np.ptp(rims) < 2.3


def test_body_spans_the_psionic_extent_and_faces_minus_z(jeep):
    everything = jeep.positions
    low, high = everything.min(axis=0), everything.max(axis=0)
    # README: x -5.53..5.53, y -0.01..7.63, z -8.54..8.11; within 0.1 units.
    assert np.allclose(low, [-5.53, -0.01, -8.54], atol=0.1) and np.allclose(high, [5.53, 7.63, 8.11], atol=0.1)
    # The front wheels are at -z, and so are the steering wheels (in front of the seats).
    front = jeep.part_pivots[jeep.part_index("frw")][2]
    rear = jeep.part_pivots[jeep.part_index("rrw")][2]
    assert front < 0 < rear
    for name, x_sign in (("rsteer", 1), ("lsteer", -1)):
        pivot = jeep.part_pivots[jeep.part_index(name)]
        assert np.sign(pivot[0]) == x_sign and pivot[2] < 0 and 4.5 < pivot[1] < 6.5


@pytest.mark.parametrize("name", PART_NAMES)
def test_every_part_is_closed_and_wound_counter_clockwise_from_outside(jeep, name):
    part = jeep.part_index(name)
    triangles = jeep.triangles[jeep.triangle_parts == part]
    # Closed and consistently wound: each directed edge a->b appears once, and b->a once too.
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    directed = {tuple(edge) for edge in edges}
    assert len(directed) == len(edges)
    assert all((b, a) in directed for a, b in directed)
    # Outward: a closed surface wound CCW from outside encloses a positive volume (divergence theorem).
    corners = jeep.positions[triangles]
    volume = np.einsum("ij,ij->i", corners[:, 0], np.cross(corners[:, 1], corners[:, 2])).sum() / 6.0
    assert volume > 0


def test_corner_normals_are_unit_and_agree_with_the_winding(jeep):
    corners = jeep.positions[jeep.triangles]
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    face /= np.linalg.norm(face, axis=1, keepdims=True)
    normals = jeep.corner_normals.astype(np.float64)
    assert np.allclose(np.linalg.norm(normals, axis=2), 1.0, atol=1e-6)
    # Flat faces: equal to the face normal; the tyre's radial normals lean at most half a segment (3.75 degrees)
    # and the steering wheels' (9 sides) at most 20 degrees.
    cosine = np.einsum("tk,tck->tc", face, normals)
    assert cosine.min() > np.cos(np.radians(20.0 + 0.1))
    wheels = np.isin(jeep.triangle_parts, [jeep.part_index(name) for name in WHEELS])
    assert cosine[wheels].min() > np.cos(np.radians(3.75 + 0.1))
    main = jeep.triangle_parts == jeep.part_index("main")
    assert cosine[main].min() > 1 - 1e-6


def sample_nearest(texture, uv):
    """Texels at (u, v) (v up, row 0 at the top), nearest, as float."""
    height, width = texture.shape[:2]
    columns = np.clip((uv[..., 0] * width).astype(int), 0, width - 1)
    rows = np.clip(((1.0 - uv[..., 1]) * height).astype(int), 0, height - 1)
    return texture[rows, columns].astype(np.float64)


def test_a_turning_wheel_is_plainly_visible_in_its_texture(jeep):
    texture = jeep.materials[0].texture
    wheel = jeep.part_index("frw")
    triangles = np.flatnonzero(jeep.triangle_parts == wheel)
    normals = jeep.corner_normals[triangles, 0]
    outer_cap = triangles[normals[:, 0] > 0.99]  # the right wheel's outer face, +x
    treads = triangles[np.abs(normals[:, 0]) < 0.01]
    # A cap is a fan: corner 0 of each triangle is the hub, corners 1 and 2 lie on the rim.
    centre = jeep.corner_uvs[outer_cap[0], 0]
    rim = jeep.corner_uvs[outer_cap, 1:].reshape(-1, 2)
    order = np.argsort(np.arctan2(*(rim - centre).T[::-1]))
    rim = rim[order][::2]  # each rim point is a corner of two neighbouring fan triangles
    assert len(rim) == 48
    # Sample the painted disc at 45 % of its radius, going round once: spokes and the gaps between them.
    colours = sample_nearest(texture, centre + 0.45 * (rim - centre))
    big_change = 50.0  # grey levels (mean over RGB): spoke (175) against gap (45) is 130
    # Turning by one segment (7.5 degrees) changes what is seen at fixed places: the 5 spokes give
    # 10 edges round the circle, each one a big change between neighbouring samples.
    one_step = np.abs(colours - np.roll(colours, 1, axis=0)).mean(axis=1)
    assert (one_step > big_change).sum() >= 8
    # A half turn is not the same picture either (5-fold spokes have no 2-fold symmetry), so the
    # wheel's angle can be read off a frame, not only its motion.
    half_turn = np.abs(colours - np.roll(colours, 24, axis=0)).mean(axis=1)
    assert (half_turn > big_change).mean() > 0.25
    # The tread: colours along the tyre's circumference vary (blocks and grooves).
    tread_colours = sample_nearest(texture, jeep.corner_uvs[treads].mean(axis=1))
    assert tread_colours.std(axis=0).mean() > 5.0


def test_body_panels_are_not_a_flat_colour(jeep):
    texture = jeep.materials[0].texture
    main = jeep.triangle_parts == jeep.part_index("main")
    seen = sample_nearest(texture, jeep.corner_uvs[main].reshape(-1, 2))
    assert seen.std(axis=0).mean() > 10.0
    column0, row0, column1, row1 = REGIONS["side"]
    side = texture[row0:row1, column0:column1].astype(np.float64)
    # Within the side panel itself (not only between regions): shading, dirt, seams, a star.
    assert side.std(axis=(0, 1)).mean() > 8.0
    assert len(np.unique(side.reshape(-1, 3), axis=0)) > 100  # a flat panel would have 1


def test_texture_is_deterministic_and_its_noise_follows_the_seed():
    assert np.array_equal(paint_texture(), paint_texture())
    assert not np.array_equal(paint_texture(seed=7), paint_texture())


def test_committed_asset_is_what_the_code_builds(jeep):
    path = default_jeep_path()
    assert path.is_file() and path.with_name("jeep.png").is_file()
    assert path.with_name("jeep.png").stat().st_size < 500_000
    loaded = load_default_jeep()
    assert mesh_differences(jeep, loaded) == [], "assets/ is stale: run `python -m raster.jeep`"
    assert loaded.file_vertex_count == loaded.vertex_count == jeep.vertex_count


def test_module_command_writes_a_loadable_jeep(tmp_path, jeep):
    result = subprocess.run([sys.executable, "-m", "raster.jeep", str(tmp_path)], capture_output=True, text=True,
                            cwd=Path(__file__).resolve().parent.parent, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "jeep.ms3d" in result.stdout
    assert mesh_differences(jeep, load_ms3d(tmp_path / "jeep.ms3d")) == []


def test_load_default_jeep_builds_in_memory_with_a_warning_when_the_asset_is_missing(monkeypatch, tmp_path, jeep):
    import raster.jeep

    monkeypatch.setattr(raster.jeep, "default_jeep_path", lambda: tmp_path / "absent.ms3d")
    with pytest.warns(UserWarning, match="python -m raster.jeep"):
        mesh = raster.jeep.load_default_jeep()
    assert mesh_differences(jeep, mesh) == []
