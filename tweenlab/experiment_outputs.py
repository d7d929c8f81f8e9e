"""The experiment's pictures and files: difference images, the contact sheet (with the wheel crops), write_outputs.

``contact_sheet`` lays out one mid-interval frame per method beside the
reference, its amplified difference and the enlarged wheel nearest the camera
(the crop box is chosen during the run: ``tweenlab.experiment_framing.wheel_crop_box``);
``write_outputs`` writes every frame, GIF, the sheet, results.json and the
tables, each atomically.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from .animation_files import FRAME_GLOB
from .experiment import DIFFERENCE_GAIN, ExperimentResult
from .experiment_tables import _fmt, results_document, table_csv, table_markdown

# --------------------------------------------------------------------------- pictures


def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1 has only the fixed bitmap font
        return ImageFont.load_default()


def amplified_difference(image: np.ndarray, reference: np.ndarray, gain: float = DIFFERENCE_GAIN) -> np.ndarray:
    """``imaging.difference_image`` (grey, ``gain`` times the channel-mean |difference|) as RGB: black = equal."""
    from imaging import difference_image

    grey = difference_image(image, reference, gain=gain)
    return np.repeat(grey[..., None], 3, axis=2)


def contact_sheet(result: ExperimentResult) -> np.ndarray:
    """The sheet for one mid-interval frame: one column for the reference and one per method.

    Rows: the frame; ``DIFFERENCE_GAIN`` x |frame - reference|; the wheel nearest
    the camera enlarged (nearest neighbour, so the pixels are the rendered ones:
    the B-spline's shrunken wheel shows); its difference, enlarged.  Each column
    is labelled with the method and its PSNR for that frame.
    """
    from PIL import Image, ImageDraw

    index = result.sheet_index
    reference = result.reference_images[index]
    height, width = reference.shape[:2]
    # Halve big frames so the sheet stays a reasonable size; small ones stay as they are.
    scale = 0.5 if width > 400 else 1.0
    tile_w, tile_h = max(1, int(round(width * scale))), max(1, int(round(height * scale)))
    label_h = 34
    row = result.interpolated_indices.index(index)
    columns = [("reference (exact pose)", reference, None)]
    for name in result.methods:
        columns.append((name, result.method_images[name][index], result.methods[name].frames[row]["psnr"]))
    crop = result.wheel_crop
    rows = 4 if crop is not None else 2
    band = tile_h + label_h
    sheet = Image.new("RGB", (tile_w * len(columns), band * rows), (255, 255, 255))
    draw = ImageDraw.Draw(sheet)
    font = _font(13)

    def fit(array: np.ndarray, size, resample) -> Image.Image:
        image = Image.fromarray(np.ascontiguousarray(array))
        return image if image.size == size else image.resize(size, resample)

    lanczos, nearest = Image.Resampling.LANCZOS, Image.Resampling.NEAREST
    for column, (name, frame, value) in enumerate(columns):
        left = column * tile_w
        title = name if value is None else f"{name}: PSNR {_fmt(value, 2)} dB"
        draw.text((left + 4, 3), title, fill=(0, 0, 0), font=font)
        draw.text((left + 4, 18), f"frame {index}, t = {result.times[index]:.3g}", fill=(90, 90, 90), font=font)
        sheet.paste(fit(frame, (tile_w, tile_h), lanczos), (left, label_h))
        difference = amplified_difference(frame, reference)
        caption = f"difference x{DIFFERENCE_GAIN} (black = equal)" if value is None else f"|{name} - reference| x{DIFFERENCE_GAIN}"
        draw.text((left + 4, band + 3), caption, fill=(0, 0, 0), font=font)
        if value is not None:
            sheet.paste(fit(difference, (tile_w, tile_h), lanczos), (left, band + label_h))
        if crop is None:
            continue
        left_c, top_c, right_c, bottom_c = crop
        side = min(tile_w, tile_h)
        offset = left + (tile_w - side) // 2
        draw.text((left + 4, 2 * band + 3), "nearest wheel, enlarged", fill=(0, 0, 0), font=font)
        sheet.paste(fit(frame[top_c:bottom_c, left_c:right_c], (side, side), nearest), (offset, 2 * band + label_h))
        draw.text((left + 4, 3 * band + 3), f"its difference x{DIFFERENCE_GAIN}", fill=(0, 0, 0), font=font)
        if value is not None:
            sheet.paste(fit(difference[top_c:bottom_c, left_c:right_c], (side, side), nearest),
                        (offset, 3 * band + label_h))
    return np.asarray(sheet)


# --------------------------------------------------------------------------- files


#: The files ``tweenlab experiment`` writes (globs in its folder): what its manifest records and ``--force`` may remove.
EXPERIMENT_OUTPUTS = ("results.json", "table.md", "table.csv", "sheet.png", "report.md", "*.gif",
                      f"reference/{FRAME_GLOB}", f"frames/*/{FRAME_GLOB}", "plots/*.png")


def write_outputs(result: ExperimentResult, out_dir: Path, progress: bool = True) -> dict[str, Path]:
    """Write every output file (each atomically) into ``out_dir``; return their paths by role.

    PNG and GIF encoding run on two threads: Pillow's encoders release the GIL
    while they compress, so the two cores share the work.
    """
    from concurrent.futures import ThreadPoolExecutor

    from imaging import atomic_output, save_image
    from tqdm import tqdm

    from .animation_files import FRAME_PATTERN, write_animation

    out_dir = Path(out_dir)
    paths: dict[str, Path] = {}
    duration_ms = 1000.0 / result.settings.fps
    work = [(save_image, image, out_dir / "reference" / FRAME_PATTERN.format(index))
            for index, image in enumerate(result.reference_images)]
    for name, images in result.method_images.items():
        work += [(save_image, image, out_dir / "frames" / name / FRAME_PATTERN.format(index))
                 for index, image in enumerate(images)]
    animations = {"reference": result.reference_images, **result.method_images}
    for name, images in animations.items():
        paths[f"animation:{name}"] = out_dir / f"{name}.gif"
        work.append((lambda frames, path: write_animation(frames, path, duration_ms), images, paths[f"animation:{name}"]))
    paths["sheet"] = out_dir / "sheet.png"
    work.append((save_image, contact_sheet(result), paths["sheet"]))
    with tqdm(total=len(work), desc="writing", unit="file", file=sys.stderr, disable=not progress) as bar:
        with ThreadPoolExecutor(max_workers=2) as pool:
            for future in [pool.submit(function, data, path) for function, data, path in work]:
                future.result()
                bar.update(1)
    texts = {
        "results": ("results.json", json.dumps(results_document(result), indent=2, allow_nan=False) + "\n"),
        "table_md": ("table.md", table_markdown(result)),
        "table_csv": ("table.csv", table_csv(result)),
    }
    for role, (name, text) in texts.items():
        paths[role] = out_dir / name
        with atomic_output(paths[role]) as temporary:
            temporary.write_text(text, encoding="utf-8")
    return paths
