"""Image files in and out (Pillow), with modes converted once, at the boundary.

``load_image`` returns (H, W, 3) or (H, W, 4) uint8: RGB and RGBA as they are;
grey (L, LA) and bilevel (1) replicated to RGB(A), which loses nothing; palette
(P, PA) and CMYK converted to RGB(A) with a warning that says so (CMYK through
Pillow's naive ``R = 255 - C - K``-style conversion, no colour profile); every
other mode (16-bit, 32-bit integer, float, YCbCr, LAB, HSV...) is refused rather
than silently truncated to 8 bits.

Files that are not files, and bombs.  ``read_regular_file`` reads a path only when it is a regular
file (a FIFO, a device such as ``/dev/zero`` or a socket is refused before it is opened), with its
size checked against a cap before reading and a non-blocking open, so no read can hang (procfs files
that claim to be regular but would block, such as ``/proc/kmsg``, fail instead of waiting).  An image
is then checked against an ``ImageBudget`` from its header, before Pillow decodes a pixel: a
157 KB PNG that claims 9000 x 9000 16-bit pixels is refused, not decoded into a gigabyte.
"""
from __future__ import annotations

import errno
import io
import os
import re
import stat
import warnings
from dataclasses import dataclass

import numpy as np

from .atomic import atomic_output
from .errors import ImageError
from .resample import MAX_SIDE, MAX_WORKING_BYTES

#: Environment variable that raises (or lowers) the default image budget's pixel count, e.g. ``2e8``.
MAX_PIXELS_VARIABLE = "TWEENLAB_MAX_IMAGE_PIXELS"


@dataclass(frozen=True)
class ImageBudget:
    """The largest image we decode, checked from the file's header before decoding.

    max_side    pixels per side (``imaging.MAX_SIDE``, the resizer's output limit)
    max_pixels  width x height; the default, 2**26 (67 M, e.g. 8192 x 8192), keeps an RGB uint8
                texture with its mip chain and packed copy (about 13 bytes a texel) under 1 GiB
    max_bytes   decoded bytes (width x height x bands x bytes per band), at most the resizer's
                float32 working image ``imaging.MAX_WORKING_BYTES``
    file_bytes  bytes of the file itself (the compressed stream), checked before reading
    """

    max_side: int = MAX_SIDE
    max_pixels: int = 2**26
    max_bytes: int = MAX_WORKING_BYTES
    file_bytes: int = 512 * 2**20

    @classmethod
    def default(cls) -> "ImageBudget":
        """The default budget, with ``max_pixels`` taken from $TWEENLAB_MAX_IMAGE_PIXELS when it is set."""
        text = os.environ.get(MAX_PIXELS_VARIABLE, "").strip()
        if not text:
            return cls()
        try:
            pixels = int(float(text))
        except (ValueError, OverflowError):
            raise ImageError(f"${MAX_PIXELS_VARIABLE}={text!r}: expected a number of pixels") from None
        if pixels < 1:
            raise ImageError(f"${MAX_PIXELS_VARIABLE}={text!r}: must be at least 1")
        return cls(max_pixels=pixels, max_bytes=max(cls.max_bytes, pixels * 8))

    def check(self, width: int, height: int, mode: str, where: str) -> None:
        """Refuse an image whose header says it is larger than this budget (names the limit and how to raise it)."""
        bands = {"1": 1, "L": 1, "P": 1, "I;16": 2, "I;16B": 2, "I;16L": 2, "I;16N": 2, "LA": 2, "PA": 2, "I": 4,
                 "F": 4, "RGB": 3, "YCbCr": 3, "LAB": 3, "HSV": 3, "RGBA": 4, "RGBa": 4, "RGBX": 4, "CMYK": 4}
        decoded = width * height * bands.get(mode, 8)
        how = (f"raise it with ${MAX_PIXELS_VARIABLE} (now {self.max_pixels}) or an ImageBudget")
        if width > self.max_side or height > self.max_side:
            raise ImageError(f"{where}: image of {width}x{height} pixels exceeds {self.max_side} pixels per side "
                             "(imaging.MAX_SIDE, the largest side any image of the project has)")
        if width * height > self.max_pixels:
            raise ImageError(f"{where}: image of {width}x{height} = {width * height} pixels exceeds the budget of "
                             f"{self.max_pixels} pixels; {how}")
        if decoded > self.max_bytes:
            raise ImageError(f"{where}: image of {width}x{height} ({mode}) decodes to {decoded} bytes, over the budget "
                             f"of {self.max_bytes} bytes; {how}")


