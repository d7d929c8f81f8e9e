"""glTF 2.0 containers: the JSON document, GLB chunks, buffers, and accessors decoded into numpy.

Read from the specification (Khronos glTF 2.0, sections 3.6 "Binary data storage" and 4.4
"GLB file format"); no glTF library is used.  NB: pygltflib was read and not taken: it turns
the JSON into dataclasses but decodes no accessor, and its errors do not name the JSON path
of a bad field, which is what our error messages must say.

* GLB: a 12-byte header (magic ``glTF``, version 2, total length), then chunks of
  (length u32, type u32, data): the first is JSON (``JSON``), an optional second is the
  binary buffer (``BIN\\0``) that ``buffers[0]`` refers to when it has no ``uri``.
* Buffers: a ``data:`` URI (base64), a file beside the model (percent-encoded relative URI),
  or the GLB's BIN chunk.  Files follow the one path rule of ``raster.loaders``
  (``resolve_reference``: inside the model's folder or an asset folder, else refused unopened)
  and are read by ``imaging.io.read_regular_file`` (regular files only, capped, non-blocking);
  the .gltf/.glb itself by ``read_model_bytes``.
* Accessors: ``count`` elements of ``type`` (SCALAR .. MAT4) of ``componentType`` read from a
  bufferView at ``byteOffset`` with the view's ``byteStride`` (or packed); matrix columns of
  1- and 2-byte components are padded to 4 bytes; ``normalized`` integers map to [0, 1]
  (unsigned, ``c / (2^n - 1)``) or [-1, 1] (signed, ``max(c / (2^(n-1) - 1), -1)``); a sparse
  accessor starts from the dense data (or zeros) and replaces the rows its indices name.

Every problem raises ``ModelFormatError`` naming the file and the JSON path
(``accessors[3].count``, ``bufferViews[1].byteLength``).
"""
from __future__ import annotations

import base64
import binascii
import json
import math
import os
import re
import struct
import urllib.parse
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from imaging.io import read_regular_file

from .loaders import ModelWarning, ReferencePathWarning, read_model_bytes, resolve_reference_or_refusal
from .mesh import ModelFormatError

GLB_MAGIC = 0x46546C67  # b"glTF" little-endian
CHUNK_JSON = 0x4E4F534A  # b"JSON"
CHUNK_BIN = 0x004E4942  # b"BIN\0"

#: componentType -> numpy dtype (little-endian), from the specification's table 3.6.2.
COMPONENT_TYPES = {
    5120: np.dtype("<i1"),
    5121: np.dtype("<u1"),
    5122: np.dtype("<i2"),
    5123: np.dtype("<u2"),
    5125: np.dtype("<u4"),
    5126: np.dtype("<f4"),
}
#: accessor type -> element shape.
ACCESSOR_TYPES = {
    "SCALAR": (),
    "VEC2": (2,),
    "VEC3": (3,),
    "VEC4": (4,),
    "MAT2": (2, 2),
    "MAT3": (3, 3),
    "MAT4": (4, 4),
}
#: Largest buffer (a file beside the model, or a data URI) read; images have ``imaging.io.ImageBudget``.
MAX_EXTERNAL_BYTES = 1 << 30
#: An accessor without a bufferView (zeros, maybe sparse) may not hold more bytes than this
#: multiple of the model's binary data plus a floor: its size must be justified by the file.
_ZERO_ACCESSOR_FACTOR = 16
_ZERO_ACCESSOR_FLOOR = 1 << 20
#: Arrays a file makes us build by reuse (a mesh instanced by many nodes, many morph targets sharing
#: one accessor) may hold at most this multiple of the file's binary data, plus a floor.
EXPANSION_FACTOR = 64
EXPANSION_FLOOR = 1 << 26


class GltfWarning(ModelWarning):
    """A glTF file is readable but something in it is skipped (a primitive mode, an optional extension)."""


