"""Animated GIF and APNG written one frame at a time: memory is a frame or two, not the whole animation.

Pillow's ``save(save_all=True, append_images=...)`` keeps every frame of the animation until the file
is closed (4.5 GB at 2,003 frames of 784x364), so ``tweenlab render`` writes the files itself, frame
by frame, into the temporary file ``imaging.atomic_output`` renames at the end:

GIF (89a): the global header and palette from Pillow's ``GifImagePlugin.getheader``, then per frame
  a graphic control block (its duration, in hundredths of a second) and the LZW data from
  ``GifImagePlugin.getdata``, cropped to the rectangle that changed since the frame before (the
  rest stays on screen: disposal "do not dispose"), then the trailer ``;``.  Every frame is
  quantised to the one shared palette beforehand (see ``tweenlab.animation_files._palette_image``).
APNG (the PNG extension): signature, ``IHDR`` (8-bit RGB), ``acTL`` (frame count, patched at the end),
  then per frame ``fcTL`` (the rectangle that changed, its offset, delay in ms; dispose none, blend
  source) and its zlib-compressed scanlines (``IDAT`` for the first, whole frame, which is also the
  still image, ``fdAT`` after), each row with the PNG "Up" filter; then ``IEND``.

Both merge a frame identical to the one before it into that frame (adding the durations), as Pillow
does, so the number of stored frames can be less than the number shown; ``write`` returns it.
"""
from __future__ import annotations

import struct
import zlib
from typing import BinaryIO, Iterable

import numpy as np

#: Largest delay an APNG fcTL holds with a denominator of 1000 (ms): uint16.
APNG_MAX_DELAY_MS = 65535


class GifStream:
    """Append palette frames ((H, W) uint8 indices into ``palette``) to an open binary file."""

    def __init__(self, handle: BinaryIO, palette_image, width: int, height: int, loop: int = 0):
        from PIL import GifImagePlugin, Image

        self.handle = handle
        self.palette_image = palette_image  # a P image whose palette every frame shares
        screen = Image.new("P", (width, height))  # the header takes the canvas size from its image
        screen.putpalette(palette_image.getpalette())
        header, _ = GifImagePlugin.getheader(screen, None, {"loop": loop, "optimize": False, "duration": 10})
        handle.writelines(header)
        self.previous: np.ndarray | None = None
        self.pending: tuple[np.ndarray, tuple[int, int, int, int], float] | None = None
        self.stored = 0

    def add(self, indices: np.ndarray, duration_ms: float) -> None:
        if self.previous is not None and np.array_equal(indices, self.previous):
            frame, box, duration = self.pending
            self.pending = (frame, box, duration + duration_ms)
            return
        self._flush()
        if self.previous is None:
            box = (0, 0, indices.shape[1], indices.shape[0])
        else:
            box = _changed_box(indices, self.previous, 1)
        self.pending = (indices, box, duration_ms)
        self.previous = indices

    def _flush(self) -> None:
        from PIL import GifImagePlugin, Image

        if self.pending is None:
            return
        indices, (left, top, right, bottom), duration = self.pending
        crop = np.ascontiguousarray(indices[top:bottom, left:right], dtype=np.uint8)
        image = Image.frombytes("P", (crop.shape[1], crop.shape[0]), crop.tobytes())
        image.putpalette(self.palette_image.getpalette())
        # duration in hundredths of a second (at least 1); disposal 1 keeps the rest of the frame on screen
        rounded = max(10, int(round(duration / 10.0)) * 10)
        self.handle.writelines(GifImagePlugin.getdata(image, (left, top), duration=rounded, disposal=1))
        self.pending = None
        self.stored += 1

    def close(self) -> int:
        self._flush()
        self.handle.write(b";")
        return self.stored


def _changed_box(now: np.ndarray, before: np.ndarray, channels: int) -> tuple[int, int, int, int]:
    """(left, top, right, bottom) of the pixels that differ between two (H, W * channels) frames.

    Reduced along contiguous rows first (a reduction over the short channel axis is several
    times slower)."""
    changed = now != before
    rows = np.flatnonzero(changed.any(axis=1))
    columns = np.flatnonzero(changed.any(axis=0).reshape(-1, channels).any(axis=1))
    return int(columns[0]), int(rows[0]), int(columns[-1]) + 1, int(rows[-1]) + 1


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


