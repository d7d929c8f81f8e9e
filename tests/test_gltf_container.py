"""glTF containers and accessors: every component and accessor type, strides, normalized integers,
sparse accessors, GLB chunks, buffers from files and data URIs, and the errors naming JSON paths."""
from __future__ import annotations

import json
import struct
import warnings

import numpy as np
import pytest

from gltf_raw import SHAPES, RawGltf, pack_element, quad_strip
from raster.gltf_container import read_document
from raster.mesh import ModelFormatError

COMPONENTS = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}


def _values(component: int, kind: str, count: int, seed: int) -> np.ndarray:
    rows, columns = SHAPES[kind]
    shape = (count,) + (() if kind == "SCALAR" else (rows,) if columns == 1 else (rows, columns))
    rng = np.random.default_rng(seed)
    dtype = COMPONENTS[component]
    if dtype is np.float32:
        return rng.normal(size=shape).astype(np.float32)
    info = np.iinfo(dtype)
    return rng.integers(info.min, int(info.max) + 1, size=shape, dtype=np.int64).astype(dtype)


@pytest.mark.parametrize("kind", list(SHAPES))
@pytest.mark.parametrize("component", list(COMPONENTS))
def test_every_component_and_accessor_type_decodes(tmp_path, component, kind):
    raw = RawGltf()
    values = _values(component, kind, 5, component + len(kind))
    index = raw.accessor(values, component, kind)
    document = read_document(raw.write_glb(tmp_path / "a.glb"))
    decoded = document.accessor(index)
    assert decoded.shape == values.shape
    assert decoded.dtype == values.dtype
    np.testing.assert_array_equal(decoded, values)


@pytest.mark.parametrize("component", [5120, 5121, 5122, 5123])
def test_normalized_integers_follow_the_spec_formulas(tmp_path, component):
    raw = RawGltf()
    dtype = COMPONENTS[component]
    info = np.iinfo(dtype)
    values = np.array([[info.min, 0, info.max, 1]], dtype)
    index = raw.accessor(values, component, "VEC4", normalized=True)
    decoded = read_document(raw.write_glb(tmp_path / "n.glb")).accessor(index)
    if info.min < 0:
        expected = [max(int(v) / info.max, -1.0) for v in values[0]]  # signed: max(c / (2^(n-1) - 1), -1)
    else:
        expected = [int(v) / info.max for v in values[0]]  # unsigned: c / (2^n - 1)
    assert decoded.dtype == np.float32
    np.testing.assert_allclose(decoded[0], expected, rtol=1e-6)
    assert decoded.min() >= -1.0


def test_byte_stride_interleaves_two_attributes(tmp_path):
    raw = RawGltf()
    positions = np.arange(12, dtype=np.float32).reshape(4, 3)
    uvs = (np.arange(8, dtype=np.float32).reshape(4, 2) + 100) / 7
    stride = 24  # 12 bytes of position, 8 of uv, 4 of padding
    payload = b"".join(pack_element(p, 5126, "VEC3") + pack_element(u, 5126, "VEC2") + b"\xff" * 4 for p, u in zip(positions, uvs))
    view = raw.view(payload, stride=stride)
    raw.json["accessors"] += [
        {"bufferView": view, "byteOffset": 0, "componentType": 5126, "count": 4, "type": "VEC3"},
        {"bufferView": view, "byteOffset": 12, "componentType": 5126, "count": 4, "type": "VEC2"},
    ]
    document = read_document(raw.write_gltf(tmp_path / "s.gltf"))
    np.testing.assert_array_equal(document.accessor(0), positions)
    np.testing.assert_array_equal(document.accessor(1), uvs)


def test_sparse_accessor_replaces_rows_of_dense_data_and_of_zeros(tmp_path):
    raw = RawGltf()
    dense = np.arange(15, dtype=np.float32).reshape(5, 3)
    base = raw.accessor(dense, 5126, "VEC3")
    rows_view = raw.view(struct.pack("<HH", 1, 4))
    values_view = raw.view(np.array([[-1, -2, -3], [-4, -5, -6]], np.float32).tobytes())
    sparse = {"count": 2, "indices": {"bufferView": rows_view, "componentType": 5123},
              "values": {"bufferView": values_view}}
    raw.json["accessors"][base]["sparse"] = sparse
    raw.json["accessors"].append({"componentType": 5126, "count": 5, "type": "VEC3", "sparse": sparse})
    document = read_document(raw.write_glb(tmp_path / "sp.glb"))
    expected = dense.copy()
    expected[1], expected[4] = [-1, -2, -3], [-4, -5, -6]
    np.testing.assert_array_equal(document.accessor(0), expected)
    zeros = np.zeros((5, 3), np.float32)
    zeros[1], zeros[4] = [-1, -2, -3], [-4, -5, -6]
    np.testing.assert_array_equal(document.accessor(1), zeros)


