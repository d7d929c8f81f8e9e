"""Choosing a loader by suffix, reading texture images, and finding a texture a model names.

Texture paths in model files were written on someone else's machine: MS3D files made on
Windows say ``.\\jeep1.jpg`` or ``C:\\models\\JEEP1.JPG``.  ``resolve_texture_path`` turns such a
string into a file beside the model, matching each path component exactly first and
case-insensitively second, and as a last resort the bare file name in the model's folder.
A texture that cannot be found or decoded is not fatal: a warning, and a magenta/black checker
(``checker_texture``) that no real texture looks like, with ``Material.texture_missing`` set.
"""
from __future__ import annotations

import os
import re
import warnings
from pathlib import Path, PurePosixPath

import numpy as np
from PIL import Image, UnidentifiedImageError

from .mesh import Material, Mesh, ModelFormatError

#: Suffixes load_model knows, lower case.
MODEL_SUFFIXES = (".ms3d", ".obj", ".gltf", ".glb")

_WINDOWS_DRIVE = re.compile(r"^[A-Za-z]:")


class ModelWarning(UserWarning):
    """A model file is readable but incomplete (a material library or material it names is missing)."""


class MissingTextureWarning(ModelWarning):
    """A model names a texture that cannot be found or decoded; a checker stands in for it."""


def load_model(path: str | os.PathLike) -> Mesh:
    """Read a model file, choosing the loader by its suffix (``.ms3d`` or ``.obj``, any case); ``"default"``
    is the embedded jeep."""
    # NB: imported here, not at the top, because both loaders import this module's texture helpers.
    from .ms3d import load_ms3d
    from .obj import load_obj

    if isinstance(path, str) and path == "default":  # the embedded jeep, as spec files name it
        from .jeep import load_default_jeep
        return load_default_jeep()
    model_path = Path(path)
    suffix = model_path.suffix.lower()
    if suffix == ".ms3d":
        return load_ms3d(model_path)
    if suffix == ".obj":
        return load_obj(model_path)
    if suffix in (".gltf", ".glb"):
        from .gltf_scene import load_gltf

        return load_gltf(model_path)
    raise ModelFormatError(f"{model_path}: unknown model suffix {model_path.suffix!r}; expected one of {', '.join(MODEL_SUFFIXES)}")


def checker_texture(size: int = 64, squares: int = 8) -> np.ndarray:
    """The missing-texture fallback: a (size, size, 3) uint8 magenta/black checker of squares x squares cells."""
    cell = np.arange(size) * squares // size
    magenta = (cell[:, None] + cell[None, :]) % 2 == 0
    image = np.zeros((size, size, 3), np.uint8)
    image[magenta] = (255, 0, 255)
    return image


def image_to_array(image: Image.Image) -> np.ndarray:
    """A Pillow image as (H, W, 3) or (H, W, 4) uint8, row 0 at the top.

    Palette images keep their transparency as alpha; greyscale becomes grey RGB; integer
    greyscale (16-bit, and 32-bit read as 16-bit) is divided by 257 (65535 -> 255) and float
    greyscale (0..1) multiplied by 255, then rounded and clipped to 0..255.
    """
    mode = image.mode
    if mode == "P":
        image = image.convert("RGBA" if "transparency" in image.info else "RGB")
    elif mode in ("LA", "PA", "RGBa", "La"):
        image = image.convert("RGBA")
    elif mode in ("I;16", "I;16B", "I;16L", "I;16N", "I", "F"):
        values = np.asarray(image, dtype=np.float64)
        scale = 255.0 if mode == "F" else 1.0 / 257.0
        grey = np.clip(np.rint(values * scale), 0, 255).astype(np.uint8)
        return np.ascontiguousarray(np.repeat(grey[:, :, None], 3, axis=2))
    elif mode != "RGBA" and mode != "RGB":
        image = image.convert("RGB")
    return np.ascontiguousarray(np.asarray(image, dtype=np.uint8))


def load_texture(path: str | os.PathLike) -> np.ndarray:
    """Read a texture image as (H, W, 3|4) uint8, row 0 at the top (see ``image_to_array``).

    A file that is missing or cannot be decoded gives a ``MissingTextureWarning`` and the
    ``checker_texture`` fallback instead of an exception; use ``read_texture`` to also learn
    whether the fallback was used.
    """
    return read_texture(path)[0]


