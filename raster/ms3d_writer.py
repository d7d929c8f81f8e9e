"""MilkShape 3D (``.ms3d``) version 4 written exactly: ``encode_ms3d`` (the bytes) and ``save_ms3d`` (a file,
and its textures beside it, in the formats their names' suffixes give).

The layout and the conventions are the reader's (``raster/ms3d.py``, whose dtypes and sizes this module
uses): ``t = 1 - v`` on the way out, nudged by an ulp where the reader's ``1 - t`` would not give ``v`` back;
a part's pivot is written as a group comment ``pivot=x,y,z`` where it is not the bounding-box centre.
"""
from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np

from imaging.atomic import atomic_output

from .mesh import Mesh, bounding_box_centres
from .ms3d import (MAGIC, MATERIAL_DTYPE, MAX_COUNT, MAX_MATERIALS, NAME_SIZE, PATH_SIZE, TRIANGLE_DTYPE,
                   VERTEX_DTYPE)


def _fixed_text(text: str, size: int, what: str) -> bytes:
    try:
        encoded = text.encode("latin-1")
    except UnicodeEncodeError:
        raise ValueError(f"{what} {text!r}: MS3D stores Latin-1 text only") from None
    if len(encoded) >= size or b"\0" in encoded:
        raise ValueError(f"{what} {text!r}: MS3D allows at most {size - 1} bytes without NUL")
    return encoded


def _downward_t(v: np.ndarray) -> np.ndarray:
    """t = 1 - v as float32, nudged by an ulp where needed so the reader's 1 - t gives v back exactly."""
    v32 = np.asarray(v, np.float32)
    best = (1.0 - v32.astype(np.float64)).astype(np.float32)
    exact = (1.0 - best.astype(np.float64)).astype(np.float32) == v32
    for steps in (1, -1, 2, -2):
        if exact.all():
            break
        candidate = best.copy()
        for _ in range(abs(steps)):
            candidate = np.nextafter(candidate, np.float32(np.inf if steps > 0 else -np.inf))
        works = ~exact & ((1.0 - candidate.astype(np.float64)).astype(np.float32) == v32)
        best = np.where(works, candidate, best)
        exact |= works
    return best


def encode_ms3d(mesh: Mesh, texture_files: list[str] | None = None, comment: str = "") -> bytes:
    """The MS3D version 4 bytes for ``mesh`` (see the module docstring for the layout).

    Positions are stored as float32 (exact for a mesh whose positions are float32 values, as
    every loaded mesh's are).  Writes the optional sections too: group comments holding pivots
    that are not the bounding-box centre, an optional model ``comment``, empty vertex extras and
    the model extras, so MS3D readers that expect them find them.
    """
    positions = np.asarray(mesh.positions, np.float64)
    triangles = np.asarray(mesh.triangles)
    vertex_count, triangle_count, part_count = len(positions), len(triangles), len(mesh.part_names)
    where = mesh.source or "mesh"
    if vertex_count > MAX_COUNT or triangle_count > MAX_COUNT or part_count > MAX_COUNT:
        raise ValueError(f"{where}: MS3D holds at most {MAX_COUNT} vertices, triangles and groups; "
                         f"this mesh has {vertex_count}, {triangle_count}, {part_count}")
    if len(mesh.materials) > MAX_MATERIALS:
        raise ValueError(f"{where}: MS3D holds at most {MAX_MATERIALS} materials, found {len(mesh.materials)}")
    if triangle_count and (triangles.min() < 0 or triangles.max() >= vertex_count):
        raise ValueError(f"{where}: triangle vertex indices must be in 0..{vertex_count - 1}")
    parts = np.asarray(mesh.triangle_parts)
    if triangle_count and (parts.min() < 0 or parts.max() >= part_count):
        raise ValueError(f"{where}: triangle_parts must be in 0..{part_count - 1}")
    for name, values in (("positions", positions), ("corner_uvs", mesh.corner_uvs), ("corner_normals", mesh.corner_normals)):
        if not np.isfinite(np.asarray(values, np.float64)).all():
            raise ValueError(f"{where}: {name} must be finite to be written")
    part_materials = np.asarray(mesh.part_materials)
    if len(part_materials) != part_count or (part_count and (part_materials.min() < -1 or part_materials.max() >= len(mesh.materials))):
        raise ValueError(f"{where}: part_materials must hold one index in -1..{len(mesh.materials) - 1} per part")

    chunks = [MAGIC, struct.pack("<iH", 4, vertex_count)]
    vertex_records = np.zeros(vertex_count, VERTEX_DTYPE)
    vertex_records["position"] = positions.astype(np.float32)
    vertex_records["bone"] = -1
    vertex_records["references"] = np.minimum(np.bincount(triangles.ravel(), minlength=vertex_count), 255)
    chunks += [vertex_records.tobytes(), struct.pack("<H", triangle_count)]

    triangle_records = np.zeros(triangle_count, TRIANGLE_DTYPE)
    triangle_records["vertices"] = triangles
    triangle_records["normals"] = np.asarray(mesh.corner_normals, np.float32)
    triangle_records["s"] = np.asarray(mesh.corner_uvs, np.float32)[:, :, 0]
    triangle_records["t"] = _downward_t(np.asarray(mesh.corner_uvs, np.float32)[:, :, 1])
    triangle_records["smoothing"] = 1
    # The per-triangle group byte only holds 0..255; the group lists below are what readers trust.
    triangle_records["group"] = np.minimum(parts, 255)
    chunks += [triangle_records.tobytes(), struct.pack("<H", part_count)]

    for part, name in enumerate(mesh.part_names):
        members = np.flatnonzero(parts == part).astype("<u2")
        chunks += [b"\0", _fixed_text(name, NAME_SIZE, f"{where}: part name").ljust(NAME_SIZE, b"\0"),
                   struct.pack("<H", len(members)), members.tobytes(), struct.pack("<b", int(part_materials[part]))]

    chunks.append(struct.pack("<H", len(mesh.materials)))
    material_records = np.zeros(len(mesh.materials), MATERIAL_DTYPE)
    for index, material in enumerate(mesh.materials):
        if not -128 <= int(material.mode) <= 127:
            raise ValueError(f"{where}: material {material.name!r} mode {material.mode} does not fit MS3D's signed byte")
        texture_file = material.texture_file if texture_files is None else texture_files[index]
        material_records[index] = (
            _fixed_text(material.name, NAME_SIZE, f"{where}: material name"),
            material.ambient, material.diffuse, material.specular, material.emissive,
            material.shininess, material.transparency, material.mode,
            _fixed_text(texture_file, PATH_SIZE, f"{where}: texture file"),
            _fixed_text(material.alphamap_file, PATH_SIZE, f"{where}: alpha map file"),
        )
    chunks.append(material_records.tobytes())
    chunks.append(struct.pack("<ffiH", 24.0, 0.0, 1, 0))  # keyframer: 24 fps, one frame; no joints

    centres = bounding_box_centres(positions.astype(np.float32).astype(np.float64), np.asarray(mesh.vertex_parts), part_count)
    group_comments = []
    for part in range(part_count):
        pivot = np.asarray(mesh.part_pivots[part], np.float64)
        if not np.array_equal(pivot, centres[part]):
            group_comments.append((part, "pivot=" + ",".join(repr(float(value)) for value in pivot)))
    model_comments = [(0, comment)] if comment else []
    chunks.append(struct.pack("<i", 1))
    for comments in (group_comments, [], [], model_comments):
        chunks.append(struct.pack("<i", len(comments)))
        for index, text in comments:
            encoded = text.encode("latin-1", errors="replace")
            chunks += [struct.pack("<ii", index, len(encoded)), encoded]
    vertex_extras = np.zeros(vertex_count, np.dtype([("bones", "i1", (3,)), ("weights", "u1", (3,)), ("extra", "<u4")]))
    vertex_extras["bones"] = -1
    vertex_extras["weights"] = (100, 0, 0)
    chunks += [struct.pack("<i", 2), vertex_extras.tobytes()]
    chunks += [struct.pack("<i", 1)]  # joint extras: sub-version 1, no joints
    chunks += [struct.pack("<ifif", 1, 1.0, 0, 0.0)]  # model extras: joint size, transparency mode, alpha ref
    return b"".join(chunks)


