"""One mesh data model for every loader, the writer and the rasterizer.

Conventions (converted by the loaders on the way in, stated here once):
- Positions are in model space, right-handed, y up, in the file's units.
- Texture coordinates follow OpenGL: ``u`` grows to the right, ``v`` grows
  upwards, ``v = 0`` is the bottom row of the texture image.  Texture images
  are stored as arrays with row 0 at the top, so texel row = ``(1 - v) * H``.
  MS3D stores ``t`` downwards (``v = 1 - t``); OBJ already uses ``v`` upwards.
- Triangles wind counter-clockwise seen from the front (OpenGL's default).
- Every vertex belongs to exactly one part (loaders split a vertex shared by
  two parts), so a per-part transform moves each vertex once.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


class ModelFormatError(ValueError):
    """A model file that cannot be read: the message names the file, the byte offset or line, and what was expected."""


@dataclass
class Material:
    """Surface colours (RGBA in [0, 1]) and an optional texture image (H, W, 3 or 4) uint8, row 0 at the top."""

    name: str
    diffuse: np.ndarray = field(default_factory=lambda: np.array([0.8, 0.8, 0.8, 1.0], np.float32))
    ambient: np.ndarray = field(default_factory=lambda: np.array([0.2, 0.2, 0.2, 1.0], np.float32))
    specular: np.ndarray = field(default_factory=lambda: np.zeros(4, np.float32))
    emissive: np.ndarray = field(default_factory=lambda: np.zeros(4, np.float32))
    shininess: float = 0.0
    transparency: float = 1.0
    texture_file: str = ""  # as written in the model file
    texture_path: str | None = None  # resolved on disk, or None
    texture: np.ndarray | None = None  # the loaded image, or a marked fallback when the file was missing
    texture_missing: bool = False
    # Added for the MS3D loader and writer (issue 3); defaults keep older constructors valid.
    alphamap_file: str = ""  # as written in the model file
    alphamap_path: str | None = None  # resolved on disk, or None (the image is not loaded)
    mode: int = 0  # MS3D material mode byte, kept so a written file says what the read one said


@dataclass
class Mesh:
    """A triangle mesh split into named parts.

    Shapes: V vertices, T triangles, P parts.
        positions        (V, 3) float64   model space
        triangles        (T, 3) int32     vertex indices, counter-clockwise
        corner_uvs       (T, 3, 2) float32  per-corner (u, v), OpenGL orientation
        corner_normals   (T, 3, 3) float32  per-corner unit normals, model space
        triangle_parts   (T,) int32       part index of each triangle
        vertex_parts     (V,) int32       part index of each vertex
        part_names       list of P names
        part_pivots      (P, 3) float64   the point a part turns about (bounding-box centre unless the file says)
        part_materials   (P,) int32       material index per part, -1 for none
        materials        list of Material
    """

    positions: np.ndarray
    triangles: np.ndarray
    corner_uvs: np.ndarray
    corner_normals: np.ndarray
    triangle_parts: np.ndarray
    vertex_parts: np.ndarray
    part_names: list[str]
    part_pivots: np.ndarray
    part_materials: np.ndarray
    materials: list[Material]
    source: str = ""
    #: Vertices as stored in the file, before loaders split vertices shared by two parts and
    #: drop vertices no triangle uses; None for a mesh built in memory.
    file_vertex_count: int | None = None

    @property
    def vertex_count(self) -> int:
        return int(self.positions.shape[0])

    @property
    def triangle_count(self) -> int:
        return int(self.triangles.shape[0])

    def part_index(self, name: str) -> int:
        """Index of the part called ``name``; a ``ModelFormatError`` naming the known parts otherwise."""
        try:
            return self.part_names.index(name)
        except ValueError:
            raise ModelFormatError(
                f"{self.source or 'mesh'}: no part named {name!r}; parts are {', '.join(self.part_names)}"
            ) from None


def flat_mesh(positions_world, triangles, uvs=None, colours=None, texture=None) -> Mesh:
    """A test or lesson mesh from corners and triangles, facing +z: one part per triangle, each with its own
    flat ``colours[k]`` (0..255 RGB), or, without colours, one part textured with ``texture`` (an (H, W, 3)
    uint8 image) at the per-vertex ``uvs``.  Pivots sit at the origin.  Cost: O(triangles)."""
    positions_world = np.asarray(positions_world, dtype=np.float64).reshape(-1, 3)
    triangles = np.asarray(triangles, dtype=np.int32).reshape(-1, 3)
    count = len(triangles)
    corner_uvs = np.zeros((count, 3, 2), np.float32) if uvs is None else np.asarray(uvs, np.float32)[triangles]
    corner_normals = np.tile(np.array([0.0, 0.0, 1.0], np.float32), (count, 3, 1))
    vertex_parts = np.zeros(len(positions_world), np.int32)
    if colours is None:
        return Mesh(positions_world, triangles, corner_uvs, corner_normals, np.zeros(count, np.int32), vertex_parts,
                    ["main"], np.zeros((1, 3)), np.zeros(1, np.int32), [Material("m", texture=texture)])
    materials = [Material(f"m{k}", diffuse=np.array([*colour, 255.0], np.float32) / 255.0)
                 for k, colour in enumerate(colours)]
    return Mesh(positions_world, triangles, corner_uvs, corner_normals, np.arange(count, dtype=np.int32), vertex_parts,
                [f"p{k}" for k in range(count)], np.zeros((count, 3)), np.arange(count, dtype=np.int32), materials)


def bounding_box_centres(positions: np.ndarray, vertex_parts: np.ndarray, part_count: int) -> np.ndarray:
    """Centre of each part's axis-aligned bounding box, (P, 3); the origin for a part with no vertices."""
    centres = np.zeros((part_count, 3))
    for part in range(part_count):
        members = positions[vertex_parts == part]
        if len(members):
            centres[part] = (members.min(axis=0) + members.max(axis=0)) / 2.0
    return centres


