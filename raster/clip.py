"""Clip space: outcodes, the viewport transform to fixed point, and Sutherland-Hodgman clipping.

Clip space is what the projection matrix outputs, ``(x, y, z, w)``; a point is
inside the view volume when ``-w <= x, y, z <= w`` (OpenGL).  We clip only where
it matters:

- the near plane ``z >= -w`` always (behind it ``w`` goes to 0 and negative and
  the perspective division explodes a triangle across the screen);
- the far plane ``z <= w`` (depth stays in [0, 1]);
- a guard band ``|x| <= guard_x w``, ``|y| <= guard_y w`` several thousand pixels
  beyond the viewport, so fixed-point coordinates stay small enough for exact
  64-bit edge functions; triangles poking past the viewport but inside the guard
  band are not cut, the rasterizer's bounding box simply stops at the image edge.

Viewport (pixel centres at ``i + 1/2``, row 0 at the top)::

    x_screen = (x / w + 1) / 2 * width         column, 0 at the left edge
    y_screen = (1 - y / w) / 2 * height        row, 0 at the top edge
    depth    = (z / w + 1) / 2                 0 at near, 1 at far

        x_screen: 0    1    2
                  +----+----+--
                  | .  | .  |     pixel (i, j) covers [i, i+1) x [j, j+1);
                  +----+----+--   its centre "." is (i + 0.5, j + 0.5)
                  | .  | .  |
                  +----+----+--

and ``x_fixed = round(x_screen * 2^SUBPIXEL_BITS)`` (8 sub-pixel bits).
"""
from __future__ import annotations

import numpy as np

from .compiled import entry, inner

SUBPIXEL_BITS = 8
SUBPIXEL_ONE = 1 << SUBPIXEL_BITS
#: Half a pixel in fixed point: pixel (i, j)'s centre is ``(i << SUBPIXEL_BITS) + HALF``.
HALF = SUBPIXEL_ONE // 2
#: How far outside the image (pixels) the guard band reaches.
GUARD_PIXELS = 8192.0
#: Screen coordinates beyond this many pixels after clipping are rejected: with
#: 8 sub-pixel bits coordinates stay below 2^29 and edge-function products below 2^62.
SCREEN_LIMIT = 2.0e6

# Outcode bits of a clip-space vertex.
OUT_LEFT, OUT_RIGHT, OUT_BOTTOM, OUT_TOP = 1, 2, 4, 8
OUT_NEAR, OUT_FAR = 16, 32
OUT_GUARD = 64  # outside the guard band in x or y
OUT_NONFINITE = 128
#: Bits that make a triangle go through the clipper.
NEEDS_CLIP = OUT_NEAR | OUT_FAR | OUT_GUARD
#: Bits of which all three vertices sharing one means the triangle is wholly outside.
OUTSIDE_PLANES = OUT_LEFT | OUT_RIGHT | OUT_BOTTOM | OUT_TOP | OUT_NEAR | OUT_FAR

#: Rows of the polygon buffers: a convex triangle gains at most one vertex per plane
#: (3 + 6 = 9); the rest is headroom for rounding, and past it the polygon is dropped.
POLYGON_ROWS = 32
#: At most this many triangles come out of one clipped triangle (a fan of 9 vertices).
MAX_FAN = 7


def guard_factors(width: int, height: int) -> tuple[float, float]:
    """``guard_x, guard_y`` in NDC units: the guard band reaches ``GUARD_PIXELS`` past each image edge."""
    return 1.0 + 2.0 * GUARD_PIXELS / width, 1.0 + 2.0 * GUARD_PIXELS / height


@inner
def outcode(x, y, z, w, guard_x, guard_y):
    """Bit set of the planes ``(x, y, z, w)`` lies outside of (see the OUT_* constants)."""
    if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(z) and np.isfinite(w)):
        return OUT_NONFINITE
    code = 0
    if x < -w:
        code |= OUT_LEFT
    if x > w:
        code |= OUT_RIGHT
    if y < -w:
        code |= OUT_BOTTOM
    if y > w:
        code |= OUT_TOP
    if z < -w:
        code |= OUT_NEAR
    if z > w:
        code |= OUT_FAR
    if x < -guard_x * w or x > guard_x * w or y < -guard_y * w or y > guard_y * w:
        code |= OUT_GUARD
    return code


@inner
def to_screen(x, y, z, w, width, height):
    """Viewport transform of one clip-space point: ``(x_fixed, y_fixed, depth, inv_w, ok)``.

    ``ok`` is False when the result is not finite or beyond ``SCREEN_LIMIT`` (then
    the fixed coordinates are 0 and must not be used).
    """
    if not (w > 0.0):
        return np.int64(0), np.int64(0), 0.0, 0.0, False
    inv_w = 1.0 / w
    x_screen = (x * inv_w + 1.0) * 0.5 * width
    y_screen = (1.0 - y * inv_w) * 0.5 * height
    depth = (z * inv_w + 1.0) * 0.5
    if not (abs(x_screen) < SCREEN_LIMIT and abs(y_screen) < SCREEN_LIMIT and np.isfinite(depth)):
        return np.int64(0), np.int64(0), 0.0, 0.0, False
    x_fixed = np.int64(np.floor(x_screen * SUBPIXEL_ONE + 0.5))
    y_fixed = np.int64(np.floor(y_screen * SUBPIXEL_ONE + 0.5))
    return x_fixed, y_fixed, depth, inv_w, True


