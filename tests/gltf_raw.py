"""glTF files built by hand for the tests: JSON dicts and packed bytes, independent of raster.gltf_writer."""
from __future__ import annotations

import base64
import json
import struct
from pathlib import Path

import numpy as np

FORMATS = {5120: "b", 5121: "B", 5122: "h", 5123: "H", 5125: "I", 5126: "f"}
SIZES = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
SHAPES = {"SCALAR": (1, 1), "VEC2": (2, 1), "VEC3": (3, 1), "VEC4": (4, 1), "MAT2": (2, 2), "MAT3": (3, 3), "MAT4": (4, 4)}


def pack_element(values, component: int, kind: str) -> bytes:
    """One element, packed with struct as the spec lays it out: matrices column by column, each
    column padded to a multiple of 4 bytes."""
    rows, columns = SHAPES[kind]
    fmt = "<" + FORMATS[component]
    array = np.asarray(values).reshape(rows, columns) if columns > 1 else np.asarray(values).reshape(rows, 1)
    out = b""
    for column in range(columns):
        chunk = b"".join(struct.pack(fmt, array[row, column].item()) for row in range(rows))
        if columns > 1:
            chunk += b"\0" * (-len(chunk) % 4)
        out += chunk
    return out


class RawGltf:
    """A glTF being assembled: ``json`` is the document, ``data`` buffer 0's bytes."""

    def __init__(self):
        self.json: dict = {"asset": {"version": "2.0"}, "buffers": [], "bufferViews": [], "accessors": []}
        self.data = bytearray()

    def view(self, payload: bytes, stride: int | None = None) -> int:
        self.data.extend(b"\0" * (-len(self.data) % 4))
        spec = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(payload)}
        if stride:
            spec["byteStride"] = stride
        self.data.extend(payload)
        self.json["bufferViews"].append(spec)
        return len(self.json["bufferViews"]) - 1

    def accessor(self, values, component: int, kind: str, normalized: bool = False, **extra) -> int:
        """Pack ``values`` (count, ...) element by element into a new view and describe it."""
        values = np.asarray(values)
        if kind in ("SCALAR", "VEC2", "VEC3", "VEC4") and len(values) > 1000:
            # Big vector arrays: numpy's packing (the same bytes; struct per element would take minutes).
            payload = values.astype(np.dtype(FORMATS[component]).newbyteorder("<")).tobytes()
        else:
            payload = b"".join(pack_element(v, component, kind) for v in values)
        spec = {"bufferView": self.view(payload), "componentType": component, "count": len(values), "type": kind}
        if normalized:
            spec["normalized"] = True
        spec.update(extra)
        self.json["accessors"].append(spec)
        return len(self.json["accessors"]) - 1

    def add(self, key: str, spec: dict) -> int:
        self.json.setdefault(key, []).append(spec)
        return len(self.json[key]) - 1

    def _finish(self, uri: str | None) -> dict:
        document = json.loads(json.dumps(self.json))
        buffer = {"byteLength": len(self.data)}
        if uri is not None:
            buffer["uri"] = uri
        document["buffers"] = [buffer] if self.data else []
        if not self.data:
            document.pop("bufferViews")
            document.pop("accessors")
        return document

    def write_gltf(self, path: Path, embed: bool = False) -> Path:
        if embed:
            document = self._finish("data:application/octet-stream;base64," + base64.b64encode(bytes(self.data)).decode())
        else:
            bin_path = path.with_suffix(".bin")
            bin_path.write_bytes(bytes(self.data))
            document = self._finish(bin_path.name)
        path.write_text(json.dumps(document))
        return path

    def glb_bytes(self) -> bytes:
        text = json.dumps(self._finish(None)).encode()
        text += b" " * (-len(text) % 4)
        binary = bytes(self.data) + b"\0" * (-len(self.data) % 4)
        chunks = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(binary), 0x004E4942) + binary
        return struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks

    def write_glb(self, path: Path) -> Path:
        path.write_bytes(self.glb_bytes())
        return path


def quad_strip(raw: RawGltf, name: str = "quad", translation=(0.0, 0.0, 0.0), material: int | None = None, uv_sets: int = 1):
    """A unit square of two triangles in z = 0 as a node with a mesh; returns the node index."""
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    attributes = {"POSITION": raw.accessor(positions, 5126, "VEC3", min=[0, 0, 0], max=[1, 1, 0])}
    for uv_set in range(uv_sets):
        uvs = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32) * (uv_set + 1)
        attributes[f"TEXCOORD_{uv_set}"] = raw.accessor(uvs, 5126, "VEC2")
    primitive = {"attributes": attributes, "indices": raw.accessor(np.array([0, 1, 2, 0, 2, 3], np.uint16), 5123, "SCALAR")}
    if material is not None:
        primitive["material"] = material
    mesh = raw.add("meshes", {"primitives": [primitive]})
    return raw.add("nodes", {"name": name, "mesh": mesh, "translation": list(translation)})
