"""MilkShape 3D (``.ms3d``) binary models, versions 3 and 4: a checked reader (the exact writer,
``encode_ms3d`` and ``save_ms3d``, is ``raster/ms3d_writer.py``, with this module's layout).

The layout (little-endian, packed, as MilkShape's published specification gives it)::

    header      char id[10] = "MS3D000000"; int32 version (3 or 4)
    vertices    uint16 count; count x {uint8 flags; float32 xyz[3]; int8 bone; uint8 refs}       15 bytes
    triangles   uint16 count; count x {uint16 flags; uint16 vertex[3]; float32 normal[3][3];
                                        float32 s[3]; float32 t[3]; uint8 smoothing; uint8 group}  70 bytes
    groups      uint16 count; count x {uint8 flags; char name[32]; uint16 n; uint16 triangle[n];
                                        int8 material (-1 = none)}
    materials   uint16 count; count x {char name[32]; float32 ambient[4], diffuse[4], specular[4],
                                        emissive[4], shininess, transparency; int8 mode;
                                        char texture[128]; char alphamap[128]}                    361 bytes
    keyframer   float32 fps; float32 current time; int32 total frames
    joints      uint16 count; count x {uint8 flags; char name[32], parent[32]; float32 rotation[3],
                                        position[3]; uint16 rot_keys, pos_keys;
                                        (rot_keys + pos_keys) x {float32 time; float32 xyz[3]}}  93 + 16 k bytes
    -- optional, each may be where the file ends --
    comments    int32 sub-version (1); then four times (groups, materials, joints, model):
                int32 count; count x {int32 index; int32 length; char text[length]}
    vertex ex   int32 sub-version (1, 2, 3); vertex-count x 6, 10 or 14 bytes
    joint ex    int32 sub-version (1); joint-count x float32 colour[3]
    model ex    int32 sub-version (1, 2); float32 joint size; int32 transparency mode; float32 alpha ref

Conventions converted on the way in (see ``raster.mesh``): ``v = 1 - t``; a vertex used by two
groups is split so every vertex has one part; vertices no triangle uses are dropped (the file's
count stays in ``Mesh.file_vertex_count``); a part's pivot is its bounding-box centre unless a
group comment says ``pivot=x,y,z`` (what ``save_ms3d`` writes for a pivot placed elsewhere).

Every malformed input raises ``ModelFormatError`` naming the file, the byte offset and what was
expected; counts are checked against the bytes left before anything is allocated.
"""
from __future__ import annotations

import os
import re
import struct
from pathlib import Path

import numpy as np

from .loaders import attach_texture, read_model_bytes
from .mesh import Material, Mesh, ModelFormatError, bounding_box_centres

MAGIC = b"MS3D000000"
VERSIONS = (3, 4)

VERTEX_DTYPE = np.dtype([("flags", "u1"), ("position", "<f4", (3,)), ("bone", "i1"), ("references", "u1")])
TRIANGLE_DTYPE = np.dtype([
    ("flags", "<u2"), ("vertices", "<u2", (3,)), ("normals", "<f4", (3, 3)),
    ("s", "<f4", (3,)), ("t", "<f4", (3,)), ("smoothing", "u1"), ("group", "u1"),
])
MATERIAL_DTYPE = np.dtype([
    ("name", "S32"), ("ambient", "<f4", (4,)), ("diffuse", "<f4", (4,)), ("specular", "<f4", (4,)),
    ("emissive", "<f4", (4,)), ("shininess", "<f4"), ("transparency", "<f4"), ("mode", "i1"),
    ("texture", "S128"), ("alphamap", "S128"),
])
JOINT_FIXED_SIZE = 1 + 32 + 32 + 12 + 12 + 2 + 2  # 93 bytes before the keyframes
KEYFRAME_SIZE = 16
VERTEX_EXTRA_SIZES = {1: 6, 2: 10, 3: 14}
MODEL_EXTRA_SIZE = 12
NAME_SIZE = 32
PATH_SIZE = 128
MAX_COUNT = 65535  # counts are uint16 words
MAX_MATERIALS = 127  # a group's material index is a signed byte
_PIVOT_COMMENT = re.compile(r"^\s*pivot\s*=\s*([^,\s]+)\s*,\s*([^,\s]+)\s*,\s*([^,\s]+)\s*$")