_MISSING = object()
_KINDS = {
    int: "an integer",
    float: "a number",
    str: "a string",
    list: "an array",
    dict: "an object",
    bool: "a boolean",
}


@dataclass
class Document:
    """A parsed glTF: the JSON object, the decoded buffers, where it came from."""

    path: Path
    json: dict
    buffers: list[memoryview] = field(default_factory=list)
    glb_bin: memoryview | None = None
    asset_folders: tuple[Path, ...] = ()
    _accessor_cache: dict = field(default_factory=dict)

    def expansion_budget(self) -> int:
        """Bytes the arrays built by reusing data may take (see ``EXPANSION_FACTOR``)."""
        return EXPANSION_FACTOR * sum(len(b) for b in self.buffers) + EXPANSION_FLOOR

    def error(self, where: str, message: str) -> ModelFormatError:
        return ModelFormatError(f"{self.path}: {where}: {message}")

    # ---------------------------------------------------------------- typed JSON access

    def get(self, obj: dict, key: str, where: str, kind, default=_MISSING):
        """``obj[key]`` checked to be of ``kind`` (int, float, str, list, dict, bool); ``default`` when absent."""
        if key not in obj:
            if default is _MISSING:
                raise self.error(f"{where}.{key}", "required field is missing")
            return default
        value = obj[key]
        ok = isinstance(value, kind) and not (kind in (int, float) and isinstance(value, bool))
        if kind is float:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
            value = float(value) if ok else value
        if not ok:
            raise self.error(f"{where}.{key}", f"expected {_KINDS[kind]}, found {type(value).__name__} {_short(value)}")
        return value

    def numbers(self, obj: dict, key: str, where: str, length: int, default=_MISSING) -> np.ndarray | None:
        """A fixed-length array of finite numbers, as float64."""
        value = self.get(obj, key, where, list, default)
        if value is None or value is default:
            return value
        if len(value) != length or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value
        ):
            raise self.error(f"{where}.{key}", f"expected {length} finite numbers, found {_short(value)}")
        return np.asarray(value, dtype=np.float64)

    def index(self, obj: dict, key: str, where: str, array: str, default=_MISSING) -> int | None:
        """An index into the top-level ``array``, checked to be in range."""
        value = self.get(obj, key, where, int, default)
        if value is None or value is default:
            return value
        size = len(self.array(array))
        if not 0 <= value < size:
            raise self.error(f"{where}.{key}", f"index {value} out of range ({array} has {size})")
        return value

    def array(self, name: str) -> list:
        """A top-level array (``nodes``, ``accessors``, ...) checked to hold objects; [] when absent."""
        value = self.json.get(name, [])
        if not isinstance(value, list):
            raise self.error(name, f"expected an array, found {type(value).__name__}")
        for position, item in enumerate(value):
            if not isinstance(item, dict):
                raise self.error(f"{name}[{position}]", f"expected an object, found {type(item).__name__}")
        return value

    # ---------------------------------------------------------------- buffers and views

    def buffer_view_bytes(self, view_index: int) -> tuple[memoryview, int | None]:
        """(the view's bytes, byteStride or None)."""
        where = f"bufferViews[{view_index}]"
        view = self.array("bufferViews")[view_index]
        buffer_index = self.index(view, "buffer", where, "buffers")
        offset = self.get(view, "byteOffset", where, int, 0)
        length = self.get(view, "byteLength", where, int)
        stride = self.get(view, "byteStride", where, int, None)
        if offset < 0:
            raise self.error(f"{where}.byteOffset", f"must be >= 0, found {offset}")
        if length < 1:
            raise self.error(f"{where}.byteLength", f"must be >= 1, found {length}")
        if stride is not None and not (4 <= stride <= 252 and stride % 4 == 0):
            raise self.error(f"{where}.byteStride", f"must be a multiple of 4 in 4..252, found {stride}")
        data = self.buffers[buffer_index]
        if offset + length > len(data):
            raise self.error(f"{where}.byteLength",
                             f"view ends at byte {offset + length}, past the end of buffers[{buffer_index}] ({len(data)} bytes)")
        return memoryview(data)[offset:offset + length], stride

    # ---------------------------------------------------------------- accessors

    def accessor(self, index: int, where: str = "") -> np.ndarray:
        """Accessor ``index`` decoded: (count,) + element shape; float32 for floats and normalized
        integers, the component's integer dtype otherwise.  Cached; the caller must not modify it."""
        if index in self._accessor_cache:
            return self._accessor_cache[index]
        accessors = self.array("accessors")
        if not isinstance(index, int) or not 0 <= index < len(accessors):
            raise self.error(where or "accessors", f"accessor index {index!r} out of range ({len(accessors)} accessors)")
        array = self._decode_accessor(index)
        array.setflags(write=False)
        self._accessor_cache[index] = array
        return array

    def _decode_accessor(self, index: int) -> np.ndarray:
        where = f"accessors[{index}]"
        spec = self.array("accessors")[index]
        component = self.get(spec, "componentType", where, int)
        if component not in COMPONENT_TYPES:
            raise self.error(f"{where}.componentType", f"unknown component type {component}; known {sorted(COMPONENT_TYPES)}")
        dtype = COMPONENT_TYPES[component]
        kind = self.get(spec, "type", where, str)
        if kind not in ACCESSOR_TYPES:
            raise self.error(f"{where}.type", f"unknown accessor type {kind!r}; known {', '.join(ACCESSOR_TYPES)}")
        shape = ACCESSOR_TYPES[kind]
        count = self.get(spec, "count", where, int)
        if count < 1:
            raise self.error(f"{where}.count", f"must be >= 1, found {count}")
        normalized = self.get(spec, "normalized", where, bool, False)
        if normalized and dtype.kind == "f" or normalized and component == 5125:
            raise self.error(f"{where}.normalized", f"only 8- and 16-bit integers may be normalized, not componentType {component}")
        element_bytes, column_stride = _element_layout(shape, dtype.itemsize)
        view_index = self.index(spec, "bufferView", where, "bufferViews", None)
        offset = self.get(spec, "byteOffset", where, int, 0)
        if offset < 0 or offset % dtype.itemsize:
            raise self.error(f"{where}.byteOffset", f"must be >= 0 and a multiple of {dtype.itemsize}, found {offset}")
        if view_index is None:
            budget = _ZERO_ACCESSOR_FACTOR * sum(len(b) for b in self.buffers) + _ZERO_ACCESSOR_FLOOR
            if count * element_bytes > budget:
                raise self.error(f"{where}.count",
                                 f"{count} elements ({count * element_bytes} bytes of zeros) is more than the file justifies")
            values = np.zeros((count,) + shape, dtype)
        else:
            data, stride = self.buffer_view_bytes(view_index)
            stride = stride or element_bytes
            if stride < element_bytes:
                raise self.error(f"bufferViews[{view_index}].byteStride",
                                 f"{stride} is smaller than an element of {where} ({element_bytes} bytes)")
            end = offset + stride * (count - 1) + element_bytes
            if end > len(data):
                raise self.error(f"{where}.count", f"{count} elements from byte {offset} with stride {stride} end at byte "
                                                   f"{end}, past bufferViews[{view_index}] ({len(data)} bytes)")
            values = _strided(data, offset, count, stride, shape, dtype, column_stride)
        if "sparse" in spec:
            values = self._apply_sparse(index, spec, values, dtype, shape, element_bytes, column_stride, count)
        if normalized:
            values = normalize_integers(values)
        elif dtype.kind == "f":
            values = np.ascontiguousarray(values)
        return np.ascontiguousarray(values)

    def _apply_sparse(self, index, spec, values, dtype, shape, element_bytes, column_stride, count):
        where = f"accessors[{index}].sparse"
        sparse = self.get(spec, "sparse", f"accessors[{index}]", dict)
        sparse_count = self.get(sparse, "count", where, int)
        if not 1 <= sparse_count <= count:
            raise self.error(f"{where}.count", f"must be 1..{count} (the accessor's count), found {sparse_count}")
        indices_spec = self.get(sparse, "indices", where, dict)
        values_spec = self.get(sparse, "values", where, dict)
        index_type = self.get(indices_spec, "componentType", f"{where}.indices", int)
        if index_type not in (5121, 5123, 5125):
            raise self.error(f"{where}.indices.componentType", f"must be 5121, 5123 or 5125, found {index_type}")
        index_dtype = COMPONENT_TYPES[index_type]
        rows = self._packed(indices_spec, f"{where}.indices", sparse_count, (), index_dtype, index_dtype.itemsize, index_dtype.itemsize)
        replacement = self._packed(values_spec, f"{where}.values", sparse_count, shape, dtype, element_bytes, column_stride)
        rows = rows.astype(np.int64)
        if np.any(rows >= count):
            bad = int(np.argmax(rows >= count))
            raise self.error(f"{where}.indices", f"index [{bad}] = {int(rows[bad])} is past the accessor's count {count}")
        if np.any(np.diff(rows) <= 0):
            raise self.error(f"{where}.indices", "must be strictly increasing")
        values = np.array(values, copy=True)
        values[rows] = replacement
        return values

    def _packed(self, spec, where, count, shape, dtype, element_bytes, column_stride):
        view_index = self.index(spec, "bufferView", where, "bufferViews")
        offset = self.get(spec, "byteOffset", where, int, 0)
        if offset < 0:
            raise self.error(f"{where}.byteOffset", f"must be >= 0, found {offset}")
        data, _ = self.buffer_view_bytes(view_index)
        end = offset + element_bytes * count
        if end > len(data):
            raise self.error(where, f"{count} elements from byte {offset} end at byte {end}, "
                                    f"past bufferViews[{view_index}] ({len(data)} bytes)")
        return _strided(data, offset, count, element_bytes, shape, dtype, column_stride)


