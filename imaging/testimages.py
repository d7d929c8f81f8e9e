"""Test pictures the project makes itself, so the comparisons run on a fresh install.

``test_card`` puts a zone plate (left) beside sharp edges (right): the zone plate's
rings rise in frequency towards its corners, so aliasing shows as false rings
(moire) and blur as lost rings; the edges and thin lines show ringing (overshoot
halos of cubic and Lanczos kernels) and staircases (nearest).  Below the edges sit
text-like strokes (letters drawn with Pillow's default font) and a flat grey patch.
``test_card_regions`` names each region's box, so compare-upscale scores them apart
instead of one figure the zone plate dominates.
"""
from __future__ import annotations

import numpy as np


def zone_plate(width: int, height: int, border_frequency: float = 0.1) -> np.ndarray:
    """``0.5 + 0.5 cos(k r^2)`` in [0, 1], float64 (height, width).

    Local frequency ``k r / pi`` cycles per pixel; ``k = pi f / r_max`` puts
    ``border_frequency`` f at the nearest border, half-way along a side (0.5 is
    Nyquist; the default 0.1 leaves rings that survive a 4x downscale (0.125) near
    the centre and rings that cannot, beyond).
    """
    rows, cols = np.mgrid[0:height, 0:width].astype(np.float64)
    rows -= (height - 1) / 2
    cols -= (width - 1) / 2
    radius_max = min(width, height) / 2
    return 0.5 + 0.5 * np.cos(np.pi * border_frequency / radius_max * (rows * rows + cols * cols))


def sharp_edges(width: int, height: int) -> np.ndarray:
    """Slanted black/white edges, 1-pixel lines at widening spacing and colour bars; float64 (height, width, 3) in [0, 1]."""
    rows, cols = np.mgrid[0:height, 0:width].astype(np.float64)
    picture = np.full((height, width, 3), 0.5)
    # A square turned by 5 degrees: slanted edges at every phase, the classic edge target.
    angle = np.deg2rad(5.0)
    u = (cols - width / 2) * np.cos(angle) + (rows - height / 3) * np.sin(angle)
    v = -(cols - width / 2) * np.sin(angle) + (rows - height / 3) * np.cos(angle)
    inside = (np.abs(u) < width / 4) & (np.abs(v) < height / 5)
    picture[inside] = 1.0
    picture[inside & (u * v > 0)] = 0.0
    # Thin dark lines on white, spacing 2, 3, 4, ... pixels.
    band = (rows >= 2 * height // 3) & (rows < 2 * height // 3 + height // 8)
    picture[band] = 1.0
    position, spacing = 2, 2
    while position < width - 2:
        picture[band & (cols == position)] = 0.0
        position += spacing
        spacing += 1
    # Saturated colour bars: chroma edges.
    bars = rows >= 2 * height // 3 + height // 8 + 2
    colours = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [0, 1, 1], [1, 0, 1], [0, 0, 0], [1, 1, 1]], float)
    index = np.minimum((cols * len(colours) / width).astype(int), len(colours) - 1)
    picture[bars] = colours[index[bars]]
    return picture


def text_strokes(width: int, height: int) -> np.ndarray:
    """Dark letters on white in rows of growing size: float64 (height, width) in [0, 1]."""
    from PIL import Image, ImageDraw, ImageFont

    canvas = Image.new("L", (width, height), 255)
    draw = ImageDraw.Draw(canvas)
    y, size = 1, 8
    while y < height - 4:
        try:
            font = ImageFont.load_default(size=size)
        except TypeError:  # Pillow < 10.1 has one bitmap size
            font = ImageFont.load_default()
        draw.text((2, y), "Rag Hx 0123 ampersand &", fill=0, font=font)
        y += size + 3
        size += 3
    return np.asarray(canvas, dtype=np.float64) / 255.0


def test_card_regions(width: int = 512, height: int = 384) -> dict[str, tuple[int, int, int, int]]:
    """Each region of ``test_card(width, height)`` as (x, y, w, h): zone plate, edges, text, flat, lines."""
    left = width // 2
    edges_height = int(0.45 * height)
    text_height = int(0.25 * height)
    flat_height = int(0.12 * height)
    lines_top = edges_height + text_height + flat_height
    return {
        "zone plate": (0, 0, left, height),
        "edges": (left, 0, width - left, edges_height),
        "text": (left, edges_height, width - left, text_height),
        "flat": (left, edges_height + text_height, width - left, flat_height),
        "lines and bars": (left, lines_top, width - left, height - lines_top),
    }


def test_card(width: int = 512, height: int = 384) -> np.ndarray:
    """Zone plate on the left half; on the right, from the top: slanted edges, text, flat grey, lines and
    colour bars (``test_card_regions`` gives the boxes): (height, width, 3) uint8."""
    regions = test_card_regions(width, height)
    card = np.empty((height, width, 3))
    x, y, w, h = regions["zone plate"]
    card[y:y + h, x:x + w] = zone_plate(w, h)[:, :, None]
    x, y, w, h = regions["edges"]
    card[y:y + h, x:x + w] = sharp_edges(w, 3 * h // 2)[:h]  # the slanted square sits in its top two thirds
    x, y, w, h = regions["text"]
    card[y:y + h, x:x + w] = text_strokes(w, h)[:, :, None]
    x, y, w, h = regions["flat"]
    card[y:y + h, x:x + w] = 0.5
    x, y, w, h = regions["lines and bars"]
    card[y:y + h, x:x + w] = sharp_edges(w, 3 * h)[2 * h:]  # the lines and colour bars of the edge target
    return np.clip(np.rint(card * 255.0), 0, 255).astype(np.uint8)
