"""glTF materials and images: baseColorFactor, baseColorTexture with its UV set and sampler.

``pbrMetallicRoughness.baseColorFactor`` is the diffuse colour; ``baseColorTexture`` gives the image
(PNG/JPEG from a bufferView, a data URI or a file beside the model, each within the image budget
``imaging.io.ImageBudget`` checked from its header) and the UV set (``texCoord``).
The factor is baked into the texture at load time (``bake_factor``: texel x factor in the
texture's own dtype, rounded half up, clipped to its range), so the renderer, which shows the texel,
draws glTF's base colour; an untextured material gets the factor as its diffuse colour (which the
renderer shows), a missing image's checker is left unbaked (it marks the gap).  Samplers map onto our modes: wrap
10497 -> repeat, 33071 -> clamp, 33648 (mirrored) -> repeat with a warning; magFilter 9728 ->
nearest, a mipmapped minFilter -> trilinear, else bilinear; a texture without a sampler has no
modes of its own (the commands use bilinear / repeat).  An image that is missing, refused or
undecodable gives a warning and the checker (``texture_missing``).  Our own material fields, as
``save_gltf`` writes them in ``extras.tweenlab``, are restored.
"""
from __future__ import annotations

import os
import warnings

import numpy as np

from imaging.io import ImageBudget

from .gltf_container import Document, GltfWarning, decode_data_uri, resolve_uri
from .loaders import MissingTextureWarning, checker_texture, read_texture, read_texture_bytes
from .mesh import Material, ModelFormatError

WRAP_MODES = {10497: "repeat", 33071: "clamp", 33648: "repeat"}


def _read_image(document: Document, index: int, budget: ImageBudget) -> tuple[np.ndarray, bool, str]:
    """(image, missing, texture_file) for images[index].

    A file goes through ``raster.loaders``' path rule (``resolve_uri``) and ``read_texture``; bytes from a
    bufferView or a data URI through ``read_texture_bytes``: either way the image's header is checked
    against ``budget`` (``imaging.io.ImageBudget``) before a pixel is decoded, and a data URI longer than
    the budget's ``file_bytes`` is refused before it is decoded from base64."""
    where = f"images[{index}]"
    spec = document.array("images")[index]
    uri = document.get(spec, "uri", where, str, None)
    name = document.get(spec, "name", where, str, "")
    label = name or (uri if uri and not uri.startswith("data:") else "") or where
    model = os.fspath(document.path)
    if uri is not None and uri.startswith("data:"):
        try:
            data = decode_data_uri(document, uri, f"{where}.uri", budget.file_bytes)
        except ModelFormatError as error:  # an image is not fatal: the checker stands in
            warnings.warn(f"{error}; using a checker fallback", MissingTextureWarning, stacklevel=4)
            return checker_texture(), True, label
        image, missing = read_texture_bytes(data, f"{where}.uri (data URI)", model=model, budget=budget)
        return image, missing, label
    if uri is not None:
        resolved, refused = resolve_uri(document, uri, f"{where}.uri")
        if resolved is None:
            if not refused:  # a refusal was one warning already
                warnings.warn(f"{document.path}: {where}: image {label!r} not found in the model's folder or the "
                              "asset paths; using a checker fallback", GltfWarning, stacklevel=4)
            return checker_texture(), True, label
        image, missing = read_texture(resolved, model=model, budget=budget)
        return image, missing, label
    if "bufferView" in spec:
        view = document.index(spec, "bufferView", where, "bufferViews")
        data, _ = document.buffer_view_bytes(view)
        image, missing = read_texture_bytes(data, f"{where} (bufferViews[{view}])", model=model, budget=budget)
        return image, missing, label
    raise document.error(where, "has neither uri nor bufferView")