def _short(value) -> str:
    text = json.dumps(value) if not isinstance(value, (bytes, bytearray)) else repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _element_layout(shape: tuple[int, ...], itemsize: int) -> tuple[int, int]:
    """(bytes per element, bytes per matrix column): columns start on 4-byte boundaries (spec 3.6.2.4)."""
    if len(shape) < 2:
        size = itemsize * (shape[0] if shape else 1)
        return size, size
    rows, columns = shape
    column_stride = -(-rows * itemsize // 4) * 4
    return column_stride * columns, column_stride


def _strided(data: memoryview, offset: int, count: int, stride: int, shape, dtype, column_stride) -> np.ndarray:
    """A copy of ``count`` elements read every ``stride`` bytes; matrices come out (count, rows, cols)
    from glTF's column-major storage."""
    raw = np.frombuffer(data, dtype=np.uint8)
    if len(shape) < 2:
        components = shape[0] if shape else 1
        view = np.lib.stride_tricks.as_strided(
            raw[offset:].view(np.uint8), shape=(count, components * dtype.itemsize), strides=(stride, 1)
        )
        values = np.ascontiguousarray(view).view(dtype).reshape((count,) + shape)
        return values
    rows, columns = shape
    view = np.lib.stride_tricks.as_strided(
        raw[offset:], shape=(count, columns, rows * dtype.itemsize), strides=(stride, column_stride, 1)
    )
    columns_major = np.ascontiguousarray(view).view(dtype).reshape(count, columns, rows)
    return np.ascontiguousarray(columns_major.transpose(0, 2, 1))


def normalize_integers(values: np.ndarray) -> np.ndarray:
    """Normalized integers to float32: unsigned ``c / (2^n - 1)``, signed ``max(c / (2^(n-1) - 1), -1)``."""
    info = np.iinfo(values.dtype)
    scaled = values.astype(np.float32) / np.float32(info.max)
    return np.maximum(scaled, np.float32(-1.0)) if info.min < 0 else scaled


# -------------------------------------------------------------------- files


#: A URI scheme (``http:``, ``file:``...); one letter is a Windows drive, which the path rule handles.
_URI_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]+:")