assert VERTEX_DTYPE.itemsize == 15 and TRIANGLE_DTYPE.itemsize == 70 and MATERIAL_DTYPE.itemsize == 361


class _Reader:
    """A cursor over the file's bytes whose every read checks the bytes left and names the offset."""

    def __init__(self, data: bytes, source: str):
        self.data = data
        self.source = source
        self.offset = 0

    @property
    def remaining(self) -> int:
        return len(self.data) - self.offset

    def error(self, expected: str, offset: int | None = None) -> ModelFormatError:
        at = self.offset if offset is None else offset
        return ModelFormatError(f"{self.source}: byte {at}: expected {expected} (file has {len(self.data)} bytes)")

    def need(self, size: int, what: str) -> None:
        if size > self.remaining:
            raise self.error(f"{what} ({size} bytes), but only {self.remaining} bytes are left")

    def scalar(self, fmt: str, what: str):
        size = struct.calcsize(fmt)
        self.need(size, what)
        (value,) = struct.unpack_from(fmt, self.data, self.offset)
        self.offset += size
        return value

    def raw(self, size: int, what: str) -> bytes:
        self.need(size, what)
        chunk = self.data[self.offset:self.offset + size]
        self.offset += size
        return chunk

    def records(self, dtype: np.dtype, count: int, what: str) -> np.ndarray:
        # The count was read from the file: check it against the bytes left before numpy allocates.
        self.need(count * dtype.itemsize, f"{count} {what} of {dtype.itemsize} bytes")
        array = np.frombuffer(self.data, dtype, count, self.offset).copy()
        self.offset += count * dtype.itemsize
        return array

    def count(self, fmt: str, what: str, item_size: int, limit: int | None = None) -> int:
        start = self.offset
        value = self.scalar(fmt, f"the number of {what}")
        if value < 0 or (limit is not None and value > limit):
            raise self.error(f"a number of {what} in 0..{limit if limit is not None else 'inf'}, found {value}", start)
        if value * item_size > self.remaining:
            raise self.error(
                f"{value} {what} of at least {item_size} bytes each ({value * item_size} bytes), "
                f"but only {self.remaining} bytes are left", start)
        return value


def _text(raw: bytes) -> str:
    """A fixed-size, NUL-terminated MS3D string (bytes after the first NUL are padding or garbage)."""
    return raw.split(b"\0", 1)[0].decode("latin-1")


def _field_offset(dtype: np.dtype, name: str) -> int:
    """Byte offset of field ``name`` inside one record of ``dtype`` (for error messages)."""
    return int(dtype.fields[name][1])


def _check_finite(values: np.ndarray, what: str, reader: _Reader, base: int, record_size: int) -> None:
    """Raise naming the first record whose ``values`` are not all finite, at ``base + index * record_size``."""
    if len(values) == 0:
        return
    bad = ~np.isfinite(values.reshape(len(values), -1)).all(axis=1)
    if bad.any():
        index = int(np.flatnonzero(bad)[0])
        raise reader.error(f"finite {what} in record {index}, found {values[index].ravel().tolist()}",
                           base + index * record_size)


def _read_comments(reader: _Reader, what: str, limit: int | None = None) -> list[tuple[int, str]]:
    comments = []
    count = reader.count("<i", f"{what} comments", 8, limit)
    for _ in range(count):
        index = reader.scalar("<i", f"the index of a {what} comment")
        length = reader.count("<i", f"characters of a {what} comment", 1)
        comments.append((index, reader.raw(length, f"a {what} comment").decode("latin-1")))
    return comments


def load_ms3d(path: str | os.PathLike, asset_paths=()) -> Mesh:
    """Read an MS3D file (versions 3 and 4) into a ``Mesh``, loading its textures from beside it
    (or from ``asset_paths``: see ``raster.loaders.resolve_reference``).

    Only a regular file up to ``raster.loaders.MAX_MODEL_BYTES`` is read.
    Cost: O(file size) with numpy record reads; one pass over the groups in Python.
    """
    model_path = Path(path)
    source = os.fspath(model_path)
    data = read_model_bytes(model_path)
    return parse_ms3d(data, source, model_path, asset_paths=asset_paths)