_MESH_ARRAYS = ("positions", "triangles", "corner_uvs", "corner_normals", "triangle_parts", "vertex_parts",
                "part_pivots", "part_materials")
_MATERIAL_ARRAYS = ("diffuse", "ambient", "specular", "emissive")
_MATERIAL_VALUES = ("name", "shininess", "transparency", "texture_file", "texture_missing", "alphamap_file", "mode")


def mesh_differences(first: Mesh, second: Mesh) -> list[str]:
    """What differs between two meshes, exactly (bit for bit, dtype included); [] when they are equal.

    Compares geometry, parts, pivots and materials with their texture images.  Provenance is
    ignored: ``source``, ``file_vertex_count`` and the resolved ``texture_path``/``alphamap_path``
    depend on where a file was read from, not on what it holds.  Cost O(V + T + texels).
    """
    differences = []
    for name in _MESH_ARRAYS:
        left, right = np.asarray(getattr(first, name)), np.asarray(getattr(second, name))
        if left.dtype != right.dtype or left.shape != right.shape or not np.array_equal(left, right):
            differences.append(f"{name}: {left.dtype}{left.shape} vs {right.dtype}{right.shape}"
                               + ("" if left.shape != right.shape else ", values differ"))
    if list(first.part_names) != list(second.part_names):
        differences.append(f"part_names: {first.part_names} vs {second.part_names}")
    if len(first.materials) != len(second.materials):
        differences.append(f"materials: {len(first.materials)} vs {len(second.materials)}")
    for index, (left, right) in enumerate(zip(first.materials, second.materials)):
        for name in _MATERIAL_VALUES:
            if getattr(left, name) != getattr(right, name):
                differences.append(f"materials[{index}].{name}: {getattr(left, name)!r} vs {getattr(right, name)!r}")
        for name in _MATERIAL_ARRAYS:
            if not np.array_equal(np.asarray(getattr(left, name), np.float32), np.asarray(getattr(right, name), np.float32)):
                differences.append(f"materials[{index}].{name}: {getattr(left, name)} vs {getattr(right, name)}")
        if (left.texture is None) != (right.texture is None) or (
            left.texture is not None and not np.array_equal(left.texture, right.texture)
        ):
            differences.append(f"materials[{index}].texture differs")
    return differences