def resolve_uri(document: Document, uri: str, where: str) -> tuple[Path | None, bool]:
    """(the regular file a relative ``uri`` names, refused) by ``raster.loaders``' one path rule.

    The URI is percent-decoded and resolved by ``resolve_reference``: only inside the model's folder or
    the document's asset folders; a path outside them (``../../etc/passwd``, ``/etc/passwd``, a symlink
    out) is refused with a ``ReferencePathWarning`` and never opened; a FIFO or device is not a regular
    file and is not found.  A URI with a scheme (``http:``, ``file:``) is refused the same way: we read
    files beside the model and ``data:`` URIs only.  ``refused`` is True when a warning was given."""
    if _URI_SCHEME.match(uri):
        warnings.warn(f"{document.path}: {where} {_short(uri)}: only data: URIs and files beside the model are "
                      "read, not URIs with a scheme; refused, not opened", ReferencePathWarning, stacklevel=3)
        return None, True
    return resolve_reference_or_refusal(document.path, urllib.parse.unquote(uri), document.asset_folders,
                                        what=where)


def read_buffer_file(document: Document, uri: str, where: str) -> bytes:
    """The bytes of the external buffer file ``uri`` names (``resolve_uri``), read by
    ``imaging.io.read_regular_file`` under ``MAX_EXTERNAL_BYTES``; a ``ModelFormatError`` when it is
    missing, refused, not a regular file or too long."""
    resolved, refused = resolve_uri(document, uri, where)
    if resolved is None:
        why = "refused (see the warning)" if refused else "not found as a regular file in the model's folder or the asset paths"
        raise document.error(where, f"buffer file {uri!r} is {why}")
    return read_regular_file(resolved, MAX_EXTERNAL_BYTES, f"buffer file ({where})", error=ModelFormatError)


