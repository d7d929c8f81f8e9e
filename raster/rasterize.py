"""Triangle setup, tile binning and the tile rasterizer (numba).

Coverage, in fixed point (``x_fixed = round(x_screen * 256)``, see ``raster.clip``).
For a triangle ``a, b, c`` and a pixel centre ``p``, the edge function of edge
``a -> b`` is::

    E_ab(p) = (b.x - a.x) (p.y - a.y) - (b.y - a.y) (p.x - a.x)      (exact int64)

With ``area = E_ab(c) > 0``, ``p`` is inside when all three edge functions are
positive.  Screen y points down, so a triangle counter-clockwise in NDC (front-
facing, OpenGL's default) has ``area < 0``: it gets ``b`` and ``c`` swapped; back-
face culling drops ``area > 0``.  A pixel centre exactly on an
edge belongs to the triangle only when the edge is a *top* edge (horizontal,
``b.y == a.y`` and ``b.x > a.x``: the interior lies below it on screen) or a
*left* edge (``b.y < a.y``: going up the screen, interior to its right).  Two
triangles sharing an edge traverse it in opposite directions, and exactly one of
``d`` and ``-d`` is top-left, so a shared edge's pixels are drawn exactly once.

Barycentrics: ``bary_screen = (E_bc, E_ca, E_ab) / area`` are affine in screen
space; depth ``(z/w + 1)/2`` is interpolated with them.  Attributes are
interpolated perspective-correctly with ``bary_clip_k = bary_screen_k / w_k /
sum_j (bary_screen_j / w_j)`` (1/w and attribute/w are affine in screen space).

Parallelism: triangles are binned into square tiles of the image; workers take
tiles (interleaved, so a model in the middle is shared fairly) and each tile's
pixels are written by exactly one worker: no write races, and the triangle order
within a tile is the submission order, so the image does not depend on the
thread count.  Depth test: float32, less-than, before any attribute work (early z).
"""
from __future__ import annotations

import numpy as np
from numba import get_num_threads, njit, prange

from .clip import (MAX_FAN, NEEDS_CLIP, OUT_NONFINITE, OUTSIDE_PLANES, POLYGON_ROWS, SUBPIXEL_BITS,
                   SUBPIXEL_ONE, clip_polygon, to_screen)
from .texture import (FILTER_BILINEAR, FILTER_NEAREST, level_of_detail, sample_bilinear, sample_nearest,
                      sample_trilinear)

TILE_SIZE = 64


def tile_size_for(width: int, height: int) -> int:
    """64-pixel tiles up to a megapixel (enough tiles to share between threads), 128 above (fewer
    triangles set up twice at tile borders); measured on the jeep at 784x364 and 1920x1080."""
    return TILE_SIZE if width * height <= 1 << 20 else 2 * TILE_SIZE
#: Below this many vertices or triangles the setup passes run on the calling thread.
PARALLEL_MIN = 16384
SHADE_NONE, SHADE_FLAT, SHADE_GOURAUD, SHADE_PHONG = 0, 1, 2, 3
STATUS_CULLED, STATUS_DRAW, STATUS_CLIP = 0, 1, 2
HALF = SUBPIXEL_ONE // 2


@njit(cache=True)
def pixel_bbox(ax, ay, bx, by, cx, cy, width, height):
    """Pixels whose centres ``(i + 1/2) * 256`` lie in the triangle's fixed-point bounding box,
    clamped to the image: ``(i0, j0, i1, j1)`` inclusive (empty when ``i0 > i1`` or ``j0 > j1``)."""
    min_x = min(ax, min(bx, cx))
    max_x = max(ax, max(bx, cx))
    min_y = min(ay, min(by, cy))
    max_y = max(ay, max(by, cy))
    # smallest i with i*256 + 128 >= min_x, largest with <= max_x (>> floors, also for negatives)
    i0 = (min_x - HALF + SUBPIXEL_ONE - 1) >> SUBPIXEL_BITS
    i1 = (max_x - HALF) >> SUBPIXEL_BITS
    j0 = (min_y - HALF + SUBPIXEL_ONE - 1) >> SUBPIXEL_BITS
    j1 = (max_y - HALF) >> SUBPIXEL_BITS
    i0 = max(i0, 0)
    j0 = max(j0, 0)
    i1 = min(i1, width - 1)
    j1 = min(j1, height - 1)
    return i0, j0, i1, j1


