"""What the loaders' tests share: the promises every loaded mesh makes the rasterizer, checked
(``check_mesh_invariants``), and an MS3D file whose material names a texture file it does not write
(``ms3d_naming_texture``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from raster.jeep import build_jeep
from raster.mesh import Mesh
from raster.ms3d_writer import save_ms3d


def check_mesh_invariants(mesh: Mesh) -> None:
    """What every loaded mesh promises the rasterizer (raster/mesh.py)."""
    vertex_count, triangle_count, part_count = mesh.vertex_count, mesh.triangle_count, len(mesh.part_names)
    assert mesh.positions.shape == (vertex_count, 3) and mesh.positions.dtype == np.float64
    assert mesh.triangles.shape == (triangle_count, 3) and mesh.triangles.dtype == np.int32
    assert mesh.corner_uvs.shape == (triangle_count, 3, 2) and mesh.corner_uvs.dtype == np.float32
    assert mesh.corner_normals.shape == (triangle_count, 3, 3) and mesh.corner_normals.dtype == np.float32
    assert np.isfinite(mesh.positions).all() and np.isfinite(mesh.corner_uvs).all()
    assert np.isfinite(mesh.corner_normals).all()
    if triangle_count:
        assert 0 <= mesh.triangles.min() and mesh.triangles.max() < vertex_count
        assert 0 <= mesh.triangle_parts.min() and mesh.triangle_parts.max() < part_count
        # Every vertex is used, and by one part only: its own.
        assert np.array_equal(np.unique(mesh.triangles), np.arange(vertex_count))
        assert np.array_equal(mesh.vertex_parts[mesh.triangles], np.repeat(mesh.triangle_parts[:, None], 3, axis=1))
        # Unit normals: float32 storage of a unit vector is within a few ulps of length 1.
        assert np.allclose(np.linalg.norm(mesh.corner_normals, axis=2), 1.0, atol=1e-4)
    assert mesh.part_pivots.shape == (part_count, 3)
    assert len(mesh.part_materials) == part_count
    assert all(-1 <= index < len(mesh.materials) for index in mesh.part_materials)


def ms3d_naming_texture(folder: Path, texture_file: str) -> Path:
    """Our jeep as ``folder/model.ms3d``, its material naming ``texture_file`` and no texture written: the test
    places (or withholds) the file itself."""
    mesh = build_jeep()
    mesh.materials[0].texture_file = texture_file
    mesh.materials[0].texture = None
    return save_ms3d(mesh, folder / "model.ms3d", write_textures=False)
