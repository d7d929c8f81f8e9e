"""MS3D models (and the loaders' dispatch): the Psionic jeep's counts, exact round trips through MS3D and OBJ,
every optional MS3D section, and bad input that only ever raises ModelFormatError.  Textures are in
test_raster_textures.py, the OBJ reader's own cases in test_raster_obj.py."""
from __future__ import annotations

import shutil
import struct
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raster.jeep import build_jeep, default_jeep_path
from raster.loaders import MissingTextureWarning, load_model
from raster.mesh import Material, Mesh, ModelFormatError, bounding_box_centres, mesh_differences
from raster.ms3d import load_ms3d, ms3d_sections, parse_ms3d
from raster.ms3d_writer import encode_ms3d, save_ms3d
from raster.obj import load_obj, save_obj

from loader_helpers import check_mesh_invariants

# The Psionic jeep's groups and triangle counts, as its README measures them.
PSIONIC_PARTS = {"frw": 192, "rrw": 192, "flw": 192, "rlw": 192, "rsteer": 36, "lsteer": 36, "main": 1192}


@pytest.fixture(scope="module")
def jeep_bytes() -> bytes:
    return default_jeep_path().read_bytes()


# ---------------------------------------------------------------------------------------- the Psionic jeep


def test_psionic_jeep_counts_parts_and_texture(psionic_jeep_path):
    mesh = load_ms3d(psionic_jeep_path)
    # 1,190 vertices in the file; none is shared by two groups and all are used, so no split changes that.
    assert mesh.file_vertex_count == 1190
    assert mesh.vertex_count == 1190
    assert mesh.triangle_count == 2032
    assert mesh.part_names == list(PSIONIC_PARTS)
    assert [int((mesh.triangle_parts == part).sum()) for part in range(7)] == list(PSIONIC_PARTS.values())
    check_mesh_invariants(mesh)
    (material,) = mesh.materials
    assert material.name == "Material01" and material.texture_file == ".\\jeep1.jpg"
    assert not material.texture_missing and Path(material.texture_path).name == "jeep1.jpg"
    assert material.texture.shape == (512, 512, 3) and material.texture.dtype == np.uint8
    # Pivots are bounding-box centres of each part's vertices.
    assert np.array_equal(mesh.part_pivots, bounding_box_centres(mesh.positions, mesh.vertex_parts, 7))


def test_psionic_jeep_texture_coordinates_are_flipped_to_v_up(psionic_jeep_path):
    # MS3D's t runs downwards and the tyres sit at the bottom of the image (t 0.71..1.0): v = 1 - t
    # puts them at v 0..0.29, with float32 slack of 1e-6 and the file's own overshoot of 0.0013.
    mesh = load_ms3d(psionic_jeep_path)
    wheels = np.isin(mesh.triangle_parts, [mesh.part_index(name) for name in ("frw", "rrw", "flw", "rlw")])
    v_wheels = mesh.corner_uvs[wheels][:, :, 1]
    assert v_wheels.min() > -0.002 and v_wheels.max() < 0.29 + 1e-6


def test_psionic_jeep_round_trips_through_ms3d_and_obj(psionic_jeep_path, tmp_path):
    mesh = load_ms3d(psionic_jeep_path)
    # The texture is JPEG (lossy to re-encode): put a copy beside the written files instead.
    shutil.copy(psionic_jeep_path.with_name("jeep1.jpg"), tmp_path / "jeep1.jpg")
    again = load_ms3d(save_ms3d(mesh, tmp_path / "copy.ms3d", write_textures=False))
    assert mesh_differences(mesh, again) == []
    from_obj = load_obj(save_obj(mesh, tmp_path / "copy.obj", write_textures=False))
    # OBJ/MTL has no material mode byte; everything else survives.
    assert mesh_differences(mesh, from_obj) == ["materials[0].mode: 1 vs 0"]


