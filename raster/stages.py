"""The per-pixel stages of the tile rasterizer, one idea each, in pipeline order (numba).

Each stage has a plain twin in ``raster/reference.py`` (numpy, whole image at once)
and a test holding the two together in ``tests/test_raster_stages.py``:

===========================  ===========================  =================================
stage                        here                         plain twin
===========================  ===========================  =================================
triangle setup               ``triangle_setup``           ``reference.py:edge_functions``
coverage of a span           ``span_coverage``            ``reference.py:covered``
depth test                   ``depth_test_span``          ``reference.py:depth_test_stage``
bary_screen -> bary_clip     ``bary_screen_to_clip``;     ``reference.py:bary_clip_from_screen``
                             along a run
                             ``bary_screen_span``,
                             ``bary_clip_span``
attribute interpolation      ``interpolate``;             ``reference.py:interpolate``
                             ``interpolate_span``
texel fetch                  ``fetch_texel`` (bilinear    ``reference.py:sample``
                             along a run:
                             ``texture.bilinear_span``)
shading                      ``shade_intensity``          ``reference.py:shade``
===========================  ===========================  =================================

Fixed point: ``x_fixed = round(x_screen * 256)`` (``raster.clip``).  The edge
function of edge ``a -> b`` at a pixel centre ``p`` is, in exact int64::

    E_ab(p) = (b.x - a.x) (p.y - a.y) - (b.y - a.y) (p.x - a.x)

The corners come oriented so that ``area = E_ab(c) > 0``; a pixel is covered when
all three are positive, or zero on a *top-left* edge (the top-left rule: two
triangles sharing an edge traverse it in opposite directions and exactly one of
them owns the pixels on it).  ``bary_screen = (E_bc, E_ca, E_ab) / area`` is
affine in screen space; depth ``(z/w + 1)/2`` is interpolated with it.
Attributes use ``bary_clip_k = bary_screen_k inv_w_k / sum_j bary_screen_j inv_w_j``.

Compile-time budget: these functions hold no string formatting, no raise, no
array slicing with shape checks, and take one type each (called from one place),
so a cold compile builds each once.  Tuples bundle what travels together (see
``raster/tiles.py`` for the bundles), but the per-pixel stages take numbers and bare
arrays.  Each is ``@inner`` (``imaging/compiled.py``): called only from numba code, without
a Python wrapper (so ``python_callables(raster.stages)`` to call one from Python) and without
numba's runtime (they allocate nothing, so no reference counting).
"""
from __future__ import annotations

import numpy as np

from imaging.scalar import larger, smaller

from .clip import HALF, SUBPIXEL_BITS
from .compiled import inner, inner_inlined
from .texture import (FILTER_BILINEAR, FILTER_NEAREST, level_of_detail, sample_bilinear, sample_nearest,
                      sample_trilinear)

SHADE_NONE, SHADE_FLAT, SHADE_GOURAUD, SHADE_PHONG = 0, 1, 2, 3
#: Base colour (0..255) of a triangle without a material.
NO_MATERIAL_GREY = 204.0


# -- 1. triangle setup ---------------------------------------------------------------------------

@inner
def is_top_left(dx, dy):
    """Top edge (horizontal, going right) or left edge (going up the screen), with y pointing down."""
    return dy < 0 or (dy == 0 and dx > 0)


@inner
def edge_functions_at(corners_fixed, i, j):
    """The three edge functions ``(E_ab, E_bc, E_ca)`` of ``corners_fixed = (ax, ay, bx, by, cx, cy)`` at the
    centre of pixel ``(i, j)``, and their steps per pixel to the right, in exact int64 fixed point."""
    ax, ay, bx, by, cx, cy = corners_fixed
    px = (np.int64(i) << SUBPIXEL_BITS) + HALF
    py = (np.int64(j) << SUBPIXEL_BITS) + HALF
    edge = ((bx - ax) * (py - ay) - (by - ay) * (px - ax),
            (cx - bx) * (py - by) - (cy - by) * (px - bx),
            (ax - cx) * (py - cy) - (ay - cy) * (px - cx))
    step_x = (-(by - ay) << SUBPIXEL_BITS, -(cy - by) << SUBPIXEL_BITS, -(ay - cy) << SUBPIXEL_BITS)
    return edge, step_x


