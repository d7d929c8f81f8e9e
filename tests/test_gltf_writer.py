"""save_gltf: files our loader reads back exactly, the jeep renders the same through glTF, clips
come back as the animation that was written; and a fuzz of mutated files raises only ModelFormatError."""
from __future__ import annotations

import json
import struct
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gltf_raw import RawGltf, quad_strip
from raster.camera import default_camera
from raster.gltf_animation import find_animation, pose_at
from raster.gltf_scene import load_gltf_scene
from raster.gltf_writer import Clip, ClipChannel, save_gltf
from raster.jeep import default_jeep_path
from raster.loaders import load_model
from raster.mesh import ModelFormatError, mesh_differences
from raster.render import RenderSettings, render


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_a_written_glTF_mesh_reads_back_exactly(tmp_path, suffix):
    # First generation: the MS3D jeep's per-corner UVs split some vertices, so compare the surface;
    # second generation: a mesh read from glTF is written and read back bit for bit.
    jeep = load_model(default_jeep_path())
    first = load_model(save_gltf(jeep, tmp_path / f"one{suffix}"))
    assert first.triangle_count == jeep.triangle_count and first.part_names == jeep.part_names
    np.testing.assert_allclose(first.positions[first.triangles], jeep.positions[jeep.triangles], atol=1e-6)
    np.testing.assert_array_equal(first.corner_uvs, jeep.corner_uvs)
    np.testing.assert_array_equal(first.part_pivots, jeep.part_pivots)
    np.testing.assert_array_equal(first.triangle_parts, jeep.triangle_parts)
    second = load_model(save_gltf(first, tmp_path / f"two{suffix}"))
    assert mesh_differences(first, second) == []


def test_the_jeep_through_glTF_renders_the_same_image(tmp_path):
    jeep = load_model(default_jeep_path())
    again = load_model(save_gltf(jeep, tmp_path / "jeep.glb"))
    settings = RenderSettings(width=160, height=80)
    camera = default_camera(jeep.positions, 2.0)
    before = render(jeep, camera, settings).color.astype(int)
    after = render(again, camera, settings).color.astype(int)
    assert before.std() > 10  # a real picture, not a blank frame
    # Positions differ by float32 rounding of (position - pivot) only (< 1e-6 here), far below a pixel's
    # fixed-point step: the frames are identical (deterministic, no randomness in the renderer).
    np.testing.assert_array_equal(before, after)


def test_a_clip_comes_back_as_the_animation_written(tmp_path):
    jeep = load_model(default_jeep_path())
    times = np.array([0.0, 0.5, 2.0])
    angles = np.radians([0.0, 90.0, 400.0]) / 2
    spin = np.column_stack([np.sin(angles), np.zeros(3), np.zeros(3), np.cos(angles)])
    clip = Clip("drive", [
        ClipChannel("frw", "rotation", times, spin),
        ClipChannel("root", "translation", times, [[0, 0, 0], [1, 0, 0], [4, 0, 0]], mode="STEP"),
        ClipChannel("main", "scale", times, np.ones((3, 3)), mode="CUBICSPLINE",
                    in_tangents=np.zeros((3, 3)), out_tangents=np.zeros((3, 3))),
    ])
    scene = load_gltf_scene(save_gltf(jeep, tmp_path / "drive.glb", animation=clip))
    animation = find_animation(scene, "drive")
    assert [s.mode for s in animation.samplers] == ["LINEAR", "STEP", "CUBICSPLINE"]
    assert animation.duration == pytest.approx(2.0)
    posed = pose_at(scene, animation, 0.5)
    wheel = scene.mesh.vertex_parts == scene.mesh.part_index("frw")
    pivot = scene.mesh.part_pivots[scene.mesh.part_index("frw")]
    rest = scene.mesh.positions
    # At t = 0.5 the wheel has turned 90 degrees about x through its pivot and everything moved by (1, 0, 0).
    relative = rest[wheel] - pivot
    turned = np.column_stack([relative[:, 0], -relative[:, 2], relative[:, 1]]) + pivot + [1, 0, 0]
    np.testing.assert_allclose(posed[wheel], turned, atol=1e-5)
    np.testing.assert_allclose(posed[~wheel], rest[~wheel] + [1, 0, 0], atol=1e-5)


# ----------------------------------------------------------------------------- fuzz