class ApngStream:
    """Append (H, W, 3) uint8 frames to an open, seekable binary file as an animated PNG."""

    def __init__(self, handle: BinaryIO, width: int, height: int, loop: int = 0):
        self.handle, self.width, self.height, self.loop = handle, width, height, loop
        handle.write(b"\x89PNG\r\n\x1a\n")
        handle.write(_chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)))
        self.actl_offset = handle.tell()
        handle.write(_chunk(b"acTL", struct.pack(">II", 0, loop)))  # the frame count is patched in close()
        self.sequence = 0
        self.previous: np.ndarray | None = None
        self.shown: np.ndarray | None = None  # the last frame written
        self.pending: tuple[np.ndarray, float] | None = None
        self.stored = 0

    def add(self, frame: np.ndarray, duration_ms: float) -> None:
        if frame.shape != (self.height, self.width, 3):
            raise ValueError(f"APNG frame of shape {frame.shape}, expected {(self.height, self.width, 3)}")
        if self.previous is not None and np.array_equal(frame, self.previous):
            self.pending = (self.pending[0], self.pending[1] + duration_ms)
            return
        self._flush()
        self.pending = (frame, duration_ms)
        self.previous = frame

    def _flush(self) -> None:
        if self.pending is None:
            return
        frame, duration = self.pending
        delay = int(min(APNG_MAX_DELAY_MS, max(0, round(duration))))
        if self.shown is None:
            left, top, right, bottom = 0, 0, self.width, self.height  # the first frame is the still image: whole
        else:  # only the rectangle that changed; the rest stays (dispose none, blend source)
            left, top, right, bottom = _changed_box(frame.reshape(self.height, -1), self.shown.reshape(self.height, -1), 3)
        width, height = right - left, bottom - top
        self.handle.write(_chunk(b"fcTL", struct.pack(">IIIIIHHBB", self.sequence, width, height, left, top,
                                                      delay, 1000, 0, 0)))
        self.sequence += 1
        rows_bytes = np.ascontiguousarray(frame[top:bottom, left:right]).reshape(height, width * 3)
        above = np.vstack([np.zeros((1, rows_bytes.shape[1]), np.uint8), rows_bytes[:-1]])
        filtered = np.empty((height, rows_bytes.shape[1] + 1), np.uint8)
        filtered[:, 0] = 2  # PNG filter "Up": each byte minus the byte above it, modulo 256
        filtered[:, 1:] = rows_bytes - above
        data = zlib.compress(filtered.tobytes(), 6)
        if self.stored == 0:
            self.handle.write(_chunk(b"IDAT", data))
        else:
            self.handle.write(_chunk(b"fdAT", struct.pack(">I", self.sequence) + data))
            self.sequence += 1
        self.shown = frame
        self.pending = None
        self.stored += 1

    def close(self) -> int:
        self._flush()
        self.handle.write(_chunk(b"IEND", b""))
        end = self.handle.tell()
        self.handle.seek(self.actl_offset)
        self.handle.write(_chunk(b"acTL", struct.pack(">II", self.stored, self.loop)))
        self.handle.seek(end)
        return self.stored


def write_frames(handle: BinaryIO, image_format: str, frames: Iterable[np.ndarray], durations_ms, palette_image=None,
                 loop: int = 0) -> int:
    """Write ``frames`` ((H, W, 3) uint8, or palette indices for GIF) one at a time; return the frames stored."""
    stream = None
    for frame, duration in zip(frames, durations_ms):
        if stream is None:
            if image_format == "GIF":
                stream = GifStream(handle, palette_image, frame.shape[1], frame.shape[0], loop)
            else:
                stream = ApngStream(handle, frame.shape[1], frame.shape[0], loop)
        stream.add(frame, float(duration))
    if stream is None:
        raise ValueError("no frames to write")
    return stream.close()
