"""``save_gltf(mesh, path, animation=None)``: our Mesh (and optionally keyframes) as glTF 2.0.

Layout written: one root node ``root`` (no mesh) whose children are one node per part, named
after the part, its ``translation`` the part's pivot and its mesh the part's vertices relative to
that pivot (so a part turns about its pivot in Blender or three.js as it does here).  Each part is
one TRIANGLES primitive with POSITION (float32), NORMAL, TEXCOORD_0 (``v_gltf = 1 - v``) and
uint32 indices.  glTF attributes are per vertex while our UVs and normals are per triangle corner:
a vertex whose corners disagree is split (one glTF vertex per distinct corner), so the file reads
back with the same triangles, corner UVs and corner normals, and more vertices only where split.
Positions come back exact to float32 rounding of ``position - pivot``.

Materials: diffuse -> baseColorFactor for an untextured material; a textured one writes factor 1
(the texture is its base colour, as our renderer draws it; glTF multiplies the two) and keeps its
diffuse in extras; a texture -> a PNG image (in the GLB's binary chunk, or the
``.bin`` beside a ``.gltf``) named after ``texture_file``; our other material fields ride in the
material's ``extras.tweenlab`` so that our loader restores them (other tools ignore extras).

``animation``: a ``Clip`` of channels, each (target part name or ``"root"``, path, key times,
values, mode); written as one glTF animation.  Output is written atomically.
"""
from __future__ import annotations

import io
import json
import struct
import urllib.parse
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image

from imaging.atomic import atomic_output

from .gltf_container import CHUNK_BIN, CHUNK_JSON, GLB_MAGIC
from .mesh import Mesh, ModelFormatError

ROOT_NODE = "root"


@dataclass
class ClipChannel:
    """Keys for one node property: ``target`` a part name or ``"root"``; ``path`` translation/rotation/scale;
    ``values`` (K, 3) or (K, 4) quaternions (x, y, z, w); ``mode`` STEP/LINEAR/CUBICSPLINE (then
    ``in_tangents`` and ``out_tangents`` per key, per second)."""

    target: str
    path: str
    times: np.ndarray
    values: np.ndarray
    mode: str = "LINEAR"
    in_tangents: np.ndarray | None = None
    out_tangents: np.ndarray | None = None


@dataclass
class Clip:
    name: str
    channels: list[ClipChannel] = field(default_factory=list)


class _Buffer:
    """One binary buffer being assembled, with its bufferViews and accessors."""

    def __init__(self):
        self.data = bytearray()
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def view(self, payload: bytes, target: int | None = None) -> int:
        self.data.extend(b"\0" * (-len(self.data) % 4))
        spec = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(payload)}
        if target is not None:
            spec["target"] = target
        self.data.extend(payload)
        self.views.append(spec)
        return len(self.views) - 1

    def accessor(self, array: np.ndarray, kind: str, component: int, target: int | None = None, bounds=False) -> int:
        dtype = {5126: "<f4", 5125: "<u4"}[component]
        array = np.ascontiguousarray(array, dtype=dtype)
        view = self.view(array.tobytes(), target)
        spec = {"bufferView": view, "componentType": component, "count": int(array.shape[0]), "type": kind}
        if bounds:
            flat = array.reshape(array.shape[0], -1)
            spec["min"] = [float(v) for v in flat.min(axis=0)]
            spec["max"] = [float(v) for v in flat.max(axis=0)]
        self.accessors.append(spec)
        return len(self.accessors) - 1