def decode_data_uri(document: Document, uri: str, where: str, max_bytes: int | None = None) -> bytes | None:
    """The bytes of a ``data:[mime][;base64],...`` URI; None when ``uri`` is not a data URI.

    The decoded length is known from the payload's length before decoding (base64: 3 bytes per 4
    characters; percent-encoded: at most one byte a character), so a payload over ``max_bytes``
    (default ``MAX_EXTERNAL_BYTES``) is refused before a byte is allocated for it."""
    if not uri.startswith("data:"):
        return None
    limit = MAX_EXTERNAL_BYTES if max_bytes is None else max_bytes
    header, comma, payload = uri.partition(",")
    if not comma:
        raise document.error(where, "data URI without a comma")
    base64_encoded = header.endswith(";base64")
    decoded_bound = len(payload) // 4 * 3 if base64_encoded else len(payload)
    if decoded_bound > limit:
        raise document.error(where, f"data URI decodes to up to {decoded_bound} bytes, over the limit of {limit} bytes")
    if base64_encoded:
        try:
            return base64.b64decode(payload, validate=True)
        except (binascii.Error, ValueError) as error:
            raise document.error(where, f"bad base64 in data URI ({error})") from None
    return urllib.parse.unquote_to_bytes(payload)


def _parse_glb(path: Path, data: bytes) -> tuple[bytes, bytes | None]:
    if len(data) < 20:
        raise ModelFormatError(f"{path}: GLB header: file is {len(data)} bytes, shorter than a header and one chunk")
    magic, version, length = struct.unpack_from("<III", data, 0)
    if magic != GLB_MAGIC:
        raise ModelFormatError(f"{path}: GLB header: magic {magic:#x} is not 'glTF'")
    if version != 2:
        raise ModelFormatError(f"{path}: GLB header: version {version}, only 2 is supported")
    if length != len(data):
        raise ModelFormatError(f"{path}: GLB header: length says {length} bytes, the file has {len(data)}")
    position, chunks = 12, []
    while position < length:
        if position + 8 > length:
            raise ModelFormatError(f"{path}: GLB chunk {len(chunks)} at byte {position}: header runs past the end")
        chunk_length, chunk_type = struct.unpack_from("<II", data, position)
        start, end = position + 8, position + 8 + chunk_length
        if end > length:
            raise ModelFormatError(f"{path}: GLB chunk {len(chunks)} at byte {position}: length {chunk_length} runs past the end ({length} bytes)")
        chunks.append((chunk_type, memoryview(data)[start:end]))  # no copy of the binary chunk
        position = end
    if not chunks or chunks[0][0] != CHUNK_JSON:
        raise ModelFormatError(f"{path}: GLB chunk 0: the first chunk must be JSON")
    binary = chunks[1][1] if len(chunks) > 1 and chunks[1][0] == CHUNK_BIN else None
    return chunks[0][1], binary