@inner
def triangle_setup(corners_fixed, i0, j0):
    """Edge functions of the oriented triangle ``corners_fixed = (ax, ay, bx, by, cx, cy)`` at the pixel
    centre ``(i0, j0)``, their steps per column and per row, and the top-left biases.

    Returns ``(edge_first, step_x, step_y, bias, inv_step_x)``, each ``(ab, bc, ca)``: a
    pixel is covered when every ``E + bias >= 0`` (bias 0 on a top-left edge, -1 elsewhere:
    an exact integer stand-in for ``E > 0 or (E == 0 and top-left)``); ``inv_step_x = 1 /
    step_x`` (0 for a horizontal edge) keeps divisions out of the row loop.
    """
    ax, ay, bx, by, cx, cy = corners_fixed
    edge_first, step_x = edge_functions_at(corners_fixed, i0, j0)
    step_y = ((bx - ax) << SUBPIXEL_BITS, (cx - bx) << SUBPIXEL_BITS, (ax - cx) << SUBPIXEL_BITS)
    bias = (np.int64(0) if is_top_left(bx - ax, by - ay) else np.int64(-1),
            np.int64(0) if is_top_left(cx - bx, cy - by) else np.int64(-1),
            np.int64(0) if is_top_left(ax - cx, ay - cy) else np.int64(-1))
    inv_step_x = (1.0 / step_x[0] if step_x[0] != 0 else 0.0, 1.0 / step_x[1] if step_x[1] != 0 else 0.0,
                  1.0 / step_x[2] if step_x[2] != 0 else 0.0)
    return edge_first, step_x, step_y, bias, inv_step_x


# -- 2. coverage of a span -----------------------------------------------------------------------

#: How far (in pixels) ``edge_span`` widens each float estimate of a bound: far more than the estimate's
#: rounding error (under 2^-40 of a pixel, see ``edge_span``), far less than a pixel.
BOUND_MARGIN = 2.0 ** -8


@inner
def edge_span(edge_at_first, step, inv_step, first_k, last_k):
    """Narrow ``[first_k, last_k]`` towards the ``k`` with ``edge_at_first + k * step >= 0``: to a span that
    holds every one of them, and at most the pixel next to each end besides.

    The bound ``q = -edge / step`` is estimated in floating point (``inv_step = 1 / step``; the edge
    functions are whole numbers below 2^53, so exact as floats): two roundings, so the estimate is within
    ``|q| 2^-51`` of ``q``, under 2^-40 of a pixel for a bound that falls inside a row (``|q| <= 2^9``;
    one outside is clamped to the row's end, where the error cannot move it).  Widened by
    ``BOUND_MARGIN`` and rounded outwards, it cuts no covered pixel, and lets one past the bound in only
    when ``q`` lies within the margin of a whole number.  The exact test is ``depth_test_span``'s, per
    pixel.  No integer test and no loop: a row costs three multiplications and roundings.  An empty span
    comes back with ``first_k > last_k``.  Cost: O(1) per row.
    """
    if step > 0:  # covered from the bound onwards
        estimate = smaller(larger(-edge_at_first * inv_step - BOUND_MARGIN, np.float64(first_k)),
                           np.float64(last_k + 1))
        first_k = np.int64(np.ceil(estimate))
    elif step < 0:  # covered up to the bound
        estimate = smaller(larger(-edge_at_first * inv_step + BOUND_MARGIN, np.float64(first_k - 1)),
                           np.float64(last_k))
        last_k = np.int64(np.floor(estimate))
    elif edge_at_first < 0:
        last_k = first_k - 1
    return first_k, last_k


@inner_inlined
def span_coverage(edge_row, step_x, inv_step_x, bias, last_k):
    """A span ``first_k .. last_k`` of a row of ``last_k + 1`` pixels that holds every covered pixel (see
    ``edge_span``), from the edge functions ``edge_row`` at its first pixel: each edge's span of the
    whole row, then their intersection.  NB: the three spans are independent (not one narrowed by the
    next), so the CPU works on the three at once rather than waiting for each in turn."""
    first_ab, last_ab = edge_span(edge_row[0] + bias[0], step_x[0], inv_step_x[0], np.int64(0), last_k)
    first_bc, last_bc = edge_span(edge_row[1] + bias[1], step_x[1], inv_step_x[1], np.int64(0), last_k)
    first_ca, last_ca = edge_span(edge_row[2] + bias[2], step_x[2], inv_step_x[2], np.int64(0), last_k)
    return larger(larger(first_ab, first_bc), first_ca), smaller(smaller(last_ab, last_bc), last_ca)


