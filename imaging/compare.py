"""Upscaling compared the way the super-resolution field does: datasets, scales, a protocol.

For every image of every dataset and every scale ``s``: mod-crop the image to a
multiple of ``s``, shrink it with the protocol's downscaler (MATLAB's bicubic for
``sr``), enlarge it back with each method (our kernels, then Pillow's, OpenCV's and
scipy's upscalers when installed and asked for), and score by the protocol
(``imaging.protocol``).  Each method is timed (median of ``repeats`` runs; its first
call ever is an untimed warm-up, so numba's compilation is not counted) and the
time is given per output megapixel.  Beside PSNR and SSIM two measures say *how*
a method fails:

- ``overshoot``: ringing, the largest excursion (Y levels) of the result beyond the
  reference's range in a ``max(16, 4 s)`` square centred on the image's strongest edge;
- ``high_band``: blur, the share of the reference's spectral energy above half the
  new Nyquist (|f| > 1/4 cycle per output pixel) that the result keeps (1 = all).

The sheet and the crops are drawn by ``imaging.sheet``; the files by ``write_report``.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

import interp

from .color import y_channel
from .errors import ImageError
from .io import load_image
from .protocol import (DEFAULT_DOWNSCALER, MIN_SCORED_SIDE, check_downscaler, check_protocol, check_scale, downscale,
                       mod_crop, score, score_piece, shave_for)
from .resample import resize

#: Our methods: (label, resize keyword arguments).  ``bicubic (matlab)`` is the field's baseline row.
OUR_METHODS = (
    ("bicubic (matlab)", {"convention": "matlab"}),
    ("nearest", {"kernel": "nearest"}), ("linear", {"kernel": "linear"}),
    ("catmull-rom", {"kernel": "catmull-rom"}), ("keys(a=-0.75)", {"kernel": interp.kernel("keys", a=-0.75)}),
    ("bspline (smoothing)", {"kernel": "bspline"}), ("bspline-interp", {"kernel": "bspline-interp"}),
    ("lanczos3", {"kernel": "lanczos3"}),
)
#: The label of the field's baseline row (the report compares every method with it).
BASELINE = OUR_METHODS[0][0]
#: Peer libraries by their ``--peers`` name.
PEERS = ("pillow", "opencv", "scipy")
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp", ".ppm")
TEST_CARD = "test card"


@dataclass(frozen=True)
class Method:
    """One upscaler: ``upscale(low_res uint8 (h, w, 3), (width, height)) -> uint8 (height, width, 3)``."""

    name: str
    library: str
    upscale: Callable[[np.ndarray, tuple[int, int]], np.ndarray] = field(repr=False)


@dataclass(frozen=True)
class Picture:
    """One input: its name, dataset, pixels (uint8 RGB) and named regions (x, y, w, h) to score apart."""

    name: str
    dataset: str
    pixels: np.ndarray = field(repr=False)
    regions: dict = field(default_factory=dict)


@dataclass
class Run:
    """One (picture, scale): the mod-cropped reference, the LR input, and each method's result."""

    picture: Picture
    scale: int
    high_res: np.ndarray
    low_res: np.ndarray
    results: dict = field(default_factory=dict)  # method name -> uint8 result (kept for the sheet only)


def _ours(options: dict) -> Callable:
    return lambda low_res, size: resize(low_res, size=size, **options)


def _pillow_methods() -> list[Method]:
    from PIL import Image

    methods = []
    for name in ("BICUBIC", "LANCZOS"):
        flag = getattr(Image.Resampling, name)
        methods.append(Method(f"Pillow {name}", "Pillow",
                              lambda low_res, size, flag=flag: np.asarray(Image.fromarray(low_res).resize(size, flag))))
    return methods


def _opencv_methods() -> list[Method]:
    import cv2

    return [Method(f"OpenCV {name}", "OpenCV",
                   lambda low_res, size, flag=getattr(cv2, name): cv2.resize(low_res, size, interpolation=flag))
            for name in ("INTER_CUBIC", "INTER_LANCZOS4", "INTER_AREA")]


def _scipy_methods() -> list[Method]:
    from scipy import ndimage

    def zoom3(low_res, size):
        factors = (size[1] / low_res.shape[0], size[0] / low_res.shape[1], 1)
        result = ndimage.zoom(low_res.astype(np.float64), factors, order=3, grid_mode=True, mode="nearest")
        return np.clip(np.floor(result + 0.5), 0, 255).astype(np.uint8)

    return [Method("scipy zoom order=3", "scipy", zoom3)]


_PEER_METHODS = {"pillow": ("PIL", _pillow_methods), "opencv": ("cv2", _opencv_methods),
                 "scipy": ("scipy", _scipy_methods)}