@njit(cache=True, parallel=True)
def setup_triangles(chunk_count, triangles, vert_fixed, vert_code, width, height, cull_backfaces, status, bbox):
    """``setup_triangle_range`` over all triangles in ``chunk_count`` chunks, in parallel."""
    total = triangles.shape[0]
    for chunk in prange(chunk_count):
        setup_triangle_range(total * chunk // chunk_count, total * (chunk + 1) // chunk_count, triangles,
                             vert_fixed, vert_code, width, height, cull_backfaces, status, bbox)


@njit(cache=True)
def setup_triangle_range(start, stop, triangles, vert_fixed, vert_code, width, height, cull_backfaces, status, bbox):
    """Classify triangles ``start .. stop-1``: culled, drawn as is, or sent to the clipper; store the pixel bbox.

    Culled: a non-finite vertex, all three vertices outside one plane of the view
    volume, zero area in fixed point, back-facing (when culling), or no pixel
    centre inside its bounding box.  O(stop - start), serial.
    """
    for tri in range(start, stop):
        a = triangles[tri, 0]
        b = triangles[tri, 1]
        c = triangles[tri, 2]
        code_a = vert_code[a]
        code_b = vert_code[b]
        code_c = vert_code[c]
        result = STATUS_CULLED
        if ((code_a | code_b | code_c) & OUT_NONFINITE) != 0 or (code_a & code_b & code_c & OUTSIDE_PLANES) != 0:
            result = STATUS_CULLED
        elif ((code_a | code_b | code_c) & NEEDS_CLIP) != 0:
            result = STATUS_CLIP
        else:
            ax = vert_fixed[a, 0]
            ay = vert_fixed[a, 1]
            bx = vert_fixed[b, 0]
            by = vert_fixed[b, 1]
            cx = vert_fixed[c, 0]
            cy = vert_fixed[c, 1]
            area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
            if area != 0 and not (cull_backfaces and area > 0):
                i0, j0, i1, j1 = pixel_bbox(ax, ay, bx, by, cx, cy, width, height)
                if i0 <= i1 and j0 <= j1:
                    bbox[tri, 0] = i0
                    bbox[tri, 1] = j0
                    bbox[tri, 2] = i1
                    bbox[tri, 3] = j1
                    result = STATUS_DRAW
        status[tri] = result


@njit(cache=True)
def clip_triangles(clip_list, triangles, verts_clip, width, height, guard_x, guard_y, cull_backfaces,
                   first_vertex, extra_fixed, extra_zw, extra_tris, extra_src, extra_bary, extra_bbox):
    """Clip the triangles listed in ``clip_list`` (Sutherland-Hodgman, see ``clip.clip_polygon``) and
    fan-triangulate what is left into extra primitives.

    New vertices go to ``extra_*`` (index ``first_vertex + k`` in the combined vertex
    arrays).  Each extra primitive keeps its source triangle and a 3x3 matrix
    ``extra_bary[e, corner, j]``: the weight of source corner ``j`` in its corner, so
    the rasterizer reads the source's attributes.  Capacity: ``MAX_FAN`` primitives
    and ``MAX_FAN + 2`` vertices per listed triangle.  Serial: clipped triangles are
    few.  Returns ``(vertex_count, primitive_count)``.
    """
    polygon = np.zeros((POLYGON_ROWS, 7))
    scratch = np.zeros((POLYGON_ROWS, 7))
    vertex_count = 0
    prim_count = 0
    for item in range(clip_list.shape[0]):
        tri = clip_list[item]
        for corner in range(3):
            vertex = triangles[tri, corner]
            for k in range(4):
                polygon[corner, k] = verts_clip[vertex, k]
            for k in range(3):
                polygon[corner, 4 + k] = 1.0 if k == corner else 0.0
        count = clip_polygon(polygon, 3, scratch, guard_x, guard_y)
        if count < 3 or count > MAX_FAN + 2:
            continue
        ok_all = True
        for index in range(count):
            x_fixed, y_fixed, depth, inv_w, ok = to_screen(polygon[index, 0], polygon[index, 1],
                                                           polygon[index, 2], polygon[index, 3], width, height)
            ok_all = ok_all and ok
            extra_fixed[vertex_count + index, 0] = x_fixed
            extra_fixed[vertex_count + index, 1] = y_fixed
            extra_zw[vertex_count + index, 0] = depth
            extra_zw[vertex_count + index, 1] = inv_w
        if not ok_all:
            continue
        for fan in range(1, count - 1):
            corners = (0, fan, fan + 1)
            ax = extra_fixed[vertex_count, 0]
            ay = extra_fixed[vertex_count, 1]
            bx = extra_fixed[vertex_count + fan, 0]
            by = extra_fixed[vertex_count + fan, 1]
            cx = extra_fixed[vertex_count + fan + 1, 0]
            cy = extra_fixed[vertex_count + fan + 1, 1]
            area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
            if area == 0 or (cull_backfaces and area > 0):
                continue
            i0, j0, i1, j1 = pixel_bbox(ax, ay, bx, by, cx, cy, width, height)
            if i0 > i1 or j0 > j1:
                continue
            for k in range(3):
                extra_tris[prim_count, k] = first_vertex + vertex_count + corners[k]
                for j in range(3):
                    extra_bary[prim_count, k, j] = polygon[corners[k], 4 + j]
            extra_src[prim_count] = tri
            extra_bbox[prim_count, 0] = i0
            extra_bbox[prim_count, 1] = j0
            extra_bbox[prim_count, 2] = i1
            extra_bbox[prim_count, 3] = j1
            prim_count += 1
        vertex_count += count
    return vertex_count, prim_count


