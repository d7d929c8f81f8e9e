"""Wavefront OBJ models with their MTL materials: a checked reader and a writer.

Read: ``v x y z [w]`` (w and extra vertex colours ignored), ``vt u [v [w]]``, ``vn x y z``, ``f`` with
``v``, ``v/vt``, ``v//vn`` or ``v/vt/vn`` corners (1-based; negative counts back from the latest),
polygons triangulated as a fan from their first corner (right for the convex polygons exporters
write), ``o``/``g`` naming the part that following faces belong to, ``usemtl``, ``mtllib``; and in
the MTL: ``newmtl``, ``Ka``/``Kd``/``Ks``/``Ke``, ``Ns``, ``d`` (or ``Tr`` = 1 - d), ``map_Kd``,
``map_d`` (options such as ``-s 1 1 1`` are skipped).  ``s``, ``l``, ``p`` and unknown statements are
ignored.  OBJ's ``vt`` v already runs upwards, as ours does.

A part is one (group, material) pair: a group whose faces use two materials becomes two parts,
``name`` and ``name:material``, because a Mesh part has one material.  Faces before any ``o``/``g``
go to a part called ``default``.  Corners without ``vn`` get their triangle's face normal, corners
without ``vt`` get (0, 0).

Every malformed line raises ``ModelFormatError`` naming the file, the line number and what was
expected: a bad number, a NaN or infinite coordinate, an index that is 0 or out of range, a face
with fewer than three corners.
"""
from __future__ import annotations

import io
import math
import os
import re
import warnings
from array import array
from pathlib import Path

import numpy as np

from imaging.atomic import atomic_output

from .loaders import MAX_MTL_BYTES, ModelWarning, attach_texture, read_model_bytes, resolve_reference_or_refusal
from .mesh import Material, Mesh, ModelFormatError, bounding_box_centres

DEFAULT_PART = "default"
# map_* options and how many arguments each takes (the -o/-s/-t vectors take 1 to 3 numbers).
_MAP_OPTIONS = {"-blendu": 1, "-blendv": 1, "-bm": 1, "-boost": 1, "-cc": 1, "-clamp": 1, "-imfchan": 1,
                "-mm": 2, "-texres": 1, "-type": 1, "-o": 3, "-s": 3, "-t": 3}


#: Most triangles an OBJ may hold (after fan triangulation), checked while parsing; ``load_obj(max_triangles=)``
#: raises it.  Parsing costs about 220 bytes a triangle at its peak (see ``load_obj``): 4 M triangles ~ 0.9 GB.
MAX_OBJ_TRIANGLES = 4_000_000
_FIELD = re.compile(r"\S+")


def _physical_lines(data: bytes):
    """Each line of ``data`` decoded on its own (memory: one line at a time, not a list of all)."""
    for raw in io.BytesIO(data):
        text = raw.decode("utf-8", errors="replace")
        # str.splitlines's line ends (\r, \v, \f, \x1c..., \u2028) inside a \n-terminated line.
        yield from text.splitlines() or [""]


def _lines(path: Path, what: str, max_bytes: int | None = None):
    """(line number, statement, arguments text) for each non-empty line, joining backslash continuations."""
    data = read_model_bytes(path, what, max_bytes)
    pending, start = "", 0
    for number, line in enumerate(_physical_lines(data), start=1):
        if not pending:
            start = number
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        line, pending = pending + line, ""
        line = line.split("#", 1)[0].strip()
        if line:
            fields = line.split(None, 1)
            yield start, fields[0], fields[1].strip() if len(fields) > 1 else ""


def _numbers(path: Path, line: int, keyword: str, text: str, minimum: int, maximum: int) -> list[float]:
    fields = text.split()
    if not minimum <= len(fields) <= maximum:
        raise ModelFormatError(f"{path}: line {line}: expected {minimum} to {maximum} numbers after {keyword!r}, found {len(fields)}")
    try:
        values = [float(field) for field in fields]
    except ValueError:
        raise ModelFormatError(f"{path}: line {line}: expected numbers after {keyword!r}, found {text!r}") from None
    if not all(math.isfinite(value) for value in values):
        raise ModelFormatError(f"{path}: line {line}: expected finite numbers after {keyword!r}, found {text!r}")
    return values