def parse_peers(text: str | None) -> tuple[list[str], list[str]]:
    """``--peers`` to (asked and installed, skipped as not installed).  ``None``: every installed peer;
    ``none`` or ``""``: no peer.  An unknown name, or a named peer that is not installed, is an error."""
    import importlib.util

    if text is None:
        names, explicit = list(PEERS), False
    else:
        names = [] if text.strip() in ("", "none") else [part.strip().lower() for part in text.split(",")]
        explicit = True
        if "" in names:
            raise ImageError(f"--peers {text!r}: an empty name between commas; known: {', '.join(PEERS)} (or none)")
    for name in names:
        if name not in PEERS:
            raise ImageError(f"--peers: unknown peer {name!r}; known: {', '.join(PEERS)} (or none)")
    installed = [name for name in names if importlib.util.find_spec(_PEER_METHODS[name][0]) is not None]
    missing = [name for name in names if name not in installed]
    if explicit and missing:
        raise ImageError(f"--peers: {', '.join(missing)} not installed (pip install tweenlab[test])")
    return installed, missing


def build_methods(names=None, peers=()) -> list[Method]:
    """Our methods (all, or those ``names`` lists, by label) then each peer's."""
    known = [label for label, _ in OUR_METHODS]
    for name in names or ():
        if name not in known:
            raise ImageError(f"--methods: unknown method {name!r}; known: {', '.join(known)}")
    chosen = [Method(label, "tweenlab", _ours(options)) for label, options in OUR_METHODS
              if not names or label in names]
    for peer in peers:
        chosen.extend(_PEER_METHODS[peer][1]())
    return chosen


def gather_pictures(inputs) -> list[Picture]:
    """Files and folders (a folder is a dataset of its images, sorted by name) into pictures.

    No inputs: the generated test card, scored per region.  A folder without images, a missing path
    or an unreadable file is an ``ImageError`` naming it.
    """
    if not inputs:
        from .testimages import test_card, test_card_regions

        return [Picture(TEST_CARD, TEST_CARD, test_card(), test_card_regions())]
    pictures = []
    for entry in inputs:
        path = Path(entry)
        if path.is_dir():
            files = sorted(p for p in path.iterdir() if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES)
            if not files:
                raise ImageError(f"{path}: no images in this folder (suffixes {', '.join(IMAGE_SUFFIXES)})")
            pictures.extend(Picture(f.stem, path.name or str(path), load_image(f)[:, :, :3]) for f in files)
        else:
            pictures.append(Picture(path.stem, "images", load_image(path)[:, :, :3]))
    names = [(p.dataset, p.name) for p in pictures]
    duplicate = next((n for n in names if names.count(n) > 1), None)
    if duplicate:
        raise ImageError(f"two inputs are both named {duplicate[1]!r} in dataset {duplicate[0]!r}; rename one")
    return pictures


def high_band_energy(image: np.ndarray) -> float:
    """Spectral energy of ``image`` (2-D) above half the Nyquist frequency: ``sum |F(f)|^2`` over
    ``max(|fx|, |fy|) > 1/4`` cycle per pixel, after removing the mean.  Cost: one 2-D FFT."""
    spectrum = np.abs(np.fft.rfft2(image - image.mean())) ** 2
    fy = np.abs(np.fft.fftfreq(image.shape[0]))[:, None]
    fx = np.abs(np.fft.rfftfreq(image.shape[1]))[None, :]
    return float(spectrum[(fy > 0.25) | (fx > 0.25)].sum())


def gradient_magnitude(luma: np.ndarray) -> np.ndarray:
    """``|grad Y|`` per pixel, central differences (one-sided at the borders): ``hypot(dY/dy, dY/dx)``."""
    return np.hypot(np.gradient(luma, axis=0), np.gradient(luma, axis=1))