# ---------------------------------------------------------------------------------------- round trips


def random_meshes():
    """Small meshes that keep the conventions; uvs as an MS3D file can hold them (v = 1 - t of a float32 t)."""

    @st.composite
    def build(draw):
        part_count = draw(st.integers(1, 4))
        triangle_count = draw(st.integers(1, 12))
        float32 = st.floats(-1e4, 1e4, width=32, allow_nan=False)
        triangle_parts = np.array(draw(st.lists(st.integers(0, part_count - 1), min_size=triangle_count,
                                                max_size=triangle_count)), np.int32)
        # Each triangle gets its own three vertices, so each vertex has one part and is used.
        positions = np.array(draw(st.lists(float32, min_size=9 * triangle_count, max_size=9 * triangle_count)),
                             np.float64).reshape(-1, 3)
        triangles = np.arange(3 * triangle_count, dtype=np.int32).reshape(-1, 3)
        unit = st.floats(0.0, 1.0, width=32)
        u = np.array(draw(st.lists(unit, min_size=3 * triangle_count, max_size=3 * triangle_count)), np.float32)
        t = np.array(draw(st.lists(unit, min_size=3 * triangle_count, max_size=3 * triangle_count)), np.float32)
        v = (1.0 - t.astype(np.float64)).astype(np.float32)
        directions = np.array(draw(st.lists(st.floats(-1, 1), min_size=9 * triangle_count,
                                            max_size=9 * triangle_count)), np.float64).reshape(-1, 3) + [0, 0, 1e-3]
        normals = (directions / np.linalg.norm(directions, axis=1, keepdims=True)).astype(np.float32)
        vertex_parts = np.repeat(triangle_parts, 3).astype(np.int32)
        pivots = bounding_box_centres(positions, vertex_parts, part_count)
        if draw(st.booleans()):
            pivots[0] = draw(st.tuples(float32, float32, float32))  # a pivot the file must say
        names = [f"part{index}" + draw(st.sampled_from(["", " x", "_é"])) for index in range(part_count)]
        material_count = draw(st.integers(0, 2))
        materials = [Material(name=f"m{index}", diffuse=np.array([0.5, 0.25, 1.0, 1.0], np.float32), shininess=8.0)
                     for index in range(material_count)]
        part_materials = np.array([draw(st.integers(-1, material_count - 1)) for _ in range(part_count)], np.int32)
        return Mesh(positions=positions, triangles=triangles,
                    corner_uvs=np.stack([u, v], axis=1).reshape(-1, 3, 2), corner_normals=normals.reshape(-1, 3, 3),
                    triangle_parts=triangle_parts, vertex_parts=vertex_parts, part_names=names, part_pivots=pivots,
                    part_materials=part_materials, materials=materials)

    return build()


@settings(max_examples=40, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mesh=random_meshes())
def test_ms3d_round_trip_is_exact(mesh, tmp_path):
    again = load_ms3d(save_ms3d(mesh, tmp_path / "random.ms3d"))
    assert mesh_differences(mesh, again) == []


@settings(max_examples=25, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mesh=random_meshes())
def test_obj_round_trip_is_exact_with_bounding_box_pivots(mesh, tmp_path):
    mesh.part_pivots = bounding_box_centres(mesh.positions, mesh.vertex_parts, len(mesh.part_names))
    # OBJ lists only parts with faces, and a part's usemtl carries on until the next one: keep parts
    # that have triangles, those without material first.
    used = [part for part in range(len(mesh.part_names)) if (mesh.triangle_parts == part).any()]
    used.sort(key=lambda part: mesh.part_materials[part] >= 0)
    mesh = remap_parts(mesh, used)
    again = load_obj(save_obj(mesh, tmp_path / "random.obj"))
    assert mesh_differences(mesh, again) == []