# -- 3. depth test -------------------------------------------------------------------------------

@inner
def depth_test_span(edges, inv_area, depth_abc, pixels, prim, depth, visible):
    """Coverage and depth test of ``count`` pixels of one row from ``first_pixel`` (``pixels = (first_pixel,
    count)``, a span from ``span_coverage``); the covered, closer ones record ``prim``.

    ``edges = (edge_first, step_x, bias)`` from ``triangle_setup``, ``edge_first`` at the span's first pixel.
    A pixel is covered when every ``E + bias >= 0`` (the top-left rule, exactly as ``triangle_setup`` says);
    ``depth_window = bary_screen . (z_a, z_b, z_c)`` in float32, less-than.  The edge functions come from
    the pixel number (``E + k step``) and the update is written as selects, so LLVM vectorises the loop.
    """
    edge_first, step_x, bias = edges
    depth_a, depth_b, depth_c = depth_abc
    first_pixel, count = pixels
    # The edge functions as float64, exactly: the clipper cuts every triangle to the guard band, so the corners
    # and the pixel centres lie in a square of side (16384 + 2 * 8192) * 256 = 2^23 in fixed point (the largest
    # side RenderSettings allows, clip.GUARD_PIXELS each way), and an edge function there, twice a triangle's
    # area, is an integer of at most 2^46 (as is E + k step at every pixel of the row): float64 holds every
    # integer up to 2^53, so these are the int64 values, in a loop of float operations that LLVM vectorises.
    # (clip.SCREEN_LIMIT, far outside the guard band, bounds only the int64 arithmetic.)  E + bias >= 0 with
    # bias 0 or -1 is E >= -bias: a whole-number threshold, exact too.
    edge_a, edge_b, edge_c = np.float64(edge_first[1]), np.float64(edge_first[2]), np.float64(edge_first[0])
    step_a, step_b, step_c = np.float64(step_x[1]), np.float64(step_x[2]), np.float64(step_x[0])
    least_a, least_b, least_c = np.float64(-bias[1]), np.float64(-bias[2]), np.float64(-bias[0])
    depth_row = depth[first_pixel:first_pixel + count]
    visible_row = visible[first_pixel:first_pixel + count]
    for k in range(count):
        at = np.float64(np.int32(k))  # (k < count <= a tile's side; see bary_clip_span for why int32)
        e_a = edge_a + at * step_a
        e_b = edge_b + at * step_b
        e_c = edge_c + at * step_c
        covered = (e_a >= least_a) & (e_b >= least_b) & (e_c >= least_c)
        depth_window = np.float32((e_a * inv_area) * depth_a + (e_b * inv_area) * depth_b + (e_c * inv_area) * depth_c)
        stored = depth_row[k]
        closer = covered & (depth_window < stored)
        depth_row[k] = depth_window if closer else stored
        visible_row[k] = prim if closer else visible_row[k]


# -- 4. bary_screen -> bary_clip -----------------------------------------------------------------

@inner_inlined
def bary_screen_span(corners_fixed, i, j):
    """``bary_screen`` along a row from the centre of pixel ``(i, j)``, as exact integers: the edge
    functions ``(E_bc, E_ca, E_ab)`` there and their steps per pixel to the right.  Pixel ``i + k`` has
    ``bary_screen = (edge + k step) / area``: the same integers the visibility pass tested."""
    (edge_ab, edge_bc, edge_ca), (step_ab, step_bc, step_ca) = edge_functions_at(corners_fixed, i, j)
    return (edge_bc, edge_ca, edge_ab), (step_bc, step_ca, step_ab)


@inner
def bary_screen_to_clip(bary_screen, inv_w):
    """Perspective correction: ``bary_clip_k = (bary_screen_k inv_w_k) / q`` with
    ``q = sum_k bary_screen_k inv_w_k`` (= 1/w at the pixel).  Returns ``(bary_clip, inv_q)``."""
    weighted_a = bary_screen[0] * inv_w[0]
    weighted_b = bary_screen[1] * inv_w[1]
    weighted_c = bary_screen[2] * inv_w[2]
    inv_q = 1.0 / (weighted_a + weighted_b + weighted_c)
    return (weighted_a * inv_q, weighted_b * inv_q, weighted_c * inv_q), inv_q