def strongest_edge(luma: np.ndarray, margin: int, size: int = 16) -> tuple[int, int, int, int]:
    """(x, y, w, h) of the ``size`` square centred on the largest gradient magnitude, ``margin`` from the borders."""
    gradient = gradient_magnitude(luma)
    inner = gradient[margin:-margin or None, margin:-margin or None]
    row, col = np.unravel_index(int(np.argmax(inner)), inner.shape)
    height, width = luma.shape
    y = int(np.clip(row + margin - size // 2, 0, height - size))
    x = int(np.clip(col + margin - size // 2, 0, width - size))
    return x, y, size, size


def overshoot(reference: np.ndarray, result: np.ndarray, box) -> float:
    """Ringing: how far (levels) ``result`` leaves the range of ``reference`` inside ``box``.

    ``max(max(result) - max(reference), min(reference) - min(result), 0)`` over the box: a blurred
    edge stays inside the range (its values are weighted means of both sides), a ringing one does not.
    """
    x, y, w, h = box
    piece, target = result[y:y + h, x:x + w], reference[y:y + h, x:x + w]
    return float(max(0.0, piece.max() - target.max(), target.min() - piece.min()))


def region_scores(high_res, upscaled, scale, protocol, regions) -> dict:
    """PSNR and SSIM inside each named region, clipped to the scored area (a region left narrower
    than ``MIN_SCORED_SIDE``, the SSIM window, is skipped)."""
    shave = shave_for(protocol, scale)
    scores = {}
    height, width = high_res.shape[:2]
    for name, (x, y, w, h) in regions.items():
        x0, y0 = max(x, shave), max(y, shave)
        x1, y1 = min(x + w, width - shave), min(y + h, height - shave)
        if x1 - x0 < MIN_SCORED_SIDE or y1 - y0 < MIN_SCORED_SIDE:
            continue
        result = score_piece(high_res[y0:y1, x0:x1], upscaled[y0:y1, x0:x1], protocol)
        scores[name] = {"psnr": result.psnr, "ssim": result.ssim}
    return scores


@dataclass
class Comparison:
    """Everything a report needs: one row per (image, method, scale), and the runs kept for the sheet."""

    protocol: str
    downscaler: str
    scales: tuple[int, ...]
    methods: list
    rows: list = field(default_factory=list)
    runs: list = field(default_factory=list)  # Run objects at the sheet scale
    sheet_scale: int = 0


def check_sizes(pictures, scales, protocol) -> None:
    """Every picture must be big enough for every scale: checked before any work or any file."""
    for picture in pictures:
        for scale in scales:
            mod_crop(picture.pixels, scale, f"{picture.dataset}/{picture.name}", protocol)


def compare(pictures, scales=(2, 3, 4), protocol: str = "sr", downscaler: str | None = None, methods=None,
            repeats: int = 1, progress: bool = False) -> Comparison:
    """Run every method on every picture at every scale; keep the results of the largest scale for the sheet."""
    check_protocol(protocol)
    downscaler = check_downscaler(downscaler or DEFAULT_DOWNSCALER[protocol])
    scales = tuple(check_scale(s) for s in scales)
    if not scales:
        raise ImageError("give at least one scale")
    if repeats < 1:
        raise ImageError(f"repeats must be at least 1, got {repeats!r}")
    methods = build_methods() if methods is None else methods
    check_sizes(pictures, scales, protocol)
    comparison = Comparison(protocol, downscaler, scales, methods, sheet_scale=max(scales))
    warmed = set()
    work = [(picture, scale) for picture in pictures for scale in scales]
    if progress:
        from tqdm import tqdm

        work = tqdm(work, desc="compare-upscale", unit="image x scale")
    for picture, scale in work:
        high_res = mod_crop(picture.pixels, scale, picture.name, protocol)
        low_res = downscale(high_res, scale, downscaler)
        run = Run(picture, scale, high_res, low_res)
        luma = y_channel(high_res)
        edge_box = strongest_edge(luma, max(scale, 2), size=max(16, 4 * scale))
        reference_band = high_band_energy(luma)
        size = (high_res.shape[1], high_res.shape[0])
        for method in methods:
            if method.name not in warmed:
                method.upscale(low_res, size)  # numba compiles here, untimed
                warmed.add(method.name)
            times = []
            for _ in range(repeats):
                start = time.perf_counter()
                result = method.upscale(low_res, size)
                times.append(time.perf_counter() - start)
            result = np.ascontiguousarray(result, dtype=np.uint8)
            scored = score(high_res, result, scale, protocol)
            seconds = float(np.median(times))
            megapixels = size[0] * size[1] / 1e6
            result_luma = y_channel(result)
            row = {"dataset": picture.dataset, "image": picture.name, "method": method.name,
                   "library": method.library, "scale": scale, "psnr": scored.psnr, "ssim": scored.ssim,
                   "seconds": seconds, "megapixels": megapixels, "seconds_per_megapixel": seconds / megapixels,
                   "overshoot": overshoot(luma, result_luma, edge_box),
                   "high_band": high_band_energy(result_luma) / reference_band if reference_band > 0 else 1.0}
            if picture.regions:
                row["regions"] = region_scores(high_res, result, scale, protocol, picture.regions)
            comparison.rows.append(row)
            if scale == comparison.sheet_scale:
                run.results[method.name] = result
        if scale == comparison.sheet_scale:
            comparison.runs.append(run)
    return comparison


def dataset_means(rows) -> list[dict]:
    """Per (dataset, scale, method): mean PSNR and SSIM over the images, median s/MP; best PSNR first."""
    groups = {}
    for row in rows:
        groups.setdefault((row["dataset"], row["scale"], row["method"]), []).append(row)
    means = []
    for (dataset, scale, method), members in groups.items():
        entry = {"dataset": dataset, "scale": scale, "method": method, "library": members[0]["library"],
                 "images": len(members),
                 "psnr": float(np.mean([m["psnr"] for m in members])),
                 "ssim": float(np.mean([m["ssim"] for m in members])),
                 "seconds_per_megapixel": float(np.median([m["seconds_per_megapixel"] for m in members])),
                 "overshoot": float(np.mean([m["overshoot"] for m in members])),
                 "high_band": float(np.mean([m["high_band"] for m in members]))}
        region_names = sorted({name for m in members for name in m.get("regions", {})})
        if region_names:
            entry["regions"] = {name: {key: float(np.mean([m["regions"][name][key] for m in members
                                                            if name in m.get("regions", {})]))
                                       for key in ("psnr", "ssim")} for name in region_names}
        means.append(entry)
    means.sort(key=lambda m: (m["dataset"], m["scale"], -m["psnr"], -m["ssim"]))
    return means