def read_regular_file(path: str | os.PathLike, max_bytes: int, what: str = "file", error: type = ImageError) -> bytes:
    """The bytes of ``path`` if it is a regular file of at most ``max_bytes``; else ``error`` naming the path.

    The path is ``stat``-ed first (following symlinks) and anything but a regular file (FIFO, device,
    socket, folder) is refused without being opened.  The open is non-blocking (``O_NONBLOCK``), the
    opened file is checked again (``fstat``: no swap between stat and open), and the read stops one
    byte past the cap, so a file whose size the kernel does not report (procfs) cannot grow the read
    either.  Cost: one read of the file; memory at most ``max_bytes + 1``.
    """
    name = os.fspath(path)
    try:
        info = os.stat(name)
    except FileNotFoundError:
        raise error(f"{name}: cannot read the {what}: no such file") from None
    except OSError as failure:
        raise error(f"{name}: cannot read the {what}: {failure.strerror or failure}") from None
    if not stat.S_ISREG(info.st_mode):
        raise error(f"{name}: the {what} is not a regular file ({_file_kind(info.st_mode)}); refused without opening it")
    if info.st_size > max_bytes:
        raise error(f"{name}: the {what} has {info.st_size} bytes, over the limit of {max_bytes} bytes")
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_BINARY", 0)
    try:
        descriptor = os.open(name, flags)
    except OSError as failure:
        raise error(f"{name}: cannot open the {what}: {failure.strerror or failure}") from None
    try:
        opened = os.fstat(descriptor)
        if not stat.S_ISREG(opened.st_mode):
            raise error(f"{name}: the {what} is not a regular file ({_file_kind(opened.st_mode)})")
        chunks, total = [], 0
        while True:
            try:
                chunk = os.read(descriptor, min(1 << 20, max_bytes + 1 - total))
            except OSError as failure:
                if failure.errno in (errno.EAGAIN, errno.EWOULDBLOCK):
                    raise error(f"{name}: reading the {what} would block; refused") from None
                raise error(f"{name}: cannot read the {what}: {failure.strerror or failure}") from None
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > max_bytes:
                raise error(f"{name}: the {what} is longer than the limit of {max_bytes} bytes")
        return b"".join(chunks)
    finally:
        os.close(descriptor)


def _file_kind(mode: int) -> str:
    for test, kind in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return "not a regular file"


def open_image_checked(path: str | os.PathLike, budget: ImageBudget | None = None):
    """A Pillow image of the regular file ``path``, its header checked against ``budget``, not yet decoded.

    Raises ``ImageError`` for a file that is not a regular file, too long, not an image, or over budget.
    The caller decodes it (``image.load()``) inside a ``with`` block.
    """
    budget = ImageBudget.default() if budget is None else budget
    name = os.fspath(path)
    return open_image_bytes_checked(read_regular_file(name, budget.file_bytes, "image file"), name, budget)


def open_image_bytes_checked(data: bytes | memoryview, name: str, budget: ImageBudget | None = None):
    """A Pillow image of the encoded bytes ``data`` (an image embedded in a model: a glTF bufferView or
    data URI), checked like a file by ``open_image_checked``: at most ``budget.file_bytes`` long, and its
    header within ``budget`` before a pixel is decoded.  ``name`` says where the bytes came from."""
    from PIL import Image, UnidentifiedImageError

    budget = ImageBudget.default() if budget is None else budget
    if len(data) > budget.file_bytes:
        raise ImageError(f"{name}: the image has {len(data)} bytes, over the limit of {budget.file_bytes} bytes")
    try:
        # Pillow's own bomb check stays on as a second net; ours comes first, with the budget's numbers.
        image = Image.open(io.BytesIO(data))
    except UnidentifiedImageError:
        raise ImageError(f"{name}: not an image file Pillow can read") from None
    except Image.DecompressionBombError as failure:
        # Pillow refuses, from the header, an image of over 2 x Image.MAX_IMAGE_PIXELS before we see its
        # size: say it in the budget's words (its message holds the pixel count).
        claimed = re.search(r"\((\d+) pixels\)", str(failure))
        pixels = int(claimed.group(1)) if claimed else None
        over = (f"exceeds the budget of {budget.max_pixels} pixels and " if pixels is None or pixels > budget.max_pixels
                else "")
        raise ImageError(f"{name}: image of {pixels if pixels is not None else 'too many'} pixels {over}exceeds "
                         f"Pillow's decompression-bomb limit of {2 * Image.MAX_IMAGE_PIXELS} pixels; refused from its "
                         "header") from None
    except (OSError, ValueError, SyntaxError) as failure:
        raise ImageError(f"{name}: cannot read the image ({failure})") from None
    width, height = image.size
    try:
        budget.check(width, height, image.mode, name)
    except ImageError:
        image.close()
        raise
    return image