def test_buffers_from_a_file_a_data_uri_and_the_glb_chunk_agree(tmp_path):
    def build():
        raw = RawGltf()
        quad_strip(raw)
        return raw
    external = read_document(build().write_gltf(tmp_path / "e.gltf"))
    embedded = read_document(build().write_gltf(tmp_path / "d.gltf", embed=True))
    binary = read_document(build().write_glb(tmp_path / "b.glb"))
    assert external.buffers == embedded.buffers == binary.buffers


def _error(path) -> str:
    with pytest.raises(ModelFormatError) as caught, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        document = read_document(path)
        for index in range(len(document.array("accessors"))):
            document.accessor(index)
    assert str(path) in str(caught.value)
    return str(caught.value)


def test_errors_name_the_json_path(tmp_path):
    raw = RawGltf()
    quad_strip(raw)
    path = raw.write_gltf(tmp_path / "m.gltf")
    good = json.loads(path.read_text())

    def variant(change) -> str:
        document = json.loads(json.dumps(good))
        change(document)
        path.write_text(json.dumps(document))
        return _error(path)

    assert "accessors[0].count" in variant(lambda d: d["accessors"][0].update(count=1000))
    assert "accessors[1].bufferView" in variant(lambda d: d["accessors"][1].update(bufferView=99))
    assert "accessors[0].componentType" in variant(lambda d: d["accessors"][0].update(componentType="float"))
    assert "bufferViews[0].byteLength" in variant(lambda d: d["bufferViews"][0].update(byteLength=10 ** 9))
    assert "bufferViews[0].byteStride" in variant(lambda d: d["bufferViews"][0].update(byteStride=3))
    assert "accessors[0].type" in variant(lambda d: d["accessors"][0].update(type="VEC5"))
    assert "extensionsRequired" in variant(lambda d: d.update(extensionsRequired=["KHR_draco_mesh_compression"]))
    assert "KHR_draco_mesh_compression" in variant(lambda d: d.update(extensionsRequired=["KHR_draco_mesh_compression"]))
    assert "asset.version" in variant(lambda d: d["asset"].update(version="1.0"))
    # A zero-filled accessor must be justified by the file's size.
    assert "accessors[0].count" in variant(lambda d: d["accessors"][0].update(count=10 ** 12, bufferView=None) or d["accessors"][0].pop("bufferView"))
    (tmp_path / "m.bin").unlink()
    path.write_text(json.dumps(good))
    assert "buffers[0].uri" in _error(path)


def test_unknown_optional_extension_warns_and_reads(tmp_path):
    raw = RawGltf()
    quad_strip(raw)
    raw.json["extensionsUsed"] = ["EXT_something_new"]
    with pytest.warns(UserWarning, match="EXT_something_new"):
        read_document(raw.write_glb(tmp_path / "x.glb"))


def test_glb_whose_lengths_lie_is_refused(tmp_path):
    raw = RawGltf()
    quad_strip(raw)
    data = bytearray(raw.glb_bytes())
    path = tmp_path / "lie.glb"
    total = bytearray(data)
    total[8:12] = struct.pack("<I", len(data) + 4)
    path.write_bytes(bytes(total))
    assert "GLB header" in _error(path)
    chunk = bytearray(data)
    chunk[12:16] = struct.pack("<I", len(data))
    path.write_bytes(bytes(chunk))
    assert "GLB chunk 0" in _error(path)
    binary = bytearray(data)
    json_length = struct.unpack_from("<I", data, 12)[0]
    binary[20 + json_length:24 + json_length] = struct.pack("<I", 4)  # the BIN chunk claims 4 bytes
    path.write_bytes(bytes(binary))
    assert "GLB" in _error(path)


def test_a_buffer_outside_the_model_folder_is_refused_unopened(tmp_path):
    raw = RawGltf()
    quad_strip(raw)
    inner = tmp_path / "inner"
    inner.mkdir()
    raw.write_gltf(tmp_path / "outside.gltf")  # writes tmp_path/outside.bin
    document = json.loads((tmp_path / "outside.gltf").read_text())
    document["buffers"][0]["uri"] = "../outside.bin"
    (inner / "m.gltf").write_text(json.dumps(document))
    with pytest.warns(UserWarning, match="outside the model's folder"), pytest.raises(ModelFormatError, match="buffers\\[0\\].uri"):
        read_document(inner / "m.gltf")
    # An asset folder the caller names is allowed.
    assert read_document(inner / "m.gltf", asset_folders=[tmp_path]).buffers[0] == bytes(raw.data)
