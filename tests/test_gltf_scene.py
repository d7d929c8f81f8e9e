"""glTF scenes into our Mesh: nodes and hierarchy, primitive modes, materials and images, parts and
pivots, cameras, bad files; trimesh's flattened scene as an independent reader of the same files."""
from __future__ import annotations

import base64
import io
import json
import math
import warnings

import numpy as np
import pytest
from PIL import Image

from gltf_raw import RawGltf, quad_strip
from raster.gltf_scene import load_gltf_scene, scene_camera
from raster.loaders import load_model
from raster.mesh import ModelFormatError


def _png(colour, size=(4, 2)) -> bytes:
    stream = io.BytesIO()
    Image.new("RGB", size, colour).save(stream, format="PNG")
    return stream.getvalue()


def _quiet_load(path, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_gltf_scene(path, **kwargs)


def test_node_trs_matrix_and_children_compose_parent_first(tmp_path):
    raw = RawGltf()
    child = quad_strip(raw, "child", translation=(0.0, 0.0, 1.0))
    raw.json["nodes"][child]["scale"] = [2.0, 2.0, 2.0]
    # Parent: a quarter turn about z (x -> y), given as a column-major matrix, then moved by (10, 0, 0).
    turn = [0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1, 0, 10, 0, 0, 1]
    parent = raw.add("nodes", {"name": "parent", "matrix": turn, "children": [child]})
    raw.add("scenes", {"nodes": [parent]})
    raw.json["scene"] = 0
    scene = load_gltf_scene(raw.write_glb(tmp_path / "h.glb"))
    mesh = scene.mesh
    local = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    in_parent = local * 2.0 + [0, 0, 1]
    expected = np.column_stack([-in_parent[:, 1], in_parent[:, 0], in_parent[:, 2]]) + [10, 0, 0]
    np.testing.assert_allclose(mesh.positions, expected, atol=1e-12)
    assert mesh.part_names == ["child"]
    np.testing.assert_allclose(mesh.part_pivots[0], [10, 0, 1])  # the child's origin in the scene


def test_default_scene_is_the_one_drawn(tmp_path):
    raw = RawGltf()
    first = quad_strip(raw, "first")
    second = quad_strip(raw, "second")
    raw.add("scenes", {"nodes": [first]})
    raw.add("scenes", {"nodes": [second]})
    raw.json["scene"] = 1
    assert load_gltf_scene(raw.write_gltf(tmp_path / "s.gltf")).mesh.part_names == ["second"]
    del raw.json["scene"]
    assert load_gltf_scene(raw.write_gltf(tmp_path / "s.gltf")).mesh.part_names == ["first"]


@pytest.mark.parametrize("mode, expected", [
    (4, [[0, 1, 2], [3, 4, 5]]),
    (5, [[0, 1, 2], [1, 3, 2], [2, 3, 4], [3, 5, 4]]),  # strip: v_i, v_{i+1+i%2}, v_{i+2-i%2}
    (6, [[1, 2, 0], [2, 3, 0], [3, 4, 0], [4, 5, 0]]),  # fan: v_{i+1}, v_{i+2}, v_0
])
def test_triangle_modes(tmp_path, mode, expected):
    raw = RawGltf()
    angles = np.linspace(0, math.pi, 6)
    positions = np.column_stack([np.cos(angles), np.sin(angles), angles]).astype(np.float32)
    position = raw.accessor(positions, 5126, "VEC3")
    mesh = raw.add("meshes", {"primitives": [{"attributes": {"POSITION": position}, "mode": mode}]})
    raw.add("nodes", {"mesh": mesh})
    loaded = load_gltf_scene(raw.write_glb(tmp_path / "m.glb")).mesh
    np.testing.assert_array_equal(loaded.triangles, expected)


def test_points_and_lines_are_skipped_with_a_warning_naming_them(tmp_path):
    raw = RawGltf()
    quad_strip(raw)
    position = raw.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
    raw.json["meshes"][0]["primitives"].append({"attributes": {"POSITION": position}, "mode": 1})
    with pytest.warns(UserWarning, match=r"meshes\[0\].primitives\[1\]: mode 1 \(LINES\)"):
        mesh = load_gltf_scene(raw.write_glb(tmp_path / "l.glb")).mesh
    assert mesh.triangle_count == 2


def test_materials_images_from_buffer_view_data_uri_and_file_with_texcoord_set(tmp_path):
    raw = RawGltf()
    red, green, blue = _png((255, 0, 0)), _png((0, 255, 0)), _png((0, 0, 255))
    (tmp_path / "blue.png").write_bytes(blue)
    raw.add("images", {"bufferView": raw.view(red), "mimeType": "image/png"})
    raw.add("images", {"uri": "data:image/png;base64," + base64.b64encode(green).decode()})
    raw.add("images", {"uri": "blue.png"})
    raw.add("samplers", {"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071})
    for image in range(3):
        raw.add("textures", {"source": image, "sampler": 0})
    raw.add("materials", {"name": "plain", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1.0, 1.0]}})
    for texture in range(3):
        raw.add("materials", {"name": f"t{texture}", "pbrMetallicRoughness": {
            "baseColorTexture": {"index": texture, "texCoord": 1 if texture == 2 else 0}}})
    for material in range(4):
        quad_strip(raw, f"q{material}", translation=(2.0 * material, 0, 0), material=material, uv_sets=2)
    scene = load_gltf_scene(raw.write_gltf(tmp_path / "mat.gltf"))
    mesh = scene.mesh
    assert [m.name for m in mesh.materials] == ["plain", "t0", "t1", "t2"]
    np.testing.assert_allclose(mesh.materials[0].diffuse, [0.5, 0.25, 1.0, 1.0])
    assert mesh.materials[0].texture is None
    for material, colour in zip(mesh.materials[1:], [(255, 0, 0), (0, 255, 0), (0, 0, 255)]):
        assert not material.texture_missing
        assert material.texture.shape == (2, 4, 3)
        assert (material.texture == colour).all()
    assert mesh.materials[3].texture_file == "blue.png"
    np.testing.assert_array_equal(mesh.part_materials, [0, 1, 2, 3])
    # UV set 0 is (0,1),(1,1),(1,0),(0,0); set 1 is twice that; our v = 1 - v_gltf.
    first_corner_uv = mesh.corner_uvs[mesh.triangle_parts == 1][0, 1]
    np.testing.assert_allclose(first_corner_uv, [1.0, 0.0])
    np.testing.assert_allclose(mesh.corner_uvs[mesh.triangle_parts == 3][0, 1], [2.0, -1.0])
    assert scene.sampler_modes == ("nearest", "clamp")


def test_a_missing_image_is_a_checker_with_a_warning(tmp_path):
    raw = RawGltf()
    raw.add("images", {"uri": "nowhere.png"})
    raw.add("textures", {"source": 0})
    raw.add("materials", {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}})
    quad_strip(raw, material=0)
    with pytest.warns(UserWarning, match="nowhere.png"):
        mesh = load_gltf_scene(raw.write_glb(tmp_path / "miss.glb")).mesh
    assert mesh.materials[0].texture_missing


