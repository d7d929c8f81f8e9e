"""Upscaling compared: downscale a picture, upscale it back with every method, measure.

The picture is cropped to a multiple of the factor, downscaled by it with the
antialiased catmull-rom (what Pillow's BICUBIC ``resize`` does), and upscaled
back to the original size by each of our kernels and by Pillow's, OpenCV's and
scipy's own upscalers where they are installed.  Each result is scored against
the original (PSNR, SSIM on uint8 RGB) and timed (median of ``repeats`` runs
after one untimed warm-up, so numba's compilation is not counted).
"""
from __future__ import annotations

import csv
import io
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

import interp

from .atomic import atomic_output
from .errors import ImageError
from .io import save_image
from .metrics import psnr, ssim
from .resample import resize

#: Our kernels in the comparison: (label, kernel).
OUR_KERNELS = (
    ("nearest", "nearest"), ("linear", "linear"), ("catmull-rom", "catmull-rom"),
    ("keys(a=-0.75)", interp.kernel("keys", a=-0.75)), ("bspline (smoothing)", "bspline"),
    ("bspline-interp", "bspline-interp"), ("lanczos3", "lanczos3"),
)


@dataclass(frozen=True)
class Method:
    """One upscaler: ``upscale(low_res uint8 (h, w, 3), (width, height)) -> uint8 (height, width, 3)``."""

    name: str
    library: str
    upscale: Callable[[np.ndarray, tuple[int, int]], np.ndarray] = field(repr=False)


@dataclass(frozen=True)
class Score:
    method: str
    library: str
    psnr_db: float
    ssim: float
    seconds: float
    image: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class Comparison:
    original: np.ndarray
    low_res: np.ndarray
    factor: int
    scores: tuple[Score, ...]  # best first


def _ours(kernel) -> Callable:
    return lambda low_res, size: resize(low_res, size=size, kernel=kernel)


def available_methods() -> list[Method]:
    """Our kernels, then every peer upscaler that is installed."""
    methods = [Method(label, "tweenlab", _ours(kernel)) for label, kernel in OUR_KERNELS]
    try:
        from PIL import Image
    except ImportError:
        Image = None
    if Image is not None:
        for name in ("NEAREST", "BILINEAR", "BICUBIC", "LANCZOS"):
            flag = getattr(Image.Resampling, name)
            methods.append(Method(f"Pillow {name}", "Pillow",
                                  lambda low_res, size, flag=flag: np.asarray(Image.fromarray(low_res).resize(size, flag))))
    try:
        import cv2
    except ImportError:
        cv2 = None
    if cv2 is not None:
        for name in ("INTER_NEAREST", "INTER_LINEAR", "INTER_CUBIC", "INTER_LANCZOS4"):
            flag = getattr(cv2, name)
            methods.append(Method(f"OpenCV {name}", "OpenCV",
                                  lambda low_res, size, flag=flag: cv2.resize(low_res, size, interpolation=flag)))
    try:
        from scipy import ndimage
    except ImportError:
        ndimage = None
    if ndimage is not None:
        def scipy_zoom(low_res, size, order):
            zoom = (size[1] / low_res.shape[0], size[0] / low_res.shape[1])
            planes = [ndimage.zoom(low_res[:, :, c].astype(np.float64), zoom, order=order, grid_mode=True,
                                   mode="nearest") for c in range(low_res.shape[2])]
            return np.clip(np.rint(np.stack(planes, axis=-1)), 0, 255).astype(np.uint8)

        for order in (1, 3):
            methods.append(Method(f"scipy zoom order={order}", "scipy",
                                  lambda low_res, size, order=order: scipy_zoom(low_res, size, order)))
    return methods