@njit(cache=True)
def _prim_bbox(prim, status, bbox, extra_bbox, triangle_count):
    """``(drawn, i0, j0, i1, j1)`` of primitive ``prim`` (mesh triangle or extra)."""
    if prim < triangle_count:
        if status[prim] != STATUS_DRAW:
            return False, 0, 0, -1, -1
        return True, bbox[prim, 0], bbox[prim, 1], bbox[prim, 2], bbox[prim, 3]
    extra = prim - triangle_count
    return True, extra_bbox[extra, 0], extra_bbox[extra, 1], extra_bbox[extra, 2], extra_bbox[extra, 3]


@njit(cache=True)
def _count_chunk(chunk, chunk_count, status, bbox, extra_bbox, extra_count, tile_size, tiles_x, counts):
    triangle_count = status.shape[0]
    total = triangle_count + extra_count
    for prim in range(total * chunk // chunk_count, total * (chunk + 1) // chunk_count):
        drawn, i0, j0, i1, j1 = _prim_bbox(prim, status, bbox, extra_bbox, triangle_count)
        if drawn:
            for tile_y in range(j0 // tile_size, j1 // tile_size + 1):
                for tile_x in range(i0 // tile_size, i1 // tile_size + 1):
                    counts[chunk, tile_y * tiles_x + tile_x] += 1


@njit(cache=True)
def _fill_chunk(chunk, status, bbox, extra_bbox, extra_count, tile_size, tiles_x, offsets, tile_prims):
    triangle_count = status.shape[0]
    total = triangle_count + extra_count
    chunk_count = offsets.shape[0]
    cursor = offsets[chunk].copy()
    for prim in range(total * chunk // chunk_count, total * (chunk + 1) // chunk_count):
        drawn, i0, j0, i1, j1 = _prim_bbox(prim, status, bbox, extra_bbox, triangle_count)
        if drawn:
            for tile_y in range(j0 // tile_size, j1 // tile_size + 1):
                for tile_x in range(i0 // tile_size, i1 // tile_size + 1):
                    tile = tile_y * tiles_x + tile_x
                    tile_prims[cursor[tile]] = prim
                    cursor[tile] += 1


@njit(cache=True, parallel=True)
def bin_count(status, bbox, extra_bbox, extra_count, tile_size, tiles_x, counts):
    """``counts[chunk, tile]``: how many primitives of each chunk touch each tile (parallel over chunks)."""
    for chunk in prange(counts.shape[0]):
        _count_chunk(chunk, counts.shape[0], status, bbox, extra_bbox, extra_count, tile_size, tiles_x, counts)


@njit(cache=True, parallel=True)
def bin_fill(status, bbox, extra_bbox, extra_count, tile_size, tiles_x, offsets, tile_prims):
    """Write each primitive's index into the lists of the tiles it touches; ``offsets[chunk, tile]`` is
    where that chunk's part of the tile's list starts, so the lists keep submission order."""
    for chunk in prange(offsets.shape[0]):
        _fill_chunk(chunk, status, bbox, extra_bbox, extra_count, tile_size, tiles_x, offsets, tile_prims)


@njit(cache=True)
def bin_serial(status, bbox, extra_bbox, extra_count, tile_size, tiles_x, counts, pass_number, offsets, tile_prims):
    """Both passes as one chunk on the calling thread (pass 0: count, pass 1: fill): for small meshes
    waking the thread pool costs more than the work."""
    if pass_number == 0:
        _count_chunk(0, 1, status, bbox, extra_bbox, extra_count, tile_size, tiles_x, counts)
    else:
        _fill_chunk(0, status, bbox, extra_bbox, extra_count, tile_size, tiles_x, offsets, tile_prims)


def bin_primitives(status, bbox, extra_bbox, extra_count, width, height, tile_size=TILE_SIZE):
    """Per-tile primitive lists: ``(tile_start (tiles+1,), tile_prims)``; tile ``t``'s list is
    ``tile_prims[tile_start[t]:tile_start[t+1]]``.  Two parallel passes (count, fill) and a prefix sum."""
    tiles_x = (width + tile_size - 1) // tile_size
    tiles_y = (height + tile_size - 1) // tile_size
    tile_count = tiles_x * tiles_y
    total = status.shape[0] + extra_count
    parallel = total >= PARALLEL_MIN
    chunk_count = 4 * get_num_threads() if parallel else 1
    counts = np.zeros((chunk_count, tile_count), np.int64)
    if parallel:
        bin_count(status, bbox, extra_bbox, extra_count, tile_size, tiles_x, counts)
    else:
        bin_serial(status, bbox, extra_bbox, extra_count, tile_size, tiles_x, counts, 0, counts, counts[0])
    order = counts.T.ravel()  # tile-major, chunk-minor: chunk 0's primitives first within each tile
    starts = np.zeros(order.size + 1, np.int64)
    np.cumsum(order, out=starts[1:])
    offsets = np.ascontiguousarray(starts[:-1].reshape(tile_count, chunk_count).T)
    tile_start = np.append(starts[:-1:chunk_count], starts[-1]) if tile_count else np.zeros(1, np.int64)
    tile_prims = np.empty(int(starts[-1]), np.int64)
    if parallel:
        bin_fill(status, bbox, extra_bbox, extra_count, tile_size, tiles_x, offsets, tile_prims)
    else:
        bin_serial(status, bbox, extra_bbox, extra_count, tile_size, tiles_x, counts, 1, offsets, tile_prims)
    return tile_start, tile_prims, tiles_x, tiles_y


@njit(cache=True, inline="always")
def _is_top_left(dx, dy):
    """Top edge (horizontal, going right) or left edge (going up the screen), with y pointing down."""
    return dy < 0 or (dy == 0 and dx > 0)


@njit(cache=True, inline="always")
def _span(edge_at_first, step, inv_step, first_k, last_k):
    """Narrow ``[first_k, last_k]`` to the ``k`` with ``edge_at_first + k * step >= 0``, exactly.

    The bound ``-edge / step`` is estimated in floating point (``inv_step = 1 / step``,
    no integer division in the row loop) and then corrected with exact integer
    tests, so the span is the one the per-pixel test would give.  An empty span
    comes back with ``first_k > last_k``.
    """
    if step > 0:
        estimate = -edge_at_first * inv_step
        k = last_k + 1
        if estimate < last_k + 1:
            k = first_k if estimate < first_k else np.int64(np.ceil(estimate))
        while k > first_k and edge_at_first + (k - 1) * step >= 0:
            k -= 1
        while k <= last_k and edge_at_first + k * step < 0:
            k += 1
        first_k = k
    elif step < 0:
        estimate = -edge_at_first * inv_step
        k = first_k - 1
        if estimate > first_k - 1:
            k = last_k if estimate > last_k else np.int64(np.floor(estimate))
        while k < last_k and edge_at_first + (k + 1) * step >= 0:
            k += 1
        while k >= first_k and edge_at_first + k * step < 0:
            k -= 1
        last_k = k
    elif edge_at_first < 0:
        last_k = first_k - 1
    return first_k, last_k


@njit(cache=True)
def _corner_value(values, source, channel, is_extra, extra_bary, extra, corner):
    """Attribute ``channel`` at ``corner`` of a primitive: the source triangle's own corner, or for a
    clipped primitive the mix of the source's three corners by that corner's clip weights."""
    if not is_extra:
        return np.float64(values[source, corner, channel])
    return (extra_bary[extra, corner, 0] * values[source, 0, channel]
            + extra_bary[extra, corner, 1] * values[source, 1, channel]
            + extra_bary[extra, corner, 2] * values[source, 2, channel])


@njit(cache=True, inline="always")
def _clamp_byte(value):
    if not (value > 0.0):
        return np.uint8(0)
    if value >= 255.0:
        return np.uint8(255)
    return np.uint8(np.int64(value + 0.5))


@njit(cache=True, inline="always")
def _visibility_span(e_ab, e_bc, e_ca, step_ab, step_bc, step_ca, inv_area, za, zb, zc, first_pixel, count,
                     prim, depth, visible):
    """Depth-test ``count`` covered pixels of one row from ``first_pixel``; the closer ones record ``prim``.

    Edge functions from the pixel number (``e + k step``, exact integers, as the
    incremental sums would give) and the update as selects, without branches:
    LLVM can vectorise this loop.
    """
    for k in range(count):
        la = (e_bc + k * step_bc) * inv_area  # bary_screen
        lb = (e_ca + k * step_ca) * inv_area
        lc = (e_ab + k * step_ab) * inv_area
        z = np.float32(la * za + lb * zb + lc * zc)
        pixel = first_pixel + k
        stored = depth[pixel]
        closer = z < stored
        depth[pixel] = z if closer else stored
        visible[pixel] = prim if closer else visible[pixel]


@njit(cache=True)
def _prim_corners(prim, triangle_count, triangles, extra_tris, extra_src, vert_fixed):
    """Vertices of primitive ``prim`` oriented so that ``area > 0``.

    Returns ``(source, extra, va, vb, vc, kb, kc, ax, ay, bx, by, cx, cy, area)``:
    the source triangle, the extra index (-1 for a mesh triangle), the vertex
    indices playing a, b, c, which corner of the primitive plays b and c (a is
    corner 0), their fixed-point positions and the doubled area (0: degenerate).
    """
    if prim >= triangle_count:
        extra = prim - triangle_count
        source = extra_src[extra]
        va = extra_tris[extra, 0]
        vb = extra_tris[extra, 1]
        vc = extra_tris[extra, 2]
    else:
        extra = -1
        source = prim
        va = triangles[prim, 0]
        vb = triangles[prim, 1]
        vc = triangles[prim, 2]
    kb, kc = 1, 2
    ax = vert_fixed[va, 0]
    ay = vert_fixed[va, 1]
    bx = vert_fixed[vb, 0]
    by = vert_fixed[vb, 1]
    cx = vert_fixed[vc, 0]
    cy = vert_fixed[vc, 1]
    area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    if area < 0:  # front-facing (culling was decided at setup): swap b and c
        vb, vc = vc, vb
        kb, kc = kc, kb
        bx, cx = cx, bx
        by, cy = cy, by
        area = -area
    return source, extra, va, vb, vc, kb, kc, ax, ay, bx, by, cx, cy, area


@njit(cache=True, parallel=True)
def raster_tiles(tile_start, tile_prims, tiles_x, tiles_y, tile_size,
                 triangles, extra_tris, extra_src, extra_bary,
                 vert_fixed, vert_zw,
                 corner_uvs, tri_material, material_texture, material_colour,
                 shading, tri_intensity, corner_shade, light_direction, ambient,
                 texels, levels, first_level, level_count, texture_filter, texture_wrap,
                 width, height, background_row, color, depth, visible):
    """Rasterize every tile's primitives into ``color`` (H * W * 3,) uint8 and ``depth`` (H * W,) float32,
    flat views of the (H, W, 3) and (H, W) buffers (one index per pixel, no per-axis wraparound checks).

    Call it inside ``numba.parallel_chunksize(1)``: tiles are then handed to the
    threads one at a time (a thread the OS has put aside does not hold the frame
    up, and a model in the middle of the image is shared); each tile's pixels are
    written only by the thread that took it.  Per tile, two passes:

    1. visibility: clear the tile (depth 1, ``background_row`` (3 * tile_size,) uint8
       = the background colour repeated); for each primitive in submission
       order, the edge functions at the first pixel centre of its bounding box
       (clipped to the tile), exact per-row spans, then integer increments; a
       covered pixel whose depth (from ``bary_screen``) passes less-than records
       the primitive in ``visible`` (H * W,) int32;
    2. shading, once per visible pixel (deferred: with 3-4x overdraw on the jeep
       most fragments never get textured): the edge functions again (exact
       integers, so the same ``bary_screen``), ``bary_clip``, the attributes, the
       texel, the light.  Consecutive pixels of one primitive share its setup.

    Cost: O(rows of bounding boxes + covered pixels) + O(visible pixels x filter taps).
    """
    triangle_count = triangles.shape[0]
    tile_count = tiles_x * tiles_y
    for tile in prange(tile_count):
        tile_x0 = (tile % tiles_x) * tile_size
        tile_y0 = (tile // tiles_x) * tile_size
        tile_x1 = min(tile_x0 + tile_size, width) - 1
        tile_y1 = min(tile_y0 + tile_size, height) - 1
        # clear the tile here rather than in numpy: in parallel, and while it is in cache; row slices
        # (depth 1, no primitive, the background colour copied from a ready-made row) vectorise
        span = tile_x1 - tile_x0 + 1
        for j in range(tile_y0, tile_y1 + 1):
            first = j * width + tile_x0
            depth[first:first + span] = 1.0
            visible[first:first + span] = -1
            color[3 * first:3 * (first + span)] = background_row[:3 * span]
        # -- pass 1: visibility -------------------------------------------------------
        for item in range(tile_start[tile], tile_start[tile + 1]):
            prim = tile_prims[item]
            (source, extra, va, vb, vc, kb, kc,
             ax, ay, bx, by, cx, cy, area) = _prim_corners(prim, triangle_count, triangles, extra_tris,
                                                          extra_src, vert_fixed)
            if area == 0:
                continue
            i0, j0, i1, j1 = pixel_bbox(ax, ay, bx, by, cx, cy, width, height)
            i0 = max(i0, tile_x0)
            j0 = max(j0, tile_y0)
            i1 = min(i1, tile_x1)
            j1 = min(j1, tile_y1)
            if i0 > i1 or j0 > j1:
                continue
            # edge a->b weighs c, b->c weighs a, c->a weighs b
            bias_ab = 0 if _is_top_left(bx - ax, by - ay) else -1
            bias_bc = 0 if _is_top_left(cx - bx, cy - by) else -1
            bias_ca = 0 if _is_top_left(ax - cx, ay - cy) else -1
            px0 = (np.int64(i0) << SUBPIXEL_BITS) + HALF
            py0 = (np.int64(j0) << SUBPIXEL_BITS) + HALF
            row_ab = (bx - ax) * (py0 - ay) - (by - ay) * (px0 - ax)
            row_bc = (cx - bx) * (py0 - by) - (cy - by) * (px0 - bx)
            row_ca = (ax - cx) * (py0 - cy) - (ay - cy) * (px0 - cx)
            step_x_ab = -(by - ay) << SUBPIXEL_BITS
            step_x_bc = -(cy - by) << SUBPIXEL_BITS
            step_x_ca = -(ay - cy) << SUBPIXEL_BITS
            step_y_ab = (bx - ax) << SUBPIXEL_BITS
            step_y_bc = (cx - bx) << SUBPIXEL_BITS
            step_y_ca = (ax - cx) << SUBPIXEL_BITS
            inv_area = 1.0 / np.float64(area)
            za = vert_zw[va, 0]
            zb = vert_zw[vb, 0]
            zc = vert_zw[vc, 0]
            last = i1 - i0
            inv_step_ab = 1.0 / step_x_ab if step_x_ab != 0 else 0.0
            inv_step_bc = 1.0 / step_x_bc if step_x_bc != 0 else 0.0
            inv_step_ca = 1.0 / step_x_ca if step_x_ca != 0 else 0.0
            for j in range(j0, j1 + 1):
                # the row's span where all three biased edge functions are >= 0, in exact integers
                first_k, last_k = 0, last
                first_k, last_k = _span(row_ab + bias_ab, step_x_ab, inv_step_ab, first_k, last_k)
                first_k, last_k = _span(row_bc + bias_bc, step_x_bc, inv_step_bc, first_k, last_k)
                first_k, last_k = _span(row_ca + bias_ca, step_x_ca, inv_step_ca, first_k, last_k)
                _visibility_span(row_ab + first_k * step_x_ab, row_bc + first_k * step_x_bc,
                                 row_ca + first_k * step_x_ca, step_x_ab, step_x_bc, step_x_ca, inv_area,
                                 za, zb, zc, j * width + i0 + first_k, last_k - first_k + 1, np.int32(prim),
                                 depth, visible)
                row_ab += step_y_ab
                row_bc += step_y_bc
                row_ca += step_y_ca
        # -- pass 2: shade each visible pixel once ---------------------------------------
        current = -1
        is_extra = False
        inv_area = 0.0
        ax = ay = bx = by = cx = cy = np.int64(0)
        extra = 0
        source = 0
        iwa = iwb = iwc = 0.0
        ua = ub = uc = va_tex = vb_tex = vc_tex = 0.0
        texture = -1
        base_r = base_g = base_b = 0.0
        intensity_flat = 1.0
        sa = sb = sc = 1.0
        nax = nay = naz = nbx = nby = nbz = ncx = ncy = ncz = 0.0
        tex_width = tex_height = 1.0
        dq_dx = dq_dy = dsu_dx = dsu_dy = dsv_dx = dsv_dy = 0.0
        for j in range(tile_y0, tile_y1 + 1):
            for i in range(tile_x0, tile_x1 + 1):
                pixel = j * width + i
                prim = visible[pixel]
                if prim < 0:  # background, already cleared
                    continue
                if prim != current:  # this primitive's attributes at its corners a, b, c
                    current = prim
                    (source, extra, va, vb, vc, kb, kc,
                     ax, ay, bx, by, cx, cy, area) = _prim_corners(prim, triangle_count, triangles, extra_tris,
                                                                  extra_src, vert_fixed)
                    is_extra = extra >= 0
                    inv_area = 1.0 / np.float64(area)
                    iwa = vert_zw[va, 1]
                    iwb = vert_zw[vb, 1]
                    iwc = vert_zw[vc, 1]
                    ua = _corner_value(corner_uvs, source, 0, is_extra, extra_bary, extra, 0)
                    ub = _corner_value(corner_uvs, source, 0, is_extra, extra_bary, extra, kb)
                    uc = _corner_value(corner_uvs, source, 0, is_extra, extra_bary, extra, kc)
                    va_tex = _corner_value(corner_uvs, source, 1, is_extra, extra_bary, extra, 0)
                    vb_tex = _corner_value(corner_uvs, source, 1, is_extra, extra_bary, extra, kb)
                    vc_tex = _corner_value(corner_uvs, source, 1, is_extra, extra_bary, extra, kc)
                    material = tri_material[source]
                    texture = material_texture[material] if material >= 0 else -1
                    base_r = material_colour[material, 0] if material >= 0 else 204.0
                    base_g = material_colour[material, 1] if material >= 0 else 204.0
                    base_b = material_colour[material, 2] if material >= 0 else 204.0
                    if shading == SHADE_FLAT:
                        intensity_flat = tri_intensity[source]
                    elif shading == SHADE_GOURAUD:
                        sa = _corner_value(corner_shade, source, 0, is_extra, extra_bary, extra, 0)
                        sb = _corner_value(corner_shade, source, 0, is_extra, extra_bary, extra, kb)
                        sc = _corner_value(corner_shade, source, 0, is_extra, extra_bary, extra, kc)
                    elif shading == SHADE_PHONG:
                        nax = _corner_value(corner_shade, source, 0, is_extra, extra_bary, extra, 0)
                        nay = _corner_value(corner_shade, source, 1, is_extra, extra_bary, extra, 0)
                        naz = _corner_value(corner_shade, source, 2, is_extra, extra_bary, extra, 0)
                        nbx = _corner_value(corner_shade, source, 0, is_extra, extra_bary, extra, kb)
                        nby = _corner_value(corner_shade, source, 1, is_extra, extra_bary, extra, kb)
                        nbz = _corner_value(corner_shade, source, 2, is_extra, extra_bary, extra, kb)
                        ncx = _corner_value(corner_shade, source, 0, is_extra, extra_bary, extra, kc)
                        ncy = _corner_value(corner_shade, source, 1, is_extra, extra_bary, extra, kc)
                        ncz = _corner_value(corner_shade, source, 2, is_extra, extra_bary, extra, kc)
                    if texture >= 0:
                        tex_width = np.float64(levels[first_level[texture], 1])
                        tex_height = np.float64(levels[first_level[texture], 2])
                        if texture_filter > FILTER_BILINEAR:
                            # screen derivatives of u/w, v/w, 1/w for the trilinear footprint
                            dla_dx = (-(cy - by) << SUBPIXEL_BITS) * inv_area
                            dlb_dx = (-(ay - cy) << SUBPIXEL_BITS) * inv_area
                            dlc_dx = (-(by - ay) << SUBPIXEL_BITS) * inv_area
                            dla_dy = ((cx - bx) << SUBPIXEL_BITS) * inv_area
                            dlb_dy = ((ax - cx) << SUBPIXEL_BITS) * inv_area
                            dlc_dy = ((bx - ax) << SUBPIXEL_BITS) * inv_area
                            dq_dx = dla_dx * iwa + dlb_dx * iwb + dlc_dx * iwc
                            dq_dy = dla_dy * iwa + dlb_dy * iwb + dlc_dy * iwc
                            dsu_dx = dla_dx * iwa * ua + dlb_dx * iwb * ub + dlc_dx * iwc * uc
                            dsu_dy = dla_dy * iwa * ua + dlb_dy * iwb * ub + dlc_dy * iwc * uc
                            dsv_dx = dla_dx * iwa * va_tex + dlb_dx * iwb * vb_tex + dlc_dx * iwc * vc_tex
                            dsv_dy = dla_dy * iwa * va_tex + dlb_dy * iwb * vb_tex + dlc_dy * iwc * vc_tex
                px = (np.int64(i) << SUBPIXEL_BITS) + HALF
                py = (np.int64(j) << SUBPIXEL_BITS) + HALF
                la = ((cx - bx) * (py - by) - (cy - by) * (px - bx)) * inv_area  # bary_screen, as in pass 1
                lb = ((ax - cx) * (py - cy) - (ay - cy) * (px - cx)) * inv_area
                lc = ((bx - ax) * (py - ay) - (by - ay) * (px - ax)) * inv_area
                wa = la * iwa
                wb = lb * iwb
                wc = lc * iwc
                q = wa + wb + wc
                inv_q = 1.0 / q
                ca = wa * inv_q  # bary_clip
                cb = wb * inv_q
                cc = wc * inv_q
                if texture >= 0:
                    u = ca * ua + cb * ub + cc * uc
                    v = ca * va_tex + cb * vb_tex + cc * vc_tex
                    if texture_filter == FILTER_NEAREST:
                        red, green, blue = sample_nearest(texels, levels, first_level[texture], u, v, texture_wrap)
                    elif texture_filter == FILTER_BILINEAR:
                        red, green, blue = sample_bilinear(texels, levels, first_level[texture], u, v, texture_wrap)
                    else:
                        du_dx = (dsu_dx - u * dq_dx) * inv_q
                        du_dy = (dsu_dy - u * dq_dy) * inv_q
                        dv_dx = (dsv_dx - v * dq_dx) * inv_q
                        dv_dy = (dsv_dy - v * dq_dy) * inv_q
                        lod = level_of_detail(du_dx, dv_dx, du_dy, dv_dy, tex_width, tex_height)
                        red, green, blue = sample_trilinear(texels, levels, first_level[texture],
                                                            level_count[texture], u, v, lod, texture_wrap)
                else:
                    red, green, blue = base_r, base_g, base_b
                intensity = 1.0
                if shading == SHADE_FLAT:
                    intensity = intensity_flat
                elif shading == SHADE_GOURAUD:
                    intensity = ca * sa + cb * sb + cc * sc
                elif shading == SHADE_PHONG:
                    nx = ca * nax + cb * nbx + cc * ncx
                    ny = ca * nay + cb * nby + cc * ncy
                    nz = ca * naz + cb * nbz + cc * ncz
                    length = np.sqrt(nx * nx + ny * ny + nz * nz)
                    lambert = 0.0
                    if length > 0.0:
                        lambert = (nx * light_direction[0] + ny * light_direction[1]
                                   + nz * light_direction[2]) / length
                    intensity = ambient + (1.0 - ambient) * max(lambert, 0.0)
                color[3 * pixel] = _clamp_byte(red * intensity)
                color[3 * pixel + 1] = _clamp_byte(green * intensity)
                color[3 * pixel + 2] = _clamp_byte(blue * intensity)