def _split_corners(mesh: Mesh, part: int):
    """(source vertex per glTF vertex, triangles in glTF vertices, uvs, normals) for one part."""
    triangles = np.flatnonzero(mesh.triangle_parts == part)
    corners_vertex = mesh.triangles[triangles].reshape(-1)
    corners_uv = mesh.corner_uvs[triangles].reshape(-1, 2).astype(np.float32)
    corners_normal = mesh.corner_normals[triangles].reshape(-1, 3).astype(np.float32)
    members = np.flatnonzero(mesh.vertex_parts == part)
    # Vertices no triangle uses keep one glTF vertex each (uv 0, normal +z), in their order.
    unused = np.setdiff1d(members, corners_vertex)
    keys = np.concatenate([
        np.column_stack([corners_vertex.astype(np.float64), corners_uv.view(np.int32).astype(np.float64),
                         corners_normal.view(np.int32).astype(np.float64)]),
        np.column_stack([unused.astype(np.float64), np.zeros((len(unused), 5))]),
    ])
    unique, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    # Keep glTF vertices in order of first use (then source order), so an unsplit mesh keeps its numbering.
    order = np.lexsort((first, unique[:, 0]))
    rank = np.empty(len(order), np.int64)
    rank[order] = np.arange(len(order))
    inverse = rank[inverse.reshape(-1)]
    source = unique[order, 0].astype(np.int64)
    uvs = np.concatenate([corners_uv, np.zeros((len(unused), 2), np.float32)])
    normals = np.concatenate([corners_normal, np.tile(np.float32([0, 0, 1]), (len(unused), 1))])
    vertex_uv = np.zeros((len(order), 2), np.float32)
    vertex_normal = np.zeros((len(order), 3), np.float32)
    vertex_uv[inverse] = uvs
    vertex_normal[inverse] = normals
    return source, inverse[: len(corners_vertex)].reshape(-1, 3), vertex_uv, vertex_normal


def _png(image: np.ndarray) -> bytes:
    stream = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).save(stream, format="PNG")
    return stream.getvalue()