def _map_file(text: str) -> str:
    """The file name of a ``map_*`` statement, after its options."""
    fields = text.split()
    index = 0
    while index < len(fields) and fields[index].lower() in _MAP_OPTIONS:
        wanted = _MAP_OPTIONS[fields[index].lower()]
        index += 1
        taken = 0
        while taken < wanted and index < len(fields) - 1:
            if wanted == 3 and taken >= 1:
                try:
                    float(fields[index])
                except ValueError:
                    break
            index += 1
            taken += 1
    return " ".join(fields[index:])


def load_mtl(path: str | os.PathLike, model_path: str | os.PathLike | None = None, asset_paths=()) -> dict[str, Material]:
    """The materials of an MTL file by name, textures named relative to the MTL's folder and resolved
    inside ``model_path``'s folder (default: the MTL's) or ``asset_paths`` (``resolve_reference``)."""
    mtl_path = Path(path)
    model_path = mtl_path if model_path is None else Path(model_path)
    materials: dict[str, Material] = {}
    current: Material | None = None
    colours = {"ka": "ambient", "kd": "diffuse", "ks": "specular", "ke": "emissive"}
    for line, keyword, rest in _lines(mtl_path, "material", MAX_MTL_BYTES):
        keyword = keyword.lower()
        if keyword == "newmtl":
            current = Material(name=rest)
            materials[rest] = current
            continue
        if current is None:
            if keyword in colours or keyword in ("ns", "d", "tr", "map_kd", "map_d"):
                raise ModelFormatError(f"{mtl_path}: line {line}: expected 'newmtl' before {keyword!r}")
            continue
        if keyword in colours:
            if rest.split()[:1] and rest.split()[0].lower() in ("spectral", "xyz"):
                continue  # colour spaces we do not model; keep the default
            values = _numbers(mtl_path, line, keyword, rest, 1, 3)
            rgb = values * 3 if len(values) == 1 else values + [values[-1]] * (3 - len(values))
            setattr(current, colours[keyword], np.array(rgb[:3] + [1.0], np.float32))
        elif keyword == "ns":
            current.shininess = _numbers(mtl_path, line, keyword, rest, 1, 1)[0]
        elif keyword in ("d", "tr"):
            fields = [field for field in rest.split() if field != "-halo"]
            value = _numbers(mtl_path, line, keyword, " ".join(fields), 1, 1)[0]
            current.transparency = value if keyword == "d" else 1.0 - value
        elif keyword == "map_kd":
            current.texture_file = _map_file(rest)
        elif keyword == "map_d":
            current.alphamap_file = _map_file(rest)
    for material in materials.values():
        material.diffuse[3] = np.float32(material.transparency)
        attach_texture(material, model_path, asset_paths, relative_to=mtl_path)
    return materials


def _index(path: Path, line: int, text: str, count: int, what: str) -> int:
    """A 1-based (or negative, counting back) OBJ index as a 0-based one, checked against ``count``."""
    try:
        value = int(text)
    except ValueError:
        raise ModelFormatError(f"{path}: line {line}: expected an integer {what} index, found {text!r}") from None
    resolved = value - 1 if value > 0 else count + value
    if value == 0 or not 0 <= resolved < count:
        raise ModelFormatError(f"{path}: line {line}: expected a {what} index in 1..{count} or -{count}..-1, found {value}")
    return resolved


