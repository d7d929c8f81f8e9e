"""ITU-R BT.601 YCbCr, studio range, as the super-resolution papers (and MATLAB's ``rgb2ycbcr``) use it.

On R, G, B in [0, 1] (8-bit values divided by 255) the forward transform is::

    Y  =  16 + ( 65.481 R + 128.553 G +  24.966 B)
    Cb = 128 + (-37.797 R -  74.203 G + 112.0   B)
    Cr = 128 + (112.0   R -  93.786 G -  18.214 B)

in 8-bit levels: Y spans 16..235 and Cb, Cr 16..240 for R, G, B in 0..1.  The
rows are BT.601's luma weights (0.299, 0.587, 0.114) and colour-difference scales
times 219 (luma) and 224 (chroma) levels.  ``ycbcr_to_rgb`` is the exact matrix
inverse.  Both work in float64 and do not round or clip: the protocol scores Y as
a float, as the evaluation scripts of EDSR/RCAN/BasicSR do.
"""
from __future__ import annotations

import numpy as np

from .errors import ImageError

#: Rows Y, Cb, Cr; columns R, G, B on [0, 1] inputs; result in 8-bit levels (add ``YCBCR_OFFSET``).
YCBCR_MATRIX = np.array([[65.481, 128.553, 24.966],
                         [-37.797, -74.203, 112.0],
                         [112.0, -93.786, -18.214]])
YCBCR_OFFSET = np.array([16.0, 128.0, 128.0])


def _rgb(image, name: str) -> np.ndarray:
    array = np.asarray(image)
    if array.ndim != 3 or array.shape[2] not in (3, 4):
        raise ImageError(f"{name} must be (H, W, 3) RGB (alpha is dropped), got shape {array.shape}")
    return array[:, :, :3]


def rgb_to_ycbcr(rgb, data_range: float = 255.0) -> np.ndarray:
    """(H, W, 3) RGB with values in [0, ``data_range``] -> float64 (H, W, 3) Y, Cb, Cr in 8-bit levels.

    Cost: 9 multiply-adds per pixel.
    """
    unit = _rgb(rgb, "rgb_to_ycbcr input").astype(np.float64) / float(data_range)
    return unit @ YCBCR_MATRIX.T + YCBCR_OFFSET


def ycbcr_to_rgb(ycbcr, data_range: float = 255.0) -> np.ndarray:
    """Inverse of ``rgb_to_ycbcr``: float64 (H, W, 3) RGB in [0, ``data_range``] (not clipped)."""
    levels = _rgb(ycbcr, "ycbcr_to_rgb input").astype(np.float64)
    return (levels - YCBCR_OFFSET) @ np.linalg.inv(YCBCR_MATRIX).T * float(data_range)


def y_channel(rgb, data_range: float = 255.0) -> np.ndarray:
    """Only Y of ``rgb_to_ycbcr``: float64 (H, W), ``16 + (65.481 R + 128.553 G + 24.966 B)`` on [0, 1]."""
    unit = _rgb(rgb, "y_channel input").astype(np.float64) / float(data_range)
    return unit @ YCBCR_MATRIX[0] + YCBCR_OFFSET[0]
