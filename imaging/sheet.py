"""The compare-upscale sheet: where to look, chosen by the data, and what each method did there.

For one (image, scale) the sheet shows the high-resolution original with the crop
boxes drawn and numbered, the low-resolution input enlarged by nearest neighbour
(so its pixels are visible) and labelled, then per crop three rows: each method's
crop with the crop's own PSNR and SSIM (the protocol's planes), its difference
map (``imaging.difference_image``, gain 4) and its SSIM map (``imaging.ssim_image``:
black where it agrees).  The crops, all inside the scored area:

- ``disagreement``: the window where the methods' errors spread most (standard
  deviation across methods of each pixel's |error| on Y, summed over the window);
- ``edge``: centred on the largest gradient magnitude of the reference's Y;
- ``texture``: the window with the most "active" pixels (gradient magnitude above
  the image's 75th percentile): busy detail, not one strong edge;
- further crops (``--sheet-crops`` beyond 3) take the next disagreement; chosen
  crops (``--crop x,y,w,h``) come first.

Windows never overlap one already taken.  Cost: O(H W (methods + 1)) with
summed-area tables.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from .color import y_channel
from .compare import gradient_magnitude
from .errors import ImageError
from .metrics import difference_image, ssim_image
from .protocol import MIN_SCORED_SIDE, piece_planes, score_piece, shave_for

CROP_KINDS = ("disagreement", "edge", "texture")
DEFAULT_CROP = 64
TILE = 128
#: Box colours on the original, crop k uses ``BOX_COLOURS[k % len]``.
BOX_COLOURS = ((230, 25, 75), (60, 180, 75), (0, 130, 200), (245, 130, 48), (145, 30, 180), (70, 240, 240))


@dataclass(frozen=True)
class Crop:
    """A region of the (mod-cropped) reference, in its pixels, and why it was chosen."""

    kind: str
    x: int
    y: int
    width: int
    height: int

    @property
    def box(self) -> tuple[int, int, int, int]:
        return self.x, self.y, self.width, self.height


def parse_crop(text: str) -> Crop:
    """``--crop x,y,w,h`` (pixels of the high-resolution image) to a ``chosen`` crop."""
    match = re.fullmatch(r"\s*(\d+)\s*,\s*(\d+)\s*,\s*(\d+)\s*,\s*(\d+)\s*", text)
    if not match:
        raise ImageError(f"--crop {text!r}: expected x,y,w,h in pixels, e.g. 100,80,64,64")
    x, y, w, h = (int(v) for v in match.groups())
    if w < MIN_SCORED_SIDE or h < MIN_SCORED_SIDE:
        raise ImageError(f"--crop {text!r}: width and height must be at least {MIN_SCORED_SIDE} (the SSIM window)")
    return Crop("chosen", x, y, w, h)


def check_crop_fits(crop: Crop, shape, name: str) -> None:
    if crop.x + crop.width > shape[1] or crop.y + crop.height > shape[0]:
        raise ImageError(f"--crop {crop.x},{crop.y},{crop.width},{crop.height} does not fit {name} "
                         f"({shape[1]}x{shape[0]} after the mod-crop)")


def _window_sums(values: np.ndarray, size: int) -> np.ndarray:
    """Sum of ``values`` over every ``size`` square, indexed by its top-left corner (summed-area table)."""
    table = np.zeros((values.shape[0] + 1, values.shape[1] + 1))
    table[1:, 1:] = values.cumsum(axis=0).cumsum(axis=1)
    return table[size:, size:] - table[:-size, size:] - table[size:, :-size] + table[:-size, :-size]


def _overlaps(y: int, x: int, size: int, taken) -> bool:
    return any(y < c.y + c.height and c.y < y + size and x < c.x + c.width and c.x < x + size for c in taken)


def _best_window(sums: np.ndarray, size: int, offset: int, taken) -> tuple[int, int] | None:
    """Top-left (y, x) of the largest window sum that overlaps no taken crop, in image pixels."""
    order = np.argsort(sums, axis=None)[::-1]
    for flat in order:
        y, x = (int(v) + offset for v in np.unravel_index(int(flat), sums.shape))
        if not _overlaps(y, x, size, taken):
            return y, x
    return None


def choose_crops(high_res: np.ndarray, results, scale: int, protocol: str, count: int = 3, chosen=(),
                 size: int = DEFAULT_CROP) -> list[Crop]:
    """``chosen`` crops, then ``count`` crops picked by the data (see the module docstring)."""
    shave = shave_for(protocol, scale)
    luma = y_channel(high_res)[shave:high_res.shape[0] - shave, shave:high_res.shape[1] - shave]
    # Small images get smaller crops, so that three fit beside each other (never under the SSIM window).
    size = int(min(size, luma.shape[0], luma.shape[1], max(MIN_SCORED_SIDE, min(luma.shape) // 3)))
    crops = list(chosen)
    gradient = gradient_magnitude(luma)
    errors = np.stack([np.abs(y_channel(r)[shave:shave + luma.shape[0], shave:shave + luma.shape[1]] - luma)
                       for r in results]) if results else np.zeros((1,) + luma.shape)
    measures = {
        "disagreement": _window_sums(errors.std(axis=0), size),
        "texture": _window_sums((gradient > np.percentile(gradient, 75)).astype(np.float64), size),
    }
    order = [CROP_KINDS[i] if i < len(CROP_KINDS) else "disagreement" for i in range(count)]
    for kind in order:
        if kind == "edge":
            where = None
            for flat in np.argsort(gradient, axis=None)[::-1][:20000]:
                row, col = np.unravel_index(int(flat), gradient.shape)
                y = int(np.clip(row - size // 2, 0, luma.shape[0] - size)) + shave
                x = int(np.clip(col - size // 2, 0, luma.shape[1] - size)) + shave
                if not _overlaps(y, x, size, crops):
                    where = (y, x)
                    break
        else:
            where = _best_window(measures[kind], size, shave, crops)
        if where is not None:
            crops.append(Crop(kind, where[1], where[0], size, size))
    return crops


def _piece(image: np.ndarray, crop: Crop) -> np.ndarray:
    return np.ascontiguousarray(image[crop.y:crop.y + crop.height, crop.x:crop.x + crop.width])


def crop_pictures(run, crop: Crop, protocol: str) -> dict:
    """For one crop: {"reference": png, "low_res": png, method: {"crop", "difference", "ssim_map", "psnr", "ssim"}}.

    The pictures are uint8 arrays at the crop's own pixels (the LR crop nearest-enlarged to them)."""
    reference = _piece(run.high_res, crop)
    lr_box = Crop(crop.kind, crop.x // run.scale, crop.y // run.scale, -(-crop.width // run.scale),
                  -(-crop.height // run.scale))
    low = _piece(run.low_res, lr_box).repeat(run.scale, axis=0).repeat(run.scale, axis=1)[:crop.height, :crop.width]
    out = {"reference": reference, "low_res": np.ascontiguousarray(low), "methods": {}}
    for name, result in run.results.items():
        piece = _piece(result, crop)
        scored = score_piece(reference, piece, protocol)
        ssim_picture = ssim_image(*piece_planes(reference, piece, protocol))
        out["methods"][name] = {"crop": piece, "difference": difference_image(reference, piece),
                                "ssim_map": ssim_picture, "psnr": scored.psnr, "ssim": scored.ssim}
    return out


def _fit(image: np.ndarray, height: int) -> np.ndarray:
    from PIL import Image

    width = max(1, round(image.shape[1] * height / image.shape[0]))
    return np.asarray(Image.fromarray(image).resize((width, height), Image.Resampling.BOX))


def draw_sheet(run, crops, pictures, protocol: str, banner: int = 256) -> np.ndarray:
    """The sheet for one run (see the module docstring), uint8 RGB."""
    from PIL import Image, ImageDraw, ImageFont

    font = ImageFont.load_default()
    methods = list(run.results)
    columns = len(methods) + 2  # reference and LR, then each method
    gap, label = 6, 28
    width = max(columns * (TILE + gap) + gap, 2 * (banner * run.high_res.shape[1] // run.high_res.shape[0]) + 3 * gap)
    block = 18 + 3 * (TILE + label + gap)
    height = 22 + banner + 20 + len(crops) * block + gap
    sheet = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(sheet)
    draw.text((gap, 4), f"{run.picture.dataset}/{run.picture.name}  x{run.scale}  protocol {protocol}  "
                        f"({run.high_res.shape[1]}x{run.high_res.shape[0]} from "
                        f"{run.low_res.shape[1]}x{run.low_res.shape[0]})", fill=(0, 0, 0), font=font)
    original = _fit(run.high_res, banner)
    factor = banner / run.high_res.shape[0]
    sheet.paste(Image.fromarray(original), (gap, 22))
    for index, crop in enumerate(crops):
        colour = BOX_COLOURS[index % len(BOX_COLOURS)]
        x0, y0 = gap + crop.x * factor, 22 + crop.y * factor
        draw.rectangle((x0, y0, x0 + crop.width * factor, y0 + crop.height * factor), outline=colour, width=2)
        draw.text((x0 + 3, y0 + 2), str(index + 1), fill=colour, font=font)
    enlarged = run.low_res.repeat(run.scale, axis=0).repeat(run.scale, axis=1)
    lr_x = 2 * gap + original.shape[1]
    sheet.paste(Image.fromarray(np.asarray(Image.fromarray(enlarged).resize((original.shape[1], banner),
                                                                            Image.Resampling.NEAREST))), (lr_x, 22))
    draw.text((gap, 24 + banner), "original, crops boxed", fill=(0, 0, 0), font=font)
    draw.text((lr_x, 24 + banner), f"LR input {run.low_res.shape[1]}x{run.low_res.shape[0]} (1/{run.scale}), "
                                   "nearest-enlarged", fill=(0, 0, 0), font=font)
    top = 22 + banner + 20
    for index, crop in enumerate(crops):
        colour = BOX_COLOURS[index % len(BOX_COLOURS)]
        draw.text((gap, top), f"crop {index + 1}: {crop.kind} at x={crop.x} y={crop.y} {crop.width}x{crop.height}",
                  fill=colour, font=font)
        parts = pictures[index]
        rows = [[("original", "", parts["reference"]), ("LR input", "nearest", parts["low_res"])]]
        rows[0] += [(name, f"{m['psnr']:.2f} dB  {m['ssim']:.3f}", m["crop"]) for name, m in parts["methods"].items()]
        rows.append([None, None] + [(name, "difference x4", m["difference"]) for name, m in parts["methods"].items()])
        rows.append([None, None] + [(name, "1 - SSIM", m["ssim_map"]) for name, m in parts["methods"].items()])
        for row_index, row in enumerate(rows):
            y = top + 18 + row_index * (TILE + label + gap)
            for column, tile in enumerate(row):
                if tile is None:
                    continue
                name, caption, picture = tile
                x = gap + column * (TILE + gap)
                image = Image.fromarray(picture).convert("RGB").resize((TILE, TILE), Image.Resampling.NEAREST)
                sheet.paste(image, (x, y))
                draw.text((x, y + TILE + 1), name[:22], fill=(0, 0, 0), font=font)
                draw.text((x, y + TILE + 13), caption, fill=(0, 0, 0), font=font)
        top += block
    return np.asarray(sheet)