def ms3d_sections(data: bytes, source: str = "<bytes>") -> dict[str, int]:
    """Byte offset where each section present in valid MS3D ``data`` starts (its count field), and "end".

    For tests and for anyone learning the format with a hex viewer; raises like ``parse_ms3d``.
    """
    sections: dict[str, int] = {}
    parse_ms3d(data, source, None, sections=sections)
    return sections


def parse_ms3d(data: bytes, source: str = "<bytes>", model_path: str | os.PathLike | None = None, *,
               sections: dict[str, int] | None = None, asset_paths=()) -> Mesh:
    """Parse MS3D bytes; textures are resolved against ``model_path``'s folder (not loaded when it is None).

    ``sections``, when given, is filled with the byte offset where each section starts.
    """
    reader = _Reader(bytes(data), source)
    sections = {} if sections is None else sections
    magic = reader.raw(len(MAGIC), 'the magic "MS3D000000"') if len(data) >= len(MAGIC) else None
    if magic != MAGIC:
        raise ModelFormatError(f"{source}: byte 0: expected the magic \"MS3D000000\", found {bytes(data[:10])!r}")
    version_offset = reader.offset
    version = reader.scalar("<i", "the version")
    if version not in VERSIONS:
        raise reader.error(f"version 3 or 4, found {version}", version_offset)

    sections["vertices"] = reader.offset
    vertex_count = reader.count("<H", "vertices", VERTEX_DTYPE.itemsize)
    vertex_base = reader.offset
    vertices = reader.records(VERTEX_DTYPE, vertex_count, "vertices")
    _check_finite(vertices["position"], "vertex coordinates", reader, vertex_base + _field_offset(VERTEX_DTYPE, "position"),
                  VERTEX_DTYPE.itemsize)

    sections["triangles"] = reader.offset
    triangle_count = reader.count("<H", "triangles", TRIANGLE_DTYPE.itemsize)
    triangle_base = reader.offset
    triangles = reader.records(TRIANGLE_DTYPE, triangle_count, "triangles")
    if triangle_count:
        out_of_range = triangles["vertices"] >= vertex_count
        if out_of_range.any():
            index = int(np.flatnonzero(out_of_range.any(axis=1))[0])
            raise reader.error(f"vertex indices below {vertex_count} in triangle {index}, "
                               f"found {triangles['vertices'][index].tolist()}",
                               triangle_base + index * TRIANGLE_DTYPE.itemsize + _field_offset(TRIANGLE_DTYPE, "vertices"))
    _check_finite(triangles["normals"], "normals", reader, triangle_base + _field_offset(TRIANGLE_DTYPE, "normals"),
                  TRIANGLE_DTYPE.itemsize)
    _check_finite(np.concatenate([triangles["s"], triangles["t"]], axis=1), "texture coordinates", reader,
                  triangle_base + _field_offset(TRIANGLE_DTYPE, "s"), TRIANGLE_DTYPE.itemsize)

    sections["groups"] = reader.offset
    group_count = reader.count("<H", "groups", 1 + NAME_SIZE + 2 + 1)
    triangle_group = np.full(triangle_count, -1, np.int64)
    group_names, group_materials, material_offsets = [], [], []
    for group in range(group_count):
        reader.raw(1, f"the flags of group {group}")
        group_names.append(_text(reader.raw(NAME_SIZE, f"the name of group {group}")))
        member_count = reader.count("<H", f"triangles of group {group} ({group_names[-1]!r})", 2)
        members_base = reader.offset
        members = reader.records(np.dtype("<u2"), member_count, f"triangle indices of group {group}")
        if member_count:
            bad = members >= triangle_count
            if bad.any():
                index = int(np.flatnonzero(bad)[0])
                raise reader.error(f"triangle indices below {triangle_count} in group {group} ({group_names[-1]!r}), "
                                   f"found {int(members[index])}", members_base + 2 * index)
            # A triangle listed before (by an earlier group, or earlier in this one) would be drawn twice.
            seen_here = np.zeros(member_count, bool)
            seen_here[np.unique(members, return_index=True)[1]] = True
            listed_twice = (triangle_group[members] >= 0) | ~seen_here
            if listed_twice.any():
                index = int(np.flatnonzero(listed_twice)[0])
                raise reader.error(f"each triangle in one group only; triangle {int(members[index])} is listed twice "
                                   f"(group {group}, {group_names[-1]!r})", members_base + 2 * index)
            triangle_group[members] = group
        material_offsets.append(reader.offset)
        group_materials.append(reader.scalar("<b", f"the material index of group {group}"))

    sections["materials"] = reader.offset
    material_count = reader.count("<H", "materials", MATERIAL_DTYPE.itemsize, MAX_COUNT)
    material_base = reader.offset
    material_records = reader.records(MATERIAL_DTYPE, material_count, "materials")
    for group, material in enumerate(group_materials):
        if material < -1 or material >= material_count:
            raise reader.error(f"a material index in -1..{material_count - 1} for group {group}, found {material}",
                               material_offsets[group])
    for field in ("ambient", "diffuse", "specular", "emissive", "shininess", "transparency"):
        _check_finite(material_records[field], field, reader, material_base + _field_offset(MATERIAL_DTYPE, field),
                      MATERIAL_DTYPE.itemsize)

    joint_count = 0
    group_comments: list[tuple[int, str]] = []
    # A file may end after the materials (no animation) or after the joints (what the Psionic jeep does).
    if reader.remaining:
        sections["keyframer"] = reader.offset
        reader.raw(12, "the keyframer data (fps, current time, total frames)")
        sections["joints"] = reader.offset
        joint_count = reader.count("<H", "joints", JOINT_FIXED_SIZE)
        for joint in range(joint_count):
            reader.raw(JOINT_FIXED_SIZE - 4, f"joint {joint}")
            rotation_keys = reader.scalar("<H", f"the rotation keyframe count of joint {joint}")
            position_keys = reader.scalar("<H", f"the position keyframe count of joint {joint}")
            reader.raw((rotation_keys + position_keys) * KEYFRAME_SIZE, f"the keyframes of joint {joint}")
    if reader.remaining:
        start = sections["comments"] = reader.offset
        sub_version = reader.scalar("<i", "the comment sub-version")
        if sub_version != 1:
            raise reader.error(f"comment sub-version 1, found {sub_version}", start)
        group_comments = _read_comments(reader, "group")
        _read_comments(reader, "material")
        _read_comments(reader, "joint")
        _read_comments(reader, "model", limit=1)
    if reader.remaining:
        start = sections["vertex_extras"] = reader.offset
        sub_version = reader.scalar("<i", "the vertex extra sub-version")
        if sub_version not in VERTEX_EXTRA_SIZES:
            raise reader.error(f"vertex extra sub-version 1, 2 or 3, found {sub_version}", start)
        reader.raw(vertex_count * VERTEX_EXTRA_SIZES[sub_version], f"{vertex_count} vertex extras")
    if reader.remaining:
        start = sections["joint_extras"] = reader.offset
        sub_version = reader.scalar("<i", "the joint extra sub-version")
        if sub_version != 1:
            raise reader.error(f"joint extra sub-version 1, found {sub_version}", start)
        reader.raw(joint_count * 12, f"{joint_count} joint colours")
    if reader.remaining:
        start = sections["model_extras"] = reader.offset
        sub_version = reader.scalar("<i", "the model extra sub-version")
        if sub_version not in (1, 2):
            raise reader.error(f"model extra sub-version 1 or 2, found {sub_version}", start)
        reader.raw(MODEL_EXTRA_SIZE, "the model extras (joint size, transparency mode, alpha ref)")
    if reader.remaining:
        raise reader.error(f"the end of the file after the model extras, found {reader.remaining} more bytes")
    sections["end"] = reader.offset

    pivots_from_comments = {}
    for index, text in group_comments:
        match = _PIVOT_COMMENT.match(text)
        if match and 0 <= index < group_count:
            try:
                pivot = np.array([float(value) for value in match.groups()])
            except ValueError:
                continue
            if np.isfinite(pivot).all():
                pivots_from_comments[index] = pivot

    materials = []
    for index, record in enumerate(material_records):
        material = Material(
            name=_text(record["name"]),
            diffuse=record["diffuse"].astype(np.float32), ambient=record["ambient"].astype(np.float32),
            specular=record["specular"].astype(np.float32), emissive=record["emissive"].astype(np.float32),
            shininess=float(record["shininess"]), transparency=float(record["transparency"]),
            texture_file=_text(record["texture"]), alphamap_file=_text(record["alphamap"]), mode=int(record["mode"]),
        )
        if model_path is not None:
            attach_texture(material, model_path, asset_paths)
        materials.append(material)

    return _to_mesh(source, vertices["position"], triangles, triangle_group, group_names, group_materials,
                    pivots_from_comments, materials, vertex_count)