def compare_upscale(image: np.ndarray, factor: int = 4, repeats: int = 3, methods=None, progress: bool = False
                    ) -> Comparison:
    """Score every method on ``image`` (uint8 (H, W, 3|4); alpha is dropped) at ``factor``."""
    if isinstance(factor, bool) or not isinstance(factor, (int, np.integer)) or factor < 2:
        raise ImageError(f"factor must be an integer >= 2, got {factor!r}")
    if repeats < 1:
        raise ImageError(f"repeats must be at least 1, got {repeats!r}")
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] not in (3, 4):
        raise ImageError(f"compare_upscale needs uint8 RGB(A), got {image.dtype} {image.shape}")
    height = image.shape[0] - image.shape[0] % factor
    width = image.shape[1] - image.shape[1] % factor
    if height // factor < 4 or width // factor < 4 or height < 11 or width < 11:
        raise ImageError(f"image {image.shape[1]}x{image.shape[0]} is too small for factor {factor} "
                         "(the downscaled picture needs at least 4x4 pixels, SSIM 11x11)")
    original = np.ascontiguousarray(image[:height, :width, :3])
    low_res = resize(original, size=(width // factor, height // factor), kernel="catmull-rom", antialias=True)
    methods = available_methods() if methods is None else methods
    scores = []
    iterator = methods
    if progress:
        from tqdm import tqdm

        iterator = tqdm(methods, desc="compare-upscale", unit="method")
    for method in iterator:
        result = method.upscale(low_res, (width, height))  # warm-up: numba compiles here, untimed
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            result = method.upscale(low_res, (width, height))
            times.append(time.perf_counter() - start)
        result = np.asarray(result, dtype=np.uint8)
        scores.append(Score(method.name, method.library, psnr(original, result), ssim(original, result),
                            float(np.median(times)), result))
    scores.sort(key=lambda score: (-score.psnr_db, -score.ssim))
    return Comparison(original, low_res, factor, tuple(scores))


def markdown_table(comparison: Comparison) -> str:
    lines = [f"Upscaling by {comparison.factor} ({comparison.low_res.shape[1]}x{comparison.low_res.shape[0]} -> "
             f"{comparison.original.shape[1]}x{comparison.original.shape[0]}), best first", "",
             "| rank | method | library | PSNR (dB) | SSIM | time (ms) |", "|---:|---|---|---:|---:|---:|"]
    for rank, score in enumerate(comparison.scores, start=1):
        lines.append(f"| {rank} | {score.method} | {score.library} | {score.psnr_db:.3f} | {score.ssim:.4f} | "
                     f"{score.seconds * 1e3:.2f} |")
    return "\n".join(lines) + "\n"


def csv_table(comparison: Comparison) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["rank", "method", "library", "psnr_db", "ssim", "time_ms"])
    for rank, score in enumerate(comparison.scores, start=1):
        writer.writerow([rank, score.method, score.library, f"{score.psnr_db:.6f}", f"{score.ssim:.6f}",
                         f"{score.seconds * 1e3:.4f}"])
    return buffer.getvalue()


def telling_crop(original: np.ndarray, results, size: int) -> tuple[int, int]:
    """Top-left (row, col) of the ``size`` square where the methods disagree most (on a half-size stride).

    Disagreement is the spread (standard deviation across methods) of each pixel's error, summed over
    the square: where every method is equally right or equally wrong there is nothing to see.
    """
    errors = np.stack([np.abs(result.astype(np.float32) - original).mean(axis=2) for result in results])
    spread = errors.std(axis=0)
    best, where = -1.0, (0, 0)
    stride = max(1, size // 2)
    for row in range(0, max(1, spread.shape[0] - size + 1), stride):
        for col in range(0, max(1, spread.shape[1] - size + 1), stride):
            total = float(spread[row:row + size, col:col + size].sum())
            if total > best:
                best, where = total, (row, col)
    return where


def contact_sheet(comparison: Comparison, crop: int = 96, zoom: int = 2, columns: int = 4) -> np.ndarray:
    """The same crop (``telling_crop``) from the original and from every method, magnified by ``zoom``
    (nearest, so the pixels stay visible), the method's name and PSNR written under each."""
    from PIL import Image, ImageDraw, ImageFont

    crop = min(crop, comparison.original.shape[0], comparison.original.shape[1])
    row, col = telling_crop(comparison.original, [score.image for score in comparison.scores], crop)
    tiles = [("original", "reference", comparison.original)]
    tiles += [(score.method, f"PSNR {score.psnr_db:.2f} dB", score.image) for score in comparison.scores]
    tile = crop * zoom
    label_height = 30
    rows = -(-len(tiles) // columns)
    sheet = Image.new("RGB", (columns * (tile + 8) + 8, rows * (tile + label_height + 8) + 8), (255, 255, 255))
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default()
    for index, (name, caption, picture) in enumerate(tiles):
        x = 8 + (index % columns) * (tile + 8)
        y = 8 + (index // columns) * (tile + label_height + 8)
        piece = np.ascontiguousarray(picture[row:row + crop, col:col + crop])
        sheet.paste(Image.fromarray(piece).resize((tile, tile), Image.Resampling.NEAREST), (x, y))
        draw.text((x, y + tile + 2), name, fill=(0, 0, 0), font=font)
        draw.text((x, y + tile + 15), caption, fill=(0, 0, 0), font=font)
    return np.asarray(sheet)


REPORT_FILES = ("compare_upscale.md", "compare_upscale.csv", "contact_sheet.png")


def write_report(comparison: Comparison, out_dir, force: bool = False) -> list[Path]:
    """Write the markdown table, the CSV and the contact sheet into ``out_dir`` (atomically)."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ImageError(f"--out {out_dir}: exists and is not a folder")
    paths = [out_dir / name for name in REPORT_FILES]
    existing = [path.name for path in paths if path.exists()]
    if existing and not force:
        raise ImageError(f"{out_dir}: {', '.join(existing)} already there; pass --force to overwrite")
    for path, text in zip(paths[:2], (markdown_table(comparison), csv_table(comparison))):
        with atomic_output(path) as temporary:
            temporary.write_text(text, encoding="utf-8")
    save_image(contact_sheet(comparison), paths[2])
    return paths