def _small_file() -> bytes:
    """A small file touching most of the loader: texture, sparse accessor, morph target, skin, camera, animation."""
    import io

    from PIL import Image

    raw = RawGltf()
    stream = io.BytesIO()
    Image.new("RGB", (2, 2), (10, 200, 30)).save(stream, format="PNG")
    raw.add("images", {"bufferView": raw.view(stream.getvalue()), "mimeType": "image/png"})
    raw.add("samplers", {"magFilter": 9728, "wrapS": 33071})
    raw.add("textures", {"source": 0, "sampler": 0})
    raw.add("materials", {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "baseColorFactor": [1, 1, 1, 1]}})
    quad_strip(raw, "a", material=0)
    primitive = raw.json["meshes"][0]["primitives"][0]
    rows = raw.view(struct.pack("<BB", 1, 3))
    deltas = raw.view(np.array([[0, 0, 1], [0, 0, 2]], np.float32).tobytes())
    raw.json["accessors"].append({"componentType": 5126, "count": 4, "type": "VEC3", "sparse": {
        "count": 2, "indices": {"bufferView": rows, "componentType": 5121}, "values": {"bufferView": deltas}}})
    primitive["targets"] = [{"POSITION": len(raw.json["accessors"]) - 1}]
    primitive["attributes"]["JOINTS_0"] = raw.accessor(np.zeros((4, 4), np.uint8), 5121, "VEC4")
    primitive["attributes"]["WEIGHTS_0"] = raw.accessor(np.tile([255, 0, 0, 0], (4, 1)).astype(np.uint8), 5121, "VEC4",
                                                        normalized=True)
    raw.json["nodes"][0]["skin"] = 0
    raw.add("nodes", {"name": "bone", "children": [2]})
    raw.add("nodes", {"name": "tip", "translation": [0, 1, 0]})
    raw.add("skins", {"joints": [1, 2], "inverseBindMatrices": raw.accessor(np.array([np.eye(4)] * 2, np.float32), 5126, "MAT4")})
    raw.add("cameras", {"type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.1}})
    raw.add("nodes", {"name": "eye", "camera": 0, "translation": [0, 0, 3]})
    raw.add("scenes", {"nodes": [0, 1, 3]})
    times = raw.accessor(np.array([0.0, 1.0], np.float32), 5126, "SCALAR")
    moves = raw.accessor(np.array([[0, 0, 0], [1, 2, 3]], np.float32), 5126, "VEC3")
    turns = raw.accessor(np.array([[0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0],
                                   [0, 0, 0, 0], [0, 0, 0.7, 0.7], [0, 0, 0, 0]], np.float32), 5126, "VEC4")
    weights = raw.accessor(np.array([0.0, 1.0], np.float32), 5126, "SCALAR")
    raw.add("animations", {"samplers": [{"input": times, "output": moves}, {"input": times, "output": turns,
                                                                            "interpolation": "CUBICSPLINE"},
                                        {"input": times, "output": weights, "interpolation": "STEP"}],
                           "channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}},
                                        {"sampler": 1, "target": {"node": 2, "path": "rotation"}},
                                        {"sampler": 2, "target": {"node": 0, "path": "weights"}}]})
    return raw.glb_bytes()


GLB = _small_file()
JSON_LENGTH = struct.unpack_from("<I", GLB, 12)[0]
DOCUMENT = json.loads(GLB[20:20 + JSON_LENGTH])


def _load_only_model_errors(path):
    from raster.gltf_scene import scene_camera

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            scene = load_gltf_scene(path)
            for animation in scene.animations:
                pose_at(scene, animation, 0.5)
            for index in range(len(scene.cameras)):
                scene_camera(scene, str(index), points_world=scene.mesh.positions)
        except ModelFormatError:
            pass


def test_the_fuzzed_file_is_valid_to_start_with(tmp_path):
    path = tmp_path / "small.glb"
    path.write_bytes(GLB)
    scene = load_gltf_scene(path)
    assert scene.mesh.triangle_count == 2 and len(scene.animations[0].channels) == 3 and len(scene.cameras) == 1
    np.testing.assert_allclose(pose_at(scene, scene.animations[0], 1.0)[3] - pose_at(scene, scene.animations[0], 0.0)[3],
                               [1, 2, 5], atol=1e-6)  # moved by the bone and lifted by the morph's sparse delta


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture], max_examples=80)
@given(st.lists(st.tuples(st.integers(0, len(GLB) - 1), st.integers(0, 255)), min_size=1, max_size=6),
       st.integers(0, len(GLB)))
def test_mutated_glb_bytes_raise_only_model_format_errors(tmp_path, edits, cut):
    data = bytearray(GLB)
    for position, value in edits:
        data[position] = value
    path = tmp_path / "fuzz.glb"
    path.write_bytes(bytes(data[:cut]) if cut < len(data) // 2 else bytes(data))
    _load_only_model_errors(path)


def _paths(value, prefix=()):
    yield prefix
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _paths(item, prefix + (key,))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from _paths(item, prefix + (index,))


FIELD_PATHS = [p for p in _paths(DOCUMENT) if p]
REPLACEMENTS = st.one_of(st.none(), st.booleans(), st.integers(-3, 10 ** 12), st.floats(allow_nan=True),
                         st.text(max_size=4), st.lists(st.integers(-2, 5), max_size=3), st.just({}),
                         st.just([[0]]), st.just(1e308))


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture], max_examples=120)
@given(st.lists(st.tuples(st.sampled_from(FIELD_PATHS), REPLACEMENTS), min_size=1, max_size=3))
def test_mutated_json_raises_only_model_format_errors(tmp_path, changes):
    document = json.loads(json.dumps(DOCUMENT))
    for path, replacement in changes:
        holder = document
        try:
            for key in path[:-1]:
                holder = holder[key]
            holder[path[-1]] = replacement
        except (KeyError, IndexError, TypeError):
            continue
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    binary = GLB[20 + JSON_LENGTH:]
    body = struct.pack("<II", len(text), 0x4E4F534A) + text + binary
    path = tmp_path / "fuzz.glb"
    path.write_bytes(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)
    _load_only_model_errors(path)


def test_writer_refuses_unknown_suffixes(tmp_path):
    with pytest.raises(ModelFormatError, match="gltf or .glb"):
        save_gltf(load_model(default_jeep_path()), tmp_path / "jeep.fbx")
