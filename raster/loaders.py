"""Choosing a loader by suffix, reading texture images, and finding a texture a model names.

Texture paths in model files were written on someone else's machine: MS3D files made on
Windows say ``.\\jeep1.jpg`` or ``C:\\models\\JEEP1.JPG``.  ``resolve_reference`` turns such a
string into a file beside the model, matching each path component exactly first and
case-insensitively second, and as a last resort the bare file name in the model's folder.

Model files are hostile input.  A reference resolves only inside the model's folder or a folder
the user names (``asset_paths``, the commands' ``--asset-path``): ``/etc/passwd``, ``..\\..\\x.jpg``
or a symlink out of the folder is refused with a ``ReferencePathWarning`` and never opened.  Model,
MTL and texture files are read only when they are regular files under a size cap, without blocking
(``read_model_bytes``, ``imaging.io.read_regular_file``), and a texture only within its pixel budget
(``imaging.io.ImageBudget``), checked from its header.
A texture that cannot be found or decoded is not fatal: a warning, and a magenta/black checker
(``checker_texture``) that no real texture looks like, with ``Material.texture_missing`` set.
"""
from __future__ import annotations

import os
import re
import stat
import warnings
from pathlib import Path, PurePosixPath
from typing import Sequence

import numpy as np
from PIL import Image, UnidentifiedImageError

from imaging.errors import ImageError
from imaging.io import ImageBudget, open_image_bytes_checked, open_image_checked, read_regular_file

from .mesh import Material, Mesh, ModelFormatError

#: Suffixes load_model knows, lower case.
MODEL_SUFFIXES = (".ms3d", ".obj", ".gltf", ".glb")

_WINDOWS_DRIVE = re.compile(r"^[A-Za-z]:")

#: Largest model file read (bytes): 256 MiB, checked before reading; pass ``max_bytes`` to raise it.
MAX_MODEL_BYTES = 256 * 2**20
#: Largest material library (MTL) read.
MAX_MTL_BYTES = 16 * 2**20


class ModelWarning(UserWarning):
    """A model file is readable but incomplete (a material library or material it names is missing)."""


class MissingTextureWarning(ModelWarning):
    """A model names a texture that cannot be found or decoded; a checker stands in for it."""


class ReferencePathWarning(ModelWarning):
    """A model names a file outside its folder and the asset paths: refused, never opened."""


def load_model(path: str | os.PathLike, asset_paths: Sequence[str | os.PathLike] = ()) -> Mesh:
    """Read a model file, choosing the loader by its suffix (``.ms3d``, ``.obj``, ``.gltf`` or ``.glb``, any
    case); ``"default"`` is the embedded jeep.

    The files it names (textures, material libraries, buffers) resolve inside its folder or ``asset_paths``
    only (``resolve_reference``)."""
    # NB: imported here, not at the top, because both loaders import this module's texture helpers.
    from .ms3d import load_ms3d
    from .obj import load_obj

    if isinstance(path, str) and path == "default":  # the embedded jeep, as spec files name it
        from .jeep import load_default_jeep
        return load_default_jeep()
    model_path = Path(path)
    suffix = model_path.suffix.lower()
    if suffix == ".ms3d":
        return load_ms3d(model_path, asset_paths)
    if suffix == ".obj":
        return load_obj(model_path, asset_paths)
    if suffix in (".gltf", ".glb"):
        from .gltf_scene import load_gltf

        return load_gltf(model_path, asset_paths)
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


def read_texture(path: str | os.PathLike | None, *, model: str = "",
                 budget: ImageBudget | None = None) -> tuple[np.ndarray, bool]:
    """(image, missing): the texture at ``path``, or the checker and True after a warning naming ``model``.

    Only a regular file is read, and only an image within ``budget`` (``imaging.io.ImageBudget``,
    checked from its header) is decoded: a decompression bomb costs its header, not its pixels."""
    where = f"{model}: " if model else ""
    if path is None:
        warnings.warn(f"{where}texture not found; using a checker fallback", MissingTextureWarning, stacklevel=3)
        return checker_texture(), True
    return _decode_texture(lambda: open_image_checked(path, budget), os.fspath(path), where)