def remap_parts(mesh: Mesh, order: list[int]) -> Mesh:
    """The mesh with its parts reordered (and unlisted parts dropped), triangles grouped by part, materials in use order."""
    new_index = {old: new for new, old in enumerate(order)}
    triangle_order = np.concatenate([np.flatnonzero(mesh.triangle_parts == old) for old in order])
    triangles = mesh.triangles[triangle_order]
    vertex_order = triangles.ravel()  # each vertex is used by one corner in random_meshes
    material_order = list(dict.fromkeys(int(mesh.part_materials[old]) for old in order if mesh.part_materials[old] >= 0))
    parts = np.array([new_index[int(part)] for part in mesh.triangle_parts[triangle_order]], np.int32)
    positions = mesh.positions[vertex_order]
    vertex_parts = np.repeat(parts, 3)
    return Mesh(positions=positions, triangles=np.arange(len(vertex_order), dtype=np.int32).reshape(-1, 3),
                corner_uvs=mesh.corner_uvs[triangle_order], corner_normals=mesh.corner_normals[triangle_order],
                triangle_parts=parts, vertex_parts=vertex_parts, part_names=[mesh.part_names[old] for old in order],
                part_pivots=bounding_box_centres(positions, vertex_parts, len(order)),
                part_materials=np.array([material_order.index(int(mesh.part_materials[old]))
                                         if mesh.part_materials[old] >= 0 else -1 for old in order], np.int32),
                materials=[mesh.materials[index] for index in material_order])


def test_generated_jeep_round_trips_through_ms3d_and_obj_with_its_texture(tmp_path):
    mesh = build_jeep()
    assert mesh_differences(mesh, load_ms3d(save_ms3d(mesh, tmp_path / "jeep.ms3d"))) == []
    assert mesh_differences(mesh, load_obj(save_obj(mesh, tmp_path / "obj" / "jeep.obj"))) == []
    assert (tmp_path / "jeep.png").is_file() and (tmp_path / "obj" / "jeep.mtl").is_file()


def test_version_3_reads_like_version_4(jeep_bytes):
    version_3 = jeep_bytes[:10] + struct.pack("<i", 3) + jeep_bytes[14:]
    assert mesh_differences(parse_ms3d(jeep_bytes), parse_ms3d(version_3)) == []


# ---------------------------------------------------------------------------------------- optional sections


def with_sections(data: bytes, joints=(), vertex_extra_version=None, comments=None, joint_extras=False,
                  model_extra_version=None) -> bytes:
    """The file cut after its materials, then keyframer, ``joints`` (rotation, position key counts) and the tail given."""
    sections = ms3d_sections(data)
    vertex_count = struct.unpack_from("<H", data, sections["vertices"])[0]
    out = [data[:sections["keyframer"]], struct.pack("<ffiH", 30.0, 0.0, 10, len(joints))]
    for index, (rotation_keys, position_keys) in enumerate(joints):
        out += [b"\0", f"joint{index}".encode().ljust(32, b"\0"), b"".ljust(32, b"\0"), struct.pack("<6f", *range(6)),
                struct.pack("<HH", rotation_keys, position_keys), b"\x11" * 16 * (rotation_keys + position_keys)]
    if comments is not None:
        out.append(struct.pack("<i", 1))
        for kind in ("group", "material", "joint", "model"):
            entries = comments.get(kind, [])
            out.append(struct.pack("<i", len(entries)))
            for index, text in entries:
                out += [struct.pack("<ii", index, len(text)), text.encode("latin-1")]
    if vertex_extra_version is not None:
        size = {1: 6, 2: 10, 3: 14}[vertex_extra_version]
        out += [struct.pack("<i", vertex_extra_version), b"\xff" * size * vertex_count]
    if joint_extras:
        out += [struct.pack("<i", 1), b"\0" * 12 * len(joints)]
    if model_extra_version is not None:
        out += [struct.pack("<i", model_extra_version), struct.pack("<fif", 1.0, 0, 0.5)]
    return b"".join(out)


