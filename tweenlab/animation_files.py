"""A sequence's files: numbered PNG frames (``FRAME_PATTERN``), read back lazily, and the GIF/APNG made of them.

``write_animation`` turns frames into an animated GIF (one shared 256-colour palette, durations in
hundredths of a second) or APNG (full colour, milliseconds), streaming them one at a time through
``tweenlab.animation_writer`` into a temporary file that is renamed at the end
(``imaging.atomic_output``); ``LazyFrames`` is the frame files as a sequence that loads an image
when indexed, so memory is a frame or two whatever the length; ``read_animation`` gives what a
viewer would play (frame count, durations).
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from .frame_schedule import SequenceError

#: The numbered frame files of a rendered sequence (``str.format`` with the frame index).
FRAME_PATTERN = "frame_{:04d}.png"
#: The glob that matches every ``FRAME_PATTERN`` file (what a folder's ``--force`` may remove).
FRAME_GLOB = "frame_*.png"
#: ``--animation`` choice -> (file name, Pillow format).
ANIMATION_FORMATS = {"gif": ("animation.gif", "GIF"), "apng": ("animation.apng", "PNG")}


def write_animation(frames: Sequence[np.ndarray], path: str | Path, durations_ms, loop: int = 0) -> int:
    """Write an animated GIF (``.gif``) or APNG (``.apng``/``.png``) atomically; return the frames stored.

    ``frames`` is a sequence (``len`` and indexing; e.g. ``LazyFrames`` over PNG files): the frames
    are read and written one at a time (``tweenlab.animation_writer``), so memory is a frame or
    two, whatever the length.  ``durations_ms`` is one number or one per frame.  GIF stores
    durations in hundredths of a second (rounded here to the nearest 10 ms) and at most 256
    colours (one palette for the whole animation, see ``_palette_image``); APNG keeps full colour
    and millisecond durations.  NB: a frame identical to the one before it is merged into that one
    (adding the durations), as Pillow does, so a still stretch of the animation stores fewer frames
    than it shows; the count returned says how many.
    """
    from imaging import atomic_output

    from .animation_writer import write_frames

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".gif":
        image_format = "GIF"
    elif suffix in (".apng", ".png"):
        image_format = "PNG"
    else:
        raise SequenceError(f"{path}: animation must end in .gif, .apng or .png")
    count = len(frames)
    if not count:
        raise SequenceError(f"{path}: no frames to write")
    durations = np.broadcast_to(np.asarray(durations_ms, dtype=np.float64), (count,))
    if image_format == "GIF":
        durations = np.maximum(10.0, np.round(durations / 10.0) * 10.0)
    rgb = (np.ascontiguousarray(np.asarray(frames[index])[..., :3]).astype(np.uint8, copy=False) for index in range(count))
    palette = None
    if image_format == "GIF":
        palette = _palette_image(frames)
        rgb = (_quantize(frame, palette) for frame in rgb)
    with atomic_output(path) as temporary, open(temporary, "wb") as handle:
        return write_frames(handle, image_format, rgb, durations, palette_image=palette, loop=loop)


class LazyFrames:
    """The images of ``paths`` as a read-only sequence, each loaded when indexed (``imaging.load_image``)."""

    def __init__(self, paths: Sequence[Path]):
        self.paths = list(paths)

    def __len__(self) -> int:
        return len(self.paths)

    def __getitem__(self, index: int) -> np.ndarray:
        from imaging import load_image

        return load_image(self.paths[index])


def _palette_image(frames: Sequence[np.ndarray]):
    """One 256-colour palette (a Pillow P image) taken from up to four frames, for every frame.

    One palette for the whole animation keeps still regions still (no palette
    flicker) and is several times faster than Pillow's per-frame adaptive
    palette; frames are then quantised without dithering, which would add noise
    that differs from frame to frame.
    """
    from PIL import Image

    picks = list(range(0, len(frames), max(1, len(frames) // 4)))[:4]
    mosaic = np.concatenate([np.asarray(frames[index])[::2, ::2, :3].astype(np.uint8, copy=False) for index in picks], axis=0)
    return Image.fromarray(np.ascontiguousarray(mosaic)).quantize(colors=256, method=Image.Quantize.FASTOCTREE)


def _quantize(frame: np.ndarray, palette) -> np.ndarray:
    """(H, W) palette indices of an (H, W, 3) uint8 frame, nearest colours of ``palette``, no dithering."""
    from PIL import Image

    return np.asarray(Image.fromarray(frame).quantize(palette=palette, dither=Image.Dither.NONE))


def read_animation(path: str | Path) -> tuple[int, list[int]]:
    """(frame count, per-frame durations in ms) of a GIF or APNG, as a viewer would play it."""
    from PIL import Image, ImageSequence

    with Image.open(path) as image:
        durations = [int(frame.info.get("duration", 0)) for frame in ImageSequence.Iterator(image)]
    return len(durations), durations