def read_materials(document: Document):
    """(materials, texCoord set per material, (filter, wrap) per material or None)."""
    materials, uv_sets, modes = [], [], []
    images: dict[int, tuple] = {}
    budget = ImageBudget.default()
    for index, spec in enumerate(document.array("materials")):
        where = f"materials[{index}]"
        name = document.get(spec, "name", where, str, "") or f"material{index}"
        pbr = document.get(spec, "pbrMetallicRoughness", where, dict, {})
        factor = document.numbers(pbr, "baseColorFactor", f"{where}.pbrMetallicRoughness", 4, np.ones(4))
        material = Material(name=name, diffuse=factor.astype(np.float32))
        was_missing = _restore_extras(document, material, spec, where)
        uv_set, mode = 0, None
        info = document.get(pbr, "baseColorTexture", f"{where}.pbrMetallicRoughness", dict, None)
        if info is not None:
            info_where = f"{where}.pbrMetallicRoughness.baseColorTexture"
            texture_index = document.index(info, "index", info_where, "textures")
            uv_set = document.get(info, "texCoord", info_where, int, 0)
            texture = document.array("textures")[texture_index]
            texture_where = f"textures[{texture_index}]"
            source = document.index(texture, "source", texture_where, "images", None)
            mode = _sampler_mode(document, document.index(texture, "sampler", texture_where, "samplers", None))
            if source is None:
                warnings.warn(f"{document.path}: {texture_where} has no source image (an extension?); untextured",
                              GltfWarning, stacklevel=3)
            else:
                if source not in images:
                    images[source] = _read_image(document, source, budget)
                image, missing, label = images[source]
                missing = missing or was_missing
                if not missing:
                    image = bake_factor(image, factor)
                material.texture, material.texture_missing, material.texture_file = image, missing, label
        materials.append(material)
        uv_sets.append(uv_set)
        modes.append(mode)
    return materials, uv_sets, modes


def bake_factor(texture: np.ndarray, factor: np.ndarray) -> np.ndarray:
    """glTF's base colour ``texel x baseColorFactor`` as a texture of the same shape and dtype.

    Integer textures: ``floor(texel * factor + 0.5)`` clipped to the dtype's range (round half up, so
    the result is within half a level of the exact product); float textures: the plain product.
    A 3-channel texture takes the factor's RGB; 4 channels take all four.  All-ones factors return
    the texture itself (no copy).  Cost: one multiply per texel channel.
    """
    channels = texture.shape[-1] if texture.ndim == 3 else 1
    scale = np.asarray(factor, np.float64)[:channels] if texture.ndim == 3 else np.asarray(factor, np.float64)[:1]
    if np.all(scale == 1.0):
        return texture
    product = texture.astype(np.float64) * scale
    if np.issubdtype(texture.dtype, np.integer):
        info = np.iinfo(texture.dtype)
        product = np.clip(np.floor(product + 0.5), info.min, info.max)
    return np.ascontiguousarray(product.astype(texture.dtype))


def _restore_extras(document: Document, material: Material, spec: dict, where: str) -> bool:
    """Our own material fields, as ``save_gltf`` keeps them in ``extras.tweenlab`` (other files have none);
    True when the written material's texture was the missing-texture checker."""
    extras = spec.get("extras")
    ours = extras.get("tweenlab") if isinstance(extras, dict) else None
    if not isinstance(ours, dict):
        return False
    where = f"{where}.extras.tweenlab"
    for key in ("diffuse", "ambient", "specular", "emissive"):
        value = document.numbers(ours, key, where, 4, None)
        if value is not None:
            setattr(material, key, value.astype(np.float32))
    for key, kind in (("shininess", float), ("transparency", float), ("alphamap_file", str), ("mode", int)):
        value = document.get(ours, key, where, kind, None)
        if value is not None:
            setattr(material, key, value)
    return bool(document.get(ours, "texture_missing", where, bool, False))


def _sampler_mode(document: Document, index: int | None) -> tuple[str, str] | None:
    """(filter, wrap) of samplers[index]; None for a texture that names no sampler (the commands then
    use their own defaults, bilinear / repeat)."""
    if index is None:
        return None
    where = f"samplers[{index}]"
    spec = document.array("samplers")[index]
    wraps = []
    for key in ("wrapS", "wrapT"):
        value = document.get(spec, key, where, int, 10497)
        if value not in WRAP_MODES:
            raise document.error(f"{where}.{key}", f"unknown wrap mode {value}; known {sorted(WRAP_MODES)}")
        if value == 33648:
            warnings.warn(f"{document.path}: {where}.{key}: MIRRORED_REPEAT is drawn as repeat", GltfWarning, stacklevel=4)
        wraps.append(WRAP_MODES[value])
    mag = document.get(spec, "magFilter", where, int, 9729)
    minify = document.get(spec, "minFilter", where, int, 9987)
    if mag == 9728:
        texture_filter = "nearest"
    elif minify in (9984, 9985, 9986, 9987):
        texture_filter = "trilinear"
    else:
        texture_filter = "bilinear"
    return texture_filter, "clamp" if "clamp" in wraps else "repeat"