def read_document(path: str | os.PathLike, asset_folders=()) -> Document:
    """Parse a .gltf or .glb file and load its buffers (external buffers must exist: a missing .bin raises)."""
    path = Path(path)
    data = read_model_bytes(path, "glTF model")  # a regular file under the cap, read without blocking
    glb_bin = None
    if data[:4] == b"glTF":
        json_view, glb_bin = _parse_glb(path, data)
        json_bytes = bytes(json_view)
    else:
        json_bytes = data
    try:
        tree = json.loads(json_bytes.decode("utf-8-sig"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as error:
        raise ModelFormatError(f"{path}: JSON: {error}") from None
    if not isinstance(tree, dict):
        raise ModelFormatError(f"{path}: JSON: the document must be an object, found {type(tree).__name__}")
    document = Document(path=path, json=tree, glb_bin=glb_bin, asset_folders=tuple(Path(f) for f in asset_folders))
    asset = document.get(tree, "asset", "", dict) if "asset" in tree else None
    if asset is None:
        raise document.error("asset", "required field is missing")
    version = document.get(asset, "version", "asset", str)
    if not version.startswith("2."):
        raise document.error("asset.version", f"only glTF 2.x is supported, found {version!r}")
    _check_extensions(document)
    for position, spec in enumerate(document.array("buffers")):
        where = f"buffers[{position}]"
        length = document.get(spec, "byteLength", where, int)
        uri = document.get(spec, "uri", where, str, None)
        if uri is None:
            if position != 0 or glb_bin is None:
                raise document.error(f"{where}.uri", "missing, and there is no GLB binary chunk for it")
            content = glb_bin
        else:
            content = decode_data_uri(document, uri, f"{where}.uri")
            if content is None:
                content = read_buffer_file(document, uri, f"{where}.uri")
        if length < 1 or length > len(content):
            raise document.error(f"{where}.byteLength", f"{length} bytes, but the data holds {len(content)}")
        document.buffers.append(memoryview(content)[:length])
    return document


#: Extensions we read (integer attributes: KHR_mesh_quantization) or that change nothing we draw (unlit).
SUPPORTED_EXTENSIONS = ("KHR_materials_unlit", "KHR_mesh_quantization")


def _check_extensions(document: Document) -> None:
    for key in ("extensionsRequired", "extensionsUsed"):
        value = document.json.get(key, [])
        if not isinstance(value, list) or not all(isinstance(name, str) for name in value):
            raise document.error(key, "expected an array of strings")
    required = [n for n in document.json.get("extensionsRequired", []) if n not in SUPPORTED_EXTENSIONS]
    if required:
        raise document.error("extensionsRequired", f"unsupported required extension(s) {', '.join(required)} "
                                                   f"(tweenlab reads none of Draco, meshopt, KTX2 ...)")
    optional = [n for n in document.json.get("extensionsUsed", []) if n not in SUPPORTED_EXTENSIONS]
    if optional:
        warnings.warn(f"{document.path}: optional extension(s) {', '.join(optional)} ignored", GltfWarning, stacklevel=3)