@inner_inlined
def bary_clip_span(edge, step, inv_area, inv_w, count, bary_clip, inv_q):
    """``bary_screen_to_clip`` at ``count`` pixels along a row (``edge, step`` from
    ``bary_screen_span``), into ``bary_clip`` (3, n) and ``inv_q`` (n): one loop of
    arithmetic only, which LLVM vectorises."""
    # The integers edge + k step as float64 sums, exactly (the bound in depth_test_span's comment), with k converted
    # from an int32: AVX2 does a vector int64 multiply, or an int64 -> float64 conversion, in several
    # instructions a lane, an int32 -> float64 conversion in one.
    edge_a, edge_b, edge_c = np.float64(edge[0]), np.float64(edge[1]), np.float64(edge[2])
    step_a, step_b, step_c = np.float64(step[0]), np.float64(step[1]), np.float64(step[2])
    for k in range(count):
        at = np.float64(np.int32(k))
        bary_screen = ((edge_a + at * step_a) * inv_area, (edge_b + at * step_b) * inv_area,
                       (edge_c + at * step_c) * inv_area)
        (bary_clip_a, bary_clip_b, bary_clip_c), inv_q_k = bary_screen_to_clip(bary_screen, inv_w)
        bary_clip[0, k] = bary_clip_a
        bary_clip[1, k] = bary_clip_b
        bary_clip[2, k] = bary_clip_c
        inv_q[k] = inv_q_k


# -- 5. attribute interpolation ------------------------------------------------------------------

@inner
def interpolate(bary_clip, values):
    """``sum_k bary_clip_k value_k``, summed left to right (the reference's order)."""
    return bary_clip[0] * values[0] + bary_clip[1] * values[1] + bary_clip[2] * values[2]


@inner_inlined
def interpolate_span(bary_clip, values, count, out):
    """``interpolate`` at ``count`` pixels: ``out[k] = sum_j bary_clip[j, k] values_j``."""
    for k in range(count):
        out[k] = interpolate((bary_clip[0, k], bary_clip[1, k], bary_clip[2, k]), values)


@inner
def corner_value(values, source, channel, extra_bary, extra, corner):
    """Attribute ``channel`` at ``corner`` of a primitive: the source triangle's own corner
    (``extra < 0``), or for a clipped primitive the mix of the source's corners by that corner's clip
    weights ``extra_bary[extra, corner]``."""
    if extra < 0:
        return np.float64(values[source, corner, channel])
    return (extra_bary[extra, corner, 0] * values[source, 0, channel]
            + extra_bary[extra, corner, 1] * values[source, 1, channel]
            + extra_bary[extra, corner, 2] * values[source, 2, channel])


@inner
def corner_triple(values, source, channel, extra_bary, extra, corner_b_c):
    """``corner_value`` at the primitive's corners a (corner 0), b and c (``corner_b_c``)."""
    return (corner_value(values, source, channel, extra_bary, extra, np.int64(0)),
            corner_value(values, source, channel, extra_bary, extra, corner_b_c[0]),
            corner_value(values, source, channel, extra_bary, extra, corner_b_c[1]))


# -- 6. texel fetch ------------------------------------------------------------------------------

@inner
def uv_footprint(corners_fixed, inv_area, inv_w, uv_u, uv_v):
    """Screen derivatives of ``q = 1/w``, ``u/w`` and ``v/w`` (all affine in screen space), for the
    trilinear footprint: ``(dq_dx, dq_dy, dsu_dx, dsu_dy, dsv_dx, dsv_dy)`` per pixel."""
    ax, ay, bx, by, cx, cy = corners_fixed
    inv_w_a, inv_w_b, inv_w_c = inv_w
    # d(bary_screen)/d(pixel): an edge function changes by -dy * 256 per column and dx * 256 per row
    dbary_a_dx = (-(cy - by) << SUBPIXEL_BITS) * inv_area
    dbary_b_dx = (-(ay - cy) << SUBPIXEL_BITS) * inv_area
    dbary_c_dx = (-(by - ay) << SUBPIXEL_BITS) * inv_area
    dbary_a_dy = ((cx - bx) << SUBPIXEL_BITS) * inv_area
    dbary_b_dy = ((ax - cx) << SUBPIXEL_BITS) * inv_area
    dbary_c_dy = ((bx - ax) << SUBPIXEL_BITS) * inv_area
    dq_dx = dbary_a_dx * inv_w_a + dbary_b_dx * inv_w_b + dbary_c_dx * inv_w_c
    dq_dy = dbary_a_dy * inv_w_a + dbary_b_dy * inv_w_b + dbary_c_dy * inv_w_c
    dsu_dx = dbary_a_dx * inv_w_a * uv_u[0] + dbary_b_dx * inv_w_b * uv_u[1] + dbary_c_dx * inv_w_c * uv_u[2]
    dsu_dy = dbary_a_dy * inv_w_a * uv_u[0] + dbary_b_dy * inv_w_b * uv_u[1] + dbary_c_dy * inv_w_c * uv_u[2]
    dsv_dx = dbary_a_dx * inv_w_a * uv_v[0] + dbary_b_dx * inv_w_b * uv_v[1] + dbary_c_dx * inv_w_c * uv_v[2]
    dsv_dy = dbary_a_dy * inv_w_a * uv_v[0] + dbary_b_dy * inv_w_b * uv_v[1] + dbary_c_dy * inv_w_c * uv_v[2]
    return dq_dx, dq_dy, dsu_dx, dsu_dy, dsv_dx, dsv_dy