def read_texture_bytes(data: bytes | memoryview, name: str, *, model: str = "",
                       budget: ImageBudget | None = None) -> tuple[np.ndarray, bool]:
    """(image, missing) for an encoded image held in memory (a glTF bufferView or data URI) called ``name``:
    the same checks and fallback as ``read_texture`` (its length and header within ``budget`` before decoding)."""
    where = f"{model}: " if model else ""
    return _decode_texture(lambda: open_image_bytes_checked(data, name, budget), name, where)


def _decode_texture(open_checked, name: str, where: str) -> tuple[np.ndarray, bool]:
    try:
        with open_checked() as image:
            image.load()
            return image_to_array(image), False
    except (OSError, UnidentifiedImageError, ValueError, SyntaxError, ImageError, MemoryError,
            Image.DecompressionBombError) as error:
        warnings.warn(f"{where}cannot read texture {name!r} ({error}); using a checker fallback",
                      MissingTextureWarning, stacklevel=4)
        return checker_texture(), True


def _match_component(folder: Path, name: str) -> Path | None:
    """``folder / name`` if it exists, else the one entry of ``folder`` whose name matches ignoring case."""
    exact = folder / name
    if os.path.lexists(exact):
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
    """Follow ``parts`` (no ``..``) down from ``folder``, each matched by ``_match_component``; a regular file or None.

    Only ``stat`` and ``listdir`` touch the file system here: nothing is opened.
    """
    current = folder
    for part in parts:
        if part in ("", "."):
            continue
        found = _match_component(current, part)
        if found is None:
            return None
        current = found
    try:
        return current if stat.S_ISREG(os.stat(current).st_mode) else None
    except OSError:
        return None


def _within(path: str, root: str) -> bool:
    """True when the absolute, normalised ``path`` is ``root`` or below it."""
    try:
        return os.path.commonpath([path, root]) == root
    except ValueError:  # different drives (Windows)
        return False


def reference_roots(model_path: str | os.PathLike, asset_paths: Sequence[str | os.PathLike] = ()) -> list[str]:
    """The folders a model's references may resolve into: the model's own folder, then ``asset_paths``
    (each made absolute with symlinks resolved)."""
    roots = [os.path.realpath(Path(model_path).parent)]
    for folder in asset_paths:
        real = os.path.realpath(folder)
        if real not in roots:
            roots.append(real)
    return roots


def resolve_reference(model_path: str | os.PathLike, name: str, asset_paths: Sequence[str | os.PathLike] = (), *,
                      relative_to: str | os.PathLike | None = None, what: str = "texture") -> Path | None:
    """The regular file a model's reference ``name`` (a texture, ``mtllib``, ``map_Kd``...) names, or None.

    The rule every loader follows (MS3D, OBJ/MTL, glTF): a reference resolves only inside the
    model's folder or one of ``asset_paths`` (the ``--asset-path`` folders); anything else is
    refused with a ``ReferencePathWarning`` naming the path, and never opened (not even
    ``stat``-ed).  ``name`` may use Windows separators and drive letters and differ in case from
    the file on disk.  Tried in order, each inside the allowed folders only:

    1. ``name`` relative to ``relative_to``'s folder (default: the model's; an MTL's textures are
       relative to the MTL), ``..`` resolved lexically; an absolute POSIX path as it is;
    2. the same path with leading components dropped one at a time, under each allowed folder
       (``C:\\Users\\art\\maps\\jeep.png`` finds ``maps/jeep.png``, then ``jeep.png``).

    A file found through a symbolic link that leads outside the allowed folders is refused too.
    Returns the path as found (not the symlink-resolved one).  Cost: a few ``stat``/``listdir``.
    """
    return _resolve(model_path, name, asset_paths, relative_to, what)[0]


def resolve_reference_or_refusal(model_path, name: str, asset_paths=(), *, relative_to=None,
                                 what: str = "texture") -> tuple[Path | None, bool]:
    """``(resolve_reference(...), refused)``: ``refused`` is True when a ``ReferencePathWarning`` was given,
    so that a caller does not add a second warning ("not found") for the same name."""
    return _resolve(model_path, name, asset_paths, relative_to, what)


