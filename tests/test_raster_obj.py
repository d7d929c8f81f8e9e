"""The OBJ loader: polygons, negative indices, parts and materials; malformed lines named by file and line;
missing material libraries warn; mutated files load or raise ModelFormatError."""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

from raster.mesh import ModelFormatError
from raster.obj import load_obj

from loader_helpers import check_mesh_invariants


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_obj_polygons_negative_indices_parts_and_materials(tmp_path):
    (tmp_path / "Tex").mkdir()
    Image.fromarray(np.full((2, 2, 3), 77, np.uint8)).save(tmp_path / "Tex" / "Wood.PNG")
    write(tmp_path / "parts.mtl", """
newmtl wood
Kd 0.5 0.4 0.3
Ns 10
d 0.75
map_Kd -s 1 1 1 -o 0 0 .\\tex\\wood.png
newmtl red
Kd 1 0 0
""")
    model = write(tmp_path / "parts.obj", """# a quad, a pentagon and a triangle
mtllib parts.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
o plate
usemtl wood
f 1/1/1 2/2/1 3/3/1 4/4/1
v 0 0 1
v 1 0 1
v 1.5 0.5 1
v 1 1 1
v 0 1 1
g roof
f -5//1 -4//1 -3//1 -2//1 -1//1
usemtl red
f 5 6 \\
  7
""")
    mesh = load_obj(model)
    check_mesh_invariants(mesh)
    assert mesh.triangle_count == 2 + 3 + 1  # quad -> 2, pentagon -> 3, triangle -> 1
    assert mesh.part_names == ["plate", "roof", "roof:red"]
    assert [int((mesh.triangle_parts == part).sum()) for part in range(3)] == [2, 3, 1]
    assert [mesh.materials[index].name for index in mesh.part_materials] == ["wood", "wood", "red"]
    wood = mesh.materials[mesh.part_materials[0]]
    assert np.allclose(wood.diffuse, [0.5, 0.4, 0.3, 0.75]) and wood.shininess == 10.0 and wood.transparency == 0.75
    assert wood.texture_file == ".\\tex\\wood.png" and not wood.texture_missing
    assert np.array_equal(wood.texture, np.full((2, 2, 3), 77, np.uint8))
    # OBJ's vt is already v-up: taken as it is.
    assert np.array_equal(mesh.corner_uvs[0], [[0, 0], [1, 0], [1, 1]])
    # Corners without vn get the face normal (the triangle 5 6 7 lies in the plane z = 1, CCW from +z).
    assert np.allclose(mesh.corner_normals[-1], [[0, 0, 1]] * 3)
    # Vertices 5, 6, 7 are used by "roof" and "roof:red": each is split in two.
    assert mesh.file_vertex_count == 9 and mesh.vertex_count == 12


@pytest.mark.parametrize("line, expected", [
    ("f 1 2 0", "index in 1..3"),
    ("f 1 2 4", "index in 1..3"),
    ("f 1 2 -4", "index in 1..3"),
    ("f 1/9 2 3", "texture coordinate index"),
    ("f 1 2", "at least 3 corners"),
    ("f 1 2 x", "integer vertex index"),
    ("f 1/1/1/1 2 3", "v/vt/vn"),
    ("v 1 nan 0", "finite numbers"),
    ("v 1 2", "3 to 7 numbers"),
    ("vn 1 2 three", "numbers after 'vn'"),
])
def test_malformed_obj_names_file_line_and_expectation(tmp_path, line, expected):
    model = write(tmp_path / "bad.obj", f"v 0 0 0\nv 1 0 0\nv 0 1 0\n{line}\n")
    with pytest.raises(ModelFormatError) as caught:
        load_obj(model)
    message = str(caught.value)
    assert str(model) in message and "line 4:" in message and expected in message, message


def test_obj_missing_material_library_and_material_warn(tmp_path):
    model = write(tmp_path / "m.obj", "mtllib none.mtl\nusemtl ghost\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.warns(UserWarning) as record:
        mesh = load_obj(model)
    assert any("none.mtl" in str(item.message) for item in record)
    assert [material.name for material in mesh.materials] == ["ghost"] and mesh.part_names == ["default"]


_CUBE_OBJ = """mtllib cube.mtl
o cube
usemtl paint
v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
vt 0 0
vt 1 0
vt 1 1
vn 0 0 -1
f 1/1/1 4/2/1 3/3/1 2/1/1
f 5/1 6/2 7/3 8/1
f 1//1 2//1 6//1 5//1
f -5 -6 -2 -1
f -8 -4 -1 -5
f -7 -6 -2 -3
"""


@settings(max_examples=60, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits=st.lists(st.tuples(st.integers(0, len(_CUBE_OBJ) - 1),
                                st.sampled_from(list("0123456789-/ .\nfvtn#e\\x"))), min_size=1, max_size=4),
       cut=st.integers(0, len(_CUBE_OBJ)))
def test_mutated_obj_loads_or_raises_model_format_error(tmp_path, edits, cut):
    text = list(_CUBE_OBJ)
    for offset, character in edits:
        text[offset] = character
    model = write(tmp_path / "cube.obj", "".join(text)[:cut])
    write(tmp_path / "cube.mtl", "newmtl paint\nKd 1 1 1\n")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            mesh = load_obj(model)
    except ModelFormatError as error:
        assert str(model) in str(error) and "line " in str(error)
        return
    check_mesh_invariants(mesh)