def save_ms3d(mesh: Mesh, path: str | os.PathLike, *, write_textures: bool = True, comment: str = "") -> Path:
    """Write ``mesh`` as MS3D version 4 at ``path`` (atomically), and its textures as PNG beside it.

    ``load_ms3d(save_ms3d(mesh, path))`` equals ``mesh`` (``raster.mesh.mesh_differences`` is
    empty) for a mesh that keeps the conventions: float32-valued positions, one part per vertex,
    every vertex used by a triangle, texture images of uint8.  A material with a texture image
    (and not the missing-texture fallback) has it written to its ``texture_file`` (made
    ``<model stem>_<index>.png`` when empty), relative to the model's folder, in the format its
    suffix names: PNG round-trips exactly, JPEG does not.
    """
    model_path = Path(path)
    texture_files = []
    for index, material in enumerate(mesh.materials):
        name = material.texture_file
        if not name and material.texture is not None and not material.texture_missing and write_textures:
            name = f"{model_path.stem}_{index}.png"
        texture_files.append(name)
    data = encode_ms3d(mesh, texture_files, comment)
    if write_textures:
        from PIL import Image

        for material, name in zip(mesh.materials, texture_files):
            if material.texture is None or material.texture_missing or not name:
                continue
            relative = Path(name.replace("\\", "/"))
            if relative.is_absolute() or ".." in relative.parts:
                raise ValueError(f"{model_path}: texture file {name!r} must be a path inside the model's folder to be written")
            image = np.asarray(material.texture)
            if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] not in (3, 4):
                raise ValueError(f"{model_path}: texture of material {material.name!r} must be (H, W, 3|4) uint8")
            image_format = Image.registered_extensions().get(relative.suffix.lower())
            if image_format is None:
                raise ValueError(f"{model_path}: texture file {name!r} has no image format Pillow can write")
            with atomic_output(model_path.parent / relative) as temporary:
                # The suffix chooses the format; only a lossless one (PNG) round-trips exactly.
                Image.fromarray(image).save(temporary, format=image_format, **({"optimize": True} if image_format == "PNG" else {}))
    with atomic_output(model_path) as temporary:
        temporary.write_bytes(data)
    return model_path