#: Modes converted without loss.
_LOSSLESS = {"RGB": "RGB", "RGBA": "RGBA", "L": "RGB", "LA": "RGBA", "1": "RGB"}
#: Modes converted with a warning.
_CONVERTED = {"CMYK": "RGB", "PA": "RGBA"}


class ImageConversionWarning(UserWarning):
    """An image file was converted to RGB(A) on loading in a way that may change its colours."""


def load_image(path: str | os.PathLike, budget: ImageBudget | None = None) -> np.ndarray:
    """Read an image file as (H, W, 3|4) uint8 (see the module docstring for modes).

    Only a regular file within ``budget`` (default ``ImageBudget.default()``) is decoded.
    """
    from PIL import Image, UnidentifiedImageError

    try:
        with open_image_checked(path, budget) as image:
            image.load()
            mode = image.mode
            if mode in _LOSSLESS:
                converted = image.convert(_LOSSLESS[mode]) if mode != _LOSSLESS[mode] else image.copy()
            elif mode == "P" or mode in _CONVERTED:
                target = _CONVERTED.get(mode, "RGBA" if "transparency" in image.info else "RGB")
                warnings.warn(f"{os.fspath(path)}: Pillow mode {mode!r} converted to {target}"
                              + (" without a colour profile" if mode == "CMYK" else " through its palette"),
                              ImageConversionWarning, stacklevel=2)
                converted = image.convert(target)
            else:
                raise ImageError(f"{os.fspath(path)}: Pillow mode {mode!r} is not supported "
                                 "(8-bit RGB, RGBA, L, LA, 1; P and CMYK are converted)")
    except UnidentifiedImageError:
        raise ImageError(f"{os.fspath(path)}: not an image file Pillow can read") from None
    except (OSError, Image.DecompressionBombError) as error:
        if isinstance(error, FileNotFoundError):
            raise ImageError(f"{os.fspath(path)}: no such file") from None
        raise ImageError(f"{os.fspath(path)}: cannot read the image ({error})") from None
    return np.array(converted, dtype=np.uint8)


def save_image(array, path: str | os.PathLike) -> None:
    """Write (H, W), (H, W, 3) or (H, W, 4) uint8 (or (H, W) uint16) to ``path`` atomically.

    The format follows the suffix (``.png``, ``.jpg``...).  Float arrays are refused:
    say how to quantise them (``np.clip(np.rint(x * 255), 0, 255).astype(np.uint8)``).
    """
    from PIL import Image

    data = np.asarray(array)
    shape_ok = data.ndim == 2 or (data.ndim == 3 and data.shape[2] in (3, 4))
    if not shape_ok or data.shape[0] < 1 or data.shape[1] < 1:
        raise ImageError(f"{os.fspath(path)}: cannot save an array of shape {data.shape} (need (H, W), (H, W, 3|4))")
    if data.dtype != np.uint8 and not (data.dtype == np.uint16 and data.ndim == 2):
        raise ImageError(f"{os.fspath(path)}: cannot save dtype {data.dtype}; quantise to uint8 first")
    extension = os.path.splitext(os.fspath(path))[1].lower()
    if extension not in Image.registered_extensions():
        raise ImageError(f"{os.fspath(path)}: unknown image suffix {extension!r}")
    image = Image.fromarray(np.ascontiguousarray(data))
    if image.mode == "RGBA" and extension in (".jpg", ".jpeg"):
        raise ImageError(f"{os.fspath(path)}: JPEG has no alpha channel; save RGBA as PNG")
    with atomic_output(path) as temporary:
        image.save(temporary, format=Image.registered_extensions()[extension])
