"""Test pictures the project makes itself, so the comparisons run on a fresh install.

``test_card`` puts a zone plate (left) beside sharp edges (right): the zone plate's
rings rise in frequency towards its corners, so aliasing shows as false rings
(moire) and blur as lost rings; the edges and thin lines show ringing (overshoot
halos of cubic and Lanczos kernels) and staircases (nearest).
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


def test_card(width: int = 512, height: int = 384) -> np.ndarray:
    """Zone plate on the left half, sharp edges on the right half: (height, width, 3) uint8."""
    left = width // 2
    card = np.empty((height, width, 3))
    card[:, :left] = zone_plate(left, height)[:, :, None]
    card[:, left:] = sharp_edges(width - left, height)
    return np.clip(np.rint(card * 255.0), 0, 255).astype(np.uint8)