@inner
def fetch_texel(texels, texel_levels, sampling, u, v, footprint, inv_q):
    """The texture's colour at ``(u, v)``, (r, g, b) floats 0..255.

    ``texels, texel_levels`` are the atlas's ``packed, packed_levels``; ``sampling = (level0,
    level_count, filter, wrap)`` of the texture (integers only: the per-pixel stages take numbers and
    bare arrays, see the module docstring).  Trilinear
    reads its level of detail from the footprint (``du/dx = (d(u/w)/dx - u dq/dx) / q``).
    """
    level0, level_count, texture_filter, texture_wrap = sampling
    if texture_filter == FILTER_NEAREST:
        return sample_nearest(texels, texel_levels, level0, u, v, texture_wrap)
    if texture_filter == FILTER_BILINEAR:
        return sample_bilinear(texels, texel_levels, level0, u, v, texture_wrap)
    dq_dx, dq_dy, dsu_dx, dsu_dy, dsv_dx, dsv_dy = footprint
    du_dx = (dsu_dx - u * dq_dx) * inv_q
    du_dy = (dsu_dy - u * dq_dy) * inv_q
    dv_dx = (dsv_dx - v * dq_dx) * inv_q
    dv_dy = (dsv_dy - v * dq_dy) * inv_q
    lod = level_of_detail(du_dx, dv_dx, du_dy, dv_dy, np.float64(texel_levels[level0, 1]),
                          np.float64(texel_levels[level0, 2]))
    return sample_trilinear(texels, texel_levels, level0, level_count, u, v, lod, texture_wrap)


# -- 7. shading ----------------------------------------------------------------------------------

@inner
def shade_intensity(shading, light, bary_clip, flat_intensity, corner_shade):
    """The light's factor at a pixel: 1 (none), the face's (flat), the corners' intensities
    interpolated (gouraud), or ``ambient + (1 - ambient) max(0, n.l / |n|)`` for the interpolated
    normal (phong).  ``light = (l_x, l_y, l_z, ambient)`` (unit direction towards the light);
    ``corner_shade`` holds the corners' intensities (gouraud, channel 0) or normals (phong)."""
    light_x, light_y, light_z, ambient = light
    if shading == SHADE_FLAT:
        return flat_intensity
    if shading == SHADE_GOURAUD:
        return interpolate(bary_clip, corner_shade[0])
    if shading == SHADE_PHONG:
        normal_x = interpolate(bary_clip, corner_shade[0])
        normal_y = interpolate(bary_clip, corner_shade[1])
        normal_z = interpolate(bary_clip, corner_shade[2])
        length = np.sqrt(normal_x * normal_x + normal_y * normal_y + normal_z * normal_z)
        lambert = 0.0
        if length > 0.0:
            lambert = (normal_x * light_x + normal_y * light_y + normal_z * light_z) / length
        return ambient + (1.0 - ambient) * larger(lambert, 0.0)
    return 1.0


@inner
def clamp_byte(value):
    """``round(value)`` into 0..255 (NaN -> 0)."""
    if not (value > 0.0):
        return np.uint8(0)
    if value >= 255.0:
        return np.uint8(255)
    return np.uint8(np.int64(value + 0.5))