def _resolve(model_path, name, asset_paths, relative_to, what) -> tuple[Path | None, bool]:
    """``resolve_reference`` and whether it refused (warned about) the name."""
    text = name.strip().replace("\\", "/")
    if not text or "\0" in text:
        return None, False
    roots = reference_roots(model_path, asset_paths)
    base = os.path.realpath(Path(model_path if relative_to is None else relative_to).parent)
    drive_absolute = bool(_WINDOWS_DRIVE.match(text))
    stripped = _WINDOWS_DRIVE.sub("", text)
    candidates: list[tuple[str, list[str]]] = []
    literal_outside = False
    if not drive_absolute:
        literal = os.path.normpath(stripped if stripped.startswith("/") else os.path.join(base, stripped))
        inside = [root for root in roots if _within(literal, root)]
        if inside:
            root = inside[0]
            candidates.append((root, list(PurePosixPath(os.path.relpath(literal, root)).parts)))
        else:
            literal_outside = True
    # Made on another machine: keep dropping leading components (C:, Users, art, ...) until what
    # is left exists under an allowed folder; the last try is the bare file name.
    relative = [part for part in PurePosixPath(stripped).parts if part not in ("", ".", "..", "/")]
    for root in dict.fromkeys([base] + roots if _any_within(base, roots) else roots):
        for start in range(len(relative)):
            candidates.append((root, relative[start:]))
    refused_link = None
    for root, parts in candidates:
        found = _walk(Path(root), parts)
        if found is None:
            continue
        if any(_within(os.path.realpath(found), allowed) for allowed in roots):
            return found, False
        refused_link = found
    if literal_outside or refused_link is not None:
        shown = os.fspath(refused_link) if refused_link is not None else name
        warnings.warn(f"{os.fspath(model_path)}: {what} {shown!r} is outside the model's folder {roots[0]!r}"
                      + (f" and the asset paths {roots[1:]!r}" if len(roots) > 1 else "")
                      + "; refused, not opened (name its folder with --asset-path to allow it)",
                      ReferencePathWarning, stacklevel=4)
        return None, True
    return None, False


def _any_within(path: str, roots: list[str]) -> bool:
    return any(_within(path, root) for root in roots)


def resolve_texture_path(model_path: str | os.PathLike, texture_file: str,
                         asset_paths: Sequence[str | os.PathLike] = ()) -> Path | None:
    """``resolve_reference`` for a texture named by the model at ``model_path`` (kept for its callers)."""
    return resolve_reference(model_path, texture_file, asset_paths)


def read_model_bytes(path: str | os.PathLike, what: str = "model", max_bytes: int | None = None) -> bytes:
    """The bytes of a model (or MTL, spec...) file: a regular file of at most ``max_bytes``
    (default ``MAX_MODEL_BYTES``), read without blocking (``imaging.io.read_regular_file``);
    anything else is a ``ModelFormatError`` naming the path."""
    return read_regular_file(path, MAX_MODEL_BYTES if max_bytes is None else max_bytes, f"{what} file",
                             error=ModelFormatError)


def attach_texture(material: Material, model_path: str | os.PathLike, asset_paths: Sequence[str | os.PathLike] = (),
                   *, relative_to: str | os.PathLike | None = None) -> None:
    """Resolve and load ``material.texture_file`` (and resolve its alpha map) in place, by ``resolve_reference``.

    No texture named: nothing loaded, not missing.  Named but absent or unreadable: a
    ``MissingTextureWarning``, the checker fallback and ``texture_missing = True``.
    """
    if material.alphamap_file.strip():
        alphamap = resolve_reference(model_path, material.alphamap_file, asset_paths, relative_to=relative_to,
                                     what="alpha map")
        material.alphamap_path = None if alphamap is None else os.fspath(alphamap)
    if not material.texture_file.strip():
        return
    resolved, refused = resolve_reference_or_refusal(model_path, material.texture_file, asset_paths,
                                                     relative_to=relative_to)
    if resolved is None:
        material.texture, material.texture_missing, material.texture_path = checker_texture(), True, None
        if refused:  # the ReferencePathWarning named it already
            return
        warnings.warn(
            f"{os.fspath(model_path)}: material {material.name!r} names texture {material.texture_file!r}, "
            f"which is not in the model's folder or the asset paths (also tried ignoring case); using a checker fallback",
            MissingTextureWarning, stacklevel=3,
        )
        return
    material.texture_path = os.fspath(resolved)
    material.texture, material.texture_missing = read_texture(resolved, model=os.fspath(relative_to or model_path))