@pytest.mark.parametrize("vertex_extra_version", [1, 2, 3])
def test_optional_sections_are_read_by_their_declared_sizes(jeep_bytes, vertex_extra_version):
    reference = parse_ms3d(jeep_bytes)
    full = with_sections(jeep_bytes, joints=[(2, 3), (0, 1)], vertex_extra_version=vertex_extra_version,
                         comments={"group": [(0, "a wheel"), (3, "")], "material": [(0, "olive")], "model": [(0, "MC")]},
                         joint_extras=True, model_extra_version=2)
    assert mesh_differences(reference, parse_ms3d(full)) == []
    # Each optional section may be where the file ends.
    sections = ms3d_sections(full)
    for name in ("comments", "vertex_extras", "joint_extras", "model_extras"):
        assert mesh_differences(reference, parse_ms3d(full[:sections[name]])) == [], name
    # Ending right after the materials (no keyframer, no joints) is accepted too.
    assert mesh_differences(reference, parse_ms3d(full[:sections["keyframer"]])) == []


def test_group_comment_pivot_overrides_the_bounding_box_centre(jeep_bytes):
    data = with_sections(jeep_bytes, comments={"group": [(6, "pivot=1.5,-2,3e-1")]})
    mesh = parse_ms3d(data)
    assert np.array_equal(mesh.part_pivots[6], [1.5, -2.0, 0.3])
    assert np.array_equal(mesh.part_pivots[:6], parse_ms3d(jeep_bytes).part_pivots[:6])


def test_vertices_shared_by_two_groups_are_split_and_unused_ones_dropped():
    # Two triangles sharing an edge, in two groups, plus a vertex no triangle uses.
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [5, 5, 5]], np.float64)
    mesh = Mesh(positions=positions, triangles=np.array([[0, 1, 2], [1, 3, 2]], np.int32),
                corner_uvs=np.zeros((2, 3, 2), np.float32),
                corner_normals=np.tile(np.array([0, 0, 1], np.float32), (2, 3, 1)),
                triangle_parts=np.array([0, 1], np.int32), vertex_parts=np.array([0, 0, 0, 1, 0], np.int32),
                part_names=["left", "right"], part_pivots=np.zeros((2, 3)), part_materials=np.array([-1, -1], np.int32),
                materials=[])
    loaded = parse_ms3d(encode_ms3d(mesh))
    assert loaded.file_vertex_count == 5
    assert loaded.vertex_count == 6  # vertices 1 and 2 twice (once per part), vertex 4 dropped
    check_mesh_invariants(loaded)
    assert np.array_equal(loaded.positions[loaded.triangles], positions[mesh.triangles])


# ---------------------------------------------------------------------------------------- bad MS3D input


def patched(data: bytes, offset: int, fmt: str, value) -> bytes:
    return data[:offset] + struct.pack(fmt, value) + data[offset + struct.calcsize(fmt):]


