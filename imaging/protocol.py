"""The super-resolution field's evaluation protocol, and the plain RGB one beside it.

Protocol ``sr`` (the one behind the bicubic rows of SRCNN, VDSR, EDSR, RCAN ... tables)::

    HR uint8 RGB --mod-crop to a multiple of s--> HR'  --imresize(HR', 1/s, 'bicubic')--> LR uint8
    LR --method, x s--> SR uint8 (same size as HR')
    score:  Y = 16 + (65.481 R + 128.553 G + 24.966 B) on [0, 1] RGB  (float, BT.601 studio range)
            shave s pixels from every border of Y(HR') and Y(SR)
            PSNR = 10 log10(255^2 / MSE);  SSIM of Wang et al. (2004) on the same Y, L = 255

``imresize`` here is ``imaging.resize(..., convention="matlab")`` (Keys a = -1/2, antialiased,
'symmetric' border, rounded to uint8).  SSIM is the original ``ssim_index.m`` form the SR
evaluation scripts call: an 11x11 Gaussian window of sigma 1.5, K1 = 0.01, K2 = 0.03, L = 255,
averaged over the 'valid' positions only (no padding), on one channel, without the automatic
downsampling of the later ``ssim.m``; ``imaging.ssim`` computes exactly that.

Protocol ``rgb`` (the earlier compare-upscale): no shave, PSNR and SSIM on the uint8 RGB
(SSIM per channel, averaged), the whole frame.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .color import y_channel
from .errors import ImageError
from .metrics import gaussian_taps, psnr, ssim
from .resample import resize

PROTOCOLS = ("sr", "rgb")

#: The downscalers that make LR from HR: (description, resize keyword arguments).
DOWNSCALERS = {
    "matlab": ("MATLAB imresize bicubic (antialiased, symmetric border)", {"convention": "matlab"}),
    "catmull-rom": ("Pillow BICUBIC (antialiased catmull-rom, edge border)", {"kernel": "catmull-rom"}),
    "box": ("area average (OpenCV INTER_AREA, Pillow BOX at integer factors)", {"kernel": "nearest"}),
}
#: Default downscaler per protocol.
DEFAULT_DOWNSCALER = {"sr": "matlab", "rgb": "catmull-rom"}

#: The smallest LR side, and the smallest scored side (the SSIM window).
MIN_LOW_RES_SIDE = 4
MIN_SCORED_SIDE = gaussian_taps().shape[0]  # 11: SSIM's window must fit


def check_protocol(protocol: str) -> str:
    if protocol not in PROTOCOLS:
        raise ImageError(f"unknown protocol {protocol!r}; known: {', '.join(PROTOCOLS)}")
    return protocol


def check_downscaler(name: str) -> str:
    if name not in DOWNSCALERS:
        raise ImageError(f"unknown downscaler {name!r}; known: {', '.join(DOWNSCALERS)}")
    return name


def check_scale(scale) -> int:
    if isinstance(scale, bool) or not isinstance(scale, (int, np.integer)) or scale < 2:
        raise ImageError(f"scale must be an integer >= 2, got {scale!r}")
    return int(scale)


def shave_for(protocol: str, scale: int) -> int:
    """Pixels cropped from every border before scoring: ``scale`` for ``sr``, none for ``rgb``."""
    return scale if check_protocol(protocol) == "sr" else 0


def mod_crop(image: np.ndarray, scale: int, name: str = "image", protocol: str = "sr") -> np.ndarray:
    """The top-left ``(H - H mod s, W - W mod s)`` of ``image`` (MATLAB's ``modcrop``), checked big enough.

    Raises ``ImageError`` naming the image when the LR would have fewer than
    ``MIN_LOW_RES_SIDE`` pixels per side or the scored area fewer than ``MIN_SCORED_SIDE``.
    """
    scale = check_scale(scale)
    height, width = image.shape[0] - image.shape[0] % scale, image.shape[1] - image.shape[1] % scale
    scored = min(height, width) - 2 * shave_for(protocol, scale)
    if height // scale < MIN_LOW_RES_SIDE or width // scale < MIN_LOW_RES_SIDE or scored < MIN_SCORED_SIDE:
        raise ImageError(f"{name}: {image.shape[1]}x{image.shape[0]} is too small for scale {scale} (needs a "
                         f"low-resolution side of {MIN_LOW_RES_SIDE} and a scored side of {MIN_SCORED_SIDE} after "
                         f"shaving {shave_for(protocol, scale)})")
    return np.ascontiguousarray(image[:height, :width, :3])


def downscale(high_res: np.ndarray, scale: int, downscaler: str = "matlab") -> np.ndarray:
    """LR = the mod-cropped ``high_res`` shrunk by ``scale`` with the named downscaler (uint8 out)."""
    _, options = DOWNSCALERS[check_downscaler(downscaler)]
    height, width = high_res.shape[:2]
    if height % scale or width % scale:
        raise ImageError(f"downscale: {width}x{height} is not a multiple of {scale}; mod_crop it first")
    return resize(high_res, size=(width // scale, height // scale), **options)


def scored_planes(high_res: np.ndarray, upscaled: np.ndarray, scale: int, protocol: str = "sr"):
    """The two arrays the protocol scores, and their data range: shaved float Y (``sr``) or uint8 RGB (``rgb``)."""
    if high_res.shape != upscaled.shape:
        raise ImageError(f"upscaled image is {upscaled.shape}, the reference {high_res.shape}")
    shave = shave_for(protocol, scale)
    window = (slice(shave, high_res.shape[0] - shave), slice(shave, high_res.shape[1] - shave))
    return piece_planes(high_res[window], upscaled[window], protocol)


def piece_planes(reference: np.ndarray, candidate: np.ndarray, protocol: str = "sr"):
    """The protocol's planes of two uint8 RGB pieces, without a shave: float Y (``sr``) or the RGB
    itself (``rgb``), and their data range (255)."""
    if check_protocol(protocol) == "rgb":
        return reference, candidate, 255.0
    return y_channel(reference), y_channel(candidate), 255.0


@dataclass(frozen=True)
class ProtocolScore:
    psnr: float
    ssim: float


def score(high_res: np.ndarray, upscaled: np.ndarray, scale: int, protocol: str = "sr") -> ProtocolScore:
    """PSNR (dB) and SSIM of ``upscaled`` against the mod-cropped ``high_res`` by the protocol."""
    reference, candidate, peak = scored_planes(high_res, upscaled, scale, protocol)
    return ProtocolScore(psnr(reference, candidate, data_range=peak), ssim(reference, candidate, data_range=peak))


def score_piece(high_res: np.ndarray, upscaled: np.ndarray, protocol: str = "sr") -> ProtocolScore:
    """PSNR and SSIM of a piece already inside the scored area (a crop, a test-card region): the
    protocol's planes (Y for ``sr``, RGB for ``rgb``) without a further shave."""
    reference, candidate, peak = piece_planes(high_res, upscaled, protocol)
    return ProtocolScore(psnr(reference, candidate, data_range=peak), ssim(reference, candidate, data_range=peak))