def read_texture(path: str | os.PathLike | None, *, model: str = "") -> tuple[np.ndarray, bool]:
    """(image, missing): the texture at ``path``, or the checker and True after a warning naming ``model``."""
    where = f"{model}: " if model else ""
    if path is None:
        warnings.warn(f"{where}texture not found; using a checker fallback", MissingTextureWarning, stacklevel=3)
        return checker_texture(), True
    try:
        with Image.open(path) as image:
            image.load()
            return image_to_array(image), False
    except (OSError, UnidentifiedImageError, ValueError, Image.DecompressionBombError) as error:
        warnings.warn(f"{where}cannot read texture {os.fspath(path)!r} ({error}); using a checker fallback",
                      MissingTextureWarning, stacklevel=3)
        return checker_texture(), True


def _match_component(folder: Path, name: str) -> Path | None:
    """``folder / name`` if it exists, else the one entry of ``folder`` whose name matches ignoring case."""
    exact = folder / name
    if exact.exists():
        return exact
    try:
        entries = sorted(os.listdir(folder))
    except OSError:
        return None
    wanted = name.casefold()
    for entry in entries:
        if entry.casefold() == wanted:
            return folder / entry
    return None


def _walk(folder: Path, parts: list[str]) -> Path | None:
    """Follow ``parts`` from ``folder`` one component at a time, each matched by ``_match_component``."""
    current = folder
    for part in parts:
        if part in ("", "."):
            continue
        if part == "..":
            current = current.parent
            continue
        found = _match_component(current, part)
        if found is None:
            return None
        current = found
    return current if current.is_file() else None


def resolve_texture_path(model_path: str | os.PathLike, texture_file: str) -> Path | None:
    """Find the file a model's texture string names, or None.

    ``texture_file`` may use Windows separators and drive letters and differ in case from the
    file on disk.  Tried in order: the path relative to the model's folder (absolute POSIX
    paths as they are), then the same path with leading components dropped one at a time
    (``C:\\Users\\art\\maps\\jeep.png`` finds ``maps/jeep.png``, then ``jeep.png`` beside the model).
    """
    text = texture_file.strip().replace("\\", "/")
    if not text:
        return None
    folder = Path(model_path).parent
    drive_absolute = bool(_WINDOWS_DRIVE.match(text))
    parts = list(PurePosixPath(_WINDOWS_DRIVE.sub("", text)).parts)
    if not drive_absolute:
        if text.startswith("/"):
            found = _walk(Path("/"), parts[1:])
        else:
            found = _walk(folder, parts)
        if found is not None:
            return found
    # Made on another machine: keep dropping leading components (C:, Users, art, ...) until what
    # is left exists under the model's folder; the last try is the bare file name.
    relative = [part for part in parts if part not in ("", ".", "..", "/")]
    for start in range(len(relative)):
        found = _walk(folder, relative[start:])
        if found is not None:
            return found
    return None


def attach_texture(material: Material, model_path: str | os.PathLike) -> None:
    """Resolve and load ``material.texture_file`` (and resolve its alpha map) in place.

    No texture named: nothing loaded, not missing.  Named but absent or unreadable: a
    ``MissingTextureWarning``, the checker fallback and ``texture_missing = True``.
    """
    if material.alphamap_file.strip():
        alphamap = resolve_texture_path(model_path, material.alphamap_file)
        material.alphamap_path = None if alphamap is None else os.fspath(alphamap)
    if not material.texture_file.strip():
        return
    resolved = resolve_texture_path(model_path, material.texture_file)
    if resolved is None:
        warnings.warn(
            f"{os.fspath(model_path)}: material {material.name!r} names texture {material.texture_file!r}, "
            f"which is not beside the model (also tried ignoring case); using a checker fallback",
            MissingTextureWarning, stacklevel=3,
        )
        material.texture, material.texture_missing, material.texture_path = checker_texture(), True, None
        return
    material.texture_path = os.fspath(resolved)
    material.texture, material.texture_missing = read_texture(resolved, model=os.fspath(model_path))