@entry
def project_vertex_range(start, stop, verts_world, world_to_clip, viewport, projected):
    """For vertices ``start .. stop-1``: ``verts_clip = world_to_clip @ [p, 1]``, the outcode, and (inside
    the guard band) the fixed-point screen position and ``(depth, 1/w)``.  O(stop - start), serial.

    ``viewport = (width, height, guard_x, guard_y)``; ``projected = (verts_clip (V, 4), vert_fixed
    (V, 2) int64, vert_zw (V, 2), vert_code (V,) int32)``, written here."""
    width, height, guard_x, guard_y = viewport
    verts_clip, vert_fixed, vert_zw, vert_code = projected
    for vertex in range(start, stop):
        px = verts_world[vertex, 0]
        py = verts_world[vertex, 1]
        pz = verts_world[vertex, 2]
        for row in range(4):
            verts_clip[vertex, row] = (world_to_clip[row, 0] * px + world_to_clip[row, 1] * py
                                       + world_to_clip[row, 2] * pz + world_to_clip[row, 3])
        x = verts_clip[vertex, 0]
        y = verts_clip[vertex, 1]
        z = verts_clip[vertex, 2]
        w = verts_clip[vertex, 3]
        code = outcode(x, y, z, w, guard_x, guard_y)
        x_fixed, y_fixed, depth, inv_w, ok = np.int64(0), np.int64(0), 0.0, 0.0, False
        if (code & (NEEDS_CLIP | OUT_NONFINITE)) == 0:
            x_fixed, y_fixed, depth, inv_w, ok = to_screen(x, y, z, w, width, height)
            if not ok:
                code |= OUT_GUARD  # send its triangles through the clipper, which rejects what it cannot place
        vert_fixed[vertex, 0] = x_fixed
        vert_fixed[vertex, 1] = y_fixed
        vert_zw[vertex, 0] = depth
        vert_zw[vertex, 1] = inv_w
        vert_code[vertex] = code


@inner
def _plane_distance(plane, x, y, z, w, guard_x, guard_y):
    """Signed distance-like value, >= 0 inside: near, far, left, right, bottom, top (guard band)."""
    if plane == 0:
        return z + w
    if plane == 1:
        return w - z
    if plane == 2:
        return x + guard_x * w
    if plane == 3:
        return guard_x * w - x
    if plane == 4:
        return y + guard_y * w
    return guard_y * w - y


@inner
def clip_polygon(polygon, count, scratch, guard_x, guard_y):
    """Sutherland-Hodgman: clip the convex polygon ``polygon[:count]`` (rows ``x, y, z, w, b0, b1, b2``:
    clip position and barycentric weights on the source triangle) against the six planes in turn.

    The intersection of an edge is always computed from its inside end towards its
    outside end, ``p = inside + t (outside - inside)``, ``t = d_in / (d_in - d_out)``:
    the two triangles sharing an edge then get bit-identical new vertices, so the
    clipped mesh stays watertight.  Attributes (the barycentric weights) are linear
    in clip space, so interpolating them with the same ``t`` is exact.
    Returns the new count (0 when nothing is left); the result is in ``polygon``.
    """
    for plane in range(6):
        if count == 0:
            return 0
        out_count = 0
        limit = scratch.shape[0] - 2
        for index in range(count):
            if out_count > limit:
                return 0
            current = polygon[index]
            previous = polygon[(index + count - 1) % count]
            d_current = _plane_distance(plane, current[0], current[1], current[2], current[3], guard_x, guard_y)
            d_previous = _plane_distance(plane, previous[0], previous[1], previous[2], previous[3], guard_x, guard_y)
            current_inside = d_current >= 0.0
            previous_inside = d_previous >= 0.0
            if current_inside != previous_inside:
                if previous_inside:
                    inside, outside, d_in, d_out = previous, current, d_previous, d_current
                else:
                    inside, outside, d_in, d_out = current, previous, d_current, d_previous
                t = d_in / (d_in - d_out)
                for k in range(7):
                    scratch[out_count, k] = inside[k] + t * (outside[k] - inside[k])
                out_count += 1
            if current_inside:
                for k in range(7):
                    scratch[out_count, k] = current[k]
                out_count += 1
        for index in range(out_count):
            for k in range(7):
                polygon[index, k] = scratch[index, k]
        count = out_count
    return count