def bad_cases(data: bytes):
    sections = ms3d_sections(data)
    vertex_count = struct.unpack_from("<H", data, sections["vertices"])[0]
    first_triangle = sections["triangles"] + 2
    first_group_material = sections["groups"] + 2 + 1 + 32 + 2 + 2 * struct.unpack_from("<H", data, sections["groups"] + 35)[0]
    return {
        "magic": (b"MS3D000001" + data[10:], "byte 0", "MS3D000000"),
        "version": (patched(data, 10, "<i", 5), "byte 10", "version 3 or 4"),
        "vertex count past the end": (patched(data, 14, "<H", 65535), "byte 14", "vertices"),
        # The error points at the count that promised more than the file holds.
        "triangle count past the end": (data[:sections["triangles"] + 2 + 70 * 3], f"byte {sections['triangles']}",
                                         "1104 triangles"),
        "vertex index out of range": (patched(data, first_triangle + 2, "<H", vertex_count), f"byte {first_triangle + 2}",
                                      f"below {vertex_count}"),
        "NaN coordinate": (patched(data, 16 + 15 * 7 + 1 + 4, "<f", float("nan")), f"byte {16 + 15 * 7 + 1}",
                           "finite vertex coordinates"),
        "infinite normal": (patched(data, first_triangle + 8, "<f", float("inf")), f"byte {first_triangle + 8}", "finite normals"),
        "group triangle index": (patched(data, sections["groups"] + 2 + 35, "<H", 65000), f"byte {sections['groups'] + 37}",
                                 "triangle indices below"),
        "material index": (patched(data, first_group_material, "<b", 9), f"byte {first_group_material}", "material index in -1..0"),
        # The first material's diffuse colour: after the count (2 bytes), the name (32) and ambient (16).
        "NaN diffuse": (patched(data, sections["materials"] + 2 + 48, "<f", float("nan")),
                        f"byte {sections['materials'] + 2 + 48}", "finite diffuse"),
        "comment sub-version": (patched(data, sections["comments"], "<i", 7), f"byte {sections['comments']}", "sub-version 1"),
        "comment count": (patched(data, sections["comments"] + 4, "<i", 2 ** 30), f"byte {sections['comments'] + 4}",
                          "group comments"),
        "negative comment count": (patched(data, sections["comments"] + 4, "<i", -1), f"byte {sections['comments'] + 4}", "0.."),
        "vertex extra sub-version": (patched(data, sections["vertex_extras"], "<i", 9), f"byte {sections['vertex_extras']}",
                                     "1, 2 or 3"),
        "triangle in two groups": (patched(data, sections["groups"] + 2 + 35 + 2, "<H", 0),
                                   f"byte {sections['groups'] + 39}", "listed twice"),
        "trailing bytes": (data + b"\0\0\0", f"byte {len(data)}", "end of the file"),
        "cut inside the keyframer": (data[:sections["keyframer"] + 5], f"byte {sections['keyframer']}", "keyframer"),
        "empty file": (b"", "byte 0", "MS3D000000"),
    }


@pytest.mark.parametrize("case", list(bad_cases(default_jeep_path().read_bytes())))
def test_malformed_ms3d_names_file_offset_and_expectation(case, jeep_bytes, tmp_path):
    data, offset_text, expected_text = bad_cases(jeep_bytes)[case]
    path = tmp_path / "broken.ms3d"
    path.write_bytes(data)
    with pytest.raises(ModelFormatError) as caught:
        load_ms3d(path)
    message = str(caught.value)
    assert str(path) in message and f"{offset_text}:" in message and expected_text in message, message


def test_missing_model_file_is_a_model_format_error(tmp_path):
    with pytest.raises(ModelFormatError, match="cannot read"):
        load_ms3d(tmp_path / "nowhere.ms3d")


def mutation_strategy(data: bytes):
    """Byte edits biased towards the count fields and section starts, where a wrong byte matters most."""
    sections = ms3d_sections(data)
    hot = sorted({offset + delta for offset in sections.values() for delta in range(4) if offset + delta < len(data)})
    offsets = st.one_of(st.sampled_from(hot), st.integers(0, len(data) - 1))
    return st.lists(st.tuples(offsets, st.integers(0, 255)), min_size=1, max_size=6)


def load_or_reject(data: bytes, model_path=None) -> None:
    try:
        mesh = parse_ms3d(data, "mutated.ms3d", model_path)
    except ModelFormatError as error:
        assert "mutated.ms3d: byte " in str(error)
        return
    check_mesh_invariants(mesh)


_JEEP_BYTES = default_jeep_path().read_bytes()


@settings(max_examples=150)
@given(edits=mutation_strategy(_JEEP_BYTES))
def test_mutated_generated_jeep_loads_or_raises_model_format_error(edits):
    data = bytearray(_JEEP_BYTES)
    for offset, value in edits:
        data[offset] = value
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MissingTextureWarning)
        load_or_reject(bytes(data), default_jeep_path())