def build_gltf(mesh: Mesh, animation: Clip | None = None) -> tuple[dict, bytes]:
    """The glTF JSON and its binary buffer (not yet attached to a file)."""
    buffer = _Buffer()
    document: dict = {"asset": {"version": "2.0", "generator": "tweenlab save_gltf"}, "scene": 0,
                      "scenes": [{"nodes": [0]}], "nodes": [{"name": ROOT_NODE, "children": []}], "meshes": []}
    images: list[dict] = []
    materials = []
    for index, material in enumerate(mesh.materials):
        spec = {"name": material.name,
                "pbrMetallicRoughness": {"baseColorFactor": [float(v) for v in material.diffuse]
                                         if material.texture is None else [1.0, 1.0, 1.0, 1.0],
                                         "metallicFactor": 0.0, "roughnessFactor": 1.0},
                "extras": {"tweenlab": {
                    "diffuse": [float(v) for v in material.diffuse],
                    "ambient": [float(v) for v in material.ambient], "specular": [float(v) for v in material.specular],
                    "emissive": [float(v) for v in material.emissive], "shininess": float(material.shininess),
                    "transparency": float(material.transparency), "alphamap_file": material.alphamap_file,
                    "mode": int(material.mode), "texture_missing": bool(material.texture_missing)}}}
        if material.texture is not None:
            view = buffer.view(_png(material.texture))
            images.append({"bufferView": view, "mimeType": "image/png", "name": material.texture_file or f"images[{len(images)}]"})
            spec["pbrMetallicRoughness"]["baseColorTexture"] = {"index": len(images) - 1}
        materials.append(spec)
    for part, name in enumerate(mesh.part_names):
        source, triangles, uvs, normals = _split_corners(mesh, part)
        if len(source) == 0:
            raise ModelFormatError(f"{mesh.source or 'mesh'}: part {name!r} has no vertices; glTF cannot hold an empty mesh")
        pivot = np.asarray(mesh.part_pivots[part], np.float64)
        local = (np.asarray(mesh.positions, np.float64)[source] - pivot).astype(np.float32)
        attributes = {"POSITION": buffer.accessor(local, "VEC3", 5126, 34962, bounds=True),
                      "NORMAL": buffer.accessor(normals, "VEC3", 5126, 34962),
                      "TEXCOORD_0": buffer.accessor(np.column_stack([uvs[:, 0], 1.0 - uvs[:, 1]]), "VEC2", 5126, 34962)}
        primitive = {"attributes": attributes, "mode": 4}
        if len(triangles):
            primitive["indices"] = buffer.accessor(triangles.reshape(-1), "SCALAR", 5125, 34963)
        material = int(mesh.part_materials[part])
        if material >= 0:
            primitive["material"] = material
        document["meshes"].append({"name": name, "primitives": [primitive]})
        document["nodes"].append({"name": name, "mesh": len(document["meshes"]) - 1,
                                  "translation": [float(v) for v in pivot]})
        document["nodes"][0]["children"].append(len(document["nodes"]) - 1)
    if materials:
        document["materials"] = materials
    if images:
        document["images"] = images
        document["textures"] = [{"source": i, "sampler": 0} for i in range(len(images))]
        document["samplers"] = [{"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}]
    if animation is not None:
        document["animations"] = [_animation(animation, mesh, buffer)]
    document["buffers"] = [{"byteLength": len(buffer.data)}]
    document["bufferViews"] = buffer.views
    document["accessors"] = buffer.accessors
    return document, bytes(buffer.data)


def _animation(clip: Clip, mesh: Mesh, buffer: _Buffer) -> dict:
    samplers, channels = [], []
    for channel in clip.channels:
        if channel.target == ROOT_NODE:
            node = 0
        else:
            node = 1 + mesh.part_index(channel.target)
        times = np.asarray(channel.times, np.float64)
        values = np.asarray(channel.values, np.float64)
        width = {"translation": 3, "scale": 3, "rotation": 4}[channel.path]
        if values.shape != (len(times), width):
            raise ModelFormatError(f"clip {clip.name!r}: {channel.target}.{channel.path} values must be ({len(times)}, {width}), got {values.shape}")
        if channel.mode == "CUBICSPLINE":
            values = np.stack([channel.in_tangents, values, channel.out_tangents], axis=1).reshape(-1, width)
        samplers.append({"input": buffer.accessor(times, "SCALAR", 5126, bounds=True),
                         "output": buffer.accessor(values, {3: "VEC3", 4: "VEC4"}[width], 5126),
                         "interpolation": channel.mode})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": node, "path": channel.path}})
    return {"name": clip.name, "samplers": samplers, "channels": channels}


def save_gltf(mesh: Mesh, path, animation: Clip | None = None) -> Path:
    """Write ``mesh`` (and ``animation``) as ``.glb`` (one file) or ``.gltf`` (JSON + ``STEM.bin`` beside)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gltf", ".glb"):
        raise ModelFormatError(f"{path}: save_gltf writes .gltf or .glb, not {path.suffix!r}")
    document, binary = build_gltf(mesh, animation)
    if suffix == ".gltf":
        bin_path = path.with_suffix(".bin")
        document["buffers"][0]["uri"] = urllib.parse.quote(bin_path.name)  # a URI: spaces and '#' escaped
        with atomic_output(bin_path) as temporary:
            Path(temporary).write_bytes(binary)
        with atomic_output(path) as temporary:
            Path(temporary).write_text(json.dumps(document, indent=1))
        return path
    json_bytes = json.dumps(document, separators=(",", ":")).encode()
    json_bytes += b" " * (-len(json_bytes) % 4)
    binary += b"\0" * (-len(binary) % 4)
    total = 12 + 8 + len(json_bytes) + 8 + len(binary)
    payload = (struct.pack("<III", GLB_MAGIC, 2, total) + struct.pack("<II", len(json_bytes), CHUNK_JSON) + json_bytes
               + struct.pack("<II", len(binary), CHUNK_BIN) + binary)
    with atomic_output(path) as temporary:
        Path(temporary).write_bytes(payload)
    return path