def load_obj(path: str | os.PathLike, asset_paths=(), *, max_triangles: int = MAX_OBJ_TRIANGLES) -> Mesh:
    """Read an OBJ file (and the MTL files it names) into a ``Mesh``. Cost: O(lines), in Python.

    Memory: numbers and corner indices go into flat typed arrays (8 bytes a coordinate, 3 x 4 bytes a
    triangle corner), never lists of Python objects, and lines are decoded one at a time, so the
    peak is the file's bytes plus about 220 bytes per triangle (the parse arrays, the Mesh's
    own 76 bytes, and ``np.unique``'s sort while splitting vertices by part).  More than
    ``max_triangles`` triangles is a ``ModelFormatError`` raised while parsing, before they cost memory.
    """
    obj_path = Path(path)
    positions, uvs, normals = array("d"), array("d"), array("d")
    corners = array("i")  # (position, uv or -1, normal or -1) per triangle corner, flat
    triangle_keys = array("i")  # index into part_keys
    part_keys: dict[tuple[str, str | None], int] = {}
    materials: dict[str, Material] = {}
    group, material_name = DEFAULT_PART, None

    for line, keyword, rest in _lines(obj_path, "model"):
        if keyword == "v":
            positions.extend(_numbers(obj_path, line, "v", rest, 3, 7)[:3])
        elif keyword == "vt":
            values = _numbers(obj_path, line, "vt", rest, 1, 3)
            uvs.extend((values + [0.0])[:2])
        elif keyword == "vn":
            normals.extend(_numbers(obj_path, line, "vn", rest, 3, 3))
        elif keyword == "f":
            counts = (len(positions) // 3, len(uvs) // 2, len(normals) // 3)
            polygon = _polygon(obj_path, line, rest, counts)
            corner_count = len(polygon) // 3
            if corner_count < 3:
                raise ModelFormatError(f"{obj_path}: line {line}: expected a face of at least 3 corners, found {corner_count}")
            if len(triangle_keys) + corner_count - 2 > max_triangles:
                raise ModelFormatError(f"{obj_path}: line {line}: more than {max_triangles} triangles (the limit "
                                       "raster.obj.MAX_OBJ_TRIANGLES; pass max_triangles= to load_obj to raise it)")
            key = part_keys.setdefault((group, material_name), len(part_keys))
            _append_fan(corners, polygon, corner_count)
            triangle_keys.extend([key] * (corner_count - 2))
        elif keyword in ("o", "g"):
            group = rest or DEFAULT_PART
        elif keyword == "usemtl":
            material_name = rest or None
            if material_name is not None and material_name not in materials:
                warnings.warn(f"{obj_path}: line {line}: material {material_name!r} is not in any mtllib; using defaults",
                              ModelWarning, stacklevel=2)
                materials[material_name] = Material(name=material_name)
        elif keyword == "mtllib":
            for name in rest.split():
                mtl_path, refused = resolve_reference_or_refusal(obj_path, name, asset_paths, what="material library")
                if mtl_path is not None:
                    for material in load_mtl(mtl_path, obj_path, asset_paths).values():
                        materials.setdefault(material.name, material)
                elif not refused:  # a refusal was its own warning
                    warnings.warn(f"{obj_path}: line {line}: material library {name!r} not found", ModelWarning,
                                  stacklevel=2)
    return _to_mesh(obj_path, positions, uvs, normals, corners, triangle_keys, part_keys, materials)


def _polygon(path: Path, line: int, text: str, counts: tuple[int, int, int]) -> array:
    """The corners of one ``f`` statement as a flat int32 array (position, uv or -1, normal or -1) each.

    The fields are visited by a regular-expression iterator, not ``split()``: a face of 10 million
    corners costs 12 bytes a corner, not a list of 10 million strings."""
    polygon = array("i")
    for match in _FIELD.finditer(text):
        field = match.group()
        pieces = field.split("/")
        if len(pieces) > 3 or not pieces[0]:
            raise ModelFormatError(f"{path}: line {line}: expected a corner v, v/vt, v//vn or v/vt/vn, found {field!r}")
        position = _index(path, line, pieces[0], counts[0], "vertex")
        uv = _index(path, line, pieces[1], counts[1], "texture coordinate") if len(pieces) > 1 and pieces[1] else -1
        normal = _index(path, line, pieces[2], counts[2], "normal") if len(pieces) > 2 and pieces[2] else -1
        polygon.extend((position, uv, normal))
    return polygon


def _append_fan(corners: array, polygon: array, corner_count: int) -> None:
    """Append the fan from the first corner, ``(0, k, k + 1)`` for k = 1..n-2 (right for convex polygons)."""
    if corner_count == 3:
        corners.extend(polygon)
        return
    table = np.frombuffer(polygon, np.int32).reshape(corner_count, 3)
    middle = np.arange(1, corner_count - 1)
    fan = np.stack([np.zeros_like(middle), middle, middle + 1], axis=1).reshape(-1)
    corners.frombytes(table[fan].tobytes())


#: Triangles per chunk of the face-normal computation (bounds its float64 temporaries to ~100 MB).
_NORMAL_CHUNK = 1 << 18


def _to_mesh(obj_path, positions, uvs, normals, corners, triangle_keys, part_keys, materials) -> Mesh:
    groups_materials: dict[str, set] = {}
    first_of_group: dict[str, tuple] = {}
    for group, material in part_keys:
        groups_materials.setdefault(group, set()).add(material)
        first_of_group.setdefault(group, (group, material))
    part_names, part_material_names = [], []
    for group, material in part_keys:
        split = len(groups_materials[group]) > 1 and (group, material) != first_of_group[group]
        part_names.append(f"{group}:{material}" if split else group)
        part_material_names.append(material)
    used_materials = [name for name in dict.fromkeys(part_material_names) if name is not None]
    material_index = {name: index for index, name in enumerate(used_materials)}
    material_list = [materials[name] for name in used_materials]
    part_materials = np.array([material_index[name] if name is not None else -1 for name in part_material_names],
                              np.int32)

    corner_table = np.frombuffer(corners, np.int32).reshape(-1, 3) if len(corners) else np.zeros((0, 3), np.int32)
    triangle_parts = np.frombuffer(triangle_keys, np.int32).copy() if len(triangle_keys) else np.zeros(0, np.int32)
    file_positions = np.frombuffer(positions, np.float64).reshape(-1, 3) if len(positions) else np.zeros((0, 3))
    part_count = max(len(part_names), 1)
    # Split vertices shared by parts (one vertex per (file vertex, part)), keeping file order.
    keys = corner_table[:, 0].astype(np.int64) * part_count + np.repeat(triangle_parts, 3)
    unique_keys, inverse = np.unique(keys, return_inverse=True)
    del keys
    triangles = inverse.reshape(-1, 3).astype(np.int32)
    del inverse
    vertex_positions = file_positions[unique_keys // part_count].reshape(-1, 3)
    vertex_parts = (unique_keys % part_count).astype(np.int32)
    del unique_keys

    uv_table = np.append(np.frombuffer(uvs, np.float64) if len(uvs) else np.zeros(0), [0.0, 0.0])
    uv_table = uv_table.reshape(-1, 2).astype(np.float32)  # the last row stands for "no vt"
    corner_uvs = uv_table[corner_table[:, 1]].reshape(-1, 3, 2)
    normal_table = np.frombuffer(normals, np.float64).reshape(-1, 3) if len(normals) else np.zeros((0, 3))
    normal_length = np.linalg.norm(normal_table, axis=1, keepdims=True)
    # Normals near unit length are kept bit for bit (an exact round trip); others are rescaled.
    near_unit = np.abs(normal_length - 1.0) <= 1e-4
    normal_table = np.where(near_unit | (normal_length == 0), normal_table, normal_table / np.where(normal_length > 0, normal_length, 1.0))
    corner_normals = np.empty((len(triangles), 3, 3), np.float32)
    for start in range(0, len(triangles), _NORMAL_CHUNK):
        stop = min(start + _NORMAL_CHUNK, len(triangles))
        corner_points = vertex_positions[triangles[start:stop]]
        face = np.cross(corner_points[:, 1] - corner_points[:, 0], corner_points[:, 2] - corner_points[:, 0])
        face_length = np.linalg.norm(face, axis=1, keepdims=True)
        face = np.where(face_length > 0, face / np.where(face_length > 0, face_length, 1.0), [0.0, 1.0, 0.0])
        normal_index = corner_table[3 * start:3 * stop, 2]
        has_normal = (normal_index >= 0).reshape(-1, 3)
        if len(normal_table):
            looked_up = normal_table[np.maximum(normal_index, 0)].reshape(-1, 3, 3)
            has_normal &= ~(normal_length[np.maximum(normal_index, 0), 0] == 0).reshape(-1, 3)
        else:
            looked_up = np.zeros((stop - start, 3, 3))
        corner_normals[start:stop] = np.where(has_normal[..., None], looked_up, face[:, None, :])

    return Mesh(
        positions=vertex_positions, triangles=triangles, corner_uvs=corner_uvs, corner_normals=corner_normals,
        triangle_parts=triangle_parts, vertex_parts=vertex_parts, part_names=part_names,
        part_pivots=bounding_box_centres(vertex_positions, vertex_parts, len(part_names)),
        part_materials=part_materials, materials=material_list, source=os.fspath(obj_path),
        file_vertex_count=len(positions) // 3,
    )


def _number_text(value) -> str:
    """Shortest text that reads back as the same float64 (and so the same float32)."""
    return repr(float(value))


def save_obj(mesh: Mesh, path: str | os.PathLike, *, write_textures: bool = True) -> Path:
    """Write ``mesh`` as OBJ + MTL (``<stem>.mtl``) and PNG textures beside it, atomically.

    ``load_obj(save_obj(mesh, path))`` equals ``mesh`` for a mesh that keeps the conventions
    (one part per vertex, every vertex used, pivots at bounding-box centres, every part with
    triangles, materials used by some part, parts without material before the others).
    Numbers are written with ``repr``, which reads back to the same float.
    """
    from PIL import Image

    obj_path = Path(path)
    mtl_name = obj_path.stem + ".mtl"
    lines = ["# written by tweenlab raster.obj.save_obj", f"mtllib {mtl_name}"]
    lines += ["v " + " ".join(_number_text(value) for value in point) for point in np.asarray(mesh.positions)]
    uvs = np.asarray(mesh.corner_uvs, np.float32).reshape(-1, 2)
    normals = np.asarray(mesh.corner_normals, np.float32).reshape(-1, 3)
    lines += ["vt " + " ".join(_number_text(value) for value in uv) for uv in uvs]
    lines += ["vn " + " ".join(_number_text(value) for value in normal) for normal in normals]
    triangles = np.asarray(mesh.triangles)
    parts = np.asarray(mesh.triangle_parts)
    for part, name in enumerate(mesh.part_names):
        members = np.flatnonzero(parts == part)
        lines.append(f"o {name}")
        material = int(mesh.part_materials[part])
        if material >= 0:
            lines.append(f"usemtl {mesh.materials[material].name}")
        for triangle in members:
            lines.append("f " + " ".join(f"{triangles[triangle, k] + 1}/{3 * triangle + k + 1}/{3 * triangle + k + 1}"
                                         for k in range(3)))
    mtl_lines = []
    defaults = Material(name="")
    for index, material in enumerate(mesh.materials):
        mtl_lines.append(f"newmtl {material.name}")
        for keyword, values in (("Ka", material.ambient), ("Kd", material.diffuse), ("Ks", material.specular),
                                ("Ke", material.emissive)):
            # MTL colours have no alpha (the reader makes it 1): a colour left at its default is not written.
            if np.array_equal(values, getattr(defaults, {"Ka": "ambient", "Kd": "diffuse", "Ks": "specular", "Ke": "emissive"}[keyword])):
                continue
            mtl_lines.append(f"{keyword} " + " ".join(_number_text(value) for value in np.asarray(values)[:3]))
        mtl_lines += [f"Ns {_number_text(material.shininess)}", f"d {_number_text(material.transparency)}"]
        texture_file = material.texture_file
        if write_textures and material.texture is not None and not material.texture_missing:
            texture_file = texture_file or f"{obj_path.stem}_{index}.png"
            relative = Path(texture_file.replace("\\", "/"))
            with atomic_output(obj_path.parent / relative) as temporary:
                Image.fromarray(np.asarray(material.texture, np.uint8)).save(temporary)
        if texture_file:
            mtl_lines.append(f"map_Kd {texture_file}")
        if material.alphamap_file:
            mtl_lines.append(f"map_d {material.alphamap_file}")
    with atomic_output(obj_path.parent / mtl_name) as temporary:
        temporary.write_text("\n".join(mtl_lines) + "\n", encoding="utf-8")
    with atomic_output(obj_path) as temporary:
        temporary.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return obj_path