@settings(max_examples=60)
@given(length=st.integers(0, len(_JEEP_BYTES) - 1))
def test_truncated_generated_jeep_loads_or_raises_model_format_error(length):
    load_or_reject(_JEEP_BYTES[:length])


@settings(max_examples=100, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_mutated_and_truncated_psionic_jeep_load_or_raise_model_format_error(psionic_jeep_path, data):
    original = psionic_jeep_path.read_bytes()
    mutated = bytearray(original)
    for offset, value in data.draw(mutation_strategy(original)):
        mutated[offset] = value
    cut = data.draw(st.integers(0, len(original)))
    load_or_reject(bytes(mutated[:cut]))


def test_load_model_dispatches_by_suffix_in_any_case(tmp_path):
    mesh = build_jeep()
    save_ms3d(mesh, tmp_path / "JEEP.MS3D")
    save_obj(mesh, tmp_path / "Jeep.Obj")
    assert mesh_differences(mesh, load_model(tmp_path / "JEEP.MS3D")) == []
    assert mesh_differences(mesh, load_model(tmp_path / "Jeep.Obj")) == []
    with pytest.raises(ModelFormatError, match="unknown model suffix '.3ds'"):
        load_model(tmp_path / "jeep.3ds")


def test_writer_refuses_what_ms3d_cannot_hold(tmp_path):
    mesh = build_jeep()
    mesh.part_names[0] = "x" * 32
    with pytest.raises(ValueError, match="at most 31 bytes"):
        save_ms3d(mesh, tmp_path / "long.ms3d")
    mesh = build_jeep()
    mesh.positions[0, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        save_ms3d(mesh, tmp_path / "nan.ms3d")
    assert not (tmp_path / "nan.ms3d").exists()


def reference_records(data: bytes):
    """The slow, obvious reading of an MS3D file's vertices and triangles: struct.unpack_from field by field."""
    offset = 14
    (vertex_count,) = struct.unpack_from("<H", data, offset)
    offset += 2
    positions = []
    for _ in range(vertex_count):
        positions.append(struct.unpack_from("<3f", data, offset + 1))  # skip the flags byte
        offset += 1 + 12 + 1 + 1
    (triangle_count,) = struct.unpack_from("<H", data, offset)
    offset += 2
    triangles, normals, s, t = [], [], [], []
    for _ in range(triangle_count):
        triangles.append(struct.unpack_from("<3H", data, offset + 2))
        normals.append(np.array(struct.unpack_from("<9f", data, offset + 8)).reshape(3, 3))
        s.append(struct.unpack_from("<3f", data, offset + 44))
        t.append(struct.unpack_from("<3f", data, offset + 56))
        offset += 2 + 6 + 36 + 12 + 12 + 1 + 1
    return np.array(positions), np.array(triangles), np.array(normals), np.array(s), np.array(t)


@pytest.mark.parametrize("which", ["generated", "psionic"])
def test_numpy_record_reading_agrees_with_a_field_by_field_reference(which, request):
    path = default_jeep_path() if which == "generated" else request.getfixturevalue("psionic_jeep_path")
    data = path.read_bytes()
    positions, triangles, normals, s, t = reference_records(data)
    mesh = parse_ms3d(data)
    # Neither file shares a vertex between groups or leaves one unused, so indices are the file's.
    assert np.array_equal(mesh.positions, positions) and np.array_equal(mesh.triangles, triangles)
    assert np.array_equal(mesh.corner_normals, normals.astype(np.float32))
    assert np.array_equal(mesh.corner_uvs[:, :, 0], s.astype(np.float32))
    # v = 1 - t, rounded once to float32.
    assert np.array_equal(mesh.corner_uvs[:, :, 1], (1.0 - t).astype(np.float32))