def _unit_normals(corner_normals: np.ndarray, positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Corner normals as unit vectors: near-unit ones kept bit for bit, others rescaled, zero ones the face normal."""
    normals = corner_normals.astype(np.float32)
    length = np.linalg.norm(normals.astype(np.float64), axis=2)
    rescale = np.abs(length - 1.0) > 1e-4
    if rescale.any():
        corners = positions[triangles]
        face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        face_length = np.linalg.norm(face, axis=1, keepdims=True)
        # A degenerate triangle has no face normal either: +y is as good as any and keeps shading finite.
        face = np.where(face_length > 0, face / np.where(face_length > 0, face_length, 1.0), [0.0, 1.0, 0.0])
        fixed = np.where((length > 1e-12)[..., None], normals / np.where(length > 1e-12, length, 1.0)[..., None],
                         face[:, None, :])
        normals = np.where(rescale[..., None], fixed, normals).astype(np.float32)
    return normals


def _to_mesh(source, file_positions, triangles, triangle_group, group_names, group_materials,
             pivots_from_comments, materials, file_vertex_count) -> Mesh:
    part_names = list(group_names)
    part_materials = list(group_materials)
    ungrouped = triangle_group < 0
    if ungrouped.any():
        # Triangles no group lists still get drawn: they form one extra part.
        triangle_group = np.where(ungrouped, len(part_names), triangle_group)
        part_names.append("(ungrouped)")
        part_materials.append(-1)
    triangle_parts = triangle_group.astype(np.int32)
    corner_vertices = triangles["vertices"].astype(np.int64)

    # Split shared vertices: one new vertex per (file vertex, part) pair, in file-vertex order, so a
    # file whose vertices each belong to one part keeps its order (and a written mesh round-trips).
    corner_parts = np.repeat(triangle_parts[:, None], 3, axis=1).astype(np.int64)
    keys = corner_vertices * max(len(part_names), 1) + corner_parts
    unique_keys, inverse = np.unique(keys.ravel(), return_inverse=True)
    new_triangles = inverse.reshape(-1, 3).astype(np.int32)
    vertex_sources = unique_keys // max(len(part_names), 1)
    vertex_parts = (unique_keys % max(len(part_names), 1)).astype(np.int32)
    positions = file_positions.astype(np.float64)[vertex_sources].reshape(-1, 3)

    corner_uvs = np.empty((len(triangles), 3, 2), np.float32)
    corner_uvs[:, :, 0] = triangles["s"]
    corner_uvs[:, :, 1] = (1.0 - triangles["t"].astype(np.float64)).astype(np.float32)  # MS3D's t runs downwards
    corner_normals = _unit_normals(triangles["normals"], positions, new_triangles)

    pivots = bounding_box_centres(positions, vertex_parts, len(part_names))
    for index, pivot in pivots_from_comments.items():
        pivots[index] = pivot
    return Mesh(
        positions=positions, triangles=new_triangles.reshape(-1, 3), corner_uvs=corner_uvs,
        corner_normals=corner_normals, triangle_parts=triangle_parts, vertex_parts=vertex_parts,
        part_names=part_names, part_pivots=pivots, part_materials=np.array(part_materials, np.int32),
        materials=materials, source=source, file_vertex_count=int(file_vertex_count),
    )
