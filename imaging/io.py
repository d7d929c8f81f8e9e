"""Image files in and out (Pillow), with modes converted once, at the boundary.

``load_image`` returns (H, W, 3) or (H, W, 4) uint8: RGB and RGBA as they are;
grey (L, LA) and bilevel (1) replicated to RGB(A), which loses nothing; palette
(P, PA) and CMYK converted to RGB(A) with a warning that says so (CMYK through
Pillow's naive ``R = 255 - C - K``-style conversion, no colour profile); every
other mode (16-bit, 32-bit integer, float, YCbCr, LAB, HSV...) is refused rather
than silently truncated to 8 bits.
"""
from __future__ import annotations

import os
import warnings

import numpy as np

from .atomic import atomic_output
from .errors import ImageError

#: Modes converted without loss.
_LOSSLESS = {"RGB": "RGB", "RGBA": "RGBA", "L": "RGB", "LA": "RGBA", "1": "RGB"}
#: Modes converted with a warning.
_CONVERTED = {"CMYK": "RGB", "PA": "RGBA"}


class ImageConversionWarning(UserWarning):
    """An image file was converted to RGB(A) on loading in a way that may change its colours."""


def load_image(path: str | os.PathLike) -> np.ndarray:
    """Read an image file as (H, W, 3|4) uint8 (see the module docstring for modes)."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as image:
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