def test_parts_are_named_after_nodes_with_pivots_at_their_origins(tmp_path):
    raw = RawGltf()
    quad_strip(raw, "wheel", translation=(1.0, 2.0, 3.0))
    quad_strip(raw, "wheel", translation=(4.0, 0.0, 0.0))
    quad_strip(raw, "", translation=(0.0, 0.0, 0.0))
    mesh = load_gltf_scene(raw.write_glb(tmp_path / "p.glb")).mesh
    assert mesh.part_names == ["wheel#0", "wheel#1", "node2"]
    np.testing.assert_allclose(mesh.part_pivots, [[1, 2, 3], [4, 0, 0], [0, 0, 0]])
    assert np.bincount(mesh.vertex_parts).tolist() == [4, 4, 4]


def test_cameras_become_our_camera_looking_down_minus_z(tmp_path):
    raw = RawGltf()
    quad_strip(raw)
    raw.add("cameras", {"name": "front", "type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1, "zfar": 50}})
    raw.add("cameras", {"type": "orthographic", "orthographic": {"xmag": 2, "ymag": 1.5, "znear": 0.1, "zfar": 9}})
    raw.add("nodes", {"name": "cam", "camera": 0, "translation": [0.5, 0.5, 4]})
    # Second camera turned a quarter about y: it looks down -x from (5, 0.5, 0).
    raw.add("nodes", {"name": "side", "camera": 1, "translation": [5, 0.5, 0],
                      "rotation": [0, math.sin(math.pi / 4), 0, math.cos(math.pi / 4)]})
    scene = load_gltf_scene(raw.write_glb(tmp_path / "c.glb"))
    front = scene_camera(scene, "front", points_world=scene.mesh.positions)
    assert front.eye == pytest.approx((0.5, 0.5, 4))
    direction = np.subtract(front.target, front.eye)
    np.testing.assert_allclose(direction / np.linalg.norm(direction), [0, 0, -1], atol=1e-12)
    assert front.fov_y_deg == pytest.approx(math.degrees(0.5))
    side = scene_camera(scene, "1", points_world=scene.mesh.positions)
    direction = np.subtract(side.target, side.eye)
    np.testing.assert_allclose(direction / np.linalg.norm(direction), [-1, 0, 0], atol=1e-12)
    assert side.projection == "orthographic" and side.ortho_height == pytest.approx(3.0)
    assert scene_camera(scene, "side").eye == side.eye
    with pytest.raises(ModelFormatError, match="cameras are front, side"):
        scene_camera(scene, "nope")


@pytest.mark.parametrize("camera, where", [
    ({"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0}}, r"cameras\[0\]\.perspective\.znear"),
    ({"type": "perspective", "perspective": {"yfov": 3.5, "znear": 0.1}}, r"cameras\[0\]\.perspective\.yfov"),
    ({"type": "perspective", "perspective": {"yfov": 0.5, "znear": 2, "zfar": 1}}, r"cameras\[0\]\.perspective\.zfar"),
    ({"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1, "aspectRatio": -1}},
     r"cameras\[0\]\.perspective\.aspectRatio"),
    ({"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 0, "znear": 0, "zfar": 1}},
     r"cameras\[0\]\.orthographic\.ymag"),
    ({"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 3, "zfar": 1}},
     r"cameras\[0\]\.orthographic\.znear"),
    ({"type": "fisheye"}, r"cameras\[0\]\.type"),
])
def test_a_bad_camera_field_is_named(tmp_path, camera, where):
    raw = RawGltf()
    quad_strip(raw)
    raw.add("cameras", camera)
    raw.add("nodes", {"name": "cam", "camera": 0})
    with pytest.raises(ModelFormatError, match=where):
        _quiet_load(raw.write_glb(tmp_path / "c.glb"))


@pytest.mark.parametrize("change, where", [
    (lambda d: d["nodes"][0].update(children=[1]) or d["nodes"][1].update(children=[0]), "cycle"),
    (lambda d: d["nodes"][0].update(children=[0]), "nodes[0].children"),
    (lambda d: d["nodes"][0].update(children=[7]), "nodes[0].children[0]"),
    (lambda d: d["nodes"][0].update(mesh=5), "nodes[0].mesh"),
    (lambda d: d["nodes"][0].update(translation=[1, 2]), "nodes[0].translation"),
    (lambda d: d["nodes"][0].update(name=3), "nodes[0].name"),
    (lambda d: d["meshes"][0]["primitives"][0].update(indices=1), "accessors[1]"),  # the uv accessor as indices
    (lambda d: d.update(nodes={"a": 1}), "nodes"),
    (lambda d: d["meshes"][0]["primitives"][0]["attributes"].update(POSITION=9), "attributes.POSITION"),
])
def test_bad_scenes_raise_naming_the_json_path(tmp_path, change, where):
    raw = RawGltf()
    quad_strip(raw, "a")
    quad_strip(raw, "b")
    path = raw.write_gltf(tmp_path / "bad.gltf")
    document = json.loads(path.read_text())
    change(document)
    path.write_text(json.dumps(document))
    with pytest.raises(ModelFormatError) as caught:
        _quiet_load(path)
    assert where in str(caught.value) and str(path) in str(caught.value)


def test_non_finite_positions_are_refused(tmp_path):
    raw = RawGltf()
    raw.accessor(np.array([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]], np.float32), 5126, "VEC3")
    raw.add("meshes", {"primitives": [{"attributes": {"POSITION": 0}}]})
    raw.add("nodes", {"mesh": 0})
    with pytest.raises(ModelFormatError, match=r"accessors\[0\].*non-finite"):
        load_model(raw.write_glb(tmp_path / "nan.glb"))


def _corner_table(positions, triangles, uvs_per_corner) -> np.ndarray:
    """Every triangle as its three (x, y, z, u, v) corners, rotated to start at its smallest corner, rows sorted:
    a description of the surface that does not depend on vertex or triangle order."""
    corners = np.concatenate([positions[triangles], uvs_per_corner], axis=2).round(5)
    rows = []
    for triangle in corners:
        start = min(range(3), key=lambda i: tuple(triangle[i]))
        rows.append(np.roll(triangle, -start, axis=0).ravel())
    rows = np.array(rows)
    return rows[np.lexsort(rows.T[::-1])]


def test_trimesh_reads_the_same_static_files(tmp_path, psionic_jeep_path):
    trimesh = pytest.importorskip("trimesh")
    from raster.gltf_writer import save_gltf

    raw = RawGltf()
    raw.add("images", {"bufferView": raw.view(_png((9, 99, 199))), "mimeType": "image/png"})
    raw.add("textures", {"source": 0})
    raw.add("materials", {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}})
    quad_strip(raw, "one", translation=(0.0, 1.0, 0.0), material=0)
    quad_strip(raw, "two", translation=(3.0, 0.0, 0.0), material=0)
    raw.add("scenes", {"nodes": [0, 1]})
    files = [raw.write_glb(tmp_path / "hand.glb"), raw.write_gltf(tmp_path / "hand.gltf")]
    files.append(save_gltf(load_model(psionic_jeep_path), tmp_path / "jeep.glb"))
    for path in files:
        ours = load_model(path)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            theirs = trimesh.load(path, process=False).to_geometry()
        assert len(theirs.vertices) == ours.vertex_count
        assert len(theirs.faces) == ours.triangle_count
        their_uvs = np.asarray(theirs.visual.uv)[theirs.faces]
        np.testing.assert_allclose(_corner_table(ours.positions, ours.triangles, ours.corner_uvs),
                                   _corner_table(np.asarray(theirs.vertices), theirs.faces, their_uvs), atol=2e-5)


def test_reuse_that_would_allocate_more_than_the_file_holds_is_refused(tmp_path):
    # 400k morph targets sharing one accessor, and a 100k-vertex mesh instanced by 200 nodes.
    raw = RawGltf()
    quad_strip(raw)
    delta = raw.accessor(np.zeros((4, 3), np.float32), 5126, "VEC3")
    raw.json["meshes"][0]["primitives"][0]["targets"] = [{"POSITION": delta}] * 400_000
    with pytest.raises(ModelFormatError, match=r"primitives\[0\].targets.*more than the file justifies"):
        load_model(raw.write_glb(tmp_path / "targets.glb"))
    raw = RawGltf()
    positions = raw.accessor(np.zeros((100_000, 3), np.float32), 5126, "VEC3")
    raw.add("meshes", {"primitives": [{"attributes": {"POSITION": positions}}]})
    raw.json["nodes"] = [{"mesh": 0}] * 200
    with pytest.raises(ModelFormatError, match="more than the file justifies"):
        load_model(raw.write_glb(tmp_path / "instances.glb"))


def test_quantized_attributes_of_khr_mesh_quantization_read_as_numbers(tmp_path):
    raw = RawGltf()
    raw.json["extensionsUsed"] = raw.json["extensionsRequired"] = ["KHR_mesh_quantization"]
    positions = raw.accessor(np.array([[0, 0, 0], [1000, 0, 0], [1000, 1000, 0], [0, 1000, 0]], np.uint16), 5123, "VEC3")
    normals = raw.accessor(np.tile([0, 0, 127], (4, 1)).astype(np.int8), 5120, "VEC3", normalized=True)
    uvs = raw.accessor(np.array([[0, 65535], [65535, 65535], [65535, 0], [0, 0]], np.uint16), 5123, "VEC2", normalized=True)
    indices = raw.accessor(np.array([0, 1, 2, 0, 2, 3], np.uint8), 5121, "SCALAR")
    raw.add("meshes", {"primitives": [{"attributes": {"POSITION": positions, "NORMAL": normals, "TEXCOORD_0": uvs},
                                       "indices": indices}]})
    raw.add("nodes", {"name": "q", "mesh": 0, "scale": [0.001, 0.001, 0.001]})  # the dequantizing transform
    mesh = load_model(raw.write_glb(tmp_path / "quantized.glb"))
    np.testing.assert_allclose(mesh.positions, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], atol=1e-12)
    np.testing.assert_allclose(mesh.corner_normals[0], np.tile([0, 0, 1], (3, 1)), atol=1e-6)
    np.testing.assert_allclose(mesh.corner_uvs[0], [[0, 0], [1, 0], [1, 1]], atol=1e-6)
